# SPDX-License-Identifier: BSD-3-Clause
"""RINEX 3 observation reader: against RTKLIB's readrnx, against the engine's own decode of the
same UBX log (through RTKLIB convbin), hand-written files for every mapping rule, hostile files."""
from __future__ import annotations

import datetime as dt
import gzip
import math
import shutil
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import skyvis
from skyvis.engine import MEASUREMENT_DTYPE
from skyvis.errors import ParseError, SkyvisError, SourceError
from skyvis.rinex_obs import gps_week_tow, read_header, read_obs

from conftest import BUNDLED_LOG, ROOT, SHARED

HK_OBS = SHARED / "rinex" / "hk_tst_2019_urban_drive" / "COM3_190428_124409.obs"
needs_hk = pytest.mark.skipif(not HK_OBS.is_file(), reason="../shared/data/rinex absent")

# u-blox gnssId per RINEX system letter (u-blox F9 interface description, GNSS identifiers).
UBX_GNSS = {"G": 0, "S": 1, "E": 2, "C": 3, "J": 5, "R": 6}


# -- writing small RINEX 3 files by hand (RINEX 3.05 Tables A2/A3) ---------------------------

def hline(body: str, label: str) -> str:
    return f"{body:<60}{label:<20}"


def obs_types_lines(sys_: str, types: list[str]) -> list[str]:
    out = []
    for i in range(0, len(types), 13):
        chunk = "".join(f" {t}" for t in types[i : i + 13])
        head = f"{sys_}  {len(types):3d}" if i == 0 else "      "
        out.append(hline(head + chunk, "SYS / # / OBS TYPES"))
    return out


def header(obs_types: dict[str, list[str]], version: float = 3.04, system: str = "M",
           time_sys: str = "GPS", extra: tuple[str, ...] = ()) -> list[str]:
    lines = [hline(f"{version:9.2f}{'':11}OBSERVATION DATA    {system}", "RINEX VERSION / TYPE"),
             hline("test", "PGM / RUN BY / DATE"),
             hline(" 3803655.0318  -148802.7065  5100626.2978", "APPROX POSITION XYZ")]
    for s, t in obs_types.items():
        lines += obs_types_lines(s, t)
    lines.append(hline(f"     1.000", "INTERVAL"))
    lines.append(hline(f"  2026     4    13    14    28    7.9990000     {time_sys}",
                       "TIME OF FIRST OBS"))
    lines += list(extra)
    lines.append(hline("", "END OF HEADER"))
    return lines


def epoch_line(sec: float, n: int, flag: int = 0, clock_s: float | None = None) -> str:
    clock = "" if clock_s is None else f"{clock_s:15.12f}"
    return f"> 2026 04 13 14 28{sec:11.7f}  {flag:1d}{n:3d}      {clock}"


def sat_line(sat: str, fields: list) -> str:
    """fields: value, or (value, lli), or None (blank)."""
    out = sat
    for f in fields:
        if f is None:
            out += " " * 16
            continue
        v, lli = f if isinstance(f, tuple) else (f, 0)
        out += f"{v:14.3f}{lli if lli else ' '} "
    return out


def assert_same_table(a: np.ndarray, b: np.ndarray) -> None:
    """Field by field (NaN equal to NaN; the dtype's padding bytes are not compared)."""
    assert len(a) == len(b)
    for name in MEASUREMENT_DTYPE.names:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def first_epoch(path: Path):
    with read_obs(path) as reader:
        return next(reader)


def write(tmp_path: Path, lines: list[str], name: str = "t.obs") -> Path:
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


# -- independent references --------------------------------------------------------------

@needs_hk
def test_epoch_count_matches_epoch_lines():
    text = HK_OBS.read_text()
    epoch_lines = [ln for ln in text.splitlines() if ln.startswith(">")]
    reader = read_obs(HK_OBS)
    epochs = list(reader)
    assert len(epochs) == len(epoch_lines) == 1760
    assert reader.stats["malformed_lines"] == reader.stats["truncated_epochs"] == 0
    assert all(e.meas.dtype == MEASUREMENT_DTYPE for e in epochs)


def _rtklib_observations(path: Path):
    """RTKLIB readrnx → {(week, round(tow, 3)): {(sys letter, prn, obs code): values}}."""
    rt = pytest.importorskip("pyrtklib")
    letters = {rt.SYS_GPS: "G", rt.SYS_GLO: "R", rt.SYS_GAL: "E", rt.SYS_QZS: "J",
               rt.SYS_CMP: "C", rt.SYS_SBS: "S"}
    obs, nav, sta = rt.obs_t(), rt.nav_t(), rt.sta_t()
    assert rt.readrnx(str(path), 1, "", obs, nav, sta) > 0
    prn, week = rt.Arr1Dint(1), rt.Arr1Dint(1)
    out: dict = {}
    data = obs.data
    for i in range(obs.n):
        d = data[i]
        sys_ = letters[rt.satsys(d.sat, prn)]
        tow = rt.time2gpst(d.time, week)
        epoch = out.setdefault((week[0], round(tow, 3)), {"tow": tow})
        for f in range(rt.NFREQ + rt.NEXOBS):
            if d.code[f] == 0 or (d.P[f] == 0.0 and d.L[f] == 0.0):
                continue
            epoch[(sys_, prn[0], rt.code2obs(d.code[f]))] = (
                d.P[f], d.L[f], d.D[f], d.SNR[f] * rt.SNR_UNIT, d.LLI[f])
    return out


@needs_hk
def test_every_observation_matches_rtklib_readrnx():
    ref = _rtklib_observations(HK_OBS)
    # The file's only signals: GPS L1C/A (C1C) and BeiDou B1I (C2I, RINEX 3.03), whose u-blox
    # sigId is 0 (D1) or 1 (D2, GEO PRNs 1-5 and 59-63).
    def expected_sig(sys_: str, prn: int, code: str) -> int:
        assert (sys_, code) in (("G", "1C"), ("C", "2I"))
        return 1 if sys_ == "C" and (prn <= 5 or prn >= 59) else 0

    letter = {v: k for k, v in UBX_GNSS.items()}
    epochs = list(read_obs(HK_OBS))
    assert len(epochs) == len(ref)
    n_rows = 0
    for e in epochs:
        r = ref[(e.week, round(e.tow, 3))]
        assert e.tow == pytest.approx(r.pop("tow"), abs=1e-6)
        assert e.flag == 0 and e.clock_offset_s is None
        assert len(e.meas) == len(r)
        for m in e.meas:
            sys_ = letter[int(m["gnss_id"])]
            key = next(k for k in r if k[0] == sys_ and k[1] == m["sv_id"])
            P, L, D, snr, lli = r[key]
            assert m["sig_id"] == expected_sig(sys_, key[1], key[2])
            assert m["pr_valid"] == (P > 0)
            if P > 0:
                assert m["pseudorange_m"] == P
            assert m["cp_valid"] == (L != 0.0)
            if L != 0.0:
                assert m["carrier_phase_cyc"] == L
                assert m["half_cyc"] == (0 if lli & 2 else 1)
                if lli & 1:
                    assert m["locktime_s"] == 0
            else:
                assert math.isnan(m["carrier_phase_cyc"]) and m["half_cyc"] == 0
            assert m["doppler_hz"] == pytest.approx(D, abs=1e-3)
            assert m["cn0_dbhz"] == pytest.approx(snr, abs=1e-3)
            assert m["freq_id"] == 0 and m["tracked"] == 1 and m["label"] == -1
            n_rows += 1
    assert n_rows > 20000


@pytest.mark.skipif(shutil.which("convbin") is None, reason="RTKLIB convbin not installed")
def test_engine_and_rinex_of_the_same_ubx_log_agree(tmp_path):
    """convbin turns the bundled UBX log into RINEX; reading that must give the table the
    engine decodes from the UBX itself (to RINEX's 1 mm / 1 mHz resolution)."""
    obs = tmp_path / "x.obs"
    subprocess.run(["convbin", "-r", "ubx", "-v", "3.04", "-od", "-os", "-oi", "-ot", "-ol",
                    "-o", str(obs), "-n", str(tmp_path / "x.nav"), str(BUNDLED_LOG)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ubx = {(e.week, round(e.tow, 3)): e for e in skyvis.replay(BUNDLED_LOG)}
    rinex = list(read_obs(obs))
    assert len(rinex) == len(ubx) > 50
    signals, n_phase = set(), 0
    for e in rinex:
        u = ubx[(e.week, round(e.tow, 3))]
        assert e.tow == pytest.approx(u.tow, abs=1e-6)
        ukey = {(int(m["gnss_id"]), int(m["sv_id"]), int(m["sig_id"])): m for m in u.meas}
        rkey = {(int(m["gnss_id"]), int(m["sv_id"]), int(m["sig_id"])): m for m in e.meas}
        assert set(rkey) == set(ukey)
        for k, b in rkey.items():
            a = ukey[k]
            signals.add(k[0:1] + k[2:])
            assert b["pr_valid"] == a["pr_valid"]
            assert b["pseudorange_m"] == pytest.approx(a["pseudorange_m"], abs=5.1e-4)
            assert b["doppler_hz"] == pytest.approx(a["doppler_hz"], abs=1e-3)
            assert b["cn0_dbhz"] == a["cn0_dbhz"]
            assert b["freq_id"] == a["freq_id"]
            if b["cp_valid"]:  # convbin drops phases with a large cpStdev, never adds one
                n_phase += 1
                assert a["cp_valid"] == 1
                assert b["carrier_phase_cyc"] == pytest.approx(a["carrier_phase_cyc"], abs=5.1e-4)
                assert b["half_cyc"] == a["half_cyc"]
    # GPS L1C/A + L2CL, Galileo E1C + E5bQ, BeiDou B1I D1, GLONASS L1OF + L2OF
    assert signals == {(0, 0), (0, 3), (2, 0), (2, 6), (3, 0), (6, 0), (6, 2)}
    assert n_phase > 1000


@pytest.mark.skipif(shutil.which("convbin") is None or shutil.which("rnx2rtkp") is None,
                    reason="RTKLIB convbin / rnx2rtkp not installed")
def test_a_converted_log_positions_with_its_own_navigation_file(tmp_path):
    """Found in review: convbin's navigation file of a 75 s log holds only the sets the log
    heard (GPS toe 16:00, 1.5 h after the epochs). The sets nearest each epoch within half a
    broadcast interval were none, and every epoch had "no ephemeris", where RTKLIB's rnx2rtkp
    positions all 75. Such a satellite now takes the nearest set its age limit allows."""
    sys.path.insert(0, str(ROOT / "tools"))
    import rtklib_spp

    obs, nav = tmp_path / "x.obs", tmp_path / "x.nav"
    subprocess.run(["convbin", "-r", "ubx", "-v", "3.03", "-od", "-os", "-o", str(obs), "-n", str(nav), str(BUNDLED_LOG)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rtklib_spp.rnx2rtkp_spp(obs, [nav], tmp_path / "x.pos", systems="GREC")
    ref = rtklib_spp.read_pos(tmp_path / "x.pos")
    ours = [e for e in skyvis.replay(obs, nav=[nav], systems="GREC") if e.fix]
    assert len(ref) == len(ours) == 75
    sol = np.array([[e.week, e.tow, e.solution["lat_deg"], e.solution["lon_deg"], e.solution["height_m"], 1, 0]
                    for e in ours])
    err = rtklib_spp.horizontal_errors(sol, ref)
    assert np.all(np.isfinite(err)) and np.mean(err) < 5.0  # WLS against RTKLIB SPP: measured 1.0 m (max 1.3)


@pytest.mark.skipif(shutil.which("convbin") is None, reason="RTKLIB convbin not installed")
def test_systems_measured_but_without_ephemeris_are_said(tmp_path):
    """Found in review: a selected system the navigation files lack was dropped without a word.
    The converted log's own nav file: a warning for each system with measurements and no record
    there (read from the file here), none for the others."""
    obs, nav = tmp_path / "x.obs", tmp_path / "x.nav"
    subprocess.run(["convbin", "-r", "ubx", "-v", "3.04", "-od", "-os", "-o", str(obs), "-n", str(nav), str(BUNDLED_LOG)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    lines = nav.read_text().splitlines()
    body = lines[next(i for i, ln in enumerate(lines) if "END OF HEADER" in ln) + 1:]
    in_nav = {ln[0] for ln in body if ln[:1] in "GRECJ" and ln[1:3].isdigit()}
    err = run_stream(obs, "--nav", nav, "-q").stderr.decode()
    for letter, name in (("G", "GPS"), ("R", "GLONASS"), ("E", "Galileo"), ("C", "BeiDou")):  # all measured
        said = f"warning: {name} measurements but no {name} ephemeris in the --nav files: {name} is not used" in err
        assert said == (letter not in in_nav), (name, err)
    # Not selected: not said.
    assert "Galileo measurements" not in run_stream(obs, "--nav", nav, "-q", "--systems", "GRC").stderr.decode()


@needs_hk
def test_a_gzip_navigation_file_reads_like_plain(tmp_path):
    """Found in review: gzip observation files were read, gzip navigation files refused as
    "not a RINEX 3 navigation file". Now the same fixes; one cut short keeps its complete
    records and says so."""
    import gzip

    nav_n, nav_b = HK_OBS.with_name("hksc1180.19n"), HK_OBS.with_name("hksc1180.19b")
    lines = HK_OBS.read_text().splitlines(keepends=True)
    starts = [i for i, ln in enumerate(lines) if ln.startswith(">")]
    obs = tmp_path / "short.obs"
    obs.write_text("".join(lines[: starts[0]] + lines[starts[0]: starts[40]]))
    gz = tmp_path / "n.19n.gz"
    gz.write_bytes(gzip.compress(nav_n.read_bytes()))
    plain = run_stream(obs, "--nav", nav_n, nav_b, "-q")
    zipped = run_stream(obs, "--nav", gz, nav_b, "-q")
    assert zipped.returncode == 0 and zipped.stdout == plain.stdout and zipped.stdout
    cut = tmp_path / "cut.19n.gz"
    cut.write_bytes(gz.read_bytes()[: len(gz.read_bytes()) * 2 // 3])
    err = run_stream(obs, "--nav", cut, nav_b, "-q").stderr.decode()
    assert f"warning: {cut}: damaged input skipped (" in err and "gzip cut short 1" in err, err


@needs_hk
def test_a_damaged_or_padded_gzip_navigation_file(tmp_path):
    """Found in review: one flipped byte at 3/4 of a gzip navigation file lost the whole file
    (decompressed in one call); zero padding after the last member read as damage."""
    import gzip

    from skyvis.engine import Engine

    nav_n = HK_OBS.with_name("hksc1180.19n")
    good = gzip.compress(nav_n.read_bytes())
    padded = tmp_path / "pad.19n.gz"
    padded.write_bytes(good + bytes(512))
    e = Engine()
    assert e.load_rinex_nav(padded) == Engine().load_rinex_nav(nav_n)
    assert os.fspath(padded) not in e.input_damage
    damaged = bytearray(good)
    damaged[len(good) * 3 // 4] ^= 0xFF
    bad = tmp_path / "bad.19n.gz"
    bad.write_bytes(bytes(damaged))
    e = Engine()
    counts = e.load_rinex_nav(bad)
    assert counts["GPS"] > 0  # the records before the damage
    assert e.input_damage[os.fspath(bad)]["gzip_cut_short"] == 1


def test_a_blank_line_inside_an_epoch_is_malformed(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 2), sat_line("G01", [2.1e7]), ""]
    reader = read_obs(write(tmp_path, lines))
    list(reader)
    assert reader.stats["malformed_lines"] == 1 and reader.stats["unknown_systems"] == 0


def test_repeated_and_earlier_epochs_are_skipped_and_counted(tmp_path):
    """Found in review: a duplicated epoch and epochs going back in time were replayed as they
    came (output time going backwards)."""
    lines = header({"G": ["C1C"]})
    for sec in (7.999, 8.999, 8.999, 9.999, 5.999, 10.999):
        lines += [epoch_line(sec, 1), sat_line("G01", [2.1e7 + sec])]
    reader = read_obs(write(tmp_path, lines))
    tows = [e.tow for e in reader]
    assert tows == sorted(tows) and len(tows) == 4
    assert reader.stats["out_of_order_epochs"] == 2


def test_observation_codes_no_signal_reads_are_said(tmp_path):
    lines = header({"G": ["C1C", "C1W", "C2W"]})
    lines += [epoch_line(7.999, 1), sat_line("G01", [2.1e7, 2.1e7, 2.1e7])]
    err = run_stream(write(tmp_path, lines), "-q").stderr.decode()
    assert "observation codes no skyvis signal reads, not used: G1W G2W" in err
    only_header = write(tmp_path, header({"G": ["C1C"]}), "h.obs")
    proc = run_stream(only_header, "-q")
    assert proc.returncode == 0 and "holds no observation epoch" in proc.stderr.decode()


def test_gps_week_tow_against_datetime():
    gps0 = dt.datetime(1980, 1, 6)
    for args in [(1980, 1, 6, 0, 0, 0.0), (2019, 4, 28, 12, 44, 33.997),
                 (2026, 4, 13, 14, 28, 7.999), (1999, 8, 21, 23, 59, 59.5),
                 (2024, 2, 29, 0, 0, 0.0000001)]:
        *ymdhm, sec = args
        delta = dt.datetime(*ymdhm) - gps0
        week, tow = gps_week_tow(*args)
        assert week == delta.days // 7
        assert tow == pytest.approx((delta.days % 7) * 86400 + delta.seconds + sec, abs=1e-9)


# -- mapping rules on hand-written files --------------------------------------------------

def test_signal_and_satellite_mapping(tmp_path):
    k_line = hline("  2 R01  1 R02 -4", "GLONASS SLOT / FRQ #")
    lines = header({"G": ["C1C", "L1C", "C2L", "C5Q"], "E": ["C1C", "C5Q", "C7Q", "C1B"],
                    "C": ["C2I", "C7I", "C5P", "C1P"], "J": ["C1C", "C2L", "C1Z"],
                    "S": ["C1C"], "R": ["C1C", "C2C"]}, extra=(k_line,))
    lines += [epoch_line(7.999, 9),
              sat_line("G05", [2.1e7, 1.1e8, 2.1e7 + 3, 2.1e7 + 5]),
              sat_line("E11", [2.3e7, 2.3e7 + 1, 2.3e7 + 2, 2.3e7 + 3]),
              sat_line("C01", [3.6e7, 3.6e7 + 1, None, None]),       # GEO: D2
              sat_line("C08", [3.7e7, 3.7e7 + 1, 3.7e7 + 2, 3.7e7 + 3]),  # IGSO: D1
              sat_line("C60", [3.6e7, None, None, None]),             # BDS-3 GEO
              sat_line("J01", [3.8e7, 3.8e7 + 1, 3.8e7 + 2]),
              sat_line("S20", [3.9e7]),
              sat_line("R02", [2.0e7, 2.0e7 + 1]),
              sat_line("R09", [2.2e7, None])]                        # slot not in the header
    e = first_epoch(write(tmp_path, lines))
    got = {(int(m["gnss_id"]), int(m["sv_id"]), int(m["sig_id"]), int(m["freq_id"]))
           for m in e.meas}
    assert got == {
        (0, 5, 0, 0), (0, 5, 3, 0), (0, 5, 7, 0),                   # L1C/A, L2CL, L5Q
        (2, 11, 0, 0), (2, 11, 4, 0), (2, 11, 6, 0), (2, 11, 1, 0),  # E1C, E5aQ, E5bQ, E1B
        (3, 1, 1, 0), (3, 1, 3, 0),                                 # B1I D2, B2I D2
        (3, 8, 0, 0), (3, 8, 2, 0), (3, 8, 7, 0), (3, 8, 5, 0),     # B1I/B2I D1, B2a, B1C
        (3, 60, 1, 0),
        (5, 1, 0, 0), (5, 1, 5, 0), (5, 1, 1, 0),                   # QZSS L1C/A, L2CL, L1S
        (1, 120, 0, 0),                                             # SBAS PRN 120
        (6, 2, 0, 3), (6, 2, 2, 3),                                 # k = -4 → freqId 3
        (6, 9, 0, 0),                                               # unknown k → 0
    }


def test_beidou_band_1_depends_on_version(tmp_path):
    old = header({"C": ["C1X", "C7I"]}, version=3.02)
    old += [epoch_line(7.999, 1), sat_line("C11", [2.2e7, 2.2e7 + 1])]
    e = first_epoch(write(tmp_path, old, "a.obs"))
    assert sorted(e.meas["sig_id"].tolist()) == [0, 2]             # B1I, B2I
    new = header({"C": ["C1X", "C2I"]}, version=3.04)
    new += [epoch_line(7.999, 1), sat_line("C11", [2.2e7, 2.2e7 + 1])]
    e = first_epoch(write(tmp_path, new, "b.obs"))
    assert sorted(e.meas["sig_id"].tolist()) == [0, 5]             # B1I, B1C


def test_more_than_13_obs_types_use_continuation_lines(tmp_path):
    types = [f"{k}{b}{a}" for b, a in (("1", "C"), ("2", "L"), ("5", "Q"), ("2", "S"))
             for k in "CLDS"]
    lines = header({"G": types})
    fields = [None] * 16
    fields[types.index("C5Q")] = 2.2e7 + 5.5       # 11th type: first line
    fields[types.index("C2S")] = 2.2e7 + 7.25      # 13th type
    fields[types.index("L2S")] = (1.2e8 + 0.5, 2)  # 14th type: on the continuation line
    fields[types.index("S2S")] = 41.0
    lines += [epoch_line(7.999, 1), sat_line("G07", fields)]
    p = write(tmp_path, lines)
    assert read_header(p).obs_types["G"] == tuple(types)
    m = {int(r["sig_id"]): r for r in first_epoch(p).meas}
    assert set(m) == {7, 4}
    assert m[7]["pseudorange_m"] == 2.2e7 + 5.5 and not m[7]["cp_valid"]
    assert m[4]["pseudorange_m"] == 2.2e7 + 7.25
    assert m[4]["carrier_phase_cyc"] == 1.2e8 + 0.5 and m[4]["half_cyc"] == 0
    assert m[4]["cn0_dbhz"] == 41.0 and math.isnan(m[4]["doppler_hz"])


def test_header_fields(tmp_path):
    lines = header({"G": ["C1C"], "R": ["C1C"]}, extra=(
        hline("  9 R01  1 R02 -4 R03  5 R04  6 R05  1 R06 -4 R07  5 R08  6",
              "GLONASS SLOT / FRQ #"),
        hline("    R09 -7", "GLONASS SLOT / FRQ #")))
    h = read_header(write(tmp_path, lines))
    assert h.version == 3.04 and h.satellite_system == "M" and h.time_system == "GPS"
    assert h.approx_xyz_m == (3803655.0318, -148802.7065, 5100626.2978)
    assert h.interval_s == 1.0
    assert h.first_obs == (2026, 4, 13, 14, 28, 7.999)
    assert h.glonass_k == {1: 1, 2: -4, 3: 5, 4: 6, 5: 1, 6: -4, 7: 5, 8: 6, 9: -7}


def test_missing_values_and_row_rule(tmp_path):
    lines = header({"G": ["C1C", "L1C", "D1C", "S1C"]})
    lines += [epoch_line(7.999, 4, clock_s=-0.000123456789),
              sat_line("G01", [2.1e7, None, 100.5, 45.0]),  # code only
              sat_line("G02", [None, 1.1e8, None, None]),   # phase only
              sat_line("G03", [None, None, 12.0, 30.0]),    # no code, no phase: no row
              sat_line("G04", [0.0, 0.0, 0.0, 0.0])]        # zeros mean missing
    e = first_epoch(write(tmp_path, lines))
    assert e.clock_offset_s == pytest.approx(-0.000123456789, abs=1e-15)
    assert e.meas["sv_id"].tolist() == [1, 2]
    a, b = e.meas
    assert a["pr_valid"] == 1 and a["cp_valid"] == 0 and math.isnan(a["carrier_phase_cyc"])
    assert a["doppler_hz"] == 100.5 and a["cn0_dbhz"] == 45.0
    assert b["pr_valid"] == 0 and math.isnan(b["pseudorange_m"]) and b["cp_valid"] == 1
    assert math.isnan(b["doppler_hz"]) and math.isnan(b["cn0_dbhz"])
    for f in ("pr_std_m", "cp_std_cyc", "do_std_hz", "azimuth_deg", "elevation_deg",
              "residual_m", "weight"):
        assert np.isnan(e.meas[f]).all()
    assert (e.meas["label"] == -1).all() and (e.meas["used"] == 0).all()
    assert (e.meas["tracked"] == 1).all()


def test_lock_time_rebuilt_from_lli_and_gaps(tmp_path):
    lines = header({"G": ["C1C", "L1C"]})
    lli = [0, 0, 1, 0, None, 0, 2]  # None: phase missing at that epoch
    for i, f in enumerate(lli):
        phase = None if f is None else (1.1e8 + i, f)
        lines += [epoch_line(7.999 + i, 1), sat_line("G01", [2.1e7, phase])]
    ms = [e.meas[0] for e in read_obs(write(tmp_path, lines))]
    assert [float(m["locktime_s"]) for m in ms] == pytest.approx([0, 1, 0, 1, 0, 0, 1])
    assert [int(m["half_cyc"]) for m in ms] == [1, 1, 1, 1, 0, 1, 0]


def test_obs_scale_factor(tmp_path):
    lines = header({"G": ["C1C", "L1C"]}, extra=(hline("G   10   1 C1C", "OBS SCALE FACTOR"),))
    lines += [epoch_line(7.999, 1), sat_line("G01", [212345678.9, 1.1e8])]
    m = first_epoch(write(tmp_path, lines)).meas[0]
    assert m["pseudorange_m"] == pytest.approx(21234567.89, abs=1e-6)
    assert m["carrier_phase_cyc"] == 1.1e8


def test_event_and_cycle_slip_records_are_skipped_and_counted(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 1), sat_line("G01", [2.1e7]),
              f">{'':30}4  2", hline("receiver restarted", "COMMENT"),
              hline("G    1 C1C", "SYS / # / OBS TYPES"),
              epoch_line(8.999, 1, flag=1), sat_line("G01", [2.1e7 + 1]),
              epoch_line(8.999, 1, flag=6), sat_line("G01", [(1.0, 1)]),
              epoch_line(9.5, 0, flag=5),
              epoch_line(9.999, 1), sat_line("G01", [2.1e7 + 2])]
    reader = read_obs(write(tmp_path, lines))
    epochs = list(reader)
    assert [e.flag for e in epochs] == [0, 1, 0]
    assert [float(e.meas[0]["pseudorange_m"]) for e in epochs] == [2.1e7, 2.1e7 + 1, 2.1e7 + 2]
    s = reader.stats
    assert (s["event_records"], s["special_lines"]) == (2, 2)
    assert (s["cycle_slip_records"], s["cycle_slip_lines"]) == (1, 1)
    assert s["malformed_lines"] == 0


def test_obs_types_changed_by_event_header_record(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 1), sat_line("G01", [2.1e7]),
              f">{'':30}4  1", hline("G    2 S1C C1C", "SYS / # / OBS TYPES"),
              epoch_line(8.999, 1), sat_line("G01", [44.0, 2.1e7 + 1])]
    a, b = list(read_obs(write(tmp_path, lines)))
    assert b.meas[0]["pseudorange_m"] == 2.1e7 + 1 and b.meas[0]["cn0_dbhz"] == 44.0


# -- hostile input -----------------------------------------------------------------------

def _error(path) -> str:
    with pytest.raises(SkyvisError) as e:
        list(read_obs(path))
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def test_rinex2_rejected(tmp_path):
    p = write(tmp_path, [hline("     2.11           OBSERVATION DATA    M (MIXED)",
                               "RINEX VERSION / TYPE"),
                         hline("     4    C1    L1    D1    S1", "# / TYPES OF OBSERV"),
                         hline("", "END OF HEADER")])
    assert "RINEX 2 observation files are not supported; convert with gfzrnx or RTKLIB convbin" \
        in _error(p)


def test_hatanaka_rejected(tmp_path):
    p = write(tmp_path, [hline("3.0                 COMPACT RINEX FORMAT", "CRINEX VERS   / TYPE")],
              "x.rnx")
    assert "Hatanaka-compressed RINEX (.crx) is not supported; decompress with crx2rnx" in _error(p)


def test_garbage_rejected(tmp_path):
    p = tmp_path / "g.obs"
    p.write_bytes(bytes(range(256)) * 40)
    assert "not a RINEX observation file" in _error(p)


def test_empty_file_rejected(tmp_path):
    p = tmp_path / "e.obs"
    p.write_bytes(b"")
    assert "not a RINEX observation file" in _error(p)


def test_navigation_file_rejected(tmp_path):
    p = write(tmp_path, [hline("     3.04           N: GNSS NAV DATA    M: Mixed",
                               "RINEX VERSION / TYPE"), hline("", "END OF HEADER")])
    assert "a RINEX 3.04 navigation file, not observations: --nav takes navigation files (RINEX 3)" in _error(p)


def test_a_line_cut_mid_number_is_malformed_not_a_value(tmp_path):
    """Found in review: a last line cut to "G22  2343157" read as a 2343 km pseudorange. F14.3
    has its decimal point in the field's column 11; without it the line is malformed."""
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 2), sat_line("G01", [2.1e7]), "G22  2343157"]
    reader = read_obs(write(tmp_path, lines))
    (epoch,) = list(reader)
    assert epoch.meas["sv_id"].tolist() == [1]
    assert reader.stats["malformed_lines"] == 1


@pytest.mark.parametrize("case", ["nav", "hatanaka", "unix-z"])
def test_what_the_cli_cannot_read_is_named(tmp_path, case):
    """A navigation file, a Hatanaka file or a .Z file given as the source is said to be one,
    not "no UBX frames"."""
    if case == "nav":
        p = write(tmp_path, [hline("     3.04           N: GNSS NAV DATA    M: Mixed", "RINEX VERSION / TYPE"),
                             hline("", "END OF HEADER")], "n.rnx")
        want = "a RINEX 3.04 navigation file, not observations: --nav takes navigation files (RINEX 3)"
    elif case == "hatanaka":
        p = write(tmp_path, [hline("3.0                 COMPACT RINEX FORMAT", "CRINEX VERS   / TYPE")], "x.obs")
        want = "Hatanaka-compressed RINEX (.crx) is not supported"
    else:
        p = tmp_path / "x.obs.Z"
        p.write_bytes(b"\x1f\x9d\x90" + bytes(200))
        want = "Unix-compressed (.Z) files are not supported"
    proc = run_stream(p)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and len(err.strip().splitlines()) == 1 and want in err, err


def test_an_impossible_pseudorange_is_invalid_and_the_fix_kept(tmp_path):
    """A well-formed but impossible pseudorange (2343 km: no satellite is nearer than ~19 000 km)
    is not used, as a RAWX one is not; the other satellites still fix."""
    import skyvis

    lines = header({"G": ["C1C"]})
    sats = [("G01", 2.10e7), ("G02", 2.2e7), ("G03", 2.3e7), ("G04", 2.4e7), ("G05", 2.343157e6)]
    lines += [epoch_line(7.999, len(sats))] + [sat_line(n, [v]) for n, v in sats]
    (epoch,) = list(skyvis.replay(write(tmp_path, lines)))
    valid = dict(zip(epoch.meas["sv_id"].tolist(), epoch.meas["pr_valid"].tolist()))
    assert valid == {1: True, 2: True, 3: True, 4: True, 5: False}


def test_header_without_end_rejected(tmp_path):
    p = write(tmp_path, header({"G": ["C1C"]})[:-1])
    assert "END OF HEADER" in _error(p)


def test_epochs_not_in_gps_time_rejected(tmp_path):
    p = write(tmp_path, header({"R": ["C1C"]}, time_sys="GLO"))
    assert "time system GLO" in _error(p)


def test_missing_file_is_source_error(tmp_path):
    with pytest.raises(SourceError):
        read_obs(tmp_path / "nope.obs")


def test_malformed_satellite_line_is_counted_and_skipped(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 3), sat_line("G01", [2.1e7]),
              "G02  2x1000000.000  ", sat_line("G03", [2.3e7]),
              "some junk between epochs",
              epoch_line(8.999, 1), sat_line("G01", [2.1e7 + 1])]
    p = write(tmp_path, lines)
    reader = read_obs(p)
    epochs = list(reader)
    assert [e.meas["sv_id"].tolist() for e in epochs] == [[1, 3], [1]]
    assert reader.stats["malformed_lines"] == 2
    with pytest.raises(ParseError):
        list(read_obs(p, on_error="raise"))


def test_epoch_with_too_few_satellite_lines_resyncs(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 3), sat_line("G01", [2.1e7]),
              epoch_line(8.999, 1), sat_line("G01", [2.1e7 + 1])]
    reader = read_obs(write(tmp_path, lines))
    assert [e.tow for e in reader] == [gps_week_tow(2026, 4, 13, 14, 28, 8.999)[1]]
    assert reader.stats["truncated_epochs"] == 1


@needs_hk
def test_truncated_last_epoch(tmp_path):
    lines = HK_OBS.read_text().splitlines()
    epoch_rows = [i for i, ln in enumerate(lines) if ln.startswith(">")]
    cut = epoch_rows[100] + 3  # epoch 100 announced more than 2 satellites
    assert int(lines[epoch_rows[100]][32:35]) > 2
    p = write(tmp_path, lines[:cut])
    reader = read_obs(p)
    part = list(reader)
    assert len(part) == 100 and reader.stats["truncated_epochs"] == 1
    with read_obs(HK_OBS) as full:
        for a, b in zip(part, full):
            assert (a.week, a.tow) == (b.week, b.tow)
            assert_same_table(a.meas, b.meas)


@needs_hk
def test_gzip_input_reads_like_plain(tmp_path):
    gz = tmp_path / "hk.obs.gz"
    gz.write_bytes(gzip.compress(HK_OBS.read_bytes()))
    plain = list(read_obs(HK_OBS))
    packed = list(read_obs(gz))
    assert len(packed) == len(plain)
    for a, b in zip(plain, packed):
        assert (a.week, a.tow) == (b.week, b.tow)
        assert_same_table(a.meas, b.meas)
    assert read_header(gz) == read_header(HK_OBS)


def test_truncated_gzip_keeps_earlier_epochs(tmp_path):
    lines = header({"G": ["C1C"]})
    for i in range(200):
        lines += [epoch_line(7.999 + i * 0.25, 1), sat_line("G01", [2.1e7 + i])]
    data = gzip.compress(("\n".join(lines) + "\n").encode())
    p = tmp_path / "cut.obs.gz"
    p.write_bytes(data[: len(data) * 3 // 4])
    reader = read_obs(p)
    epochs = list(reader)
    assert 0 < len(epochs) < 200
    assert [float(e.meas[0]["pseudorange_m"]) for e in epochs] == \
        [2.1e7 + i for i in range(len(epochs))]
    assert reader.stats["read_errors"] == 1


def test_non_finite_values_and_epochs_before_1980_are_malformed(tmp_path):
    lines = header({"G": ["C1C"]})
    lines += [epoch_line(7.999, 2), sat_line("G01", [2.1e7]), "G02" + "           inf  ",
              "> 1970 01 01 00 00  0.0000000  0  1", sat_line("G01", [2.2e7]),
              epoch_line(8.999, 1), sat_line("G01", [2.1e7 + 1])]
    reader = read_obs(write(tmp_path, lines))
    epochs = list(reader)
    assert [e.meas["sv_id"].tolist() for e in epochs] == [[1], [1]]
    assert reader.stats["malformed_lines"] == 3  # the inf line, the 1970 epoch line and its satellite line


def run_stream(*args):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)],
                          capture_output=True, timeout=300)


@needs_hk
def test_the_cli_reports_what_it_skipped_in_rinex_inputs(tmp_path):
    nav_n, nav_b = HK_OBS.with_name("hksc1180.19n"), HK_OBS.with_name("hksc1180.19b")
    lines = HK_OBS.read_text().splitlines()
    epoch_rows = [i for i, ln in enumerate(lines) if ln.startswith(">")]
    head = lines[: epoch_rows[0]]
    body = lines[epoch_rows[0]: epoch_rows[60]]
    obs = write(tmp_path, head + body[:200] + ["#### damaged ####"] * 3 + body[200:], "damaged.obs")
    nav = tmp_path / "damaged.19n"
    nav_lines = nav_n.read_text().splitlines()
    end = next(i for i, ln in enumerate(nav_lines) if "END OF HEADER" in ln)
    assert "1.100000000000D+02" in nav_lines[end + 2]  # the first record's IODE
    nav_lines[end + 2] = nav_lines[end + 2].replace("1.100000000000D+02", "1.1000000000x0D+02")
    nav.write_text("\n".join(nav_lines) + "\n")
    proc = run_stream(obs, "--nav", nav, nav_b, "--format", "summary")
    err = proc.stderr.decode()
    assert proc.returncode == 0 and "Traceback" not in err
    # the 3 junk lines inside an epoch, and the 3 satellite lines they push out of it
    assert f"warning: {obs}: damaged input skipped (malformed lines 6)" in err
    assert f"warning: {nav}: damaged input skipped (malformed records 1, the first at line {end + 3})" in err
    # Repeating --nav adds the files, as one list does.
    one = run_stream(obs, "--nav", nav_n, nav_b, "-q").stdout
    assert run_stream(obs, "--nav", nav_n, "--nav", nav_b, "-q").stdout == one


HK = SHARED / "rinex" / "hk_tst_2019_urban_drive"


@pytest.mark.skipif(not (HK / "hksc1180.19n").exists(), reason="../shared/data absent")
def test_a_daily_navigation_file_serves_a_stream_as_it_serves_a_file(tmp_path):
    """Found in review: from stdin or with --no-prescan the first epoch was unknown when the
    navigation files were loaded, so every set was, and each satellite kept its last of the day
    (22:00 for a noon log): 0 of 60 fixes, 60 of 60 from the file. Now the stream is read up to
    its first epoch first, and the sets nearest that are loaded."""
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim import simulator

    nav = [HK / "hksc1180.19n", HK / "hksc1180.19b"]
    scenario = tmp_path / "open.toml"
    scenario.write_text(f"""[scenario]
name = "open"
ephemeris = ["{nav[0]}", "{nav[1]}"]
start = {{ week = 2051, tow = 43200.0 }}
duration_s = 60
systems = "GC"
seed = 7
[city]
street_width_m = 20
height_left_m = 0
height_right_m = 0
lat = 22.30
lon = 114.18
[[points]]
name = "A"
lat = 22.3001
lon = 114.1801
[signal]
noise = false
""")
    (result,) = simulator.run(scenario_mod.load(scenario), tmp_path)
    ubx = result["ubx"]
    from_file = [e.solution["lat_deg"] for e in skyvis.replay(ubx, nav=nav) if e.fix]
    no_prescan = [e.solution["lat_deg"] for e in skyvis.replay(ubx, nav=nav, prescan=False) if e.fix]
    with open(ubx, "rb") as f:  # a file object without its first pass, as stdin
        stream = [e.solution["lat_deg"] for e in skyvis.replay(f, nav=nav, prescan=False) if e.fix]
    assert len(from_file) == 60 and no_prescan == pytest.approx(from_file, abs=1e-9)
    assert stream == pytest.approx(from_file, abs=1e-9)
    r = subprocess.run(f"cat {ubx} | {sys.executable} -m skyvis.cli.stream - --nav {nav[0]} {nav[1]} -q",
                       shell=True, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert sum('"fix":true' in line for line in r.stdout.splitlines()) == 60


@pytest.mark.skipif(not (HK / "hksc1180.19n").exists(), reason="../shared/data absent")
def test_rinex_epochs_carry_utc_from_the_headers_leap_seconds(tmp_path):
    """Found in review: RINEX epochs had leap_s 0, so time_utc and NMEA were GPS time, 18 s
    off. The leap second comes from the observation header, else from a navigation header
    (BDT − UTC in a BeiDou file: + 14 s); with neither, UTC is unknown, never GPS time."""
    obs = HK / "COM3_190428_124409.obs"
    gps_n, bds_n = HK / "hksc1180.19n", HK / "hksc1180.19b"
    gps0 = dt.datetime(1980, 1, 6)
    for nav in ([gps_n, bds_n], [bds_n]):
        e = next(skyvis.replay(obs, nav=nav))
        expected = gps0 + dt.timedelta(weeks=e.week, seconds=e.tow - 18)  # 2019: GPS − UTC = 18 s
        assert e.leap_s == 18 and e.leap_s_valid
        assert e.time_utc == expected.strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"
    # An observation file's own LEAP SECONDS line wins; none anywhere: no UTC.
    lines = obs.read_text().splitlines(keepends=True)
    end = next(i for i, line in enumerate(lines) if "END OF HEADER" in line)
    own = tmp_path / "own.obs"
    own.write_text("".join(lines[:end] + [f"{17:6d}{'':54s}LEAP SECONDS\n"] + lines[end:end + 400]))
    assert next(skyvis.replay(own, nav=[gps_n])).leap_s == 17
    # No header gives it: the IERS table's 18 s for 2019 (independently: 18 since 2017-01-01).
    bare = tmp_path / "bare.obs"
    bare.write_text("".join(lines[:end + 400]))
    assert next(skyvis.replay(bare)).leap_s == 18
    # Beyond the table's horizon: unknown, and NMEA leaves the time empty.
    from skyvis.gpstime import LEAP_SECONDS_KNOWN_UNTIL, gps_minus_utc

    later = tmp_path / "later.obs"
    year = LEAP_SECONDS_KNOWN_UNTIL.year + 1
    later.write_text("".join(line.replace("> 2019", f"> {year}") if line.startswith("> 2019") else line
                             for line in lines[:end + 400]))
    e = next(skyvis.replay(later))
    assert gps_minus_utc(e.week, e.tow) is None
    assert e.leap_s is None and not e.leap_s_valid and e.time_utc is None
    r = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", str(later), "--format", "nmea", "-q"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.split(",")[1] == "", r.stdout[:80]  # RMC without a time


def test_the_order_of_navigation_files_does_not_pick_the_set(tmp_path):
    """Found in review: a far set of one file (G02 toe 16:00, 1.5 h from the epoch) filled the
    satellite before the next file's near one (14:00) was offered, which was then refused as
    older. Every file's own window is loaded first, then the fallback: the near set wins in
    either order."""
    from skyvis.replay import NAV_RELOAD_S, load_nav_files

    far = ROOT / "tests" / "data" / "f9p_multignss_rawx_sfrbx_75s.nav"
    lines = far.read_text().splitlines(keepends=True)
    end = next(i for i, line in enumerate(lines) if "END OF HEADER" in line) + 1
    g02 = next(i for i, line in enumerate(lines) if line.startswith("G02 "))
    record = lines[g02:g02 + 8]
    record[0] = record[0].replace("2026 04 13 16 00 00", "2026 04 13 14 00 00")
    record[1] = record[1].replace(" .890000000000D+02", " .880000000000D+02", 1)  # IODE
    record[3] = record[3].replace(" .144000000000D+06", " .136800000000D+06", 1)  # toe
    record[6] = record[6].replace(" .890000000000D+02", " .880000000000D+02")  # IODC
    near = tmp_path / "near.nav"
    near.write_text("".join(lines[:end] + record))
    first = next(e for e in skyvis.replay(BUNDLED_LOG) if e.week)
    centre = first.week * 604800.0 + first.tow + NAV_RELOAD_S / 2
    rx = [3.8e6, -1.5e5, 5.1e6]  # near the log's site (Manchester)

    def g02_position(files):
        engine = skyvis.Engine(positioning=False)
        load_nav_files(engine, files, centre)
        pred = engine.predict_satellites(first.week, first.tow, rx, systems="G")
        return next(p["pos_m"] for p in pred if p["sv_id"] == 2)

    alone = g02_position([near])
    np.testing.assert_allclose(g02_position([far, near]), alone, atol=1e-3)
    np.testing.assert_allclose(g02_position([near, far]), alone, atol=1e-3)
    assert np.linalg.norm(g02_position([far]) - alone) > 1.0  # the far set is another orbit fit


def test_leap_second_table_at_its_steps():
    # GPS − UTC from IERS Bulletin C around three of its steps: 13 s from 1999-01-01, 17 s from
    # 2015-07-01, 18 s from 2017-01-01 (UTC; GPS time is that many seconds ahead).
    from skyvis.gpstime import gps_minus_utc, utc_to_gps

    for utc, before, after in (((1999, 1, 1), 12, 13), ((2015, 7, 1), 16, 17), ((2017, 1, 1), 17, 18)):
        step = dt.datetime(*utc)
        assert gps_minus_utc(*utc_to_gps(step - dt.timedelta(seconds=1), before)) == before
        assert gps_minus_utc(*utc_to_gps(step, after)) == after
    assert gps_minus_utc(0, 100.0) == 0


def test_the_fallback_takes_the_nearest_set_not_the_newest_of_a_wide_ring(tmp_path):
    """Found in review (the simulator's pseudoranges against RTKLIB's): with the fallback's
    rings a quarter of BeiDou's 6 h age limit wide, C28's set 3.9 h from the centre beat the
    one 2.9 h from it (the newest of the ring; here 4.1 h and 3.1 h), 9 m apart, where RTKLIB takes the
    nearest. HKSC logged C28's sets only from 15:00 BDT on 2019-04-28."""
    bds = SHARED / "rinex" / "hk_tst_2019_urban_drive" / "hksc1180.19b"
    if not bds.exists():
        pytest.skip("../shared/data absent")
    header, body = bds.read_text().split("END OF HEADER\n")
    lines = body.splitlines()
    records = {lines[i][4:17]: "\n".join(lines[i:i + 8]) for i in range(len(lines)) if lines[i].startswith("C28 ")}
    sets = {hour: records[f"2019 04 28 {hour}"] for hour in ("15", "16", "17")}

    def nav_file(name, hours):
        path = tmp_path / name
        path.write_text(header + "END OF HEADER\n" + "\n".join(sets[h] for h in hours) + "\n")
        return path

    # 2019-04-28 11:54 GPST (a Sunday: day 0 of week 2051): C28's 15:00 and 16:00 BDT sets lie
    # 3.1 h and 4.1 h away, both inside the old third quarter-ring (4.4 h), apart in twelfths.
    week, tow = 2051, 11 * 3600 + 54 * 60.0
    rx = np.array([-2418000.0, 5386000.0, 2404000.0])  # Hong Kong

    def c28(path):
        eng = skyvis.Engine(positioning=False)
        assert eng.load_rinex_nav(path, centre=(week, tow))["BeiDou"] == 1  # by the fallback
        (p,) = [p for p in eng.predict_satellites(week, tow, rx) if p["gnss_id"] == 3 and p["sv_id"] == 28]
        return np.asarray(p["pos_m"])

    nearest, next_one = c28(nav_file("15.rnx", ["15"])), c28(nav_file("16.rnx", ["16"]))
    assert np.linalg.norm(nearest - next_one) > 1.0  # the two sets put C28 apart
    assert np.linalg.norm(c28(nav_file("all.rnx", ["15", "16", "17"])) - nearest) < 1e-6
