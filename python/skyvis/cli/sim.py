# SPDX-License-Identifier: BSD-3-Clause
"""skyvis-sim: simulate a GNSS scenario in a city into UBX logs, truth files and figures.

    skyvis-sim SCENARIO.toml -o OUTDIR

Exit codes: 0 success; 2 a bad scenario (one error line naming the key); 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Optional

from skyvis import __version__
from skyvis.errors import SkyvisError

PROG = "skyvis-sim"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        if "scenario" in message and "--ephemeris-tle" in sys.argv[1:]:
            message += " (--ephemeris-tle takes every file after it: put the scenario first, or end the files with --)"
        sys.stderr.write(f"{PROG}: error: {message} (see --help)\n")
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Simulate u-blox UBX logs with exact truth for a scenario in a city.")
    p.add_argument("scenario", help="scenario file (TOML; see skyvis/sim/scenario.py and scenarios/)")
    p.add_argument("-o", "--output", required=True, help="output directory")
    p.add_argument("--ephemeris-tle", nargs="+", metavar="FILE",
                   help="instead of the scenario's ephemeris: broadcast data fitted to these GNSS element sets "
                        "(e.g. the CelesTrak gnss.txt), written as OUTDIR/<name>.nav.rnx; needs --start")
    p.add_argument("--start", metavar="UTC", help='scenario start, e.g. "2024-07-16T12:00:00Z"')
    p.add_argument("--systems", metavar="LETTERS", help="systems to simulate, letters of GRECJ")
    p.add_argument("--no-plots", action="store_true", help="no skyplot/map PNGs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return p


class _Bar:
    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, name: str, done: int, total: int) -> None:
        now = time.monotonic()
        if not self.enabled or (now - self.last < 0.2 and done < total):
            return
        self.last = now
        frac = done / total
        sys.stderr.write(f"\r{name:12.12s} [{'#' * int(frac * 30):30s}] {frac * 100:5.1f}%")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim import simulator

    sc = scenario_mod.override(scenario_mod.load(args.scenario), args.ephemeris_tle, args.start, args.systems)
    out = Path(args.output)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SkyvisError(f"cannot create {out}: {exc.strerror or exc}") from None
    t0 = time.monotonic()
    results = simulator.run(sc, out, progress=_Bar(not args.no_progress),
                            warn=lambda text: sys.stderr.write(f"{PROG}: warning: {text}\n"))
    seconds = time.monotonic() - t0
    if not args.no_plots:
        from skyvis.sim.city_source import open_city
        from skyvis.sim.plots import city_map, skyplot_with_truth

        city = open_city(sc)
        tracks = {}
        for r in results:
            truth = list(simulator.iter_truth(Path(r["truth"])))
            png = Path(r["truth"]).with_suffix("").with_suffix(".skyplot.png")
            skyplot_with_truth(truth, png, f"{sc.name} {r['receiver']}: true skymask, LOS/NLOS")
            r["skyplot"] = str(png)
            import numpy as np

            tracks[r["receiver"]] = np.array([t["enu"] for t in truth])
        map_png = out / f"{sc.name}_map.png"
        city_map(city, tracks, map_png, f"{sc.name}: buildings and receivers")
    nav = [str(p) for p in simulator.navigation_files(sc, out)]
    summary = {"scenario": str(sc.path), "systems": sc.systems, "navigation": [str(Path(p).resolve()) for p in nav],
               "seconds": round(seconds, 2), "receivers": results}
    (out / f"{sc.name}_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    for r in results:
        c = r["counts"]
        sys.stdout.write(f"{r['receiver']}: {r['epochs']} epochs → {r['ubx']} (LOS {c['LOS']}, NLOS {c['NLOS']}, "
                         f"not tracked {c['not-tracked']}, blocked {c['blocked']} satellite-epochs)\n")
        end = r.get("route_end_s")
        if end is not None and end < sc.duration_s - 1.0 / sc.rate_hz:
            sys.stderr.write(f"{PROG}: note: {r['receiver']} reaches its last waypoint at {end:.0f} s and stands "
                             f"there for the remaining {sc.duration_s - end:.0f} s of the scenario\n")
    if nav:
        sys.stdout.write(f"replay with: skyvis-stream <log> --nav {' '.join(nav)}\n")
    sys.stdout.write(f"simulated in {seconds:.1f} s\n")
    return 0


def main(argv: Optional[list[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except SkyvisError as exc:
        sys.stderr.write(f"{PROG}: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
