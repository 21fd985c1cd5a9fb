# SPDX-License-Identifier: BSD-3-Clause
"""The skymask estimators in generated cities unlike Shibuya, and at random Shibuya points: a
check at places the estimators' parameters never saw (issue 6: "the estimators will also be
judged at points, cities and times you have not seen"). tools/eval_skymask.py holds the
acceptance tables on the Shibuya model.

    python tools/eval_skymask_cities.py                 # 100 street points per city (and Shibuya)
    python tools/eval_skymask_cities.py --points 20 --city blocks --lat 60

Three city kinds, each a 5 × 5 grid of solid rectangular blocks (no courtyards), every block
cut at its middle north–south into a front and a back row of lots along x, each lot a prism of
its own height wall to wall (drawn from --seed):
  blocks  European blocks: 60–110 m blocks, 10–22 m streets, 15–25 m eaves (Paris);
  towers  high-rise grid: 50–80 m (x) × 120–220 m (y) blocks, 15–30 m streets, lot heights
          log-normal around 60 m, 10–250 m (Manhattan, Hong Kong);
  suburb  low-rise: 10–18 m lots of 5–10 m, 30 % of lots empty, 14–22 m streets.
And, for reference, the acceptance's own city at points and times it was never judged at:
  shibuya random outdoor points of the Shibuya model (as tools/make_validation_scenario.py draws
          them: at least 25 m from the training sites and the ten evaluation points, at least
          5 % sky), at random times of day as the generated cities.
Street points on the inner streets (not the ring road around the grid), in the middle 60 % of
the city, 1.5 m above the ground and at least 1.5 m from the kerb; true skymask by the
simulator's exact ray tracing (skyvis.sim.city). Sky: every GPS, GLONASS, Galileo, BeiDou and QZSS
satellite of the 2024 element sets at a time drawn per point within ±12 h of --tle-time, at the
city's latitude (or --lat), with each point's city turned about it by --rotate (whole
degrees, or a random angle per point; default 0: the grids run north–south and east–west);
visibility against the true skymask (perfect classification). The
accumulated row adds an epoch every --step seconds to skyvis.skymask.Accumulator (its thinning
and, when full, its boundary bins; the table says how many points it thinned). With --tle, LEO
points (--tle-max, spread as skyvis-stream spreads them, at most what the core's point capacity
leaves beside the GNSS ones) join the single epoch.

Per city and configuration: mean |sky-visibility error| [pp], its mean signed value (estimate −
truth), and mean |Δelevation| [°], for spline, svm, combined (their mean) and the naive baseline
(midpoint of the highest NLOS and lowest LOS within ±15°).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("spline", "svm", "combined", "naive")
TLE_DIR = ROOT.parent / "shared" / "data" / "tle" / "celestrak_2024-07-16"
LEO_TLES = ("starlink.txt", "oneweb.txt", "globalstar.txt", "orbcomm.txt", "iridium-next.txt")

#: Each kind: latitude/longitude of its sky [deg], and draws for block sides, street widths,
#: lot widths and lot heights [m] (height 0: an empty lot).
CITY_KINDS = {
    "blocks": dict(lat_deg=48.85, lon_deg=2.35,
                   block_x_m=lambda r: r.uniform(60, 110), block_y_m=lambda r: r.uniform(60, 110),
                   street_m=lambda r: r.uniform(10, 22), lot_m=lambda r: r.uniform(12, 30),
                   height_m=lambda r: r.uniform(15, 25)),
    "towers": dict(lat_deg=22.3, lon_deg=114.17,
                   block_x_m=lambda r: r.uniform(50, 80), block_y_m=lambda r: r.uniform(120, 220),
                   street_m=lambda r: r.uniform(15, 30), lot_m=lambda r: r.uniform(18, 45),
                   height_m=lambda r: float(np.clip(r.lognormal(math.log(60.0), 0.6), 10.0, 250.0))),
    "suburb": dict(lat_deg=40.7, lon_deg=-74.0,
                   block_x_m=lambda r: r.uniform(80, 140), block_y_m=lambda r: r.uniform(50, 70),
                   street_m=lambda r: r.uniform(14, 22), lot_m=lambda r: r.uniform(10, 18),
                   height_m=lambda r: 0.0 if r.random() < 0.3 else r.uniform(5, 10)),
}
#: The acceptance's own city as a reference row (the module docstring says how its points are drawn).
MODEL_CITY = "shibuya"
BLOCKS_PER_SIDE = 5
KERB_M = 1.5          # nearest a point comes to a street's edge
ANTENNA_M = 1.5       # above the ground
MIN_LOT_M = 5.0       # a remainder narrower than this joins the lot before it
MAX_EPOCHS = 10000    # accumulated epochs per point (--window / --step)
MAX_TLE_AGE_DAYS = 30.0  # SGP4 holds for days (as skyvis-stream --tle)


def grid_city(kind: dict, rng, blocks: int = BLOCKS_PER_SIDE):
    """A City of blocks × blocks rectangular blocks, each cut at its middle y into a front and a
    back row of lots along x. Returns (city, streets, (width_m, depth_m)): the inner streets (not
    the ring road around the grid) as (x0, x1, y0, y1) rectangles of open ground in the city
    frame [m]."""
    from skyvis.sim.city import City

    def edges(widths, sides):
        """Block (start, end) along one axis, streets of `widths` before, between and after."""
        out, pos = [], 0.0
        for w, b in zip(widths, sides):
            out.append((pos + w, pos + w + b))
            pos += w + b
        return out, pos + widths[-1]

    wx = [kind["street_m"](rng) for _ in range(blocks + 1)]
    wy = [kind["street_m"](rng) for _ in range(blocks + 1)]
    xs, width_m = edges(wx, [kind["block_x_m"](rng) for _ in range(blocks)])
    ys, depth_m = edges(wy, [kind["block_y_m"](rng) for _ in range(blocks)])
    prisms = []
    for x0, x1 in xs:
        for y0, y1 in ys:
            mid = 0.5 * (y0 + y1)
            for a, b in ((y0, mid), (mid, y1)):
                u = x0
                while u < x1:
                    w = min(kind["lot_m"](rng), x1 - u)
                    if x1 - (u + w) < MIN_LOT_M:
                        w = x1 - u
                    h = kind["height_m"](rng)
                    if h > 0.0:
                        prisms.append((np.array([[u, a], [u + w, a], [u + w, b], [u, b]]), 0.0, h))
                    u += w
    # The streets between blocks: each starts where a block ends.
    streets = [(x_end, x_end + w, 0.0, depth_m) for (_, x_end), w in zip(xs[:-1], wx[1:-1])]
    streets += [(0.0, width_m, y_end, y_end + w) for (_, y_end), w in zip(ys[:-1], wy[1:-1])]
    return City.from_prisms(prisms), streets, (width_m, depth_m)


def street_points(city, streets, extent, rng, n: int):
    """n points (east, north) [m] on the inner streets, in the middle 60 % of the city along the
    street (blocks all around), away from the kerbs, with their true skymasks."""
    width_m, depth_m = extent
    out = []
    while len(out) < n:
        x0, x1, y0, y1 = streets[rng.integers(len(streets))]
        if x1 - x0 < y1 - y0:  # a north–south street
            e, nn = rng.uniform(x0 + KERB_M, x1 - KERB_M), rng.uniform(0.2 * depth_m, 0.8 * depth_m)
        else:
            e, nn = rng.uniform(0.2 * width_m, 0.8 * width_m), rng.uniform(y0 + KERB_M, y1 - KERB_M)
        out.append((e, nn, city.skymask_enu(e, nn, ANTENNA_M)))
    return out


def model_points(rng, n: int):
    """(n outdoor points (east, north, true skymask) of the Shibuya model, (lat, lon) of its
    reference [deg]), drawn by tools/make_validation_scenario.py's rule (its masks at 1.5 m)."""
    import importlib.util

    from skyvis.sim.city import City

    spec = importlib.util.spec_from_file_location("make_validation_scenario",
                                                  Path(__file__).with_name("make_validation_scenario.py"))
    validation = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(validation)
    city = City.from_geopackage((ROOT / "scenarios" / validation.GPKG).resolve())
    return validation.outdoor_points(city, n, rng), tuple(float(v) for v in city.to_geodetic(0.0, 0.0))


def rotated(mask, degrees: int):
    """The skymask of a city turned `degrees` clockwise about the point (element i: azimuth i+1°)."""
    return np.roll(np.asarray(mask), degrees % 360)


def sky(constellation, t_gps_s: float, lat_deg: float, lon_deg: float, mask, n_max=None):
    """(az, el, los) of the constellation's satellites above the horizon at a GPS time [s],
    visibility against the true skymask; at most n_max spread over the sky."""
    from skyvis.gpstime import SECONDS_PER_WEEK
    from skyvis.leo_source import spread_subset
    from skyvis.sim.leo import los_above_skymask

    week = int(t_gps_s // SECONDS_PER_WEEK)
    _, az, el = constellation.az_el(week, t_gps_s - week * SECONDS_PER_WEEK, lat_deg, lon_deg, 0.0)
    keep = np.flatnonzero(el > 0.0)
    if n_max is not None:
        keep = keep[spread_subset(az[keep], el[keep], n_max)]
    return az[keep], el[keep], los_above_skymask(mask, az[keep], el[keep])


def evaluate_city(name, args, gnss, leo, t0_s: float, sm):
    """({configuration: {method: per point (|vis err| pp, signed vis err pp, |Δel| °)}}, true
    visibilities, the sky's latitude [deg], points the accumulator thinned per point) over
    --points points of one city (generated, or the Shibuya model)."""
    from skyvis import _core
    from skyvis.sim.city import sky_visibility

    rng = np.random.default_rng(args.seed)
    if name == MODEL_CITY:
        places, (lat_deg, lon_deg) = model_points(rng, args.points)
    else:
        kind = CITY_KINDS[name]
        city, streets, extent = grid_city(kind, rng)
        places = street_points(city, streets, extent, rng, args.points)
        lat_deg, lon_deg = kind["lat_deg"], kind["lon_deg"]
    lat_deg = lat_deg if args.lat is None else args.lat
    # The generated grids run north–south and east–west; --rotate turns each point's city about
    # it. A city turned θ clockwise has at azimuth a the skyline the unturned one has at a − θ,
    # so for whole degrees the true skymask is the unturned one rolled by θ bins, exactly. Its
    # own generator: the points and times drawn stay those without --rotate.
    turns = np.random.default_rng([args.seed, 360])
    places = [(e, n, rotated(mask, int(turns.integers(360)) if args.rotate == "random" else args.rotate))
              for e, n, mask in places]
    accumulated = f"accumulated {args.window:.0f} s"
    configs = ["single epoch", accumulated] + (["+ LEO, single epoch"] if leo is not None else [])
    rows = {c: {m: [] for m in METHODS} for c in configs}
    truths, thinned = [], []
    for _, _, mask in places:
        true_vis = sky_visibility(mask)
        truths.append(true_vis)
        t_s = t0_s + rng.uniform(-12.0, 12.0) * 3600.0
        acc = sm.Accumulator(window_s=args.window)
        sets = {"single epoch": sky(gnss, t_s, lat_deg, lon_deg, mask)}
        for dt_s in np.arange(0.0, args.window, args.step):
            points = sets["single epoch"] if dt_s == 0.0 else sky(gnss, t_s + dt_s, lat_deg, lon_deg, mask)
            acc.add(t_s + dt_s, *points)
        sets[accumulated] = acc.points()
        thinned.append(acc.thinned_full + acc.dropped_full)
        if leo is not None:
            az, el, los = sets["single epoch"]
            room = _core.MAX_SKYMASK_POINTS - len(az)  # what one estimate takes beside the GNSS points
            la, le, ll = sky(leo, t_s, lat_deg, lon_deg, mask, min(args.tle_max, room))
            sets["+ LEO, single epoch"] = (np.r_[az, la], np.r_[el, le], np.r_[los, ll])
        for config, (az, el, los) in sets.items():
            for m in METHODS:
                est = sm.estimate(az, el, los, method=m)
                err = (sm.sky_visibility(est) - true_vis) * 100.0
                rows[config][m].append((abs(err), err, float(np.mean(np.abs(est - mask)))))
    return {c: {m: np.array(v) for m, v in r.items()} for c, r in rows.items()}, np.array(truths), lat_deg, \
        np.array(thinned)


def paired(estimator, baseline):
    """((mean, standard error) of |vis err| differences [pp], (the same) of |Δel| [°]) between two
    methods' per-point rows."""
    out = []
    for column in (0, 2):
        d = estimator[:, column] - baseline[:, column]
        out.append((float(d.mean()), float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan")))
    return tuple(out)


def fail(message: str) -> int:
    print(f"eval_skymask_cities: error: {message}", file=sys.stderr)
    return 2


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--city", nargs="+", choices=tuple(CITY_KINDS) + (MODEL_CITY,),
                    default=list(CITY_KINDS) + [MODEL_CITY])
    ap.add_argument("--points", type=int, default=100,
                    help="points per city: street points, or Shibuya's outdoor points (default 100)")
    ap.add_argument("--seed", type=int, default=7, help="draws the cities, points and times (default 7)")
    ap.add_argument("--lat", type=float, help="the sky's latitude [deg] instead of each city's own")
    ap.add_argument("--rotate", default="0", metavar="DEG|random",
                    help="turn every city about each point by whole degrees clockwise, or by a random "
                         "angle per point (default 0: the grids run north–south)")
    ap.add_argument("--window", type=float, default=900.0, help="accumulation window [s] (default 900)")
    ap.add_argument("--step", type=float, default=30.0, help="epoch interval when accumulating [s] (default 30)")
    ap.add_argument("--gnss-tle", default=str(TLE_DIR / "gnss.txt"), help="GNSS element sets")
    ap.add_argument("--tle", nargs="*", default=[], help="LEO element sets for a GNSS + LEO row "
                    f"(e.g. the 2024 set: {' '.join(LEO_TLES)} in {TLE_DIR})")
    ap.add_argument("--tle-max", type=int, default=200, help="LEO points per epoch (default 200)")
    ap.add_argument("--tle-time", default="2024-07-16T12:00:00Z", help="UTC the point times are drawn around")
    args = ap.parse_args()
    from skyvis import _core

    if args.points < 1 or args.seed < 0:
        return fail("--points must be >= 1 and --seed >= 0")
    if args.rotate != "random":
        try:
            args.rotate = int(args.rotate)
        except ValueError:
            return fail(f"--rotate must be whole degrees or 'random', not {args.rotate!r}")
    if args.lat is not None and not -90.0 <= args.lat <= 90.0:
        return fail(f"--lat must be in [-90, 90], not {args.lat:g}")
    if not (math.isfinite(args.window) and 0.0 < args.window < 1e30 and math.isfinite(args.step)
            and 0.0 < args.step <= args.window and args.window / args.step <= MAX_EPOCHS):
        return fail(f"--window and --step must be finite seconds, 0 < step <= window, at most {MAX_EPOCHS} "
                    f"epochs a window (got {args.window:g} and {args.step:g})")
    if not 1 <= args.tle_max <= _core.MAX_SKYMASK_POINTS:
        return fail(f"--tle-max must be in [1, {_core.MAX_SKYMASK_POINTS}] (the core's skymask points)")
    import skyvis.skymask as sm
    from skyvis.gpstime import SECONDS_PER_WEEK, gps_minus_utc, parse_utc, utc_to_gps
    from skyvis.sim.leo import LeoConstellation, gps_to_utc_jd, load_tles, receiver_gnss

    try:
        when = parse_utc(args.tle_time)
    except ValueError:
        return fail(f"--tle-time must be a UTC time like 2024-07-16T12:00:00Z, not {args.tle_time!r}")
    try:
        leap_s = gps_minus_utc(*utc_to_gps(when, 0))
        if leap_s is None:
            return fail(f"--tle-time {args.tle_time} is past the leap-second table")
        week, tow = utc_to_gps(when, leap_s)
        sets = {"GNSS": receiver_gnss(load_tles([args.gnss_tle]))}
        if args.tle:
            sets["LEO"] = load_tles(args.tle)
    except (OSError, ValueError) as exc:
        return fail(str(exc))
    jd, fr = gps_to_utc_jd(week, tow, leap_s)
    for kind, tles in sets.items():
        if not tles:
            return fail(f"no {kind} satellites in {args.gnss_tle if kind == 'GNSS' else ' '.join(args.tle)}")
        age_days = float(np.median([abs(t.epoch_jd + t.epoch_fr - float(jd) - float(fr)) for t in tles]))
        if age_days > MAX_TLE_AGE_DAYS:
            return fail(f"the {kind} element sets are {age_days:.0f} days from --tle-time {args.tle_time}: SGP4 "
                        "holds for days, not months")
    gnss = LeoConstellation(sets["GNSS"], leap_s=leap_s)
    leo = LeoConstellation(sets["LEO"], leap_s=leap_s) if "LEO" in sets else None
    t0_s = week * SECONDS_PER_WEEK + tow

    print("| city | configuration | true visibility mean (min–max) % | "
          + " | ".join(f"{m} \\|err\\| pp (signed) / \\|Δel\\| °" for m in METHODS) + " |")
    print("|---|---|---:|" + "---:|" * len(METHODS))
    notes, differences = [], []
    for name in args.city:
        rows, truths, lat_deg, thinned = evaluate_city(name, args, gnss, leo, t0_s, sm)
        for config, row in rows.items():
            mean = {m: row[m].mean(axis=0) for m in METHODS}
            print(f"| {name} ({lat_deg:g}°) | {config} | {100 * truths.mean():.0f} ({100 * truths.min():.0f}–"
                  f"{100 * truths.max():.0f}) | "
                  + " | ".join(f"{mean[m][0]:.1f} ({mean[m][1]:+.1f}) / {mean[m][2]:.1f}" for m in METHODS) + " |")
            against = {m: paired(row[m], row["naive"]) for m in METHODS[:-1]}
            differences.append((f"{name} ({lat_deg:g}°)", config, against))
        if thinned.any():
            notes.append(f"{name}: the accumulator was full at {np.count_nonzero(thinned)} of {len(thinned)} points "
                         f"and kept its boundary bins' bounds (up to {thinned.max()} points thinned at one point)")
        sys.stdout.flush()
    print("\nEach estimator minus the baseline, point by point: mean ± standard error over the points "
          "(negative: the estimator errs less; a difference within twice its standard error is a tie).\n")
    print("| city | configuration | " + " | ".join(f"{m} − naive \\|err\\| pp / \\|Δel\\| °" for m in METHODS[:-1])
          + " |")
    print("|---|---|" + "---:|" * (len(METHODS) - 1))
    for city, config, diff in differences:
        print(f"| {city} | {config} | " + " | ".join(
            f"{d[0][0]:+.1f} ± {d[0][1]:.1f} / {d[1][0]:+.1f} ± {d[1][1]:.1f}" for d in diff.values()) + " |")
    if notes:
        print("\n" + "\n".join(notes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
