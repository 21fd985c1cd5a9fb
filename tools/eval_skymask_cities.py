"""The skymask estimators in generated cities unlike Shibuya: a check at places the estimators'
parameters never saw (issue 6: "the estimators will also be judged at points, cities and times
you have not seen"). tools/eval_skymask.py holds the acceptance tables on the Shibuya model.

    python tools/eval_skymask_cities.py                 # 100 street points per city
    python tools/eval_skymask_cities.py --points 20 --city blocks --lat 60

Three city kinds, each a grid of rectangular blocks cut into lots (drawn from --seed):
  blocks  European perimeter blocks: 60–110 m blocks, 10–22 m streets, 15–25 m eaves (Paris);
  towers  high-rise grid: 50–80 × 120–220 m blocks, 15–30 m streets, lot heights log-normal
          around 60 m, 10–250 m (Manhattan, Hong Kong);
  suburb  detached houses: 10–18 m lots of 5–10 m, 30 % of lots empty, 14–22 m streets.
Street points 1.5 m above the ground, at least 1.5 m from the kerb, true skymask by the
simulator's exact ray tracing (skyvis.sim.city). Sky: every GPS, GLONASS, Galileo, BeiDou and QZSS
satellite of the 2024 element sets at a time drawn per point within ±12 h of --tle-time, at the
city's latitude (or --lat); visibility against the true skymask (perfect classification). With
--tle, LEO points (--tle-max, spread as skyvis-stream spreads them) join the single epoch.

Per city and configuration: mean |sky-visibility error| [pp], its mean signed value (estimate −
truth), and mean |Δelevation| [°], for spline, svm and the naive baseline (midpoint of the highest
NLOS and lowest LOS within ±15°).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("spline", "svm", "naive")
TLE_DIR = ROOT.parent / "shared" / "data" / "tle" / "celestrak_2024-07-16"
LEO_TLES = ("starlink.txt", "oneweb.txt", "globalstar.txt", "orbcomm.txt", "iridium-next.txt")

#: Each kind: latitude/longitude of its sky [deg], and draws [m] for block sides, street widths,
#: lot widths and lot heights (0: an empty lot).
CITY_KINDS = {
    "blocks": dict(lat=48.85, lon=2.35,
                   block_x=lambda r: r.uniform(60, 110), block_y=lambda r: r.uniform(60, 110),
                   street=lambda r: r.uniform(10, 22), lot=lambda r: r.uniform(12, 30),
                   height=lambda r: r.uniform(15, 25)),
    "towers": dict(lat=22.3, lon=114.17,
                   block_x=lambda r: r.uniform(50, 80), block_y=lambda r: r.uniform(120, 220),
                   street=lambda r: r.uniform(15, 30), lot=lambda r: r.uniform(18, 45),
                   height=lambda r: float(np.clip(r.lognormal(math.log(60.0), 0.6), 10.0, 250.0))),
    "suburb": dict(lat=40.7, lon=-74.0,
                   block_x=lambda r: r.uniform(80, 140), block_y=lambda r: r.uniform(50, 70),
                   street=lambda r: r.uniform(14, 22), lot=lambda r: r.uniform(10, 18),
                   height=lambda r: 0.0 if r.random() < 0.3 else r.uniform(5, 10)),
}
BLOCKS_PER_SIDE = 5
KERB_M = 1.5          # nearest a point comes to a street's edge
ANTENNA_M = 1.5       # above the ground
MIN_LOT_M = 5.0       # a remainder narrower than this joins the lot before it


def grid_city(kind: dict, rng, blocks: int = BLOCKS_PER_SIDE):
    """A City of blocks × blocks rectangular blocks, each split lengthwise into a front and a
    back row of lots. Returns (city, streets, (width, depth)): streets as (x0, x1, y0, y1)
    rectangles of open ground in the city frame [m]."""
    from skyvis.sim.city import City

    def edges(widths, sides):
        """Block (start, end) along one axis, streets of `widths` before, between and after."""
        out, pos = [], 0.0
        for w, b in zip(widths, sides):
            out.append((pos + w, pos + w + b))
            pos += w + b
        return out, pos + widths[-1]

    wx = [kind["street"](rng) for _ in range(blocks + 1)]
    wy = [kind["street"](rng) for _ in range(blocks + 1)]
    xs, width = edges(wx, [kind["block_x"](rng) for _ in range(blocks)])
    ys, depth = edges(wy, [kind["block_y"](rng) for _ in range(blocks)])
    prisms = []
    for x0, x1 in xs:
        for y0, y1 in ys:
            mid = 0.5 * (y0 + y1)
            for a, b in ((y0, mid), (mid, y1)):
                u = x0
                while u < x1:
                    w = min(kind["lot"](rng), x1 - u)
                    if x1 - (u + w) < MIN_LOT_M:
                        w = x1 - u
                    h = kind["height"](rng)
                    if h > 0.0:
                        prisms.append((np.array([[u, a], [u + w, a], [u + w, b], [u, b]]), 0.0, h))
                    u += w
    starts_x = [0.0] + [e for _, e in xs]
    starts_y = [0.0] + [e for _, e in ys]
    streets = [(sx, sx + w, 0.0, depth) for sx, w in zip(starts_x, wx)]
    streets += [(0.0, width, sy, sy + w) for sy, w in zip(starts_y, wy)]
    return City.from_prisms(prisms), streets, (width, depth)


def street_points(city, streets, extent, rng, n: int):
    """n street points (east, north) [m] in the middle 60 % of the city (every point has blocks
    around it), away from the kerbs, with their true skymasks."""
    width, depth = extent
    out = []
    while len(out) < n:
        x0, x1, y0, y1 = streets[rng.integers(len(streets))]
        if x1 - x0 < y1 - y0:  # a north–south street
            e, nn = rng.uniform(x0 + KERB_M, x1 - KERB_M), rng.uniform(0.2 * depth, 0.8 * depth)
        else:
            e, nn = rng.uniform(0.2 * width, 0.8 * width), rng.uniform(y0 + KERB_M, y1 - KERB_M)
        out.append((e, nn, city.skymask_enu(e, nn, ANTENNA_M)))
    return out


def sky(constellation, t_gps_s: float, lat: float, lon: float, mask, n_max=None):
    """(az, el, los) of the constellation's satellites above the horizon at a GPS time [s],
    visibility against the true skymask; at most n_max spread over the sky."""
    from skyvis.leo_source import spread_subset
    from skyvis.sim.leo import los_above_skymask

    _, az, el = constellation.az_el(int(t_gps_s // 604800), t_gps_s % 604800, lat, lon, 0.0)
    keep = np.flatnonzero(el > 0.0)
    if n_max is not None:
        keep = keep[spread_subset(az[keep], el[keep], n_max)]
    return az[keep], el[keep], los_above_skymask(mask, az[keep], el[keep])


def evaluate_city(name, args, gnss, leo, t0_s, sm):
    """{configuration: {method: (|vis err| pp, signed vis err pp, |Δel| °)}} and the true
    visibilities, over --points street points of one generated city."""
    from skyvis.sim.city import sky_visibility

    kind = CITY_KINDS[name]
    rng = np.random.default_rng(args.seed)
    city, streets, extent = grid_city(kind, rng)
    lat = kind["lat"] if args.lat is None else args.lat
    configs = ["single epoch", f"accumulated {args.window:.0f} s"] + (["+ LEO, single epoch"] if leo else [])
    rows = {c: {m: [] for m in METHODS} for c in configs}
    truths = []
    for e, n, mask in street_points(city, streets, extent, rng, args.points):
        true_vis = sky_visibility(mask)
        truths.append(true_vis)
        t = t0_s + rng.uniform(-12.0, 12.0) * 3600.0
        sets = {}
        acc = sm.Accumulator(window_s=args.window)
        for dt in np.arange(0.0, args.window, args.step):
            points = sky(gnss, t + dt, lat, kind["lon"], mask)
            acc.add(t + dt, *points)
            if dt == 0.0:
                sets["single epoch"] = points
        sets[configs[1]] = acc.points()
        if leo:
            la, le, ll = sky(leo, t, lat, kind["lon"], mask, args.tle_max)
            az, el, los = sets["single epoch"]
            sets["+ LEO, single epoch"] = (np.r_[az, la], np.r_[el, le], np.r_[los, ll])
        for config, (az, el, los) in sets.items():
            for m in METHODS:
                est = sm.estimate(az, el, los, method=m)
                err = (sm.sky_visibility(est) - true_vis) * 100.0
                rows[config][m].append((abs(err), err, float(np.mean(np.abs(est - mask)))))
    return {c: {m: tuple(np.mean(v, axis=0)) for m, v in r.items()} for c, r in rows.items()}, np.array(truths), lat


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--city", nargs="+", choices=tuple(CITY_KINDS), default=list(CITY_KINDS))
    ap.add_argument("--points", type=int, default=100, help="street points per city (default 100)")
    ap.add_argument("--seed", type=int, default=7, help="draws the cities, points and times (default 7)")
    ap.add_argument("--lat", type=float, help="the sky's latitude [deg] instead of each city's own")
    ap.add_argument("--window", type=float, default=900.0, help="accumulation window [s] (default 900)")
    ap.add_argument("--step", type=float, default=30.0, help="epoch interval when accumulating [s] (default 30)")
    ap.add_argument("--gnss-tle", default=str(TLE_DIR / "gnss.txt"), help="GNSS element sets")
    ap.add_argument("--tle", nargs="*", default=[], help="LEO element sets for a GNSS + LEO row "
                    f"(e.g. the 2024 set: {' '.join(LEO_TLES)} in {TLE_DIR})")
    ap.add_argument("--tle-max", type=int, default=200, help="LEO points per epoch (default 200)")
    ap.add_argument("--tle-time", default="2024-07-16T12:00:00Z", help="UTC the point times are drawn around")
    args = ap.parse_args()
    if (args.points < 1 or args.seed < 0 or not args.window > 0 or not args.step > 0 or args.tle_max < 1
            or (args.lat is not None and not -90.0 <= args.lat <= 90.0)):
        print("eval_skymask_cities: error: --points >= 1, --seed >= 0, --window > 0, --step > 0, --tle-max >= 1, "
              "--lat in [-90, 90]", file=sys.stderr)
        return 2
    import skyvis.skymask as sm
    from skyvis.gpstime import parse_utc, utc_to_gps
    from skyvis.sim.leo import LeoConstellation, load_tles, receiver_gnss

    try:
        week, tow = utc_to_gps(parse_utc(args.tle_time), 18)
        gnss = LeoConstellation(receiver_gnss(load_tles([args.gnss_tle])))
        leo = LeoConstellation(load_tles(args.tle)) if args.tle else None
    except (OSError, ValueError) as exc:
        print(f"eval_skymask_cities: error: {exc}", file=sys.stderr)
        return 2
    if len(gnss) == 0:
        print(f"eval_skymask_cities: error: no GNSS satellites in {args.gnss_tle}", file=sys.stderr)
        return 2
    t0 = week * 604800.0 + tow

    print("| city | configuration | true visibility mean (min–max) % | "
          + " | ".join(f"{m} \\|err\\| pp (signed) / \\|Δel\\| °" for m in METHODS) + " |")
    print("|---|---|---:|" + "---:|" * len(METHODS))
    for name in args.city:
        rows, truths, lat = evaluate_city(name, args, gnss, leo, t0, sm)
        for config, row in rows.items():
            print(f"| {name} ({lat:g}°) | {config} | {100 * truths.mean():.0f} ({100 * truths.min():.0f}–"
                  f"{100 * truths.max():.0f}) | "
                  + " | ".join(f"{row[m][0]:.1f} ({row[m][1]:+.1f}) / {row[m][2]:.1f}" for m in METHODS) + " |")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
