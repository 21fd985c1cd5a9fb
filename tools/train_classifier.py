"""Train the LOS/NLOS SVM that ships with skyvis (python/skyvis/data/los_nlos_svm.txt).

    python tools/train_classifier.py                      # simulate the training scenarios, train, write
    python tools/train_classifier.py --sim DIR ... --out model.txt

Training data: simulator truth of scenarios/classifier_train_a.toml and _b.toml (21 Shibuya sites
that are not among the ten evaluation points, at 08:00 and 18:00 GPS time; the evaluation runs
scenarios/shibuya10.toml at 12:00). The features are the engine's own (replayed with
--classifier none), so the model sees exactly what the engine computes live. C and γ are chosen
by leave-sites-out cross-validation on the training sites only; the final model is fitted on a
stratified random subset of the capacity of the SMO solver (SKYVIS_MAX_SVM_POINTS).

The SmartLoc labels train their own model in tools/eval_classifier.py (block cross-validation):
without ephemerides they lack elevation and residuals, so they cannot train this one.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TRAIN_SCENARIOS = [ROOT / "scenarios" / "classifier_train_a.toml", ROOT / "scenarios" / "classifier_train_b.toml"]
GRID_C = (0.3, 1.0, 3.0, 10.0)
GRID_GAMMA = ("scale", 0.1, 0.5, 1.0)
#: Cross-validated accuracies this close count as equal (the spread between folds is larger).
ACCURACY_TIE = 0.002
#: Support-vector budget from the speed target (≤ 50 µs of SVM per epoch at 40 satellites):
#: one RBF kernel costs ~7 ns on the reference host (skyvis_bench_classify), so 50 µs / 40 /
#: 7 ns ≈ 180 kernels per satellite; 150 leaves a margin (and the engine holds at most
#: SKYVIS_MAX_SUPPORT_VECTORS).
MAX_SUPPORT_VECTORS = 150


def simulate(scenarios, out_dir: Path) -> list[tuple[Path, list[str]]]:
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim import simulator

    logs = []
    for path in scenarios:
        sc = scenario_mod.load(path)
        d = out_dir / sc.name
        t0 = time.perf_counter()
        results = simulator.run(sc, d)
        nav = [str(p) for p in sc.ephemeris if p.suffix.lower() not in (".ubx", ".gz")]
        print(f"simulated {sc.name}: {len(results)} receivers in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        logs += [(Path(r["ubx"]), nav) for r in results]
    return logs


def training_samples(logs):
    from skyvis.labels import Samples, from_simulation

    parts = []
    for ubx, nav in logs:
        parts.append(from_simulation(ubx, nav=nav, location=f"{ubx.parent.name}/{ubx.stem}", classifier="none"))
    return Samples.concat(parts)


ELEVATION_BINS_DEG = (5.0, 15.0, 30.0, 50.0)


def subsample(y: np.ndarray, elevation: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k row indices spread evenly over the cells class × elevation band (0–5–15–30–50–90°, and
    unknown): a few hundred support-vector candidates must cover the low-elevation LOS and
    high-elevation NLOS corners that a uniform draw from city data almost never picks. Cells
    with fewer rows give all of them; the rest is drawn uniformly."""
    n = y.size
    if n <= k:
        return np.arange(n)
    band = np.where(np.isfinite(elevation), np.digitize(np.nan_to_num(elevation), ELEVATION_BINS_DEG), -1)
    cells = [np.flatnonzero((y == c) & (band == b)) for c in (0, 1) for b in range(-1, len(ELEVATION_BINS_DEG) + 1)]
    cells = [c for c in cells if c.size]
    per_cell = k // len(cells)
    chosen = [rng.choice(c, size=min(per_cell, c.size), replace=False) for c in cells]
    taken = np.concatenate(chosen)
    rest = np.setdiff1d(np.arange(n), taken)
    extra = rng.choice(rest, size=k - taken.size, replace=False) if k > taken.size else np.zeros(0, int)
    return np.sort(np.concatenate([taken, extra]))


def fit(X, y, elevation, C, gamma, k, rng, names):
    """SVC on a class × elevation-stratified subset of k rows (elevation NaN where unknown)."""
    from skyvis.svm import SVC

    idx = subsample(y, elevation, k, rng)
    labels = np.where(y[idx] == 1, "NLOS", "LOS")
    return SVC(C=C, gamma=gamma).fit(X[idx], labels, feature_names=names)


def cross_validate(X, y, elevation, sites, C, gamma, k, rng, names, folds=5) -> tuple[float, float]:
    """Accuracy over held-out sites (sites split into `folds` groups) and the mean number of
    support vectors of the fold models."""
    unique = np.array(sorted(set(sites)))
    order = rng.permutation(unique.size)
    correct = total = 0
    n_sv = []
    for f in range(folds):
        held = set(unique[order[f::folds]])
        test = np.array([s in held for s in sites])
        clf = fit(X[~test], y[~test], elevation[~test], C, gamma, k, rng, names)
        n_sv.append(clf.dual_coef_.shape[1])
        pred = clf.predict(X[test]) == "NLOS"
        correct += int(np.sum(pred == (y[test] == 1)))
        total += int(test.sum())
    return correct / total, float(np.mean(n_sv))


def main() -> int:
    from skyvis import _core
    from skyvis.labels import PAPER_FEATURES, impute

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", nargs="+", metavar="DIR", help="simulator output directories (default: simulate "
                    "the training scenarios); RINEX nav is taken from --nav")
    ap.add_argument("--nav", nargs="*", default=[], help="RINEX navigation files of the --sim logs")
    ap.add_argument("--features", nargs="+", default=list(PAPER_FEATURES), choices=list(_core.CLASSIFIER_FEATURES))
    ap.add_argument("--points", type=int, default=min(500, _core.MAX_SVM_POINTS), help="training subset size")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-support-vectors", type=int, default=min(MAX_SUPPORT_VECTORS, _core.MAX_SUPPORT_VECTORS),
                    help=f"support-vector budget of the chosen model (default {MAX_SUPPORT_VECTORS})")
    ap.add_argument("--out", default=str(ROOT / "python" / "skyvis" / "data" / "los_nlos_svm.txt"))
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    with tempfile.TemporaryDirectory() as tmp:
        if args.sim:
            from skyvis.labels import simulation_logs

            logs = [(p, args.nav) for d in args.sim for p in simulation_logs(d)]
        else:
            logs = simulate(TRAIN_SCENARIOS, Path(tmp))
        samples = training_samples(logs)
    if len(samples) == 0 or len(set(samples.y.tolist())) < 2:
        print("train_classifier: error: the training data need LOS and NLOS samples", file=sys.stderr)
        return 1
    X_raw = samples.columns(args.features)
    fill = np.nanmean(X_raw, axis=0)
    X = impute(X_raw, fill)
    elevation = samples.columns(["elevation_deg"])[:, 0]
    y = samples.y
    # Site = the point name after the scenario prefix ("classifier_train_a_A03" → "A03"): both
    # time windows of a site stay on the same side of every split.
    sites = np.array([s.split("/")[-1].rsplit("_", 1)[-1] for s in samples.location])
    print(f"{len(y)} samples from {len(set(samples.location))} receivers ({len(set(sites))} sites): "
          f"{np.mean(y == 1) * 100:.1f} % NLOS; features {', '.join(args.features)}")

    results = []
    print("| C | gamma | leave-sites-out accuracy | support vectors |\n|---:|---:|---:|---:|")
    for C in GRID_C:
        for gamma in GRID_GAMMA:
            try:
                acc, n_sv = cross_validate(X, y, elevation, sites, C, gamma, args.points,
                                           np.random.default_rng(args.seed), args.features)
            except ValueError as e:  # over the support-vector capacity
                print(f"| {C} | {gamma} | — ({e}) | |")
                continue
            print(f"| {C} | {gamma} | {acc * 100:.2f} % | {n_sv:.0f} |")
            results.append((acc, n_sv, C, gamma))
    if not results:
        print("train_classifier: error: no grid point trained within the capacities", file=sys.stderr)
        return 1
    # Inference costs one kernel per support vector and satellite: within the support-vector
    # budget, and among the grid points within ACCURACY_TIE of the best, the fewest vectors.
    within = [r for r in results if r[1] <= args.max_support_vectors]
    if not within:
        print(f"train_classifier: error: no grid point within {args.max_support_vectors} support vectors",
              file=sys.stderr)
        return 1
    results = within
    top = max(r[0] for r in results)
    best = min((r for r in results if r[0] >= top - ACCURACY_TIE - 1e-9), key=lambda r: r[1])
    acc, _, C, gamma = best
    clf = fit(X, y, elevation, C, gamma, args.points, rng, args.features)
    t0 = time.perf_counter()
    train_acc = float(np.mean((clf.predict(X) == "NLOS") == (y == 1)))
    dt = time.perf_counter() - t0
    header = (f"# skyvis LOS/NLOS SVM, written by tools/train_classifier.py (seed {args.seed}).\n"
              f"# Training data: simulator truth, scenarios/classifier_train_a.toml and _b.toml "
              f"({len(y)} samples, {len(set(sites))} Shibuya sites, {np.mean(y == 1) * 100:.1f} % NLOS);\n"
              f"# fitted on {min(args.points, len(y))} of them. Chosen by leave-sites-out CV: C = {C}, gamma = {gamma} "
              f"({acc * 100:.2f} %). Accuracy on all training samples {train_acc * 100:.2f} %.\n")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(header + clf.to_text())
    print(f"\nchosen C = {C}, gamma = {gamma}: leave-sites-out accuracy {acc * 100:.2f} %, "
          f"{clf.dual_coef_.shape[1]} support vectors, all-sample accuracy {train_acc * 100:.2f} % "
          f"({dt * 1e6 / len(y):.2f} µs per sample in Python)\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
