"""Evaluate the LOS/NLOS classifiers: accuracy, NLOS precision/recall and the confusion matrix per
location and overall, for the C/N0 rule and the SVM, on simulator scenarios the SVM was not trained
on and on the real SmartLoc labels.

    python tools/eval_classifier.py                        # shibuya10 (simulated now) + SmartLoc
    python tools/eval_classifier.py --sim DIR --nav F...   # an existing simulator output
    python tools/eval_classifier.py --svm-model FILE --no-smartloc

Simulator: every tracked satellite of every epoch, engine labels (`--classifier cn0` and
`--classifier svm`, as skyvis-stream runs them) against the truth file. Non-tracked satellites
above the mask are NLOS under both classifiers (paper 000 Table 1) and are not counted.
Positioning: 2D error of wls and of wls-ne with each classifier against the truth.

SmartLoc (u-blox M8, Berlin, 31 epochs at 5 Hz, 542 labelled measurements): no ephemeris, so
the features are C/N0, pseudorange-rate consistency and pseudorange σ. The SVM is trained and
tested by blocks of consecutive epochs (leave one block out), never on the test block's epochs.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SMARTLOC = ROOT.parent / "shared" / "data" / "labels" / "smartloc_berlin_rawx_nlos_labels.csv"
SMARTLOC_FEATURES = ("cn0_dbhz", "pr_rate_consistency_m_s", "pr_std_m")


def pct(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{x * 100:.1f}"


def confusion_table(rows: list[tuple[str, object, object]]) -> str:
    """rows: (location, Confusion of the C/N0 rule, Confusion of the SVM)."""
    out = ["| location | samples | NLOS % | C/N0 acc % | C/N0 NLOS prec / rec % | C/N0 TP FP FN TN "
           "| SVM acc % | SVM NLOS prec / rec % | SVM TP FP FN TN |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, c, s in rows:
        nlos = (c.tp + c.fn) / c.n if c.n else float("nan")
        out.append(f"| {name} | {c.n} | {pct(nlos)} | {pct(c.accuracy)} | {pct(c.precision)} / {pct(c.recall)} "
                   f"| {c.tp} {c.fp} {c.fn} {c.tn} | {pct(s.accuracy)} | {pct(s.precision)} / {pct(s.recall)} "
                   f"| {s.tp} {s.fp} {s.fn} {s.tn} |")
    return "\n".join(out)


def paper_table(rows: list[tuple[str, float, object, object]]) -> str:
    """Paper 000 Tables 4 and 6 layout: one column per location."""
    names = [r[0] for r in rows]
    lines = ["| Location | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names),
             "| Real visibility (%) | " + " | ".join(f"{r[1] * 100:.1f}" for r in rows) + " |",
             "| C/N0 classification accuracy (%) (Table 4) | " + " | ".join(pct(r[2].accuracy) for r in rows) + " |",
             "| SVM classification accuracy (%) (Table 6) | " + " | ".join(pct(r[3].accuracy) for r in rows) + " |"]
    return "\n".join(lines)


def two_d_errors(ubx, nav, truth, **options) -> np.ndarray:
    import skyvis

    errs = []
    for e in skyvis.replay(ubx, nav=nav or None, **options):
        t = truth.get(round(e.tow, 3))
        if e.fix and t is not None:
            dn = (e.solution["lat_deg"] - t["lat"]) * 111_320.0
            de = (e.solution["lon_deg"] - t["lon"]) * 111_320.0 * math.cos(math.radians(t["lat"]))
            errs.append(math.hypot(dn, de))
    return np.asarray(errs)


def evaluate_simulation(logs, svm_model, positioning: bool) -> None:
    import json

    from skyvis.labels import Confusion, Samples, from_simulation
    from skyvis.sim.city import sky_visibility

    rows, paper, pos_rows = [], [], []
    all_cn0, all_svm = [], []
    for ubx, nav in logs:
        name = ubx.stem.rsplit("_", 1)[-1]
        cn0 = from_simulation(ubx, nav=nav, location=name, classifier="cn0")
        svm = from_simulation(ubx, nav=nav, location=name, classifier="svm", svm_model=svm_model)
        all_cn0.append(cn0)
        all_svm.append(svm)
        c, s = Confusion.of(cn0.y, cn0.predicted), Confusion.of(svm.y, svm.predicted)
        rows.append((name, c, s))
        with open(ubx.with_suffix(".truth.jsonl"), encoding="utf-8") as f:
            truth = [json.loads(line) for line in f]
        paper.append((name, sky_visibility(truth[0]["skymask"]), c, s))
        if positioning:
            by_tow = {round(t["tow"], 3): t for t in truth}
            errs = [two_d_errors(ubx, nav, by_tow, mode="wls"),
                    two_d_errors(ubx, nav, by_tow, mode="wls-ne", classifier="cn0"),
                    two_d_errors(ubx, nav, by_tow, mode="wls-ne", classifier="svm", svm_model=svm_model)]
            pos_rows.append((name, len(truth), errs))
    cn0, svm = Samples.concat(all_cn0), Samples.concat(all_svm)
    rows.append(("**overall**", Confusion.of(cn0.y, cn0.predicted), Confusion.of(svm.y, svm.predicted)))
    print(confusion_table(rows))
    print("\nIn the layout of paper 000 Tables 4 and 6:\n")
    print(paper_table(paper))
    if positioning:
        print("\n2D error against the truth, mean / RMS [m] (fixes / epochs):\n")
        print("| location | wls | wls-ne, C/N0 | wls-ne, SVM |\n|---|---:|---:|---:|")
        for name, n, errs in pos_rows:
            cells = [f"{np.mean(e):.1f} / {np.sqrt(np.mean(e ** 2)):.1f} ({e.size}/{n})" if e.size else f"— (0/{n})"
                     for e in errs]
            print(f"| {name} | " + " | ".join(cells) + " |")


def evaluate_smartloc(path: Path, blocks: int) -> None:
    from skyvis.labels import Confusion, from_smartloc, impute
    from skyvis.svm import SVC

    samples = from_smartloc(path, classifier="cn0")
    c = Confusion.of(samples.y, samples.predicted)
    X_raw = samples.columns(SMARTLOC_FEATURES)
    epochs = np.unique(samples.epoch)
    edges = np.array_split(epochs, blocks)
    predicted = np.full(len(samples), -1, np.int8)
    for held in edges:
        test = np.isin(samples.epoch, held)
        fill = np.nanmean(X_raw[~test], axis=0)
        X_train = impute(X_raw[~test], fill)
        clf = SVC(C=1.0, gamma="scale").fit(X_train, np.where(samples.y[~test] == 1, "NLOS", "LOS"))
        # The engine fills a missing feature with the model's training mean: the same here.
        predicted[test] = np.where(clf.predict(impute(X_raw[test], clf.scale_mean_)) == "NLOS", 1, 0)
    s = Confusion.of(samples.y, predicted)
    print(f"SmartLoc Berlin ({path.name}): {len(samples)} labelled measurements in {epochs.size} epochs; "
          f"SVM on {', '.join(SMARTLOC_FEATURES)} (C = 1, gamma = scale), leave-one-block-out over {blocks} "
          f"blocks of consecutive epochs\n")
    print(confusion_table([("SmartLoc Berlin", c, s)]))
    valid = np.isfinite(X_raw).all(axis=1)
    print(f"\n(pseudorange-rate consistency available for {np.sum(np.isfinite(X_raw[:, 1]))} of {len(samples)} "
          f"measurements: the M8 reports carrier lock for the rest too briefly; rows with every feature: {valid.sum()})")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "shibuya10.toml"),
                    help="scenario to simulate and evaluate on (default: the ten Shibuya points)")
    ap.add_argument("--sim", metavar="DIR", help="evaluate an existing simulator output instead")
    ap.add_argument("--nav", nargs="*", default=[], help="RINEX navigation files of --sim")
    ap.add_argument("--svm-model", help="SVM model (default: the packaged one)")
    ap.add_argument("--no-positioning", action="store_true", help="skip the wls / wls-ne error table")
    ap.add_argument("--no-smartloc", action="store_true")
    ap.add_argument("--blocks", type=int, default=5, help="SmartLoc epoch blocks (default 5)")
    args = ap.parse_args()

    from skyvis.engine import DEFAULT_SVM_MODEL
    from skyvis.labels import simulation_logs

    model = args.svm_model or DEFAULT_SVM_MODEL
    with tempfile.TemporaryDirectory() as tmp:
        if args.sim:
            logs = [(p, args.nav) for p in simulation_logs(args.sim)]
            title = args.sim
        else:
            from skyvis.sim import scenario as scenario_mod
            from skyvis.sim import simulator

            sc = scenario_mod.load(args.scenario)
            results = simulator.run(sc, Path(tmp))
            nav = [str(p) for p in sc.ephemeris if p.suffix.lower() not in (".ubx", ".gz")]
            logs = [(Path(r["ubx"]), nav) for r in results]
            title = args.scenario
        print(f"## Simulator: {title} (SVM model {model})\n")
        evaluate_simulation(logs, model, not args.no_positioning)
    if not args.no_smartloc and SMARTLOC.exists():
        print("\n## Real labels\n")
        evaluate_smartloc(SMARTLOC, args.blocks)
    return 0


if __name__ == "__main__":
    sys.exit(main())
