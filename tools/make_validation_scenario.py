"""Write scenarios/validation_random.toml: random outdoor points of the Shibuya model, neither
surveyed training sites nor evaluation points, at a third time of day — a validation set for
estimator changes chosen on the training sites, so that the ten evaluation points stay unseen.

    python tools/make_validation_scenario.py [--points 20] [--seed 2026]

Points are drawn uniformly over the inner 80 % of the model's extent (its rim is open on one
side, where the model ends) at 1.5 m above ground, and kept when more than 25 m from every
training site and evaluation point, outside every building, not
under a bridge or overhang (all 90°) and with a true sky visibility of at least 5 %.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# As the scenarios in scenarios/ name them (relative to that folder).
GPKG = "../../shared/data/buildings/shibuya_plateau/phase2_geometry_buildings.gpkg"
EPHEMERIS = ("../../shared/data/rinex/hk_tst_2019_urban_drive/hksc1180.19n",
             "../../shared/data/rinex/hk_tst_2019_urban_drive/hksc1180.19b")


SEEN = ("classifier_train_a.toml", "shibuya10.toml")  # training sites, evaluation points
MIN_DISTANCE_M = 25.0
ANTENNA_M = 1.5  # above the ground, as the scenario's points


def seen_points_enu(city) -> np.ndarray:
    from skyvis.sim import scenario

    pts = [p for name in SEEN for p in scenario.load(ROOT / "scenarios" / name).points]
    return np.array([city.to_enu(p.lat_deg, p.lon_deg) for p in pts], dtype=float)


def outdoor_points(city, n: int, rng) -> list:
    """n random (east, north, skymask) of the model's middle 80 %: outside buildings, with at
    least 5 % of sky, more than MIN_DISTANCE_M from every training site and evaluation point."""
    from skyvis.sim.city import sky_visibility

    seen = seen_points_enu(city)

    x0, y0, x1, y1 = city.extent_enu()
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, 0.4 * (x1 - x0), 0.4 * (y1 - y0)
    points = []
    while len(points) < n:
        e, nm = cx + rng.uniform(-hx, hx), cy + rng.uniform(-hy, hy)
        if np.min(np.hypot(seen[:, 0] - e, seen[:, 1] - nm)) <= MIN_DISTANCE_M:
            continue
        try:
            mask = city.skymask_enu(e, nm, ANTENNA_M)
        except ValueError:  # inside a building
            continue
        if sky_visibility(mask) >= 0.05:
            points.append((float(e), float(nm), mask))
    return points


def draw(city, n: int, rng) -> list:
    """outdoor_points as (lat, lon, sky visibility), for the scenario file."""
    from skyvis.sim.city import sky_visibility

    return [(*(float(v) for v in city.to_geodetic(e, nm)), sky_visibility(mask))
            for e, nm, mask in outdoor_points(city, n, rng)]


def main() -> int:
    from skyvis.sim.city import City

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("-o", "--output", default=str(ROOT / "scenarios" / "validation_random.toml"))
    args = ap.parse_args()
    gpkg = (ROOT / "scenarios" / GPKG).resolve()
    if not gpkg.is_file():
        print(f"make_validation_scenario: error: {gpkg} not found", file=sys.stderr)
        return 2
    city = City.from_geopackage(gpkg)
    points = draw(city, args.points, np.random.default_rng(args.seed))
    # A scenario's paths are relative to the scenario file: write them from wherever it goes.
    # (normpath, not resolve: a ../shared that is a symlink stays ../shared)
    here = os.path.dirname(os.path.abspath(args.output))
    ephemeris = [os.path.relpath(os.path.normpath(ROOT / "scenarios" / e), here) for e in EPHEMERIS]
    geopackage = os.path.relpath(os.path.normpath(ROOT / "scenarios" / GPKG), here)
    lines = [
        "# Validation set for skymask estimator choices (written by tools/make_validation_scenario.py",
        f"# --points {args.points} --seed {args.seed}): random outdoor points of the Shibuya model, outside",
        "# buildings, neither the surveyed training sites (classifier_train_a/_b) nor the ten evaluation",
        "# points (shibuya10), at 03:00 GPS time (training: 08:00 and 18:00, evaluation: 12:00), 5 min each.",
        "[scenario]",
        'name = "validation_random"',
        f'ephemeris = ["{ephemeris[0]}",',
        f'             "{ephemeris[1]}"]',
        "start = { week = 2051, tow = 10800.0 }",
        "duration_s = 300",
        "rate_hz = 1",
        'systems = "GC"',
        f"seed = {args.seed}",
        "",
        "[city]",
        f'geopackage = "{geopackage}"',
    ]
    for k, (lat, lon, vis) in enumerate(points, 1):
        lines += ["", "[[points]]", f'name = "R{k:02d}"  # true sky visibility {vis * 100:.1f} %',
                  f"lat = {lat!r}", f"lon = {lon!r}", f"height_above_ground_m = {ANTENNA_M}"]
    Path(args.output).write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"{args.output}: {len(points)} points, sky visibility "
          f"{min(p[2] for p in points) * 100:.0f}–{max(p[2] for p in points) * 100:.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
