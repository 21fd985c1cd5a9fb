"""Evaluate the skymask estimators on simulator scenarios against the true skymask, beside the
naive baseline, in the layouts of paper 000 Table 3 / Table 7 (true vs estimated sky visibility:
mean, SD over epochs) and paper 001 Tables 4–5 (|Δelevation| over azimuths: mean, SD, max), and
the sensitivity curve of paper 000 Fig. 15.

    python tools/eval_skymask.py                      # simulate shibuya10 now (15 min per point)
    python tools/eval_skymask.py --sim DIR [--every 60] [--runs 100]

Configurations (each with spline, svm, combined (their mean) and the naive baseline), tables 1–3b
for two GNSS skies:
the simulator's (the satellites of the scenario's broadcast ephemerides, visibility from its ray
tracing) and a multi-GNSS receiver's (every GPS, GLONASS, Galileo, BeiDou and QZSS satellite of
the 2024 GNSS element sets at --tle-time, visibility against the true skymask):
  1. GNSS only, single epoch, perfect classification (the truth file's LOS; NLOS, blocked and
     not-tracked satellites are NLOS, paper 000 Table 1);
  2. GNSS + LEO (the 2024 TLE set shifted to the scenario, --tle-time), single epoch, perfect;
  3. GNSS only, accumulated over the whole 15-minute scenario (skyvis.skymask.Accumulator), perfect;
     and GNSS + LEO accumulated (LEO points every --leo-every seconds, the store thinned to the
     boundary's bounds when full);
  4. GNSS only, single epoch, C/N0 and SVM classification: the simulated UBX log replayed by the
     engine, points = its labelled satellite table (what the engine's skymask stage takes);
  5. what the labels leave open, per configuration: the interval the points within ±5° / ±15°
     bound the boundary to at each azimuth, its width and how often the truth lies outside it
     (the information an estimate from binary labels starts from), beside the error of the true
     skymask sampled at the points' azimuths (what azimuth coverage alone would allow), also
     for every visible LEO satellite rather than --tle-max of them;
  6. Fig. 15: estimated sky visibility against classification accuracy at the points of lowest,
     middle and highest true visibility (k random satellites flipped, `--runs` runs per level).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Optional

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("spline", "svm", "combined", "naive")
DEFAULT_TLES = ("starlink.txt", "oneweb.txt", "globalstar.txt", "orbcomm.txt", "iridium-next.txt")


def truth_points(epoch: dict):
    sats = [s for s in epoch["sats"] if s["el"] > 0.0]
    az = np.array([s["az"] for s in sats], float)
    el = np.array([s["el"] for s in sats], float)
    los = np.array([s["state"] == "LOS" for s in sats], bool)
    return az, el, los


def engine_points(epoch, label_margin: float):
    """What the engine's skymask stage takes: labelled satellites with an elevation, without
    those labelled within the classifier's margin (|score| < margin; no score: kept)."""
    s = epoch.sats
    keep = (s["label"] >= 0) & np.isfinite(s["elevation_deg"]) & (s["elevation_deg"] >= 0)
    keep &= ~(np.abs(s["nlos_score"]) < label_margin)
    return s["azimuth_deg"][keep].astype(float), s["elevation_deg"][keep].astype(float), s["label"][keep] == 0


class Location:
    def __init__(self, truth_path: Path):
        self.name = truth_path.name.split(".")[0].rsplit("_", 1)[-1]
        self.ubx = truth_path.with_name(truth_path.name.replace(".truth.jsonl", ".ubx"))
        self.epochs = [json.loads(line) for line in open(truth_path, encoding="utf-8")]
        self.mask = np.array(self.epochs[0]["skymask"], float)


# Half widths [deg] of the azimuth neighbourhoods in the "what the labels leave open" table.
OPEN_HALF_WIDTHS = (5.0, 15.0)


def label_interval(az, el, los, half_width_deg: float):
    """Per azimuth of the skymask grid (element i at i + 1°): the interval binary labels leave for
    the boundary there, from the points within ±half_width_deg — above the highest NLOS point
    (0° without one) and below the lowest LOS point (90° without one). Returns (low, high)."""
    grid = np.arange(1.0, 361.0)
    near = np.abs((grid[:, None] - np.asarray(az, float)[None, :] + 180.0) % 360.0 - 180.0) <= half_width_deg
    el = np.asarray(el, float)[None, :]
    los = np.asarray(los, bool)[None, :]
    low = np.where(near & ~los, el, 0.0).max(axis=1, initial=0.0)
    high = np.where(near & los, el, 90.0).min(axis=1, initial=90.0)
    return low, high


def sampled_truth(mask, az):
    """The true skymask known exactly at the points' azimuths and linearly interpolated between
    them (circularly): what azimuth coverage alone would allow, with more than one bit a point."""
    grid = np.arange(1.0, 361.0)
    a = np.unique(np.mod(np.asarray(az, float), 360.0))
    if a.size == 0:
        return np.full(360, np.nan)
    return np.interp(grid, a, np.interp(a, grid, mask, period=360.0), period=360.0)


def label_stats(loc: Location, point_sets) -> dict:
    """{"open": {half width: (mean interval width °, share of azimuths with the truth outside
    it)}, "sampled": mean |Δel| ° of sampled_truth}, averaged over the point sets."""
    opened = {w: [] for w in OPEN_HALF_WIDTHS}
    sampled = []
    for az, el, los in point_sets:
        sampled.append(float(np.mean(np.abs(sampled_truth(loc.mask, az) - loc.mask))))
        for w in OPEN_HALF_WIDTHS:
            low, high = label_interval(az, el, los, w)
            outside = (loc.mask < low) | (loc.mask > high)
            opened[w].append((float(np.mean(np.clip(high - low, 0.0, None))), float(np.mean(outside))))
    return {"open": {w: tuple(np.mean(v, axis=0)) for w, v in opened.items()}, "sampled": float(np.mean(sampled))}


def score(loc: Location, point_sets, sm) -> Optional[dict]:
    """{method: (visibility per estimate, |Δel| of every estimate concatenated)}, and under
    "open" {half width: (mean interval width °, share of azimuths with the truth outside it)}
    (label_interval, averaged over the estimates) and "sampled" (mean |Δel| ° of sampled_truth);
    None when no epoch had a labelled satellite (the engine labels nothing before its first
    position)."""
    if not point_sets:
        return None
    out = label_stats(loc, point_sets)
    for m in METHODS:
        vis, dels = [], []
        for az, el, los in point_sets:
            est = sm.estimate(az, el, los, method=m)
            vis.append(sm.sky_visibility(est))
            dels.append(sm.elevation_errors(est, loc.mask))
        out[m] = (np.array(vis), np.concatenate(dels))
    return out


def print_table(title: str, locs, results, sm) -> dict:
    """Per location: true visibility, estimated mean / SD, |error| (pp, mean over estimates),
    |Δel| mean / SD / max; then the means. Returns {method: (vis err, Δel)} means."""
    print(f"\n### {title}\n")
    head = " | ".join(f"{m} vis mean / SD % | {m} \\|err\\| pp | {m} \\|Δel\\| mean / SD / max °" for m in METHODS)
    print(f"| location | true % | {head} |")
    print("|---|---:|" + "---:|---:|---:|" * len(METHODS))
    errs = {m: [] for m in METHODS}
    dels = {m: [] for m in METHODS}
    opened = {w: [] for w in OPEN_HALF_WIDTHS}
    sampled = []
    missing = []
    for loc, res in zip(locs, results):
        tv = sm.sky_visibility(loc.mask)
        if res is None:
            missing.append(loc.name)
            print(f"| {loc.name} | {tv * 100:.1f} | " + " | ".join("— | — | —" for _ in METHODS) + " |")
            continue
        for w in OPEN_HALF_WIDTHS:
            opened[w].append(res["open"][w])
        sampled.append(res["sampled"])
        cells = []
        for m in METHODS:
            vis, d = res[m]
            err = float(np.mean(np.abs(vis - tv)) * 100)
            errs[m].append(err)
            dels[m].append(float(np.mean(d)))
            cells.append(f"{np.mean(vis) * 100:.1f} / {np.std(vis) * 100:.1f} | {err:.1f} | "
                         f"{np.mean(d):.1f} / {np.std(d):.1f} / {np.max(d):.1f}")
        print(f"| {loc.name} | {tv * 100:.1f} | " + " | ".join(cells) + " |")
    print("| **mean** | | " + " | ".join(f"| **{np.mean(errs[m]):.1f}** | **{np.mean(dels[m]):.1f}**"
                                        for m in METHODS) + " |")
    print("| **worst location** | | " + " | ".join(f"| {np.max(errs[m]):.1f} | {np.max(dels[m]):.1f}"
                                                  for m in METHODS) + " |")
    if missing:
        print(f"\nNo estimate at {', '.join(missing)} (no evaluated epoch had a satellite with an elevation and a "
              "label the skymask takes, one whose classifier score lies outside the label margin; the engine labels "
              "nothing before its first position); the means are over the other locations.")
    means = {m: (float(np.mean(errs[m])), float(np.mean(dels[m]))) for m in METHODS}
    means["open"] = {w: tuple(np.mean(v, axis=0)) for w, v in opened.items()}
    means["sampled"] = float(np.mean(sampled))
    return means


def tle_points(loc: Location, epoch: dict, sats, start_s: float, max_points: Optional[int] = None):
    """The TLE satellites above the horizon at the epoch (their sky taken `start_s` GPS seconds
    at the scenario start), at most `max_points` spread over the sky as skyvis.leo_source does,
    with their visibility against the true skymask."""
    from skyvis.leo_source import spread_subset
    from skyvis.sim.leo import los_above_skymask

    t0 = loc.epochs[0]["week"] * 604800.0 + loc.epochs[0]["tow"]
    t = start_s + (epoch["week"] * 604800.0 + epoch["tow"] - t0)
    _, az, el = sats.az_el(int(t // 604800), t % 604800, epoch["lat"], epoch["lon"], epoch["height"])
    keep = np.flatnonzero(el > 0.0)
    if max_points is not None:
        keep = keep[spread_subset(az[keep], el[keep], max_points)]
    return az[keep], el[keep], los_above_skymask(loc.mask, az[keep], el[keep])


def classified_point_sets(loc: Location, classifier: str, nav, every: int):
    from skyvis.engine import Engine
    from skyvis.replay import replay

    engine = Engine(classifier=classifier, skymask="off")
    epochs = list(replay(loc.ubx, engine=engine, nav=nav))
    sets, right, total = [], 0, 0
    truth_by_tow = {round(e["tow"], 1): e for e in loc.epochs}
    margin = engine.options["skymask_label_margin"]
    for e in epochs[::every]:
        az, el, los = engine_points(e, margin)
        if len(az):
            sets.append((az, el, los))
        t = truth_by_tow.get(round(e.tow, 1))
        if t is not None:  # classification accuracy of the sky table against the truth
            state = {(s["gnss"], s["sv"]): s["state"] == "LOS" for s in t["sats"]}
            for row in e.sats[e.sats["label"] >= 0]:
                key = (int(row["gnss_id"]), int(row["sv_id"]))
                if key in state:
                    total += 1
                    right += state[key] == (row["label"] == 0)
    return sets, (right, total), margin


def sensitivity(locs, sm, runs: int, seed: int = 1) -> None:
    """Paper 000 Fig. 15: at the lowest, middle and highest true visibility, the mean (SD) of the
    estimated visibility when k random satellites of one epoch have their visibility flipped."""
    rng = np.random.default_rng(seed)
    order = sorted(locs, key=lambda l: sm.sky_visibility(l.mask))
    picks = {"low": order[0], "medium": order[len(order) // 2], "high": order[-1]}
    print("\n### Sensitivity to classification accuracy (paper 000 Fig. 15 layout)\n")
    print(f"One epoch (the middle one) per location, {runs} runs per level: mean / SD of the estimated sky "
          "visibility [%] when the visibility of k random satellites is flipped (accuracy = 1 − k/n).\n")
    levels = (1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.6, 0.5)
    print("| situation | location | true % | method | " + " | ".join(f"{a:.0%}" for a in levels) + " |")
    print("|---|---|---:|---|" + "---:|" * len(levels))
    for label, loc in picks.items():
        az, el, los = truth_points(loc.epochs[len(loc.epochs) // 2])
        n = len(az)
        for m in METHODS:
            cells = []
            for acc in levels:
                k = int(round((1.0 - acc) * n))
                vis = []
                for _ in range(runs if k > 0 else 1):
                    flipped = los.copy()
                    idx = rng.choice(n, size=k, replace=False)
                    flipped[idx] = ~flipped[idx]
                    vis.append(sm.sky_visibility(sm.estimate(az, el, flipped, method=m)))
                cells.append(f"{np.mean(vis) * 100:.0f} / {np.std(vis) * 100:.0f}")
            print(f"| {label} | {loc.name} | {sm.sky_visibility(loc.mask) * 100:.1f} | {m} | " + " | ".join(cells) + " |")


def perfect_tables(locs, sky: str, gnss_points, leo_points, args, sm, summary, labels_only) -> None:
    """Configurations 1–3b for one GNSS sky: `gnss_points(loc, epoch)` and `leo_points(loc,
    epoch, max_points)` (None: no LEO) give (az, el, los) with the true visibility. Into
    `labels_only` (name: label_stats means) goes what every visible LEO satellite's label would
    leave open, which no estimate takes (more points than the core's capacity)."""
    every = args.every
    first, last = locs[0].epochs[0], locs[0].epochs[-1]
    rate_s = (locs[0].epochs[1]["tow"] - first["tow"]) if len(locs[0].epochs) > 1 else 1.0
    span = (last["week"] - first["week"]) * 604800.0 + last["tow"] - first["tow"] + rate_s
    window = min(args.window, span)  # what the accumulator holds at the end of the scenario
    results = [score(loc, [gnss_points(loc, e) for e in loc.epochs[::every]], sm) for loc in locs]
    summary[f"GNSS ({sky}), single epoch, perfect"] = print_table(
        f"1. GNSS only ({sky}), single epoch, perfect classification (paper 000 Table 3 / paper 001 Table 4)",
        locs, results, sm)

    if leo_points is not None:
        results, n_leo = [], []
        for loc in locs:
            sets = []
            for e in loc.epochs[::every]:
                az, el, los = gnss_points(loc, e)
                la, le, ll = leo_points(loc, e, args.tle_max)
                n_leo.append(len(la))
                sets.append((np.r_[az, la], np.r_[el, le], np.r_[los, ll]))
            results.append(score(loc, sets, sm))
        summary[f"GNSS ({sky}) + LEO, single epoch, perfect"] = print_table(
            f"2. GNSS ({sky}) + LEO, single epoch, perfect classification (paper 001 Table 5); LEO {args.tle_time}, "
            f"{np.mean(n_leo):.0f} LEO points per epoch on average", locs, results, sm)
        stats, n_all = [], []
        for loc in locs:
            sets = []
            for e in loc.epochs[::every]:
                az, el, los = gnss_points(loc, e)
                la, le, ll = leo_points(loc, e, None)
                n_all.append(len(la))
                sets.append((np.r_[az, la], np.r_[el, le], np.r_[los, ll]))
            stats.append(label_stats(loc, sets))
        labels_only[f"GNSS ({sky}) + every visible LEO ({np.mean(n_all):.0f} an epoch), single epoch"] = {
            "open": {w: tuple(np.mean([st["open"][w] for st in stats], axis=0)) for w in OPEN_HALF_WIDTHS},
            "sampled": float(np.mean([st["sampled"] for st in stats]))}

    results = []
    for loc in locs:
        acc = sm.Accumulator(window_s=args.window)
        for e in loc.epochs:
            acc.add(e["week"] * 604800.0 + e["tow"], *gnss_points(loc, e))
        results.append(score(loc, [acc.points()], sm))
    summary[f"GNSS ({sky}), accumulated {window:.0f} s, perfect"] = print_table(
        f"3. GNSS only ({sky}), accumulated over {window:.0f} s (one estimate at the end of the scenario), "
        "perfect classification", locs, results, sm)

    if leo_points is not None:
        results, thinned = [], []
        for loc in locs:
            acc = sm.Accumulator(window_s=args.window, boundary_bin_deg=args.boundary_bin)
            t0 = loc.epochs[0]["week"] * 604800.0 + loc.epochs[0]["tow"]
            for e in loc.epochs:
                t = e["week"] * 604800.0 + e["tow"]
                az, el, los = gnss_points(loc, e)
                if round(t - t0) % args.leo_every == 0:
                    la, le, ll = leo_points(loc, e, args.tle_max)
                    az, el, los = np.r_[az, la], np.r_[el, le], np.r_[los, ll]
                acc.add(t, az, el, los)
            thinned.append(acc.thinned_full + acc.dropped_full)
            results.append(score(loc, [acc.points()], sm))
        summary[f"GNSS ({sky}) + LEO, accumulated {window:.0f} s, perfect"] = print_table(
            f"3b. GNSS ({sky}) + LEO accumulated over {window:.0f} s (LEO every {args.leo_every} s, "
            f"{args.boundary_bin:g}° boundary bins; {np.mean(thinned):.0f} points thinned per location), perfect "
            "classification", locs, results, sm)


def evaluate(truth_files, args, nav, leo_tles, gnss_tles) -> None:
    import skyvis.skymask as sm
    from skyvis.gpstime import parse_utc, utc_to_gps
    from skyvis.sim.leo import LeoConstellation

    locs = [Location(p) for p in truth_files]
    summary = {}
    week, tow = utc_to_gps(parse_utc(args.tle_time), 18)
    tle_start_s = week * 604800.0 + tow
    leo = None
    if leo_tles:
        leo_sats = LeoConstellation(leo_tles)
        leo = lambda loc, e, n: tle_points(loc, e, leo_sats, tle_start_s, n)  # noqa: E731

    # The sky a multi-GNSS receiver sees: every GPS, GLONASS, Galileo, BeiDou and QZSS satellite
    # of the element sets at --tle-time, visibility against the true skymask.
    gnss_sats = LeoConstellation(gnss_tles)

    # The simulator's sky: the satellites of the scenario's broadcast ephemerides, with the
    # visibility its ray tracing gave.
    labels_only = {}
    perfect_tables(locs, "simulated, " + args.sim_systems, lambda loc, e: truth_points(e), leo, args, sm, summary,
                   labels_only)
    if gnss_tles:
        perfect_tables(locs, f"GPS+GLO+GAL+BDS+QZSS, {len(gnss_tles)} TLEs",
                       lambda loc, e: tle_points(loc, e, gnss_sats, tle_start_s), leo, args, sm, summary,
                       labels_only)

    if not args.no_replay:
        for classifier in ("cn0", "svm"):
            results, accs = [], []
            for loc in locs:
                sets, acc, margin = classified_point_sets(loc, classifier, nav, args.every)
                accs.append(acc)
                results.append(score(loc, sets, sm))
            summary[f"GNSS (simulated, {args.sim_systems}), single epoch, {classifier} classification"] = print_table(
                f"4. GNSS only (simulated, {args.sim_systems}), single epoch, {classifier.upper()} classification by the engine (paper 000 Table 7), "
                f"label margin {margin:g}; classification accuracy of the sky table per location: "
                + ", ".join(f"{l.name} {100 * a[0] / a[1]:.1f} % of {a[1]}" if a[1] else f"{l.name} — (none labelled)"
                            for l, a in zip(locs, accs)), locs, results, sm)

    print("\n### Summary: mean over locations, |sky-visibility error| pp / |Δelevation| °\n")
    print("| configuration | " + " | ".join(METHODS) + " |")
    print("|---|" + "---:|" * len(METHODS))
    for name, row in summary.items():
        print(f"| {name} | " + " | ".join(f"{row[m][0]:.1f} / {row[m][1]:.1f}" for m in METHODS) + " |")

    print("\n### What the labels leave open: mean over locations\n")
    print("Per azimuth, the interval binary labels leave for the boundary from the points within ±h: "
          "above the highest NLOS, below the lowest LOS (0° / 90° without one). Its mean width, and the "
          "share of azimuths where the true skymask lies outside it (where the points within ±h "
          "mislead a local rule). An estimator's |Δel| below the width's half comes from what it "
          "assumes of the skyline between the points. Last column: the |Δel| of the true skymask known "
          "exactly at the points' azimuths and interpolated linearly between them — what azimuth "
          "coverage alone would allow. The rows with every visible LEO satellite have no estimate "
          "(more points than the core's capacity): they show what the points beyond --tle-max would add.\n")
    print("| configuration | " + " | ".join(f"±{w:g}° width ° / truth outside %" for w in OPEN_HALF_WIDTHS)
          + " | truth at the points' azimuths \\|Δel\\| ° |")
    print("|---|" + "---:|" * (len(OPEN_HALF_WIDTHS) + 1))
    for name, row in [*summary.items(), *labels_only.items()]:
        print(f"| {name} | " + " | ".join(f"{row['open'][w][0]:.1f} / {row['open'][w][1] * 100:.0f}"
                                          for w in OPEN_HALF_WIDTHS) + f" | {row['sampled']:.1f} |")

    if args.runs > 0:
        sensitivity(locs, sm, args.runs)


def main() -> int:
    from skyvis.skymask import ACCUMULATOR_DEFAULTS

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "shibuya10.toml"))
    ap.add_argument("--sim", metavar="DIR", help="an existing simulator output of --scenario instead of simulating")
    ap.add_argument("--ephemeris-tle", nargs="+", metavar="FILE",
                    help="as skyvis-sim: broadcast data fitted to GNSS element sets instead of the scenario's "
                         "(with --start; with --sim, the navigation files and systems skyvis-sim used are "
                         "read from its summary)")
    ap.add_argument("--start", metavar="UTC", help="as skyvis-sim: the scenario start")
    ap.add_argument("--systems", metavar="LETTERS", help="as skyvis-sim: the systems simulated")
    ap.add_argument("--every", type=int, default=60, help="evaluate every N-th epoch (default 60: once a minute)")
    ap.add_argument("--window", type=float, default=900.0, help="accumulation window [s] (default 900)")
    tle_dir = ROOT.parent / "shared" / "data" / "tle" / "celestrak_2024-07-16"
    ap.add_argument("--tle", nargs="*", default=[str(tle_dir / n) for n in DEFAULT_TLES],
                    help="LEO element sets (default: the 2024 CelesTrak set of paper 001's constellations); "
                         "the option with no file: skip the LEO table")
    ap.add_argument("--gnss-tle", nargs="*", default=[str(tle_dir / "gnss.txt")],
                    help="GNSS element sets for the multi-GNSS sky of tables 1–3b (default: the 2024 CelesTrak "
                         "GNSS set; its GPS, GLONASS, Galileo, BeiDou and QZSS satellites); the option with no "
                         "file: skip")
    ap.add_argument("--tle-time", default="2024-07-16T12:00:00Z", help="UTC of the LEO sky at each scenario start")
    ap.add_argument("--tle-max", type=int, default=200, help="LEO points per epoch (as skyvis-stream --tle-max)")
    ap.add_argument("--leo-every", type=int, default=10, help="LEO points every N seconds when accumulating")
    ap.add_argument("--boundary-bin", type=float, default=ACCUMULATOR_DEFAULTS["boundary_bin_deg"],
                    help="accumulator boundary bin [deg] when full (0: drop the oldest)")
    ap.add_argument("--runs", type=int, default=100, help="flip runs per accuracy level for Fig. 15 (0: skip)")
    ap.add_argument("--no-replay", action="store_true", help="skip the C/N0 and SVM classification tables")
    args = ap.parse_args()
    from skyvis import _core

    finest = 360.0 / _core.BOUNDARY_BINS
    if (args.every < 1 or not args.window >= 0 or args.runs < 0 or args.tle_max < 1 or args.leo_every < 1
            or not (args.boundary_bin == 0 or finest <= args.boundary_bin <= 360.0)):
        print("eval_skymask: error: --every >= 1, --window >= 0, --runs >= 0, --tle-max >= 1, --leo-every >= 1, "
              f"--boundary-bin 0 or in [{finest:g}, 360]", file=sys.stderr)
        return 2
    from skyvis.sim import scenario as scenario_mod

    try:
        scenario = scenario_mod.override(scenario_mod.load(args.scenario), args.ephemeris_tle, args.start,
                                         args.systems)
    except scenario_mod.ScenarioError as exc:
        print(f"eval_skymask: error: {exc}", file=sys.stderr)
        return 2
    from skyvis.sim.leo import load_tles, receiver_gnss

    try:  # before any simulation or table
        leo_tles = load_tles(args.tle) if args.tle else []
        gnss_tles = receiver_gnss(load_tles(args.gnss_tle)) if args.gnss_tle else []
    except (OSError, ValueError) as exc:
        print(f"eval_skymask: error: {exc}", file=sys.stderr)
        return 2
    from skyvis.sim import simulator

    with tempfile.TemporaryDirectory() as tmp:
        if args.sim:
            truth = sorted(Path(args.sim).glob("*.truth.jsonl"))
        else:
            try:
                results = simulator.run(scenario, Path(tmp))
            except scenario_mod.ScenarioError as exc:
                print(f"eval_skymask: error: {exc}", file=sys.stderr)
                return 2
            truth = [Path(r["truth"]) for r in results]
        if not truth:
            print("eval_skymask: error: no truth files", file=sys.stderr)
            return 2
        sim_dir = Path(args.sim) if args.sim else Path(tmp)
        nav = [str(p) for p in simulator.navigation_files(scenario, sim_dir)]
        systems = scenario.systems
        summary = sim_dir / f"{scenario.name}_summary.json"
        if args.sim and summary.is_file():  # what skyvis-sim used (its --ephemeris-tle, --systems)
            done = json.loads(summary.read_text(encoding="utf-8"))
            nav, systems = done.get("navigation", nav), done.get("systems", systems)
        names = {"G": "GPS", "R": "GLO", "E": "GAL", "C": "BDS", "J": "QZSS"}
        args.sim_systems = "+".join(names.get(c, c) for c in systems)
        # Every input file is read or found before the first table.
        needed = [] if args.no_replay else nav + [str(t).replace(".truth.jsonl", ".ubx") for t in truth]
        missing = [p for p in needed if not Path(p).is_file()]
        if missing:
            print(f"eval_skymask: error: {missing[0]} not found (the replay tables need the logs and "
                  "navigation files; --no-replay skips them)", file=sys.stderr)
            return 2
        evaluate(truth, args, nav, leo_tles, gnss_tles)
    return 0


if __name__ == "__main__":
    sys.exit(main())
