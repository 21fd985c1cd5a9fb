# SPDX-License-Identifier: BSD-3-Clause
"""LEO as a side input of the skymask: a simulated scenario with 2024 element sets shifted onto a
2019 broadcast ephemeris (scenario tle_time); the engine's LEO directions (from its own fix, by
SGP4) against the simulator's truth (from the true site), their visibility, and the CLI."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from skyvis.engine import Engine
from skyvis.leo_source import LeoSkySource
from skyvis.replay import replay
from skyvis.sim import scenario as scenario_mod
from skyvis.sim import simulator
from skyvis.sim import City
from skyvis.sim.leo import load_tles

from conftest import ROOT, SHARED
from marcher import building_paths, march, nearest_base

CELESTRAK = SHARED / "tle" / "celestrak_2024-07-16"
HK_NAV = [SHARED / "rinex" / "hk_tst_2019_urban_drive" / n for n in ("hksc1180.19n", "hksc1180.19b")]
TLES = [CELESTRAK / "oneweb.txt", CELESTRAK / "iridium-next.txt"]
BUILDINGS = SHARED / "buildings" / "shibuya_plateau" / "phase2_geometry_buildings.gpkg"
pytestmark = pytest.mark.skipif(not (CELESTRAK.is_dir() and HK_NAV[0].exists() and BUILDINGS.exists()),
                                reason="../shared/data absent")


@pytest.fixture(scope="module")
def leo_sim(tmp_path_factory):
    """One training site (not an evaluation point), 40 s, with OneWeb + Iridium NEXT at 2024-07-16."""
    text = (ROOT / "scenarios" / "classifier_train_a.toml").read_text()
    head, first, *_ = text.split("[[points]]")
    head = head.replace("duration_s = 300", "duration_s = 40").replace('"../../shared/data/', f'"{SHARED}/')
    head = head.replace("seed = 11", "seed = 11\ntle = [" + ", ".join(f'"{p}"' for p in TLES) + "]\n"
                        'tle_time = "2024-07-16T12:00:00Z"')
    out = tmp_path_factory.mktemp("leo_sim")
    path = out / "leo.toml"
    path.write_text(head + "[[points]]" + first)
    (result,) = simulator.run(scenario_mod.load(path), out)
    truth = [json.loads(line) for line in open(result["truth"], encoding="utf-8")]
    return result["ubx"], result["truth"], truth


def test_truth_has_the_shifted_leo_sky(leo_sim):
    _, _, truth = leo_sim
    assert truth[0]["leo_time_s"] == pytest.approx(2323 * 604800 + 2 * 86400 + 12 * 3600 + 18)  # GPS − UTC 18 s
    assert truth[1]["leo_time_s"] - truth[0]["leo_time_s"] == pytest.approx(1.0)
    rows = truth[0]["leo"]
    assert len(rows) > 20
    az, el = np.array([r["az"] for r in rows]), np.array([r["el"] for r in rows])
    los = np.array([r["state"] == "LOS" for r in rows])
    assert 0 < los.sum() < len(los)
    # Independent of City.skymask: march each satellite's own ray through the buildings. The
    # truth decides by the boundary of the 1° sector holding the azimuth, so it is held to the
    # marcher only where the satellite clears (or sinks below) both the marched roof and the
    # sector's boundaries at either end by 0.5° (the marcher's step).
    city = City.from_geopackage(BUILDINGS)
    x, y = city.to_enu(truth[0]["lat"], truth[0]["lon"])
    x0, y0, x1, y1 = city.extent_enu()
    r_max = max(np.hypot(cx - x, cy - y) for cx in (x0, x1) for cy in (y0, y1))
    roof = march(building_paths(city), x, y, nearest_base(city, x, y) + 1.5, az, 1.001, r_max)
    mask = np.asarray(truth[0]["skymask"])
    ends = np.column_stack([mask[(np.floor(az).astype(int) - 1) % 360], mask[(np.ceil(az).astype(int) - 1) % 360]])
    above = el > np.maximum(roof, ends.max(1)) + 0.5
    below = el < np.minimum(roof, ends.min(1)) - 0.5
    assert np.all(los[above]) and not np.any(los[below])
    assert above.sum() > 0 and below.sum() > 0 and (above | below).mean() > 0.8


def test_engine_leo_directions_and_visibility_match_the_truth(leo_sim):
    ubx, _, truth = leo_sim
    seen = []
    source = LeoSkySource(load_tles(TLES), truth[0]["skymask"], leo_time_s=truth[0]["leo_time_s"], max_points=1000)

    def recording(week, tow, rx):
        got = source(week, tow, rx)
        if got is not None:
            seen.append((week * 604800 + tow, got))
        return got

    engine = Engine()
    engine.set_sky_point_source(recording)
    epochs = list(replay(ubx, engine=engine, nav=HK_NAV))
    assert len(seen) == len(epochs) == len(truth)
    mask = np.asarray(truth[0]["skymask"])
    checked = flips = 0
    for (t, (az, el, los)), e, tr in zip(seen, epochs, truth):
        ref = {(round(r["az"], 1), round(r["el"], 1)) for r in tr["leo"]}
        ref_az = np.array([r["az"] for r in tr["leo"]])
        ref_el = np.array([r["el"] for r in tr["leo"]])
        ref_los = np.array([r["state"] == "LOS" for r in tr["leo"]])
        assert len(az) == len(ref), t
        # The engine's fix is metres off the true site: at ≥ 500 km that is < 0.01° of direction.
        for a, el_, v in zip(az, el, los):
            d = np.hypot((ref_az - a + 180) % 360 - 180, ref_el - el_)
            k = int(np.argmin(d))
            assert d[k] < 0.02, (a, el_)
            if v != ref_los[k]:  # only a satellite within that 0.02° of its sector's boundary
                near_edge = abs(a - round(a)) < 0.02 or abs(el_ - mask[(math.ceil(a) - 1) % 360]) < 0.02
                assert near_edge, (a, el_, v)
                flips += 1
            checked += 1
        assert e.skymask_info["side_points"] == len(az)
        assert e.skymask_info["points"] == e.skymask_info["epoch_points"] + len(az)
    assert checked > 1000 and flips <= 0.01 * checked


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def test_cli_tle_adds_points_and_checks_its_inputs(leo_sim):
    ubx, truth_path, truth = leo_sim
    base = [ubx, "--nav", *HK_NAV, "-q"]
    plain = run_cli(*base)
    leo = run_cli(*base, "--truth", truth_path, "--tle", *TLES, "--tle-max", "30")
    assert plain.returncode == 0 and leo.returncode == 0, leo.stderr
    p = json.loads(plain.stdout.splitlines()[-1])
    q = json.loads(leo.stdout.splitlines()[-1])
    assert q["skymask_points"] == p["skymask_points"] + 30
    for bad in (["--tle", *TLES], ["--truth", truth_path, "--tle", *TLES, "--tle-time", "tomorrow"],
                ["--tle-time", "2024-07-16T12:00:00Z"], ["--truth", truth_path, "--tle", truth_path]):
        r = run_cli(*base, *bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, (bad, r.stderr)


@pytest.mark.parametrize("extra, message", [('tle_time = "2024-07-16T12:00:00Z"', "tle_time without tle"),
                                            ('tle = "{t}"\ntle_time = "noon"', "ISO 8601")])
def test_scenario_tle_time_is_checked(tmp_path, extra, message):
    text = (ROOT / "scenarios" / "classifier_train_a.toml").read_text().replace('"../../shared/data/', f'"{SHARED}/')
    text = text.replace("seed = 11", "seed = 11\n" + extra.format(t=TLES[0]))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(scenario_mod.ScenarioError, match=message):
        scenario_mod.load(path)


def _truth_of(epochs, path, ecef=None, leo_time_s=None, mask=lambda i: [20.0] * 360):
    """A truth file at the log's own epoch times: at its fixes, or all at `ecef`."""
    with open(path, "w", encoding="utf-8") as f:
        for i, e in enumerate(epochs):
            rec = {"week": e.week, "tow": e.tow, "ecef": list(ecef if ecef is not None else e.solution["ecef_m"]),
                   "skymask": mask(i)}
            if leo_time_s is not None:
                rec["leo_time_s"] = leo_time_s
            f.write(json.dumps(rec) + "\n")
    return path


def test_cli_refuses_a_truth_of_another_time_place_or_a_stale_sky(leo_sim, tmp_path):
    from conftest import BUNDLED_LOG

    fixed = [e for e in replay(BUNDLED_LOG) if e.solution["fix"]]
    tokyo = (-3959000.0, 3352000.0, 3697000.0)
    noon = 2323 * 604800.0 + 2 * 86400.0 + 12 * 3600.0 + 18.0  # 2024-07-16 12:00 UTC, the sets' day
    cases = [
        # the Shibuya scenario's truth with the Manchester log: no epoch at the log's times
        ([leo_sim[1]], "has no epoch at GPS week"),
        # the log's times, but 9000 km away
        ([_truth_of(fixed, tmp_path / "far.jsonl", ecef=tokyo, leo_time_s=noon)], "km from this log's position"),
        # the right place and time, but 2024 element sets propagated to the log's 2026 sky
        ([_truth_of(fixed, tmp_path / "stale.jsonl")], "days from the LEO time"),
    ]
    for (truth,), message in cases:
        r = run_cli(BUNDLED_LOG, "--truth", truth, "--tle", *TLES, "-q")
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
        assert message in r.stderr, r.stderr
    # The same with the sets' own sky time: accepted, and LEO points join the skymask.
    r = run_cli(BUNDLED_LOG, "--truth", cases[2][0][0], "--tle", *TLES, "--tle-time", "2024-07-16T12:00:00Z", "-q")
    assert r.returncode == 0, r.stderr
    assert max(json.loads(line)["skymask_side_points"] for line in r.stdout.splitlines()) > 0


def test_leo_visibility_follows_the_truth_epoch_by_epoch(tmp_path):
    # A moving receiver's truth changes its skymask: each epoch's LEO labels come from its own
    # epoch's mask (an open sky at even epochs, a closed one at odd), not from the first.
    from conftest import BUNDLED_LOG
    from skyvis.sim.truth import SimTruth

    fixed = [e for e in replay(BUNDLED_LOG) if e.solution["fix"]][:6]
    truth = SimTruth(_truth_of(fixed, tmp_path / "t.jsonl", mask=lambda i: [0.0 if i % 2 == 0 else 90.0] * 360))
    noon = 2323 * 604800.0 + 2 * 86400.0 + 12 * 3600.0 + 18.0
    source = LeoSkySource(load_tles(TLES), truth.mask_at, leo_time_s=noon)
    for i, e in enumerate(fixed):
        az, el, los = source(e.week, e.tow, e.solution["ecef_m"])
        assert len(az) > 10
        assert np.all(los == (el > 0.0)) if i % 2 == 0 else not np.any(los)
