# SPDX-License-Identifier: BSD-3-Clause
"""skyvis.sim.leo against independent references: Vallado's SGP4 verification vectors
(tcppver.out), the SOFA IAU-82 GMST test value, Vallado's TEME → PEF/ITRF worked example,
skyfield's TEME → ITRF and topocentric az/el, and hostile TLE input."""
from __future__ import annotations

import importlib.util
import math
import sys

import numpy as np
import pytest

from conftest import ROOT, SHARED

try:
    from skyvis.sim import leo
except ImportError:  # package not reinstalled yet: load the source file directly
    _spec = importlib.util.spec_from_file_location(
        "skyvis_sim_leo", ROOT / "python" / "skyvis" / "sim" / "leo.py")
    leo = importlib.util.module_from_spec(_spec)
    sys.modules[_spec.name] = leo
    _spec.loader.exec_module(leo)

TLE_DIR = SHARED / "tle"
VER_DIR = TLE_DIR / "sgp4_verification"
CELESTRAK = TLE_DIR / "celestrak_2024-07-16"
needs_ver = pytest.mark.skipif(not VER_DIR.is_dir(), reason="../shared/data/tle/sgp4_verification absent")
needs_celestrak = pytest.mark.skipif(not CELESTRAK.is_dir(), reason="../shared/data/tle/celestrak_2024-07-16 absent")

ARCSEC_RAD = math.pi / (180.0 * 3600.0)
# Vallado, Fundamentals of Astrodynamics and Applications, 4th ed. (2013), Example 3-15 /
# Table 3-6: 2004-04-06 07:51:28.386009 UTC, ΔUT1 = −0.4399619 s, xp = −0.140682″,
# yp = 0.333309″.
V_UTC_S = 7 * 3600 + 51 * 60 + 28.386009
V_DUT1_S = -0.4399619
V_XP, V_YP = -0.140682 * ARCSEC_RAD, 0.333309 * ARCSEC_RAD
V_R_TEME_KM = np.array([5094.18016210, 6127.64465950, 6380.34453270])
V_V_TEME_KM_S = np.array([-4.7461314870, 0.7858180410, 5.5319312880])
V_R_PEF_KM = np.array([-1033.47503120, 7901.30558560, 6380.34453270])
V_V_PEF_KM_S = np.array([-3.2256327470, -2.8724425110, 5.5319312880])
V_R_ITRF_KM = np.array([-1033.4793830, 7901.2952754, 6380.3565958])

SITE = (53.4506143, -2.2403801, 103.2)  # the bundled F9P log's RTKLIB mean position [deg, deg, m]


# ---------------------------------------------------------------- 1. SGP4 verification vectors

def _verification_cases():
    """[(line1, line2, [(tsince_min, r_km[3], v_km_s[3]), ...]), ...] from SGP4-VER.TLE (69
    columns, then start/stop/step) and tcppver.out ("<satnum> xx" blocks of tsince r v ...)."""
    tle_lines = [s.rstrip("\n") for s in (VER_DIR / "SGP4-VER.TLE").read_text().splitlines()]
    pairs = [(a, b[:69]) for a, b in zip(tle_lines, tle_lines[1:])
             if a.startswith("1 ") and b.startswith("2 ")]
    blocks = []
    for row in (VER_DIR / "tcppver.out").read_text().splitlines():
        f = row.split()
        if len(f) == 2 and f[1] == "xx":
            blocks.append((int(f[0]), []))
        elif f:
            vals = [float(x) for x in f[:7]]
            blocks[-1][1].append((vals[0], np.array(vals[1:4]), np.array(vals[4:7])))
    assert len(pairs) == len(blocks) == 33
    cases = []
    for (l1, l2), (satnum, rows) in zip(pairs, blocks):
        assert int(l1[2:7]) == satnum
        cases.append((l1, l2, rows))
    return cases


@needs_ver
def test_sgp4_verification_vectors():
    """Every listed (tsince, r, v) of Vallado's tcppver.out, propagated through LeoConstellation
    at the corresponding UTC Julian date. The file prints 1e-8 km and 1e-9 km/s."""
    n_rows = 0
    max_dr_km = max_dv_km_s = 0.0
    bad_checksum = []
    for line1, line2, rows in _verification_cases():
        try:
            tle = leo.parse_tle(line1, line2)
        except ValueError as exc:
            # 33333/33334/33335 are the file's deliberate error cases: edited elements whose
            # checksums were left as they were. Our checker must catch exactly those.
            assert "checksum" in str(exc)
            bad_checksum.append(int(line1[2:7]))
            continue
        con = leo.LeoConstellation([tle])
        for tsince_min, r_ref, v_ref in rows:
            whole, frac = divmod(tsince_min / 1440.0, 1.0)
            err, r, v = con.propagate_teme(tle.epoch_jd + whole, tle.epoch_fr + frac)
            assert err[0] == 0, (tle.catalog_number, tsince_min, err[0])
            max_dr_km = max(max_dr_km, float(np.max(np.abs(r[0] - r_ref))))
            max_dv_km_s = max(max_dv_km_s, float(np.max(np.abs(v[0] - v_ref))))
            n_rows += 1
    assert bad_checksum == [33333, 33334, 33335]
    assert n_rows == 588  # 667 listed states less the 79 of the three error cases
    assert max_dr_km < 1e-6, max_dr_km  # < 1 mm
    assert max_dv_km_s < 1e-8, max_dv_km_s  # < 10 µm/s (file rounding 0.5 µm/s)


# ---------------------------------------------------------------- 2. GMST and TEME → ECEF

def test_gmst82_sofa_reference_value():
    """SOFA t_sofa_c.c t_gmst82: iauGmst82(2400000.5, 53736.0) = 1.754174981860675096 rad
    (2006-01-01 00:00 UT1), tolerance 1e-12 there too; split and unsplit dates."""
    assert abs(leo.gmst82_rad(2400000.5, 53736.0) - 1.754174981860675096) < 1e-12
    assert abs(leo.gmst82_rad(2453736.5) - 1.754174981860675096) < 1e-12


def test_teme_to_ecef_vallado_example():
    """Vallado 2013 Example 3-15. PEF (no polar motion): the reference's own JD was one double
    (~4e-5 s resolution ≈ 1 cm here), so 2 cm / 0.1 mm/s. ITRF: we ignore polar motion
    (|xp|,|yp| ≈ 0.36″ ≈ 1.7 µrad here), so only ~10–20 m agreement is expected (16.5 m)."""
    jd, fr = 2453101.5, (V_UTC_S + V_DUT1_S) / 86400.0
    r, v = leo.teme_to_ecef(V_R_TEME_KM, V_V_TEME_KM_S, jd, fr)
    assert np.linalg.norm(r - V_R_PEF_KM) * 1e3 < 0.02
    # 1.3e-8 km/s: the reference includes LOD (1.5563 ms) in ω⊕, teme2ecef here does not.
    assert np.max(np.abs(v - V_V_PEF_KM_S)) < 1e-7
    d_itrf_m = np.linalg.norm(r - V_R_ITRF_KM) * 1e3
    assert 5.0 < d_itrf_m < 25.0, d_itrf_m
    # Ignoring ΔUT1 as well would cost ~260 m here: the reason LeoConstellation takes dut1_s.
    r_utc, _ = leo.teme_to_ecef(V_R_TEME_KM, V_V_TEME_KM_S, jd, V_UTC_S / 86400.0)
    assert np.linalg.norm(r_utc - V_R_ITRF_KM) * 1e3 > 200.0


def test_teme_to_ecef_matches_skyfield():
    """skyfield's own TEME → ITRF (sgp4lib.TEME_to_ITRF, theta_GMST1982, AIAA 2006-6753) over
    random states and dates 1990–2040; with polar motion it reproduces Vallado's ITRF too."""
    sgp4lib = pytest.importorskip("skyfield.sgp4lib")
    rng = np.random.default_rng(7)
    for _ in range(50):
        r = rng.normal(size=3) * 7000.0
        v = rng.normal(size=3) * 7.0
        jd = 2447892.5 + float(rng.integers(0, 18262))
        fr = float(rng.random())
        r_ref, v_ref = sgp4lib.TEME_to_ITRF(jd, r, v * 86400.0, 0.0, 0.0, fr)  # km, km/day
        r_got, v_got = leo.teme_to_ecef(r, v, jd, fr)
        assert np.max(np.abs(r_got - r_ref)) < 1e-9  # km: 1 µm
        # skyfield uses dθ/dt including precession (7.2921158553e-5 rad/s) where Vallado's
        # teme2ecef uses 7.29211514670698e-5: 7e-12 rad/s × ~1e4 km ≈ 0.1 mm/s.
        assert np.max(np.abs(v_got - v_ref / 86400.0)) < 2e-7
    jd, fr = 2453101.5, (V_UTC_S + V_DUT1_S) / 86400.0
    r_pm, _ = sgp4lib.TEME_to_ITRF(jd, V_R_TEME_KM, V_V_TEME_KM_S * 86400.0, V_XP, V_YP, fr)
    assert np.linalg.norm(r_pm - V_R_ITRF_KM) * 1e3 < 0.02  # the reference data hold together


def test_gps_to_utc_julian_date():
    """2004-04-06 07:51:28.386009 UTC, when GPS − UTC was 13 s (TAI − UTC = 32 s)."""
    week, tow = 1265, 2 * 86400.0 + V_UTC_S + 13.0  # 2004-04-04 was the start of week 1265
    jd, fr = leo.gps_to_utc_jd(week, tow, leap_s=13)
    assert jd == 2453101.5
    assert abs(fr * 86400.0 - V_UTC_S) < 1e-6


# ---------------------------------------------------------------- 3. az/el against skyfield

@needs_celestrak
@pytest.mark.parametrize("tow_s", [216000.0, 230417.5, 259199.0])
def test_az_el_matches_skyfield(tow_s):
    """Iridium NEXT + OneWeb + 300 Starlink over the bundled log's site, GPS week 2323 (2024-07-16,
    near the TLE epochs). skyfield: EarthSatellite(...) − wgs84.latlon(...), altaz(), with its
    own leap seconds (time given as TT = GPS + 51.184 s) and its own ΔUT1 passed to us."""
    api = pytest.importorskip("skyfield.api")
    ts = api.load.timescale()  # built-in leap second / ΔT tables, no download
    week = 2323
    t = ts.tt_jd(leo.GPS_EPOCH_JD + 7.0 * week, (tow_s + 51.184) / 86400.0)
    tles = (leo.load_tles([CELESTRAK / "iridium-next.txt", CELESTRAK / "oneweb.txt"])
            + leo.load_tles(CELESTRAK / "starlink.txt")[::20])
    con = leo.LeoConstellation(tles, leap_s=18, dut1_s=float(t.dut1))
    ids, az, el = con.az_el(week, tow_s, *SITE)
    ids_e, r_ecef = con.positions_ecef(week, tow_s)
    assert len(ids) == len(tles) and np.array_equal(ids, ids_e)

    site = api.wgs84.latlon(SITE[0], SITE[1], elevation_m=SITE[2])
    from skyfield.framelib import itrs
    n_up = 0
    for tle, a, e, r in zip(tles, az, el, r_ecef):
        sat = api.EarthSatellite(tle.line1, tle.line2, tle.name, ts)
        r_ref = sat.at(t).frame_xyz(itrs).m
        assert np.linalg.norm(r - r_ref) < 1e-3, tle.name  # m (measured < 1 µm)
        alt_ref, az_ref, _ = (sat - site).at(t).altaz()
        # angular separation of the two line-of-sight directions [deg]
        u = _unit(a, e)
        u_ref = _unit(az_ref.degrees, alt_ref.degrees)
        sep = math.degrees(math.atan2(np.linalg.norm(np.cross(u, u_ref)), float(u @ u_ref)))
        # Required < 0.05°; the two chains agree to ~1e-11° (same IAU-82 TEME definition).
        assert sep < 1e-6, (tle.name, a, e, az_ref.degrees, alt_ref.degrees)
        if e > 0.0:
            n_up += 1
            assert abs(e - alt_ref.degrees) < 1e-6
    assert n_up >= 5

    v_ids, v_az, v_el = con.visible(week, tow_s, *SITE, min_el_deg=10.0)
    assert np.array_equal(v_ids, ids[el >= 10.0]) and np.all(v_el >= 10.0)
    assert np.array_equal(v_az, az[el >= 10.0])


def _unit(az_deg, el_deg):
    a, e = math.radians(az_deg), math.radians(el_deg)
    return np.array([math.cos(e) * math.sin(a), math.cos(e) * math.cos(a), math.sin(e)])


# ---------------------------------------------------------------- 4. TLE files, hostile input

# STARLINK-1007 as published by CelesTrak (celestrak_2024-07-16/starlink.txt), kept inline so
# the hostile-input tests run without ../shared/data.
SL_L1 = "1 44713U 19074A   24198.58334491  .01390166  00000+0  19503-1 0  9995"
SL_L2 = "2 44713  53.0541   2.0722 0001210  69.0296 177.1483 15.53199148258369"


def test_sample_checksums_valid():
    assert leo.tle_checksum(SL_L1) == 5 and leo.tle_checksum(SL_L2) == 9


def _write(tmp_path, text, name="x.tle"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_two_line_and_three_line_files(tmp_path):
    two = leo.load_tles(_write(tmp_path, f"{SL_L1}\n{SL_L2}\n"))
    three = leo.load_tles(_write(tmp_path, f"0 STARLINK-1007\r\n{SL_L1}\r\n{SL_L2}\r\n\r\n", "y.tle"))
    assert [(t.name, t.catalog_number) for t in two] == [("", 44713)]
    assert [(t.name, t.catalog_number) for t in three] == [("STARLINK-1007", 44713)]
    assert leo.load_tles(_write(tmp_path, "", "empty.tle")) == []


@needs_celestrak
def test_celestrak_files_load_and_dedupe():
    """The 3-line CelesTrak files load whole; gnss.txt contains gps-operational.txt, so the
    union keeps one element set per satellite."""
    assert len(leo.load_tles(CELESTRAK / "starlink.txt")) == 6227
    gnss = leo.load_tles(CELESTRAK / "gnss.txt")
    both = leo.load_tles([CELESTRAK / "gnss.txt", CELESTRAK / "gps-operational.txt"])
    assert len(gnss) == 163 and len(both) == 163
    assert all(t.name for t in gnss)


@needs_celestrak
def test_receiver_gnss_is_celestraks_constellation_groups_plus_qzss():
    """The name filter picks from gnss.txt exactly CelesTrak's own GPS, GLONASS, Galileo and
    BeiDou groups plus the four QZSS satellites, and none of its SBAS or NavIC satellites."""
    picked = {t.catalog_number for t in leo.receiver_gnss(leo.load_tles(CELESTRAK / "gnss.txt"))}
    groups = {t.catalog_number for t in leo.load_tles(
        [CELESTRAK / f for f in ("gps-operational.txt", "glonass.txt", "galileo.txt", "beidou.txt")])}
    qzss = {t.catalog_number for t in leo.load_tles(CELESTRAK / "gnss.txt") if "QZS" in t.name}
    assert len(qzss) == 4 and picked == groups | qzss


def _with_checksum(line):
    return line[:68] + str(leo.tle_checksum(line))


def _bad_checksum(line):
    return line[:68] + str((int(line[68]) + 1) % 10)


@pytest.mark.parametrize("text, fragment", [
    (f"{_bad_checksum(SL_L1)}\n{SL_L2}\n", "line 1 checksum is 6, computed 5"),
    (f"STARLINK-1007\n{SL_L1}\n{_bad_checksum(SL_L2)}\n", "line 2 checksum is 0, computed 9"),
    (f"{SL_L1[:60]}\n{SL_L2}\n", "line 1 has 60 characters, expected 69"),
    (f"{SL_L1}\n{SL_L2}0\n", "line 2 has 70 characters, expected 69"),
    (f"{SL_L1}\n", "line 1 is not followed by line 2"),
    (f"{SL_L2}\n{SL_L1}\n", "expected TLE line 1"),
    ("STARLINK-1007\n", "is not followed by TLE line 1"),
    (f"STARLINK-1007\nSECOND NAME\n{SL_L1}\n{SL_L2}\n", "expected TLE line 1"),
    ("\x00\xff garbage \x01\n" * 3, "expected TLE line 1"),
    (f"{SL_L1}\n{SL_L2[:2]}44714{SL_L2[7:68]}{leo.tle_checksum(SL_L2[:2] + '44714' + SL_L2[7:])}\n",
     "catalogue numbers differ"),
    (f"{SL_L1[:68]}x\n{SL_L2}\n", "checksum column 69 is not a digit"),
    # letters in the epoch with a matching checksum: sgp4's own reader would read day 0
    (f"{_with_checksum(SL_L1[:20] + 'ABCDEFGH' + SL_L1[28:])}\n{SL_L2}\n",
     "line 1 epoch (columns 19-32) is malformed"),
    (f"{SL_L1}\n{_with_checksum(SL_L2[:26] + '0.00012' + SL_L2[33:])}\n",
     "line 2 eccentricity (columns 27-33) is malformed"),
])
def test_malformed_tle_raises_one_line_value_error(tmp_path, text, fragment):
    p = _write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        leo.load_tles(p)
    msg = str(info.value)
    assert fragment in msg
    assert "\n" not in msg and msg.startswith(f"{p}:")


def test_a_leo_direction_is_judged_against_the_sector_that_holds_it():
    # The simulator's rule for LEO truth (leo.py; the engine's mask_at interpolates instead):
    # element i of a skymask is azimuth i + 1°, and a direction at (k − 1, k]° reads element
    # k − 1: 90.0° exactly reads element 89 (the 90° ray), 90.5° element 90 (the 91° ray), 0°
    # and 360° element 359. Found unpinned by a mutation audit (floor(az) passed).
    from skyvis.sim.leo import los_above_skymask

    mask = np.full(360, 10.0)
    mask[90] = 60.0  # the 91° ray
    mask[359] = 70.0  # the 360° ray (north)
    got = los_above_skymask(mask, [90.0, 90.5, 91.0, 91.2, 0.0, 360.0, 359.5, 0.5], [30.0] * 8)
    assert got.tolist() == [True, False, False, True, False, False, False, True]
