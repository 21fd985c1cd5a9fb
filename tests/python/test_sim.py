# SPDX-License-Identifier: BSD-3-Clause
"""The scenario simulator end to end: exact scenarios replay to the true point, realistic canyons
do not, the UBX it writes is valid for pyubx2, the truth is consistent with the city, the
reflection geometry matches an explicit image-point computation, bad scenarios fail cleanly."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import skyvis
from skyvis.sim import scenario as scenario_mod
from skyvis.sim import simulator
from skyvis.sim.signal_model import BLOCKED, LOS, NLOS, Walls, reflection

from conftest import ROOT, SHARED

SCENARIOS = ROOT / "scenarios"
SFRBX_LOG = SHARED / "ubx" / "f9p_sfrbx_only_3h.ubx"
BUILDINGS = SHARED / "buildings" / "shibuya_plateau" / "phase2_geometry_buildings.gpkg"
HK_NAV = [SHARED / "rinex" / "hk_tst_2019_urban_drive" / n for n in ("hksc1180.19n", "hksc1180.19b")]
needs_shared = pytest.mark.skipif(not SFRBX_LOG.exists(), reason="../shared/data absent")


def sim_cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "skyvis.cli.sim", *map(str, args)], capture_output=True, timeout=600)


def write_scenario(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text.replace("@SFRBX@", str(SFRBX_LOG)).replace("@GPKG@", str(BUILDINGS)))
    return p


def open_sky_text(duration_s: int) -> str:
    """scenarios/open_sky_exact.toml with the shared log's absolute path and another duration."""
    return (SCENARIOS / "open_sky_exact.toml").read_text().replace(
        '"../../shared/data/ubx/f9p_sfrbx_only_3h.ubx"', f'"{SFRBX_LOG}"').replace(
        "duration_s = 60", f"duration_s = {duration_s}")


def horizontal_errors(ubx: Path, truth: Path, **opts) -> tuple[np.ndarray, int]:
    by_tow = {round(t["tow"], 3): t for t in simulator.iter_truth(truth)}
    errs, n = [], 0
    for e in skyvis.replay(ubx, **opts):
        n += 1
        if not e.fix:
            continue
        t = by_tow[round(e.tow, 3)]
        ecef = np.array(e.solution["ecef_m"])
        d = ecef - np.array(t["ecef"])
        lat, lon = math.radians(t["lat"]), math.radians(t["lon"])
        up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
        errs.append(float(np.linalg.norm(d - up * d.dot(up))))
    return np.array(errs), n


@needs_shared
def test_open_sky_without_noise_replays_to_the_true_point(tmp_path):
    proc = sim_cli(SCENARIOS / "open_sky_exact.toml", "-o", tmp_path, "--no-plots")
    assert proc.returncode == 0, proc.stderr.decode()
    ubx, truth = tmp_path / "open_exact_A.ubx", tmp_path / "open_exact_A.truth.jsonl"
    errs, n = horizontal_errors(ubx, truth, mode="wls")
    print(f"open sky, noise off: {len(errs)}/{n} fixes, worst horizontal error {errs.max():.4f} m")
    assert len(errs) == n == 60
    assert errs.max() < 0.1
    # The CLI as the user runs it: skyvis-stream --mode wls on the simulated log.
    out = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", str(ubx), "--mode", "wls", "-q"],
                         capture_output=True, timeout=120)
    assert out.returncode == 0
    recs = [json.loads(line) for line in out.stdout.decode().splitlines()]
    t0 = next(simulator.iter_truth(truth))
    assert all(r["fix"] for r in recs)
    assert abs(recs[0]["lat"] - t0["lat"]) * 111e3 < 0.1 and abs(recs[0]["height"] - t0["height"]) < 0.2


@needs_shared
@pytest.mark.skipif(shutil.which("convbin") is None or shutil.which("rnx2rtkp") is None,
                    reason="RTKLIB convbin / rnx2rtkp not installed")
def test_rtklib_reads_the_simulated_log_and_lands_on_the_true_point(tmp_path):
    """An independent receiver of the simulator's UBX: RTKLIB's convbin decodes its RAWX and
    SFRBX, and rnx2rtkp's single point solution (broadcast Klobuchar, Saastamoinen) on GPS lands
    on the truth (measured 0.000 m horizontal and vertical). BeiDou is left out: RTKLIB 2.4.3
    corrects it with the GPS Klobuchar parameters, where the simulator and the engine use
    BeiDou's own (BDSA/BDSB; RTKLIB on G + C: 0.23 m horizontal, 1.5 m vertical off)."""
    sys.path.insert(0, str(ROOT / "tools"))
    import rtklib_spp

    proc = sim_cli(write_scenario(tmp_path, open_sky_text(30)), "-o", tmp_path, "--no-plots")
    assert proc.returncode == 0, proc.stderr.decode()
    obs, nav = rtklib_spp.ubx_to_rinex(tmp_path / "open_exact_A.ubx", tmp_path / "rnx", require_iono=True)
    rtklib_spp.rnx2rtkp_spp(obs, [nav], tmp_path / "x.pos", systems="G")
    sol = rtklib_spp.read_pos(tmp_path / "x.pos")
    truth = [[t["week"], t["tow"], t["lat"], t["lon"], t["height"]]
             for t in simulator.iter_truth(tmp_path / "open_exact_A.truth.jsonl")]
    assert len(sol) == len(truth) == 30
    err = rtklib_spp.horizontal_errors(sol, np.array(truth))
    assert np.all(np.isfinite(err)) and err.max() < 0.05
    assert np.max(np.abs(sol[:, 4] - np.array(truth)[:, 4])) < 0.1


@needs_shared
def test_deep_canyon_with_realistic_defaults_degrades_wls(tmp_path):
    proc = sim_cli(SCENARIOS / "deep_canyon.toml", "-o", tmp_path)
    assert proc.returncode == 0, proc.stderr.decode()
    errs, n = horizontal_errors(tmp_path / "deep_canyon_deep.ubx", tmp_path / "deep_canyon_deep.truth.jsonl", mode="wls")
    print(f"deep canyon, realistic defaults: {len(errs)}/{n} fixes, 2D mean {errs.mean():.1f} m, "
          f"RMS {np.sqrt(np.mean(errs ** 2)):.1f} m, max {errs.max():.1f} m")
    assert len(errs) > 0.5 * n
    assert errs.mean() > 3.0  # NLOS delays of metres to tens of metres (open sky: < 0.1 m above)
    for png in ("deep_canyon_deep.skyplot.png", "deep_canyon_map.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@needs_shared
def test_simulated_ubx_is_valid_for_pyubx2_and_in_range(tmp_path):
    from pyubx2 import UBXReader, VALCKSUM

    assert sim_cli(SCENARIOS / "deep_canyon.toml", "-o", tmp_path, "--no-plots").returncode == 0
    data = (tmp_path / "deep_canyon_deep.ubx").read_bytes()
    import io

    reader = UBXReader(io.BytesIO(data), validate=VALCKSUM, quitonerror=2)
    counts = {}
    for _raw, msg in reader:
        counts[msg.identity] = counts.get(msg.identity, 0) + 1
        if msg.identity != "RXM-RAWX":
            continue
        assert 0 <= msg.rcvTow < 604800
        for k in range(1, msg.numMeas + 1):
            g = lambda f: getattr(msg, f"{f}_{k:02d}")  # noqa: E731
            assert 1.9e7 < g("prMes") < 4.5e7  # MEO/GEO ranges plus clock [m]
            assert abs(g("doMes")) < 6000  # |Doppler| of a static receiver [Hz]
            assert 0 <= g("cno") <= 63 and g("locktime") <= 65535
            assert g("gnssId") in (0, 2, 3) and 1 <= g("svId") <= 63
    assert counts["RXM-RAWX"] == 300 and counts["RXM-SFRBX"] > 1000


@needs_shared
def test_truth_is_the_canyons_geometry(tmp_path):
    # deep_canyon.toml: a straight 2 km street along 20°, walls 6 m either side of the receiver
    # (1.5 m up), 40 m on the left and 35 m on the right. Independent of the city model: the wall
    # at azimuth az is 6 m / |sin(az − 20°)| away, so its top is at atan((H − 1.5)·|sin|/6),
    # and a reflection off the opposite wall adds the image path 2·6·cos(el)·|sin| at a horizontal
    # distance of 6 / |sin| (the receiver mirrored in the wall plane).
    assert sim_cli(SCENARIOS / "deep_canyon.toml", "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "deep_canyon_deep.truth.jsonl"))
    az = np.arange(1.0, 361.0)
    s = np.sin(np.radians(az - 20.0))
    height = np.where(s > 0, 35.0, 40.0) - 1.5  # right of the street direction: 35 m
    expected = np.degrees(np.arctan(height * np.abs(s) / 6.0))
    assert np.allclose(truth[0]["skymask"], expected, atol=1e-3)
    states = {}
    for t in truth[::50]:
        for sat in t["sats"]:
            states[sat["state"]] = states.get(sat["state"], 0) + 1
            side = math.sin(math.radians(sat["az"] - 20.0))
            sn = abs(side)
            top = math.degrees(math.atan(((35.0 if side > 0 else 40.0) - 1.5) * sn / 6.0))
            if abs(sat["el"] - top) < 0.05:
                continue  # on the wall's edge to the rounding of az/el
            if sat["state"] == LOS:
                assert sat["el"] > top and sat["extra_delay_m"] == 0
            elif sat["state"] in (NLOS, BLOCKED):  # not tracked: either side, too weak
                assert sat["el"] < top
            if sat["state"] == NLOS:
                # The simulator reuses a reflection while its satellite moves < 0.1° on the sky
                # (signal_model.ReflectionCache): allow what 0.1° changes in each.
                move = math.radians(0.1) / math.cos(math.radians(sat["el"]))
                assert sat["extra_delay_m"] == pytest.approx(12.0 * math.cos(math.radians(sat["el"])) * sn,
                                                             abs=12.0 * move + 2e-3)
                assert sat["reflector_distance_m"] == pytest.approx(
                    6.0 / sn, abs=6.0 * abs(math.cos(math.radians(sat["az"] - 20.0))) / sn**2 * move + 0.01)
    assert states.get(LOS, 0) > 0 and states.get(NLOS, 0) > 0 and states.get(BLOCKED, 0) > 0, states


def test_reflection_matches_the_explicit_image_point_path():
    # One long wall along north at x = +8 m (facing west), receiver at the origin, 2 m up.
    walls = Walls(np.array([[8.0, 500.0]]), np.array([[8.0, -500.0]]), np.array([0.0]), np.array([60.0]))
    assert walls.normal[0, 0] < 0  # drawn north→south (solid on the left, east): normal points west
    rx = np.array([0.0, 0.0, 2.0])
    for az, el in ((250.0, 30.0), (300.0, 15.0), (200.0, 50.0)):
        gamma, t = reflection(walls, rx, az, el)
        # Independent: a far satellite in that direction, the path via the mirror image of the
        # receiver in the wall plane (x → 16 − x) minus the direct path.
        u = np.array([math.sin(math.radians(az)) * math.cos(math.radians(el)),
                      math.cos(math.radians(az)) * math.cos(math.radians(el)), math.sin(math.radians(el))])
        sat = rx + 2.0e7 * u
        image = np.array([16.0 - rx[0], rx[1], rx[2]])
        expected = np.linalg.norm(sat - image) - np.linalg.norm(sat - rx)
        assert gamma == pytest.approx(expected, abs=1e-4)
    # A satellite on the far side of the wall (east) cannot reflect off its west face.
    assert reflection(walls, rx, 80.0, 30.0) is None


BAD = [
    ("missing key", "[scenario]\nname='x'\n[city]\nstreet_width_m=10\nheight_left_m=1\nheight_right_m=1\nlat=50\nlon=10\n"
     "[[points]]\nlat=50\nlon=10\n", "missing key [scenario] ephemeris"),
    ("unknown key", "[scenario]\nephemeris='@SFRBX@'\ncolour='red'\n[city]\nstreet_width_m=10\nheight_left_m=1\n"
     "height_right_m=1\nlat=50\nlon=10\n[[points]]\nlat=50\nlon=10\n", "unknown key in [scenario]: colour"),
    ("time outside", "[scenario]\nephemeris='@SFRBX@'\nstart={week=2300, tow=0.0}\n[city]\nstreet_width_m=10\n"
     "height_left_m=1\nheight_right_m=1\nlat=50\nlon=10\n[[points]]\nlat=50\nlon=10\n", "outside the ephemeris"),
    ("inside a building", "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage='@GPKG@'\n"
     "[[points]]\nname='A02'\nlat=35.657224187114636\nlon=139.70260376599265\n", "inside"),
    ("not toml", "this is = = not toml", "not valid TOML"),
]
# Values of the right key but the wrong kind: each one a clear line, never a traceback or a
# silent reading (bool("no") is True, int(1.7) is 1, a name with '/' writes outside -o).
_CANYON = ("[scenario]\nephemeris='@SFRBX@'\n@SC@[city]\nstreet_width_m=10\nheight_left_m=@H@\nheight_right_m=1\n"
           "lat=50\nlon=10\n[[points]]\nname=@NAME@\nlat=50\nlon=10\n@MORE@")


def _canyon(sc="", h="1", name="'A'", more=""):
    return _CANYON.replace("@SC@", sc).replace("@H@", h).replace("@NAME@", name).replace("@MORE@", more)


BAD += [
    ("seed text", _canyon(sc="seed='abc'\n"), "seed must be an integer"),
    ("no epoch", _canyon(sc="duration_s=1\nrate_hz=0.1\n"), "gives no epoch"),  # it wrote empty files, exit 0
    ("seed float", _canyon(sc="seed=1.7\n"), "seed must be an integer"),
    ("name with a slash", _canyon(sc="name='a/b'\n"), "names the output files"),
    ("point name escaping -o", _canyon(name="'../../x'"), "names the output files"),
    ("two points of one name", _canyon(more="[[points]]\nname='A'\nlat=50\nlon=10\n"), "names must differ"),
    ("negative building", _canyon(h="-10"), "height_left_m = -10 is outside"),
    ("noise text", _canyon(more="[signal]\ncn0_noise_db='abc'\n"), "cn0_noise_db must be a finite number"),
    ("noise negative", _canyon(more="[signal]\ncn0_noise_db=-5.0\n"), "cn0_noise_db must be >= 0"),
    ("threshold nan", _canyon(more="[signal]\ntracking_threshold_dbhz=nan\n"), "must be a finite number"),
    ("noise flag text", _canyon(more="[signal]\nnoise='yes'\n"), "noise must be true or false"),
    ("nav_pvt text", _canyon(more="[output]\nnav_pvt='no'\n"), "nav_pvt must be true or false"),
    ("waypoint text", _canyon(more="[trajectory]\nwaypoints=[['a','b'],[1,2]]\n"), "lat must be a number"),
    ("waypoint off the Earth", _canyon(more="[trajectory]\nwaypoints=[[95,500],[96,501]]\n"), "lat = 95 is outside"),
]
# Found by a helper acting as a user: runs that looked like results (open sky off the model, a
# route through a wall, two receivers writing one file) and tracebacks.
_NO_POINTS = ("[scenario]\nephemeris='@SFRBX@'\n[city]\nstreet_width_m=10\nheight_left_m=20\nheight_right_m=20\n"
              "lat=50\nlon=10\n")
_GPKG_POINT = "[[points]]\nname='S03'\nlat=35.65908861722603\nlon=139.69814051316988\n"
BAD += [
    ("point off the model", _canyon().replace("[[points]]\nname='A'\nlat=50", "[[points]]\nname='A'\nlat=50.05"),
     "m outside the city model"),
    ("lat and lon swapped", _canyon().replace("[[points]]\nname='A'\nlat=50\nlon=10", "[[points]]\nname='A'\nlat=10\nlon=50"),
     "(swapped?)"),
    ("route through a wall", _NO_POINTS + "[trajectory]\nwaypoints=[[50,10],[50,10.0005]]\n", "inside building"),
    ("one file for two points", _canyon(more="[[points]]\nname='A '\nlat=50\nlon=10\n").replace("name='A'", "name='A_'"),
     "same output files"),
    ("a point named as the route", _canyon(name="'drive'", more="[trajectory]\nwaypoints=[[50,10],[50.0001,10]]\n"),
     "same output files"),
    ("points not tables", "points=[1, 2]\n" + _NO_POINTS, "must be [[points]] tables"),
    ("receiver not a table", "receiver=5\n" + _canyon(), "receiver must be a table"),
    ("trajectory not a table", "trajectory=3\n" + _NO_POINTS, "trajectory must be a table"),
    ("seed negative", _canyon(sc="seed=-1\n"), "seed = -1 is outside"),
    ("week negative", _canyon(sc="start={week=-1, tow=0.0}\n"), "week = -1 is outside"),
    ("missing lon", _NO_POINTS + "[[points]]\nlat=50\n", "missing key [points #1] lon"),
    ("name a number", _canyon(name="7"), "name must be a string"),
    ("geopackage and canyon", "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage='@GPKG@'\nstreet_width_m=10\n"
     + _GPKG_POINT, "not both"),
    ("geopackage a number", "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage=5\n" + _GPKG_POINT,
     "geopackage must be a path"),
    ("negative unknown height", "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage='@GPKG@'\nunknown_height_m=-50\n"
     + _GPKG_POINT, "unknown_height_m must be"),
    ("canyon with a model's key", _canyon().replace("[city]\n", "[city]\nunknown_height_m=10\n"), "belongs to a geopackage"),
    ("bridges missing", "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage='@GPKG@'\nbridges='nope.gpkg'\n"
     + _GPKG_POINT, "bridges: no such file"),
    ("horizon above zenith", _canyon(more="[signal]\ncn0_zenith_dbhz=10\n"), "must not exceed cn0_zenith_dbhz"),
    ("threshold above zenith", _canyon(more="[signal]\ntracking_threshold_dbhz=60\n"), "no signal would be tracked"),
    ("C/N0 beyond a byte", _canyon(more="[signal]\ncn0_zenith_dbhz=1e9\n"), "must be <= 100 dB-Hz"),
]


@needs_shared
@pytest.mark.parametrize("case", BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_give_one_error_line(tmp_path, case):
    _name, text, expected = case
    proc = sim_cli(write_scenario(tmp_path, text), "-o", tmp_path / "out")
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert err.startswith("skyvis-sim: error: ") and expected in err, err


@needs_shared
def test_a_failed_run_leaves_no_half_written_files(tmp_path):
    """RINEX files of 2019 for a start in 2018: the first epoch has no satellite, the run fails,
    and no empty log or truth file is left to look like a result."""
    text = _canyon().replace("ephemeris='@SFRBX@'\n", f"ephemeris=['{HK_NAV[0]}']\nstart={{week=2000, tow=100.0}}\n"
                             "systems='G'\n").replace("lat=50\nlon=10", "lat=22.3\nlon=114.1")
    out = tmp_path / "out"
    proc = sim_cli(write_scenario(tmp_path, text), "-o", out, "--no-plots")
    assert proc.returncode == 2 and b"no satellite of G has a valid ephemeris" in proc.stderr
    assert list(out.iterdir()) == []


@needs_shared
def test_a_scenario_after_the_element_sets_gets_a_hint(tmp_path):
    proc = sim_cli("-o", tmp_path, "--ephemeris-tle", SHARED / "tle" / "celestrak_2024-07-16" / "gnss.txt",
                   SCENARIOS / "deep_canyon.toml")
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.strip().splitlines()) == 1
    assert "put the scenario first, or end the files with --" in err


@needs_shared
def test_a_scenario_can_take_the_bridges(tmp_path):
    """[city] bridges: the model's 3D bridge surfaces join the city (README: "bridges as 3D
    surfaces"); without the key there are none."""
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim.city_source import open_city

    bridges = BUILDINGS.with_name("phase2_geometry_bridges.gpkg")
    if not bridges.exists():
        pytest.skip("bridge model absent")
    base = "[scenario]\nephemeris='@SFRBX@'\n[city]\ngeopackage='@GPKG@'\n"
    with_b = write_scenario(tmp_path, base + f"bridges='{bridges}'\n" + _GPKG_POINT, "b.toml")
    without = write_scenario(tmp_path, base + _GPKG_POINT, "n.toml")
    assert len(open_city(scenario_mod.load(with_b)).city.surfaces) > 0
    assert len(open_city(scenario_mod.load(without)).city.surfaces) == 0


@needs_shared
def test_what_a_run_leaves_out_is_said(tmp_path):
    """Systems the ephemerides lack (Galileo from GPS + BeiDou files) and a route shorter than
    the scenario: a warning and a note on stderr, exit 0."""
    text = _canyon(more="[trajectory]\nname='walk'\nwaypoints=[[50,10],[50.0001,10]]\n").replace(
        "ephemeris='@SFRBX@'\n", f"ephemeris=['{HK_NAV[0]}', '{HK_NAV[1]}']\nstart={{week=2051, tow=43200.0}}\n"
        "duration_s=10\nsystems='GEC'\n").replace("lat=50\nlon=10\n[[points]]", "lat=22.3\nlon=114.18\n[[points]]")
    text = text.replace("[[points]]\nname='A'\nlat=50\nlon=10", "[[points]]\nname='A'\nlat=22.3\nlon=114.18")
    text = text.replace("waypoints=[[50,10],[50.0001,10]]", "waypoints=[[22.3,114.18],[22.3001,114.18]]")
    proc = sim_cli(write_scenario(tmp_path, text), "-o", tmp_path / "out", "--no-plots")
    err = proc.stderr.decode()
    assert proc.returncode == 0, err
    assert "skyvis-sim: warning: no Galileo satellite has a valid ephemeris at the start" in err
    # 11 m at 5 m/s: the last waypoint at 2 s of 10
    assert "skyvis-sim: note: walk reaches its last waypoint at 2 s and stands there for the remaining 8 s" in err


@needs_shared
def test_nav_pvt_and_leo_truth(tmp_path):
    tle = SHARED / "tle" / "celestrak_2024-07-16" / "iridium-next.txt"
    text = open_sky_text(10).replace(
        "duration_s = 10", f'duration_s = 10\ntle = "{tle}"\ntle_time = "2024-07-16T12:00:00Z"') + "\n[output]\nnav_pvt = true\n"
    p = write_scenario(tmp_path, text)
    assert sim_cli(p, "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "open_exact_A.truth.jsonl"))
    epochs = list(skyvis.replay(tmp_path / "open_exact_A.ubx"))
    assert len(epochs) == 10
    for e, t in zip(epochs, truth):
        # The NAV-PVT written is the truth (a perfect receiver), decoded by the engine.
        assert e.receiver is not None and abs(e.receiver["lat_deg"] - t["lat"]) < 1e-7
    # Open sky: every LEO satellite above the horizon is LOS; Iridium NEXT has ~66 satellites,
    # a handful above the horizon at any time.
    assert all(s["state"] == "LOS" for t in truth for s in t["leo"])
    assert 1 <= len(truth[0]["leo"]) <= 20
    # Which satellites are up and where, against skyfield (its own SGP4 and frames) at the
    # truth's LEO time: TT = GPS + 51.184 s. The simulator takes UT1 = UTC (0.3 s of Earth
    # rotation off skyfield's ΔUT1: < 0.01° here); the truth rounds az/el to 0.001°.
    api = pytest.importorskip("skyfield.api")
    from skyvis.sim import leo

    ts = api.load.timescale()
    sats = {int(t.line1[2:7]): api.EarthSatellite(t.line1, t.line2, t.name, ts) for t in leo.load_tles(tle)}
    for t in truth[::3]:
        when = ts.tt_jd(leo.GPS_EPOCH_JD, (t["leo_time_s"] + 51.184) / 86400.0)
        site = api.wgs84.latlon(t["lat"], t["lon"], elevation_m=t["height"])
        rows = {r["norad"]: r for r in t["leo"]}
        assert set(rows) <= set(sats)
        for norad, sat in sats.items():
            alt, az, _ = (sat - site).at(when).altaz()
            if norad in rows:
                r = rows[norad]
                assert abs(r["el"] - alt.degrees) < 0.02
                assert abs((r["az"] - az.degrees + 180.0) % 360.0 - 180.0) < 0.05
            else:
                assert alt.degrees < 0.02  # below the horizon (to the tolerance)


@needs_shared
def test_drive_moves_along_the_waypoints(tmp_path):
    if not BUILDINGS.exists():
        pytest.skip("../shared/data/buildings absent")
    text = (SCENARIOS / "shibuya_drive.toml").read_text().replace("../../shared", str(SHARED.parent)).replace(
        "duration_s = 78", "duration_s = 30") + "\n[output]\nnav_pvt = true\n"
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "shibuya_drive_drive.truth.jsonl"))
    assert len(truth) == 30
    # Epoch k lies 5·k m along the waypoints' polyline (5 m/s at 1 Hz), the polyline built here
    # from the scenario's lat/lon with pymap3d's local ENU about the first waypoint.
    import pymap3d
    import tomllib

    wps = tomllib.loads(text)["trajectory"]["waypoints"]
    lat0, lon0 = wps[0]
    xy = np.array([pymap3d.geodetic2enu(lat, lon, 0.0, lat0, lon0, 0.0)[:2] for lat, lon in wps])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    for k, t in enumerate(truth):
        want = [np.interp(5.0 * k, cum, xy[:, i]) for i in range(2)]
        got = pymap3d.geodetic2enu(t["lat"], t["lon"], 0.0, lat0, lon0, 0.0)[:2]
        assert math.dist(want, got) < 0.05, k
    assert len({tuple(t["skymask"][:5]) for t in truth}) > 1  # the skyline changes along the street
    # The NAV-PVT truth (pyubx2's decode) moves too: 5 m/s along the polyline's heading (found in
    # review: it said 0 m/s, heading 0).
    import io

    from pyubx2 import UBX_PROTOCOL, UBXReader

    data = (tmp_path / "shibuya_drive_drive.ubx").read_bytes()
    pvts = [p for _r, p in UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL) if p.identity == "NAV-PVT"]
    assert len(pvts) == 30
    corners, checked = cum[1:-1], 0
    for k, p in enumerate(pvts[1:-1], start=1):
        if np.min(np.abs(corners - 5.0 * k), initial=np.inf) < 5.0:  # within a second of a turn
            continue
        checked += 1
        a, b = ([np.interp(5.0 * j, cum, xy[:, i]) for i in range(2)] for j in (k - 0.1, k + 0.1))
        heading = math.degrees(math.atan2(b[0] - a[0], b[1] - a[1])) % 360.0
        assert abs(p.gSpeed / 1000.0 - 5.0) < 0.05, k
        assert abs((p.headMot - heading + 180.0) % 360.0 - 180.0) < 1.0, k
    assert checked > 20


@needs_shared
def test_each_satellite_is_judged_by_the_skyline_in_its_own_direction(tmp_path):
    """Two training sites (classifier_train_a.toml: A11, S09), 20 s: every satellite's state
    agrees with the city's skyline cast at its azimuth. The 1° skymask sample at ceil(az), the
    rule until a review, disagrees there for some of them (a building's edge between the two)."""
    if not BUILDINGS.exists():
        pytest.skip("../shared/data/buildings absent")
    import tomllib

    from skyvis.sim import City

    src = tomllib.loads((SCENARIOS / "classifier_train_a.toml").read_text())
    points = "".join(f"[[points]]\nname = '{p['name']}'\nlat = {p['lat']}\nlon = {p['lon']}\n"
                     for p in src["points"] if p["name"] in ("A11", "S09"))
    nav = ", ".join(f"'{n}'" for n in HK_NAV)
    text = (f"[scenario]\nname = 'edges'\nephemeris = [{nav}]\nstart = {{ week = 2051, tow = 28800.0 }}\n"
            f"duration_s = 20\nsystems = 'GC'\n[city]\ngeopackage = '{BUILDINGS}'\n" + points)
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    city = City.from_geopackage(BUILDINGS)
    exact_wrong = old_wrong = judged = 0
    for name in ("A11", "S09"):
        truth = list(simulator.iter_truth(tmp_path / f"edges_{name}.truth.jsonl"))
        east, north = (float(v) for v in city.to_enu(truth[0]["lat"], truth[0]["lon"]))
        mask = np.array(truth[0]["skymask"])
        for t in truth:
            for sat in t["sats"]:
                if sat["state"] not in (LOS, NLOS, BLOCKED):
                    continue
                sky = float(city.skyline_enu(east, north, [sat["az"]], 1.5)[0])
                old = float(mask[(math.ceil(sat["az"]) - 1) % 360])
                los = sat["state"] == LOS
                judged += 1
                exact_wrong += abs(sat["el"] - sky) > 0.01 and los != (sat["el"] > sky)  # az/el rounded to 1e-3
                old_wrong += abs(sat["el"] - old) > 0.01 and los != (sat["el"] > old)
    assert judged > 500 and exact_wrong == 0
    assert old_wrong > 10  # the sites have satellites across an edge from their 1° sample


@needs_shared
def test_a_path_that_changes_at_once_restarts_the_lock(tmp_path):
    """Found in review: on the drive the carrier jumped by the change in extra path (LOS ↔ NLOS,
    another reflector: up to 1 395 cycles) while RAWX's lock time went on growing, so nothing
    said the phase was broken. Now such epochs restart the lock, and a continuous path keeps it."""
    if not BUILDINGS.exists():
        pytest.skip("../shared/data/buildings absent")
    import io

    from pyubx2 import UBX_PROTOCOL, UBXReader

    text = (SCENARIOS / "shibuya_drive.toml").read_text().replace("../../shared", str(SHARED.parent)).replace(
        "duration_s = 78", "duration_s = 40")
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "shibuya_drive_drive.truth.jsonl"))
    data = (tmp_path / "shibuya_drive_drive.ubx").read_bytes()
    lock = []  # per epoch {(gnss, sv): locktime [ms]}, pyubx2's decode
    for _r, m in UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL):
        if m.identity == "RXM-RAWX":
            lock.append({(getattr(m, f"gnssId_{k:02d}"), getattr(m, f"svId_{k:02d}")): getattr(m, f"locktime_{k:02d}")
                         for k in range(1, m.numMeas + 1)})
    assert len(lock) == len(truth) == 40
    jumps = kept = 0
    for k in range(1, len(truth)):
        before = {(s["gnss"], s["sv"]): s for s in truth[k - 1]["sats"] if s["state"] in (LOS, NLOS)}
        for s in truth[k]["sats"]:
            key = (s["gnss"], s["sv"])
            if s["state"] not in (LOS, NLOS) or key not in before:
                continue
            step = abs(s["extra_delay_m"] - before[key]["extra_delay_m"])
            if s["state"] != before[key]["state"] or step > 20.0:  # beyond any rate at 5 m/s
                jumps += 1
                assert lock[k][key] == 0, (k, key)  # locked anew at this epoch
            elif step < 0.2:
                kept += 1
                assert lock[k][key] > lock[k - 1][key], (k, key)
    assert jumps > 5 and kept > 100


@needs_shared
def test_static_multipath_is_a_gauss_markov_process(tmp_path):
    """Code minus carrier of a LOS signal is 2·iono + multipath + λN: with the thermal noise off,
    its epoch-to-epoch change divided by σ(el) has variance 2(1 − e^(−Δt/τ)) for the
    Gauss–Markov process of a static receiver (0.033 at τ = 60 s) — white noise would give 2.
    Decoded by pyubx2, independently of the engine."""
    import io

    from pyubx2 import UBXReader

    from skyvis.sim.signal_model import SignalParams, multipath_sigma

    text = open_sky_text(300).replace(
        "noise = false", "code_noise_m_at_45 = 0.0\ncn0_noise_db = 0.0\ndoppler_noise_hz = 0.0")
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    el = {}
    for t in simulator.iter_truth(tmp_path / "open_exact_A.truth.jsonl"):
        for s in t["sats"]:
            el[(round(t["tow"], 3), s["gnss"], s["sv"])] = s["el"]
    lam = {0: 299792458.0 / 1575.42e6, 2: 299792458.0 / 1575.42e6, 3: 299792458.0 / 1561.098e6}
    series: dict = {}
    for _raw, msg in UBXReader(io.BytesIO((tmp_path / "open_exact_A.ubx").read_bytes())):
        if msg.identity != "RXM-RAWX":
            continue
        for k in range(1, msg.numMeas + 1):
            g = lambda f: getattr(msg, f"{f}_{k:02d}")  # noqa: E731
            key = (g("gnssId"), g("svId"))
            e = el[(round(msg.rcvTow, 3),) + key]
            cmc = g("prMes") - lam[key[0]] * g("cpMes")
            series.setdefault(key, []).append((cmc, multipath_sigma(SignalParams(), e)))
    # λN is constant and σ(el) changes slowly: difference first, then normalise.
    steps = np.concatenate([np.diff(v[:, 0]) / v[1:, 1] for v in map(np.array, series.values()) if len(v) > 10])
    expected = 2.0 * (1.0 - math.exp(-1.0 / SignalParams().multipath_tau_s))
    print(f"var(Δ multipath / σ) = {steps.var():.4f} over {len(steps)} steps, Gauss–Markov {expected:.4f}")
    assert len(steps) > 1000
    assert 0.8 * expected < steps.var() < 1.25 * expected


@needs_shared
@pytest.mark.parametrize("moving", [False, True], ids=["static", "moving"])
def test_doppler_is_the_rate_of_the_carrier_phase(tmp_path, moving):
    """Noise off: the carrier phase carries range, clocks, troposphere and (advanced) ionosphere,
    so its change over an epoch must equal the mean of the two Dopplers — also near the horizon,
    where the troposphere alone changes by up to metres per second, and for a receiver driving
    at 10 m/s (open sky: no NLOS extra path). Decoded by pyubx2."""
    import io

    from pyubx2 import UBXReader

    text = open_sky_text(120)
    name = "A"
    if moving:
        name = "drive"
        text = text.replace('[[points]]\nname = "A"\nlat = 50.0001\nlon = 10.0001',
                            '[trajectory]\nname = "drive"\nwaypoints = [[50.0001, 10.0001], [50.0001, 10.0181]]\n'
                            'speed_m_s = 10.0')
        assert "[trajectory]" in text
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    el = {}
    for t in simulator.iter_truth(tmp_path / f"open_exact_{name}.truth.jsonl"):
        for s in t["sats"]:
            el[(s["gnss"], s["sv"])] = min(el.get((s["gnss"], s["sv"]), 90.0), s["el"])
    lam = {0: 299792458.0 / 1575.42e6, 2: 299792458.0 / 1575.42e6, 3: 299792458.0 / 1561.098e6}
    series: dict = {}
    for _raw, msg in UBXReader(io.BytesIO((tmp_path / f"open_exact_{name}.ubx").read_bytes())):
        if msg.identity == "RXM-RAWX":
            for k in range(1, msg.numMeas + 1):
                g = lambda f: getattr(msg, f"{f}_{k:02d}")  # noqa: E731
                series.setdefault((g("gnssId"), g("svId")), []).append((g("cpMes"), g("doMes")))
    worst = {}
    for key, v in series.items():
        v = np.array(v)
        mismatch = lam[key[0]] * (np.diff(v[:, 0]) + 0.5 * (v[1:, 1] + v[:-1, 1]))  # [m/s]
        # The median: a new ephemeris set moves a satellite by centimetres once, as it should.
        worst[key] = float(np.median(np.abs(mismatch)))
    low = min(el, key=el.get)
    print(f"median |Δφ/Δt + D̄|·λ: lowest satellite {low} at {el[low]:.1f}° {worst[low]:.5f} m/s; "
          f"worst satellite {max(worst.values()):.5f} m/s")
    # Without the delay rates in the Doppler the 7° satellite shows 1 cm/s (the troposphere), the
    # GPS satellites 1–2 mm/s (the Sagnac term of the range): it must include a low satellite.
    assert el[low] < 10.0
    assert max(worst.values()) < 0.002


@needs_shared
def test_doppler_of_a_moving_receiver_carries_the_nlos_path_rate(tmp_path):
    """Noise off, a receiver crossing a canyon obliquely (7 m to 7 m either side of the axis over
    200 m, so the distance to each wall changes by 0.35 m/s): while a satellite stays NLOS off
    the same wall, its carrier phase (which includes the extra path) changes by the mean Doppler,
    which must then carry the extra path's rate. Decoded by pyubx2."""
    import io

    from pyubx2 import UBXReader

    text = ("[scenario]\nephemeris='@SFRBX@'\nduration_s=40\nsystems='GEC'\n[city]\nstreet_width_m=20\n"
            "height_left_m=30\nheight_right_m=30\nlat=50\nlon=10\n[trajectory]\nname='drive'\n"
            "waypoints=[[49.9991, 9.99990], [50.0009, 10.00010]]\nspeed_m_s=5.0\n[signal]\nnoise=false\n")
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "s_drive.truth.jsonl"))
    state = [{(s["gnss"], s["sv"]): (s["state"], s["reflector_distance_m"]) for s in t["sats"]} for t in truth]
    lam = {0: 299792458.0 / 1575.42e6, 2: 299792458.0 / 1575.42e6, 3: 299792458.0 / 1561.098e6}
    series: dict = {}
    k = -1
    for _raw, msg in UBXReader(io.BytesIO((tmp_path / "s_drive.ubx").read_bytes())):
        if msg.identity != "RXM-RAWX":
            continue
        k += 1
        for i in range(1, msg.numMeas + 1):
            g = lambda f: getattr(msg, f"{f}_{i:02d}")  # noqa: E731
            if g("sigId") == 0:  # the L1 / E1 / B1I signal of each satellite
                series.setdefault((g("gnssId"), g("svId")), []).append((k, g("cpMes"), g("doMes")))
    nlos, rates = [], []
    for key, v in series.items():
        for a, b in zip(v[:-1], v[1:]):
            s0, s1 = state[a[0]][key], state[b[0]][key]
            same_wall = s0[0] == s1[0] == "NLOS" and abs(s0[1] - s1[1]) < 0.5
            if b[0] == a[0] + 1 and same_wall:
                nlos.append(abs(lam[key[0]] * ((b[1] - a[1]) + 0.5 * (a[2] + b[2]))))
                rates.append(abs(s1[1] - s0[1]))
    print(f"{len(nlos)} NLOS steps off the same wall: median |Δφ/Δt + D̄|·λ {np.median(nlos):.4f} m/s, "
          f"90 % {np.percentile(nlos, 90):.4f} m/s; wall distance changing by {np.median(rates):.2f} m/s")
    assert np.median(rates) > 0.2  # the extra path does change: the Doppler must carry its rate
    assert len(nlos) > 20
    assert np.percentile(nlos, 90) < 0.001


@needs_shared
def test_a_long_log_gives_every_satellite_a_set_from_its_first_epoch(tmp_path):
    """80 minutes of the shared F9P log's sky, one epoch every 10 s, starting 2.1 h before the
    end of a GPS week: the first pass must hand over each satellite's first set. Its last would
    be one broadcast up to 80 min later, whose toe (the week's end) is more than the 2 h a GPS set
    is valid from the first epoch: with the last sets, 7 GPS satellites had none for 40 epochs."""
    text = open_sky_text(4800).replace("duration_s = 4800", "duration_s = 4800\nrate_hz = 0.1")
    assert sim_cli(write_scenario(tmp_path, text), "-o", tmp_path, "--no-plots").returncode == 0
    truth = list(simulator.iter_truth(tmp_path / "open_exact_A.truth.jsonl"))
    epochs = list(skyvis.replay(tmp_path / "open_exact_A.ubx", mode="wls"))
    assert len(epochs) == len(truth) == 480
    for e, t in zip(epochs, truth):
        tracked = e.sats[e.sats["tracked"] == 1]
        assert len(tracked) >= 20 and np.all(tracked["has_ephemeris"] == 1), e.tow
        assert e.fix and np.linalg.norm(np.array(e.solution["ecef_m"]) - np.array(t["ecef"])) < 0.5
