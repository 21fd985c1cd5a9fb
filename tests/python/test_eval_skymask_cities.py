# SPDX-License-Identifier: BSD-3-Clause
"""tools/eval_skymask_cities.py, the skymask estimators in generated cities: its grid city checked
against the street-canyon geometry worked by hand, and the tool's table against a baseline
recomputed here from the same city, points and sky."""
from __future__ import annotations

import importlib.util
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, SHARED

TOOL = ROOT / "tools" / "eval_skymask_cities.py"
GNSS_TLE = SHARED / "tle" / "celestrak_2024-07-16" / "gnss.txt"
pytestmark = pytest.mark.skipif(not GNSS_TLE.exists(), reason="../shared/data absent")


def tool_module():
    spec = importlib.util.spec_from_file_location("eval_skymask_cities", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_uniform_grid_street_has_the_canyon_elevations():
    """All streets 16 m, every block 80 × 80 m with 20 m eaves: halfway along a block on a
    north–south street, 3 m east of its centre line, the walls rise to atan(18.5 / 5) east and
    atan(18.5 / 11) west; looking along the street the view runs out over the grid."""
    mod = tool_module()
    kind = dict(block_x_m=lambda r: 80.0, block_y_m=lambda r: 80.0, street_m=lambda r: 16.0,
                lot_m=lambda r: 20.0, height_m=lambda r: 20.0)
    city, streets, (width, depth) = mod.grid_city(kind, np.random.default_rng(0))
    assert (width, depth) == (5 * 80 + 6 * 16, 5 * 80 + 6 * 16)
    east = 2 * (16 + 80) + 8.0 + 3.0          # third north–south street, 3 m east of its centre
    north = 2 * (16 + 80) + 16 + 40.0         # halfway along the third block
    mask = city.skymask_enu(east, north, 1.5)
    rise = 20.0 - 1.5
    assert mask[89] == pytest.approx(math.degrees(math.atan(rise / 5.0)), abs=0.3)    # 90° (east)
    assert mask[269] == pytest.approx(math.degrees(math.atan(rise / 11.0)), abs=0.3)  # 270° (west)
    # Along the street the nearest wall corner ahead is the block's end, 40 m north, the street's
    # far kerb 5 m east: the 1° sector at 0° sees only what lies beyond.
    assert mask[359] < math.degrees(math.atan(rise / 40.0))
    # Street points lie on the four inner streets of each direction (not the ring road), 1.5 m
    # from their kerbs, in the middle 60 % along them.
    inner = [(96.0 + 96.0 * k + 1.5, 112.0 + 96.0 * k - 1.5) for k in range(4)]
    pts = mod.street_points(city, streets, (width, depth), np.random.default_rng(1), 200)
    on = {"north–south": 0, "east–west": 0}
    for e, n, _ in pts:
        north_south = any(a <= e <= b for a, b in inner) and 0.2 * depth <= n <= 0.8 * depth
        east_west = any(a <= n <= b for a, b in inner) and 0.2 * width <= e <= 0.8 * width
        assert north_south or east_west, (e, n)
        on["north–south"] += north_south
        on["east–west"] += east_west
    assert min(on.values()) > 50


def test_table_matches_a_recomputation():
    """The tool's rows against the same draws recomputed here: the city, points and times from
    the seed, the sky at --lat, the LOS rule, the accumulation and the naive baseline written
    afresh (the estimators themselves have their own tests), and the difference table against
    the first one."""
    lat_deg = 52.5
    r = subprocess.run([sys.executable, str(TOOL), "--city", "suburb", "--points", "4", "--window", "90",
                        "--step", "30", "--lat", str(lat_deg)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    table, differences = r.stdout.split("Each estimator minus the baseline")
    rows = [line for line in table.splitlines() if line.startswith("| suburb (52.5°)")]
    assert [row.split("|")[2].strip() for row in rows] == ["single epoch", "accumulated 90 s"]
    mod = tool_module()
    import skyvis.skymask as sm
    from skyvis.gpstime import parse_utc, utc_to_gps
    from skyvis.sim.city import sky_visibility
    from skyvis.sim.leo import LeoConstellation, load_tles, receiver_gnss

    kind = mod.CITY_KINDS["suburb"]
    rng = np.random.default_rng(7)
    city, streets, extent = mod.grid_city(kind, rng)
    gnss = LeoConstellation(receiver_gnss(load_tles([GNSS_TLE])))
    week, tow = utc_to_gps(parse_utc("2024-07-16T12:00:00Z"), 18)
    grid = np.arange(1.0, 361.0)

    def points(t, mask):
        _, az, el = gnss.az_el(int(t // 604800), t % 604800, lat_deg, kind["lon_deg"], 0.0)
        az, el = az[el > 0], el[el > 0]
        return az, el, el > mask[(np.ceil(az).astype(int) - 1) % 360]

    def naive(az, el, los):
        near = np.abs((grid[:, None] - az[None, :] + 180.0) % 360.0 - 180.0) <= 15.0
        return 0.5 * (np.where(near & ~los, el, 0.0).max(axis=1, initial=0.0)
                      + np.where(near & los, el, 90.0).min(axis=1, initial=90.0))

    got = {c: {m: [] for m in ("spline", "svm", "combined", "naive")} for c in ("single", "accumulated")}
    for _, _, mask in mod.street_points(city, streets, extent, rng, 4):
        t = week * 604800.0 + tow + rng.uniform(-12.0, 12.0) * 3600.0
        acc = sm.Accumulator(window_s=90.0)
        for dt in (0.0, 30.0, 60.0):
            acc.add(t + dt, *points(t + dt, mask))
        for config, (az, el, los) in (("single", points(t, mask)), ("accumulated", acc.points())):
            for m in got[config]:
                est = naive(np.asarray(az, float), np.asarray(el, float), np.asarray(los, bool)) if m == "naive" \
                    else sm.estimate(az, el, los, method=m)
                err = (sm.sky_visibility(est) - sky_visibility(mask)) * 100.0
                got[config][m].append((abs(err), err, np.mean(np.abs(est - mask))))
    for row, config in zip(rows, ("single", "accumulated")):
        cells = [c.strip() for c in row.strip("|").split("|")][3:]
        for cell, m in zip(cells, ("spline", "svm", "combined", "naive"), strict=True):
            absolute, signed, dels = np.mean(got[config][m], axis=0)
            shown = cell.replace("(", " ").replace(")", " ").replace("/", " ").split()
            assert [float(x) for x in shown] == pytest.approx([absolute, signed, dels], abs=0.051), (config, m)
    # spline − naive in the difference table: the per-point mean of the same rows.
    diff = next(line for line in differences.splitlines() if line.startswith("| suburb (52.5°) | single epoch"))
    spline_cell = diff.split("|")[3].split("/")
    d = np.array(got["single"]["spline"]) - np.array(got["single"]["naive"])
    assert float(spline_cell[0].split("±")[0]) == pytest.approx(d[:, 0].mean(), abs=0.051)
    assert float(spline_cell[1].split("±")[0]) == pytest.approx(d[:, 2].mean(), abs=0.051)


def test_shibuya_reference_points_are_new_outdoor_points():
    """The Shibuya rows' points: outdoors, with at least 5 % of sky, more than 25 m from every
    training site and evaluation point (their coordinates read here from the scenarios), each
    with the model's skymask at 1.5 m; the sky is the one over Shibuya (35.66° N, 139.70° E)."""
    mod = tool_module()
    from skyvis.sim import scenario
    from skyvis.sim.city import City, sky_visibility

    points, (lat_deg, lon_deg) = mod.model_points(np.random.default_rng(3), 8)
    assert lat_deg == pytest.approx(35.66, abs=0.01) and lon_deg == pytest.approx(139.70, abs=0.01)
    city = City.from_geopackage(SHARED / "buildings" / "shibuya_plateau" / "phase2_geometry_buildings.gpkg")
    seen = np.array([city.to_enu(p.lat_deg, p.lon_deg)
                     for name in ("classifier_train_a.toml", "classifier_train_b.toml", "shibuya10.toml")
                     for p in scenario.load(ROOT / "scenarios" / name).points])
    assert len(points) == 8 and len(seen) == 52
    for east, north, mask in points:
        city.check_outside(east, north, city.ground_height_m(east, north) + 1.5)
        assert np.min(np.hypot(seen[:, 0] - east, seen[:, 1] - north)) > 25.0
        assert sky_visibility(mask) >= 0.05
        np.testing.assert_allclose(mask, city.skymask_enu(east, north, 1.5))
    r = subprocess.run([sys.executable, str(TOOL), "--city", "shibuya", "--points", "2", "--window", "60"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert [line.split("|")[2].strip() for line in r.stdout.splitlines() if line.startswith("| shibuya (35.")] \
        == ["single epoch", "accumulated 60 s"] * 2  # the table, then the differences


def test_rotated_mask_is_the_turned_city_ray_traced():
    """--rotate rolls each true skymask; here the city itself is turned 37° clockwise about the
    point (every footprint corner's azimuth from it plus 37°) and ray-traced afresh."""
    from skyvis.sim.city import City

    mod = tool_module()
    boxes = [((4, 10, -30, 25), 22.0), ((-18, -6, -5, 40), 35.0), ((-40, 40, 50, 70), 15.0), ((10, 30, -60, -45), 60.0)]
    theta = math.radians(37.0)

    def turned(x, y):  # azimuth atan2(east, north) + θ
        return x * math.cos(theta) + y * math.sin(theta), y * math.cos(theta) - x * math.sin(theta)

    def prisms(turn):
        out = []
        for (x0, x1, y0, y1), h in boxes:
            ring = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
            out.append((np.array([turned(x, y) if turn else (x, y) for x, y in ring]), 0.0, h))
        return out

    mask = City.from_prisms(prisms(False)).skymask_enu(0.0, 0.0, 1.5)
    want = City.from_prisms(prisms(True)).skymask_enu(0.0, 0.0, 1.5)
    assert np.ptp(mask) > 30  # a skyline with structure to turn
    np.testing.assert_allclose(mod.rotated(mask, 37), want, atol=1e-3)
    np.testing.assert_allclose(mod.rotated(mask, 37 - 360), want, atol=1e-3)
    # The tool turns the skymasks, not the truth's visibility, and the estimates see the turn.
    rows = {}
    for turn in ("0", "180"):
        r = subprocess.run([sys.executable, str(TOOL), "--city", "suburb", "--points", "3", "--window", "60",
                            "--rotate", turn], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        rows[turn] = [line.split("|")[3:] for line in r.stdout.splitlines() if line.startswith("| suburb (")][:2]
    assert [row[0] for row in rows["0"]] == [row[0] for row in rows["180"]]  # true visibility
    assert rows["0"] != rows["180"]


@pytest.mark.parametrize("args", [["--points", "0"], ["--gnss-tle", "/nonexistent.txt"], ["--window", "inf"],
                                  ["--step", "1e-12"], ["--step", "1000"], ["--tle-max", "1000"],
                                  ["--tle", "/dev/null"], ["--tle-time", "2025-03-01T00:00:00Z"],
                                  ["--tle-time", "noon"], ["--lat", "95"],
                                  ["--rotate", "north"], ["--rotate", "1.5"]])
def test_bad_arguments_are_one_line_errors(args):
    r = subprocess.run([sys.executable, str(TOOL), "--points", "2", *args], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stdout == ""
