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
    kind = dict(block_x=lambda r: 80.0, block_y=lambda r: 80.0, street=lambda r: 16.0,
                lot=lambda r: 20.0, height=lambda r: 20.0)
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
    # Street points stay on the street, away from the kerbs, in the city's middle.
    pts = mod.street_points(city, streets, (width, depth), np.random.default_rng(1), 30)
    for e, n, m in pts:
        assert 0.2 * width <= e <= 0.8 * width or 0.2 * depth <= n <= 0.8 * depth
        assert m.min() < 89.0  # open sky somewhere: not inside a building


def test_table_baseline_matches_a_recomputation():
    r = subprocess.run([sys.executable, str(TOOL), "--city", "suburb", "--points", "3", "--window", "60",
                        "--step", "30"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("| suburb")]
    assert [row.split("|")[2].strip() for row in rows] == ["single epoch", "accumulated 60 s"]
    # The naive baseline of the single-epoch row, written afresh from the same draws.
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
    errs, dels = [], []
    for e, n, mask in mod.street_points(city, streets, extent, rng, 3):
        t = week * 604800.0 + tow + rng.uniform(-12.0, 12.0) * 3600.0
        _, az, el = gnss.az_el(int(t // 604800), t % 604800, kind["lat"], kind["lon"], 0.0)
        az, el = az[el > 0], el[el > 0]
        los = el > mask[(np.ceil(az).astype(int) - 1) % 360]
        grid = np.arange(1.0, 361.0)
        near = np.abs((grid[:, None] - az[None, :] + 180.0) % 360.0 - 180.0) <= 15.0
        est = 0.5 * (np.where(near & ~los, el, 0.0).max(axis=1, initial=0.0)
                     + np.where(near & los, el, 90.0).min(axis=1, initial=90.0))
        errs.append(abs(sm.sky_visibility(est) - sky_visibility(mask)) * 100.0)
        dels.append(np.mean(np.abs(est - mask)))
    cells = rows[0].split("|")
    naive = cells[-2].strip()  # "a (±b) / c"
    assert float(naive.split()[0]) == pytest.approx(np.mean(errs), abs=0.06)
    assert float(naive.split("/")[-1]) == pytest.approx(np.mean(dels), abs=0.06)


def test_bad_arguments_are_one_line_errors():
    r = subprocess.run([sys.executable, str(TOOL), "--points", "0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, str(TOOL), "--gnss-tle", "/nonexistent.txt"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
