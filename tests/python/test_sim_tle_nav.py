# SPDX-License-Identifier: BSD-3-Clause
"""Broadcast data fitted to element sets (skyvis.sim.tle_nav): the engine's own RINEX reader and
orbit code (C++) put every satellite where SGP4 (Python) puts it, for every system; a scenario
under the 2024 constellations simulates and replays to the true point."""
from __future__ import annotations

import io
import math
import subprocess
import sys

import numpy as np
import pytest
from sgp4.api import WGS72, Satrec

import skyvis
from skyvis.engine import Engine
from skyvis.geodesy import geodetic_to_ecef
from skyvis.gpstime import parse_utc, utc_to_gps
from skyvis.sim import simulator, tle_nav
from skyvis.sim.leo import load_tles

from conftest import ROOT, SHARED

TLE_DIR = SHARED / "tle" / "celestrak_2024-07-16"
GNSS = TLE_DIR / "gnss.txt"
needs_tles = pytest.mark.skipif(not GNSS.exists(), reason="../shared/data absent")
T0_UTC = "2024-07-16T12:00:00Z"
WEEK, TOW0 = 2323, 2 * 86400 + 12 * 3600 + 18.0  # GPS time of T0_UTC (GPS − UTC = 18 s)
C = 299792458.0
OMEGA_E = 7.2921151467e-5


@pytest.mark.parametrize("name, expected", [
    ("GPS BIIR-2  (PRN 13)", ("G", 13)), ("GSAT0101 (PRN E11)", ("E", 11)), ("BEIDOU-2 G8 (C01)", ("C", 1)),
    ("BEIDOU-3 IGSO-1 (C38)", ("C", 38)), ("QZS-2 (QZSS/PRN 194)", ("J", 2)), ("COSMOS 2433 (720)", ("R", 0)),
    ("BEIDOU-3 M25", None), ("ASTRA 5B (EGNOS/PRN 123)", None), ("GSAT-10 (GAGAN/PRN 128)", None),
    ("IRNSS-1A", None)])
def test_celestrak_names_give_the_rinex_system_and_prn(name, expected):
    assert tle_nav.system_and_prn(name) == expected


#: Two 15-minute spans: midday, and one across the GPS week boundary (2024-07-20T23:59:42Z).
SPANS = (T0_UTC, "2024-07-20T23:50:00Z")


@pytest.fixture(scope="module", params=SPANS)
def nav_file(request, tmp_path_factory):
    """(RINEX file, GPS week, tow) of broadcast data fitted over 15 min from the span's start."""
    week, tow = utc_to_gps(parse_utc(request.param), 18)
    path = tmp_path_factory.mktemp("tle_nav") / "gnss.rnx"
    t0 = week * 604800.0 + tow
    n_kepler, n_glo, worst = tle_nav.write_rinex_nav(path, load_tles(GNSS), t0, t0 + 900.0)
    print(f"{request.param}: {n_kepler} Kepler and {n_glo} GLONASS records, worst fit {worst:.2f} m RMS")
    return path, week, tow


def _sgp4_satellites() -> dict:
    """{(gnssId, svId): Satrec} with GLONASS slots numbered as tle_nav numbers them."""
    sats, glo = {}, []
    for t in load_tles(GNSS):
        sp = tle_nav.system_and_prn(t.name)
        if sp is None:
            continue
        sat = Satrec.twoline2rv(t.line1, t.line2, WGS72)
        if sp[0] == "R":
            glo.append((t, sat))
        else:
            sats[({"G": 0, "E": 2, "C": 3, "J": 5}[sp[0]], sp[1])] = sat
    for (_, sat), slot in zip(glo, tle_nav._glonass_slots(glo, 18)):
        sats[(6, slot)] = sat
    return sats


def _light_time_sgp4(sat, t_gps_s: float, range_m: float) -> np.ndarray:
    """SGP4 at the transmit time, turned into the frame of the reception time (Sagnac): what
    the engine's prediction reports as the satellite position."""
    tau = range_m / C
    r, _ = tle_nav._sgp4_ecef(sat, np.array([t_gps_s - tau]), 18)
    a = OMEGA_E * tau
    return np.array([math.cos(a) * r[0, 0] + math.sin(a) * r[0, 1], -math.sin(a) * r[0, 0] + math.cos(a) * r[0, 1],
                     r[0, 2]])


#: |broadcast − SGP4| limits per gnssId [m]: the fits' residuals (Galileo E14/E18 are eccentric).
LIMITS_M = {0: 3.0, 2: 25.0, 3: 10.0, 5: 3.0, 6: 5.0}


@needs_tles
def test_the_engine_reads_every_system_and_puts_each_satellite_where_sgp4_does(nav_file):
    nav_file, week, tow0 = nav_file
    engine = Engine(positioning=False)
    stats = engine.load_rinex_nav(nav_file)
    assert stats["malformed"] == 0
    # One set per satellite of CelesTrak's own constellation files (BeiDou: those with a PRN).
    groups = {name: load_tles(TLE_DIR / f"{name}.txt") for name in ("gps-operational", "galileo", "glonass", "beidou")}
    counts = engine.ephemeris_count()
    assert counts["GPS"] == len(groups["gps-operational"]) == 31
    assert counts["Galileo"] == len(groups["galileo"])
    assert counts["GLONASS"] == len(groups["glonass"])
    assert counts["BeiDou"] == sum("(C" in t.name for t in groups["beidou"])
    assert counts["QZSS"] == 4

    # Every minute of the span, with the sets the simulator's loader holds then (the same
    # windows the replays use): every satellite has one, at its SGP4 place.
    sats = _sgp4_satellites()
    source = simulator.EphemerisSource.open([nav_file])
    rx = np.array(geodetic_to_ecef(35.6595, 139.7005, 40.0))
    worst: dict = {}
    for dt in np.arange(0.0, 901.0, 60.0):
        t = week * 604800.0 + tow0 + dt
        source.advance(t)
        pred = source.engine.predict_satellites(int(t // 604800), t % 604800, rx)
        assert len(pred) == sum(counts.values()), dt
        for p in pred:
            key = (int(p["gnss_id"]), int(p["sv_id"]))
            d = float(np.linalg.norm(np.asarray(p["pos_m"]) - _light_time_sgp4(sats[key], t, float(p["range_m"]))))
            worst[key[0]] = max(worst.get(key[0], 0.0), d)
    print("worst |engine − SGP4| per gnssId [m]:", {k: round(v, 2) for k, v in worst.items()})
    assert set(worst) == set(LIMITS_M) and all(worst[g] < LIMITS_M[g] for g in worst), worst
    geo = [p for p in source.engine.predict_satellites(int(t // 604800), t % 604800, rx)
           if p["gnss_id"] == 3 and tle_nav.is_bds_geo(p["sv_id"])]
    assert len(geo) >= 5  # the GEO variant of the orbit model is exercised


@needs_tles
def test_glonass_slots_are_the_icds_antipodal_layout():
    glo = [(t, Satrec.twoline2rv(t.line1, t.line2, WGS72)) for t in load_tles(TLE_DIR / "glonass.txt")]
    slots = tle_nav._glonass_slots(glo, 18)
    assert sorted(slots) == list(range(1, len(glo) + 1))  # 24 slots, then the spares
    r = {s: tle_nav._sgp4_ecef(sat, np.array([WEEK * 604800.0 + TOW0]), 18)[0][0] for (_, sat), s in zip(glo, slots)}
    for s in range(1, 25):
        plane_mate = ((s - 1) // 8) * 8 + ((s - 1) % 8 + 4) % 8 + 1
        cos_angle = r[s] @ r[plane_mate] / (np.linalg.norm(r[s]) * np.linalg.norm(r[plane_mate]))
        assert cos_angle < math.cos(math.radians(160)), (s, plane_mate)  # slots n, n + 4: antipodal
        assert tle_nav.GLO_CHANNELS[s - 1] == tle_nav.GLO_CHANNELS[plane_mate - 1]


def _open_sky_in_tokyo(tmp_path, timing: str):
    """scenarios/open_sky_exact.toml (noise off) moved to Tokyo, where QZSS is up, with the
    given duration/rate lines."""
    path = tmp_path / "s.toml"
    path.write_text((ROOT / "scenarios" / "open_sky_exact.toml").read_text().replace(
        "duration_s = 60", timing).replace("../../shared", str(SHARED.parent)).replace(
        "50.0", "35.66").replace("10.0", "139.70"))
    return path


def _sim(*args):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.sim", *map(str, args)], capture_output=True, timeout=600)


@needs_tles
def test_a_scenario_under_the_2024_constellations_replays_to_the_true_point(tmp_path):
    from pyubx2 import UBXReader, VALCKSUM

    scenario = _open_sky_in_tokyo(tmp_path, "duration_s = 10")
    proc = _sim(scenario, "-o", tmp_path, "--no-plots", "--ephemeris-tle", GNSS, "--start", T0_UTC,
                "--systems", "GRECJ")
    assert proc.returncode == 0, proc.stderr.decode()
    nav = tmp_path / "open_exact.nav.rnx"
    assert f"--nav {nav}" in proc.stdout.decode()
    ubx, truth = tmp_path / "open_exact_A.ubx", tmp_path / "open_exact_A.truth.jsonl"
    systems = set()
    for _raw, msg in UBXReader(io.BytesIO(ubx.read_bytes()), validate=VALCKSUM, quitonerror=2):
        if msg.identity == "RXM-RAWX":
            systems |= {getattr(msg, f"gnssId_{k:02d}") for k in range(1, msg.numMeas + 1)}
    assert systems == {0, 2, 3, 5, 6}  # GPS, Galileo, BeiDou, QZSS, GLONASS
    by_tow = {round(t["tow"], 3): t for t in simulator.iter_truth(truth)}
    epochs = list(skyvis.replay(ubx, nav=[nav], mode="wls"))
    assert len(epochs) == 10 and all(e.fix for e in epochs)
    for e in epochs:
        d = np.array(e.solution["ecef_m"]) - np.array(by_tow[round(e.tow, 3)]["ecef"])
        assert np.linalg.norm(d) < 0.2  # noise off: the whole chain agrees with itself
        assert e.solution["nsat_used"] >= 40


@needs_tles
@pytest.mark.parametrize("args, expected", [
    (["--ephemeris-tle", GNSS], "need a start time"),
    (["--ephemeris-tle", GNSS, "--start", "yesterday"], "ISO 8601"),
    (["--ephemeris-tle", "/nonexistent.txt", "--start", T0_UTC], "no such file"),
    (["--systems", "GXZ"], "letters of"),
    (["--ephemeris-tle", GNSS, "--start", "2030-01-01T00:00:00Z"], "days from the requested time"),
])
def test_bad_overrides_give_one_error_line(tmp_path, args, expected):
    proc = _sim(ROOT / "scenarios" / "open_sky_exact.toml", "-o", tmp_path, "--no-plots", *args)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert expected in err, err


@needs_tles
def test_a_scenario_file_with_element_set_ephemerides_needs_a_start(tmp_path):
    from skyvis.sim import scenario as scenario_mod

    text = (ROOT / "scenarios" / "open_sky_exact.toml").read_text().replace(
        'ephemeris = "../../shared/data/ubx/f9p_sfrbx_only_3h.ubx"', f'ephemeris = {{ tle = "{GNSS}" }}')
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(scenario_mod.ScenarioError, match="needs a start time"):
        scenario_mod.load(tmp_path / "s.toml")
    for start in (f'"{T0_UTC}"', T0_UTC):  # a string, or TOML's own date-time
        (tmp_path / "s.toml").write_text(text.replace("[city]", f"start = {start}\n\n[city]", 1))
        sc = scenario_mod.load(tmp_path / "s.toml")
        assert sc.ephemeris == [] and sc.ephemeris_tle == [GNSS.resolve()] and sc.start == (WEEK, TOW0)


@needs_tles
def test_rtklib_reads_every_record_and_puts_each_satellite_where_sgp4_does(nav_file):
    """An independent reader and orbit code: RTKLIB's readrnx, eph2pos and geph2pos."""
    rt = pytest.importorskip("pyrtklib")
    nav_file, week, tow0 = nav_file
    obs, nav, sta = rt.obs_t(), rt.nav_t(), rt.sta_t()
    assert rt.readrnx(str(nav_file), 1, "", obs, nav, sta) == 1
    text = nav_file.read_text()
    records = [ln for ln in text.split("END OF HEADER")[1].splitlines() if ln[:1].isalpha()]
    assert nav.n == sum(not r.startswith("R") for r in records) and nav.ng == sum(r.startswith("R") for r in records)
    gnss_id = {rt.SYS_GPS: 0, rt.SYS_GAL: 2, rt.SYS_CMP: 3, rt.SYS_QZS: 5, rt.SYS_GLO: 6}
    sats = _sgp4_satellites()
    prn = rt.Arr1Dint(1)
    rs, dts, var = rt.Arr1Ddouble(6), rt.Arr1Ddouble(2), rt.Arr1Ddouble(1)
    worst: dict = {}
    for dt in (0.0, 450.0, 900.0):
        t_s = week * 604800.0 + tow0 + dt
        t = rt.gpst2time(int(t_s // 604800), t_s % 604800)
        nearest: dict = {}  # the set of each satellite broadcast nearest t, as a receiver uses
        for i in range(nav.n):
            e = nav.eph[i]
            g = gnss_id[rt.satsys(e.sat, prn)]
            key = (g, prn[0] - 192 if g == 5 else prn[0])
            age = abs(rt.timediff(t, e.toe))
            if key not in nearest or age < nearest[key][0]:
                nearest[key] = (age, lambda e=e: rt.eph2pos(t, e, rs, dts, var))
        for i in range(nav.ng):
            ge = nav.geph[i]
            rt.satsys(ge.sat, prn)
            age = abs(rt.timediff(t, ge.toe))
            if (6, prn[0]) not in nearest or age < nearest[(6, prn[0])][0]:
                nearest[(6, prn[0])] = (age, lambda ge=ge: rt.geph2pos(t, ge, rs, dts, var))
        for key, (_, position) in nearest.items():
            position()
            r, _ = tle_nav._sgp4_ecef(sats[key], np.array([t_s]), 18)
            worst[key[0]] = max(worst.get(key[0], 0.0), float(np.linalg.norm(np.array([rs[0], rs[1], rs[2]]) - r[0])))
    print("worst |RTKLIB − SGP4| per gnssId [m]:", {k: round(v, 2) for k, v in worst.items()})
    assert set(worst) == set(LIMITS_M) and all(worst[g] < LIMITS_M[g] for g in worst), worst


@needs_tles
def test_a_long_log_keeps_every_system_through_the_replays_moving_window(tmp_path):
    """90 minutes, one epoch every 10 s: GLONASS sets live ±30 min and BeiDou's are fitted over
    ±2 h, so both the simulator's and the replay's loaders must move their window with the
    epochs; with one window (at the start or the middle) satellites would lose their sets."""
    scenario = _open_sky_in_tokyo(tmp_path, "duration_s = 5400\nrate_hz = 0.1")
    proc = _sim(scenario, "-o", tmp_path, "--no-plots", "--ephemeris-tle", GNSS, "--start", T0_UTC,
                "--systems", "GRECJ")
    assert proc.returncode == 0, proc.stderr.decode()
    epochs = list(skyvis.replay(tmp_path / "open_exact_A.ubx", nav=[tmp_path / "open_exact.nav.rnx"], mode="wls"))
    truth = list(simulator.iter_truth(tmp_path / "open_exact_A.truth.jsonl"))
    assert len(epochs) == len(truth) == 540
    for e, t in zip(epochs, truth):
        tracked = e.sats[e.sats["tracked"] == 1]
        assert len(tracked) == sum(s["state"] == "LOS" for s in t["sats"]) >= 40
        missing = tracked[tracked["has_ephemeris"] == 0]
        assert len(missing) == 0, (e.tow, missing[["gnss_id", "sv_id"]])  # one window: GLONASS lost
        # The two loaders switch to a satellite's next set at slightly different epochs, and
        # adjacent fits differ by metres (SGP4 residuals): decimetres in the fix, not 0.2 m.
        assert e.fix and np.linalg.norm(np.array(e.solution["ecef_m"]) - np.array(t["ecef"])) < 1.0


@needs_tles
@pytest.mark.parametrize("args, expected", [
    ([GNSS, "-o", "x.rnx"], "required: --start"),
    (["/nonexistent.txt", "--start", T0_UTC, "-o", "x.rnx"], "/nonexistent.txt: No such file"),
    ([ROOT / "README.md", "--start", T0_UTC, "-o", "x.rnx"], "expected TLE line 1"),
    ([GNSS, "--start", T0_UTC, "--hours", "0", "-o", "x.rnx"], "--hours must be"),
    ([GNSS, "--start", "2030-01-01T00:00:00Z", "-o", "x.rnx"], "days from the requested time"),
    ([GNSS, "--start", T0_UTC, "--systems", "Q", "-o", "x.rnx"], "letters of"),
])
def test_the_tle_nav_tool_gives_one_error_line(tmp_path, args, expected):
    out = tmp_path / "x.rnx"
    args = [out if a == "x.rnx" else a for a in args]
    proc = subprocess.run([sys.executable, "-m", "skyvis.sim.tle_nav", *map(str, args)], capture_output=True,
                          timeout=300)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert expected in err and not out.exists(), err


@needs_tles
def test_a_nearly_circular_orbit_is_written_with_a_positive_eccentricity(tmp_path):
    """E15 (e = 0.0002) at toe 2024-07-16 04:00: the unconstrained fit lands at e = −2e-5,
    which the engine's reader (like RINEX and the ICDs) refuses. The record is written as the
    same orbit with e > 0, read, and puts E15 where SGP4 does."""
    e15 = [t for t in load_tles(GNSS) if tle_nav.system_and_prn(t.name) == ("E", 15)]
    week, tow = utc_to_gps(parse_utc("2024-07-16T03:45:00Z"), 18)
    t0 = week * 604800.0 + tow
    path = tmp_path / "e15.rnx"
    tle_nav.write_rinex_nav(path, e15, t0, t0 + 1800.0, systems="E")
    lines = path.read_text().split("END OF HEADER")[1].splitlines()
    starts = [i for i, ln in enumerate(lines) if ln[:1].isalpha()]
    assert any(lines[i].startswith("E15 2024 07 16 04 00 00") for i in starts)
    eccentricities = [float(lines[i + 2][23:42]) for i in starts]  # orbit line 2: Cuc, e, Cus, √A
    assert eccentricities and min(eccentricities) > 0.0, eccentricities
    engine = Engine(positioning=False)
    stats = engine.load_rinex_nav(path)
    assert stats["malformed"] == 0 and stats["Galileo"] == len(eccentricities)
    rx = np.array(geodetic_to_ecef(35.6595, 139.7005, 40.0))
    sat = Satrec.twoline2rv(e15[0].line1, e15[0].line2, WGS72)
    for dt in (0.0, 900.0, 1800.0):  # around the 04:00 set
        t = t0 + dt
        (p,) = engine.predict_satellites(int(t // 604800), t % 604800, rx)
        d = np.linalg.norm(np.asarray(p["pos_m"]) - _light_time_sgp4(sat, t, float(p["range_m"])))
        assert d < LIMITS_M[2], (dt, d)


def test_the_eccentricity_flip_keeps_every_position():
    """e → −e with M0 + π and ω − π is the same orbit (Kepler's equation solved by E + π)."""
    rng = np.random.default_rng(3)
    p = np.array([5440.6, -3e-4, 0.97, 1.1, 2.5, -0.4, 3e-9, -5e-9, 1e-10,
                  2e-6, -1e-6, 150.0, -300.0, 1e-7, -2e-7])
    q = tle_nav.positive_eccentricity(p)
    assert q[1] == 3e-4 and not np.array_equal(q[4:6], p[4:6])
    tk = rng.uniform(-7200.0, 7200.0, 50)
    a = tle_nav.kepler_positions(p, tk, 345600.0, 3.986004418e14, OMEGA_E)
    b = tle_nav.kepler_positions(q, tk, 345600.0, 3.986004418e14, OMEGA_E)
    assert np.max(np.abs(a - b)) < 1e-6
    assert tle_nav.positive_eccentricity(q) is q  # e ≥ 0 is left as it is
