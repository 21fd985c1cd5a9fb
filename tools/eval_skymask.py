"""Evaluate the skymask estimators on simulator scenarios against the true skymask, in the layout
of paper 000 Table 3 (true vs estimated sky visibility: mean, SD over epochs) and paper 001
Tables 4–5 (|Δelevation| over azimuths: mean, SD, max), beside the naive baseline.

    python tools/eval_skymask.py                    # simulate shibuya10 now (15 min per point)
    python tools/eval_skymask.py --sim DIR [--every 60]

Configuration evaluated so far: GNSS only, single epoch, perfect classification (the truth
file's LOS; NLOS, blocked and not-tracked satellites are NLOS, paper 000 Table 1). Accumulated
windows, LEO and classifier-driven runs join as the issue progresses.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("spline", "svm", "naive")


def epoch_points(epoch: dict):
    sats = [s for s in epoch["sats"] if s["el"] > 0.0]
    az = np.array([s["az"] for s in sats], float)
    el = np.array([s["el"] for s in sats], float)
    los = np.array([s["state"] == "LOS" for s in sats], bool)
    return az, el, los


def evaluate(truth_files, every: int) -> None:
    import skyvis.skymask as sm

    vis_rows, del_rows = [], []
    for path in truth_files:
        name = path.name.split(".")[0].rsplit("_", 1)[-1]
        epochs = [json.loads(line) for line in open(path, encoding="utf-8")][::every]
        true = np.array(epochs[0]["skymask"])
        true_vis = sm.sky_visibility(true)
        vis = {m: [] for m in METHODS}
        dels = {m: [] for m in METHODS}
        for e in epochs:
            az, el, los = epoch_points(e)
            for m in METHODS:
                est = sm.estimate(az, el, los, method=m)
                vis[m].append(sm.sky_visibility(est))
                dels[m].append(sm.elevation_errors(est, true))
        vis_rows.append((name, true_vis, {m: np.array(v) for m, v in vis.items()}))
        del_rows.append((name, {m: np.concatenate(d) for m, d in dels.items()}))
    print("Sky visibility, GNSS only, single epoch, perfect classification (paper 000 Table 3 layout):\n")
    print("| location | true % | " + " | ".join(f"{m} mean / SD % | {m} abs err pp" for m in METHODS) + " |")
    print("|---|---:|" + "---:|---:|" * len(METHODS))
    errs = {m: [] for m in METHODS}
    for name, tv, v in vis_rows:
        cells = []
        for m in METHODS:
            err = abs(np.mean(v[m]) - tv) * 100
            errs[m].append(np.mean(np.abs(v[m] - tv)) * 100)
            cells.append(f"{np.mean(v[m]) * 100:.1f} / {np.std(v[m]) * 100:.1f} | {err:.1f}")
        print(f"| {name} | {tv * 100:.1f} | " + " | ".join(cells) + " |")
    print("| **mean** | | " + " | ".join(f"| {np.mean(errs[m]):.1f}" for m in METHODS) + " |")
    print("\n|Δelevation| over azimuths and epochs [deg] (paper 001 Tables 4–5 layout):\n")
    print("| location | " + " | ".join(f"{m} mean / SD / max" for m in METHODS) + " |")
    print("|---|" + "---:|" * len(METHODS))
    means = {m: [] for m in METHODS}
    for name, d in del_rows:
        for m in METHODS:
            means[m].append(np.mean(d[m]))
        print(f"| {name} | " + " | ".join(f"{np.mean(d[m]):.1f} / {np.std(d[m]):.1f} / {np.max(d[m]):.1f}"
                                         for m in METHODS) + " |")
    print("| **mean** | " + " | ".join(f"{np.mean(means[m]):.1f}" for m in METHODS) + " |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "shibuya10.toml"))
    ap.add_argument("--sim", metavar="DIR", help="an existing simulator output instead of simulating")
    ap.add_argument("--every", type=int, default=60, help="evaluate every N-th epoch (default 60: once a minute)")
    args = ap.parse_args()
    if args.every < 1:
        print("eval_skymask: error: --every must be >= 1", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        if args.sim:
            truth = sorted(Path(args.sim).glob("*.truth.jsonl"))
        else:
            from skyvis.sim import scenario as scenario_mod
            from skyvis.sim import simulator

            results = simulator.run(scenario_mod.load(args.scenario), Path(tmp))
            truth = [Path(r["truth"]) for r in results]
        if not truth:
            print("eval_skymask: error: no truth files", file=sys.stderr)
            return 2
        evaluate(truth, args.every)
    return 0


if __name__ == "__main__":
    sys.exit(main())
