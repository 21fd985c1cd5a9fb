# SPDX-License-Identifier: BSD-3-Clause
"""Positioning end to end (replay, skyvis-stream jsonl/csv/nmea/plots, RINEX input), checked
against independent references: RTKLIB's SPP of the bundled log, the HK survey-grade ground
truth, pyubx2's framing, pynmeagps' parse, pymap3d's WGS-84 and the least-squares optimality
condition. No expected value here is copied from skyvis' own output."""
from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from collections import Counter

import numpy as np
import pymap3d
import pytest
from pynmeagps import NMEAReader
from pyubx2 import UBX_PROTOCOL, UBXReader

import skyvis
from skyvis.engine import MEASUREMENT_DTYPE, SATELLITE_DTYPE

from conftest import BUNDLED_LOG, SHARED, read_bytes, shared_ubx_files

HK_DIR = SHARED / "rinex" / "hk_tst_2019_urban_drive"
HK_OBS = HK_DIR / "COM3_190428_124409.obs"
HK_NAV = [HK_DIR / "hksc1180.19n", HK_DIR / "hksc1180.19b"]
HK_TRUTH = HK_DIR / "groundTruth_TST.csv"
HK_EPOCHS = 1760
needs_hk = pytest.mark.skipif(not HK_OBS.is_file(), reason="../shared/data/rinex absent")

# RTKLIB 2.4.3 SPP of the bundled log (iono brdc, tropo saas, 10° mask), ../shared/data/README.md:
# 75/75 epochs, mean 53.4506143 N, 2.2403801 W, 103.2 m, horizontal RMS spread 3.6 m.
RTKLIB_MEAN = (53.4506143, -2.2403801, 103.2)
RTKLIB_HRMS_M = 3.6
BUNDLED_EPOCHS = 75
NO_EPHEMERIS = "no ephemeris yet"

# u-blox class/id (F9 interface description): RXM-RAWX, RXM-SFRBX, NAV-PVT, NAV-SOL.
RAWX, SFRBX, NAV_PVT, NAV_SOL = b"\x02\x15", b"\x02\x13", b"\x01\x07", b"\x01\x06"
# u-blox gnssId → the system names of the clock_bias_m keys (F9 interface description, GNSS IDs).
UBX_GNSS_NAMES = {0: "GPS", 2: "Galileo", 3: "BeiDou", 5: "QZSS", 6: "GLONASS"}

# NMEA ddmm.mmmmm: half of 1e-5 arc minutes [deg].
NMEA_LATLON_TOL_DEG = 0.5e-5 / 60 + 1e-12


def run_cli(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)],
                          capture_output=True, input=stdin, timeout=300)


def jsonl(proc) -> list[dict]:
    assert proc.returncode == 0, proc.stderr.decode()
    return [json.loads(line) for line in proc.stdout.decode().splitlines()]


def ubx_counts(path) -> Counter:
    """Checksum-valid UBX frames per (class, id), framed by pyubx2 (not by skyvis)."""
    reader = UBXReader(io.BytesIO(read_bytes(path)), protfilter=UBX_PROTOCOL, quitonerror=0, parsing=0)
    return Counter(raw[2:4] for raw, _ in reader)


def enu_from(lat, lon, h, ref) -> np.ndarray:
    """East/north/up [m] of geodetic points from ``ref`` (lat, lon, h), via pymap3d."""
    return np.stack(pymap3d.geodetic2enu(np.asarray(lat), np.asarray(lon), np.asarray(h), *ref), axis=-1)


def one_error_line(proc) -> str:
    """The README contract for bad input: exit 2, nothing on stdout, one error line, no traceback."""
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert "Traceback" not in err
    assert proc.stdout == b""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("skyvis-stream: error: ")
    return lines[0]


@pytest.fixture(scope="module")
def bundled_records():
    return jsonl(run_cli(BUNDLED_LOG, "-q"))


@pytest.fixture(scope="module")
def streamed_records():
    """--no-prescan: early epochs have no fix, so both branches of every writer run."""
    return jsonl(run_cli(BUNDLED_LOG, "-q", "--no-prescan"))


# -- Python replay of the bundled log against RTKLIB ---------------------------------------

def test_bundled_fix_matches_rtklib():
    epochs = list(skyvis.replay(BUNDLED_LOG))
    assert len(epochs) == BUNDLED_EPOCHS
    assert all(e.fix and e.reason is None for e in epochs)
    sol = [e.solution for e in epochs]
    enu = enu_from([s["lat_deg"] for s in sol], [s["lon_deg"] for s in sol], [s["height_m"] for s in sol],
                   RTKLIB_MEAN)
    mean = enu.mean(axis=0)
    assert np.hypot(mean[0], mean[1]) < 3.0 and abs(mean[2]) < 3.0, mean
    hrms = np.sqrt(np.mean(np.sum((enu[:, :2] - mean[:2]) ** 2, axis=1)))
    assert hrms < 1.5 * RTKLIB_HRMS_M
    for s in sol:
        assert 4 <= s["nsat_used"] and s["pdop"] >= s["hdop"] > 0 and s["pdop"] >= s["vdop"] > 0


def test_used_satellites_are_valid():
    mask_deg = 10.0
    for e in skyvis.replay(BUNDLED_LOG, elevation_mask_deg=mask_deg):
        assert e.sats.dtype == SATELLITE_DTYPE and e.meas.dtype == MEASUREMENT_DTYPE
        used = e.sats[e.sats["used"] == 1]
        assert len(used) == e.solution["nsat_used"]
        assert np.all(used["tracked"] == 1) and np.all(used["has_ephemeris"] == 1)
        assert np.all(np.isfinite(used["residual_m"])) and np.all(used["weight"] > 0)
        assert np.all(used["elevation_deg"] >= mask_deg)
        meas_used = e.meas[e.meas["used"] == 1]
        assert np.all(np.isfinite(meas_used["residual_m"])) and np.all(meas_used["weight"] > 0)
        assert np.all(meas_used["elevation_deg"] >= mask_deg)
        # one clock bias per system among the used satellites
        systems = {UBX_GNSS_NAMES[int(g)] for g in used["gnss_id"]}
        assert set(e.solution["clock_bias_m"]) == systems


@pytest.mark.parametrize("options", [dict(mode="wls"), dict(mode="ls"), dict(weighting="cn0-elevation")],
                         ids=["wls", "ls", "cn0-elevation"])
def test_residuals_satisfy_normal_equations(options):
    """At a converged (W)LS fix, Hᵀ W r = 0 (the normal equations of weighted least squares):
    the weighted residuals are orthogonal to every column of the geometry matrix. Line-of-sight
    rows are rebuilt from the reported az/el in ENU, so this checks residuals, weights, az/el and
    the used flags together, with no skyvis number as the expected value."""
    for e in skyvis.replay(BUNDLED_LOG, **options):
        s = e.sats[e.sats["used"] == 1]
        az = np.radians(s["azimuth_deg"].astype(float))
        el = np.radians(s["elevation_deg"].astype(float))
        los = np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=1)
        clocks = [(s["gnss_id"] == g).astype(float)[:, None] for g in np.unique(s["gnss_id"])]
        h = np.hstack([-los, *clocks])
        wr = s["weight"].astype(float) * s["residual_m"].astype(float)
        assert np.all(np.abs(h.T @ wr) <= 1e-4 * (np.abs(h).T @ np.abs(wr))), e.tow
        if options.get("mode") == "ls":
            assert np.ptp(s["weight"]) == 0  # equal weights


@pytest.mark.parametrize("options", [dict(mode="ls"), dict(weighting="cn0-elevation"), dict(raim=False)],
                         ids=["ls", "cn0-elevation", "no-raim"])
def test_options_still_fix_near_rtklib(options):
    epochs = list(skyvis.replay(BUNDLED_LOG, **options))
    assert sum(e.fix for e in epochs) == BUNDLED_EPOCHS
    assert all(e.solution["mode"] == options.get("mode", "wls") for e in epochs)
    sol = [e.solution for e in epochs]
    enu = enu_from([s["lat_deg"] for s in sol], [s["lon_deg"] for s in sol], [s["height_m"] for s in sol],
                   RTKLIB_MEAN)
    assert np.hypot(*enu.mean(axis=0)[:2]) < 5.0


def test_gps_only_has_too_few_ephemerides():
    # Only 3 GPS ephemerides are complete in this log (../shared/data/README.md): no GPS-only fix.
    epochs = list(skyvis.replay(BUNDLED_LOG, systems="G"))
    assert len(epochs) == BUNDLED_EPOCHS
    assert not any(e.fix for e in epochs)
    assert {e.reason for e in epochs} == {"not enough satellites"}
    for e in epochs:
        assert not np.any(e.sats["used"])
        assert np.count_nonzero((e.sats["gnss_id"] == 0) & (e.sats["has_ephemeris"] == 1)) <= 3


def test_bundled_log_has_no_receiver_fix():
    # No NAV-PVT/NAV-SOL in the log (pyubx2 framing), so there is no receiver fix to compare
    # with; no shared log has RAWX, navigation data and a receiver fix together either.
    counts = ubx_counts(BUNDLED_LOG)
    assert counts[NAV_PVT] == counts[NAV_SOL] == 0 and counts[RAWX] == BUNDLED_EPOCHS
    assert all(e.receiver is None for e in skyvis.replay(BUNDLED_LOG))


def test_streaming_waits_for_ephemerides():
    epochs = list(skyvis.replay(BUNDLED_LOG, prescan=False))
    assert len(epochs) == BUNDLED_EPOCHS
    first_fix = next(i for i, e in enumerate(epochs) if e.fix)
    assert first_fix > 0
    assert all(e.reason == NO_EPHEMERIS for e in epochs[:first_fix])
    assert all(e.fix for e in epochs[first_fix:])  # static receiver: once fixed, stays fixed
    sol = [e.solution for e in epochs[first_fix:]]
    enu = enu_from([s["lat_deg"] for s in sol], [s["lon_deg"] for s in sol], [s["height_m"] for s in sol],
                   RTKLIB_MEAN)
    assert np.hypot(*enu.mean(axis=0)[:2]) < 10.0


# -- skyvis-stream JSON lines ----------------------------------------------------------------

def test_jsonl_fields(bundled_records):
    assert len(bundled_records) == BUNDLED_EPOCHS
    for r in bundled_records:
        assert r["fix"] is True and r["reason"] is None
        for key in ("lat", "lon", "height", "pdop", "nsat_used"):
            assert isinstance(r[key], (int, float))
        assert r["nsat_used"] == sum(s["used"] for s in r["sats"])
        assert set(r["clock_bias_m"]) == {s["gnss"] for s in r["sats"] if s["used"]}
        # ecef and lat/lon/height describe the same point (pymap3d WGS-84)
        assert np.allclose(pymap3d.geodetic2ecef(r["lat"], r["lon"], r["height"]), r["ecef"], atol=0.01)
        for s in r["sats"]:
            assert {"az", "el", "res", "w", "used", "tracked"} <= set(s)
            if s["used"]:
                assert s["tracked"] and s["el"] >= 10.0 and s["w"] > 0 and s["res"] is not None
        used_meas = [m for m in r["meas"] if m["used"]]
        assert used_meas and all(m["res"] is not None and m["w"] > 0 for m in used_meas)
    lat, lon, h = (np.array([r[k] for r in bundled_records]) for k in ("lat", "lon", "height"))
    assert np.hypot(*enu_from(lat, lon, h, RTKLIB_MEAN).mean(axis=0)[:2]) < 3.0


def test_jsonl_elevation_mask(bundled_records):
    masked = jsonl(run_cli(BUNDLED_LOG, "-q", "--elevation-mask", "30"))
    assert len(masked) == BUNDLED_EPOCHS
    for r, r10 in zip(masked, bundled_records):
        used = [s for s in r["sats"] if s["used"]]
        assert all(s["el"] >= 30.0 for s in used)
        # the satellites below 30° that the 10° run used are gone
        low = {(s["gnss"], s["sv"]) for s in r10["sats"] if s["used"] and s["el"] < 30.0}
        assert not low & {(s["gnss"], s["sv"]) for s in used}
        assert r["nsat_used"] <= r10["nsat_used"]
    assert sum(r["nsat_used"] for r in masked) < sum(r["nsat_used"] for r in bundled_records)


def test_jsonl_no_fix_epochs(streamed_records):
    no_fix = [r for r in streamed_records if not r["fix"]]
    assert no_fix and all(r["reason"] == NO_EPHEMERIS for r in no_fix)
    for r in no_fix:
        assert r["lat"] is None and r["ecef"] is None and r["nsat_used"] == 0
        assert not any(s["used"] for s in r["sats"])


# -- skyvis-stream NMEA ----------------------------------------------------------------------

def test_nmea_parses_and_matches_jsonl(streamed_records):
    proc = run_cli(BUNDLED_LOG, "-q", "--no-prescan", "--format", "nmea")
    assert proc.returncode == 0
    text = proc.stdout.decode("ascii")
    lines = text.split("\r\n")
    assert lines[-1] == "" and all(lines[:-1]) and "\n" not in text.replace("\r\n", "")
    epochs: list[list] = []
    for line in lines[:-1]:
        msg = NMEAReader.parse(line.encode("ascii"))  # validates the checksum (raises if wrong)
        assert msg is not None
        if msg.msgID == "RMC":
            epochs.append([])
        epochs[-1].append(msg)
    assert len(epochs) == len(streamed_records) == BUNDLED_EPOCHS
    for msgs, r in zip(epochs, streamed_records):
        (gga,) = [m for m in msgs if m.msgID == "GGA"]
        gsa = [m for m in msgs if m.msgID == "GSA"]
        if r["fix"]:
            assert gga.quality == 1 and gga.numSV == r["nsat_used"]
            assert abs(gga.lat - r["lat"]) <= NMEA_LATLON_TOL_DEG
            assert abs(gga.lon - r["lon"]) <= NMEA_LATLON_TOL_DEG
            assert abs(gga.alt + gga.sep - r["height"]) <= 0.001  # MSL + separation = ellipsoidal
            assert 47.0 < gga.sep < 53.0  # EGM96 near Manchester (the receiver's own NAV-PVT: 48.5 m)
            ids = [getattr(m, f"svid_{k:02d}") for m in gsa for k in range(1, 13)]
            assert sum(i != "" for i in ids) == r["nsat_used"]
        else:
            assert gga.quality == 0 and gga.lat == ""
        hh, mm, ss = r["time_utc"][11:23].split(":")
        t = gga.time
        assert abs(t.hour * 3600 + t.minute * 60 + t.second + t.microsecond / 1e6
                   - (int(hh) * 3600 + int(mm) * 60 + float(ss))) <= 0.005 + 1e-9


# -- skyvis-stream CSV -----------------------------------------------------------------------

def _csv_matches_jsonl(csv_text: str, records: list[dict]) -> None:
    rows = list(csv.DictReader(io.StringIO(csv_text)))
    assert len(rows) == sum(len(r["sats"]) for r in records)
    it = iter(rows)
    for r in records:
        for s in r["sats"]:
            row = next(it)
            assert float(row["tow"]) == pytest.approx(r["tow"], abs=1e-6)
            assert (row["gnss"], int(row["sv"])) == (s["gnss"], s["sv"])
            assert row["tracked"] == str(int(s["tracked"])) and row["used"] == str(int(s["used"]))
            assert int(row["nsat_used"]) == r["nsat_used"]


def test_csv_one_row_per_satellite(bundled_records):
    proc = run_cli(BUNDLED_LOG, "-q", "--format", "csv")
    assert proc.returncode == 0
    _csv_matches_jsonl(proc.stdout.decode(), bundled_records)


# -- plots -----------------------------------------------------------------------------------

def assert_png(path) -> None:
    import matplotlib.image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR" and data[-8:-4] == b"IEND"
    img = matplotlib.image.imread(path)
    assert img.shape[0] > 100 and img.shape[1] > 100 and np.ptp(img) > 0  # not blank


def test_plot_bundled(tmp_path):
    out = tmp_path / "plots"
    proc = run_cli(BUNDLED_LOG, "-q", "--plot", out, "--output", tmp_path / "out.jsonl")
    assert proc.returncode == 0 and proc.stderr == b""
    assert sorted(p.name for p in out.iterdir()) == ["position.png", "skyplot.png"]
    for name in ("skyplot.png", "position.png"):
        assert_png(out / name)


def test_plot_into_a_file_is_an_error(tmp_path):
    target = tmp_path / "not_a_dir"
    target.write_text("x")
    proc = run_cli(BUNDLED_LOG, "-q", "--plot", target, "--output", tmp_path / "out.jsonl")
    one_error_line(proc)


# -- RINEX input: Hong Kong urban drive against ground truth -------------------------------

def horizontal_errors(week, tow, lat, lon, h) -> np.ndarray:
    """2D error [m] against the ground truth, for epochs within 0.05 s of a ground-truth second."""
    truth = np.loadtxt(HK_TRUTH, delimiter=",")  # week, tow, lat, lon, h
    t_truth = truth[:, 0] * 604800 + truth[:, 1]
    t = np.asarray(week) * 604800 + np.asarray(tow)
    k = np.clip(np.searchsorted(t_truth, t), 1, len(t_truth) - 1)
    k = np.where(np.abs(t_truth[k - 1] - t) < np.abs(t_truth[k] - t), k - 1, k)
    near = np.abs(t_truth[k] - t) <= 0.05
    enu = np.stack(pymap3d.geodetic2enu(np.asarray(lat)[near], np.asarray(lon)[near], np.asarray(h)[near],
                                        truth[k[near], 2], truth[k[near], 3], truth[k[near], 4]), axis=-1)
    return np.hypot(enu[:, 0], enu[:, 1])


# Sanity bound only: a deep urban canyon with single-frequency SPP; RTKLIB-class solvers see
# tens of metres there. It catches a broken solver or time frame, not a small accuracy loss.
HK_MEDIAN_2D_BOUND_M = 30.0


@pytest.fixture(scope="module")
def hk_cli(tmp_path_factory):
    if not HK_OBS.is_file():
        pytest.skip("../shared/data/rinex absent")
    out = tmp_path_factory.mktemp("hk")
    proc = run_cli(HK_OBS, "--nav", *HK_NAV, "-q", "--output", out / "hk.jsonl",
                   "--plot", out / "plots", "--reference", HK_TRUTH)
    assert proc.returncode == 0, proc.stderr.decode()
    records = [json.loads(line) for line in (out / "hk.jsonl").read_text().splitlines()]
    return records, out / "plots"


@needs_hk
def test_hk_replay_against_ground_truth():
    epochs = list(skyvis.replay(HK_OBS, nav=HK_NAV))
    assert len(epochs) == HK_EPOCHS
    fixes = [e for e in epochs if e.fix]
    assert len(fixes) >= 0.9 * HK_EPOCHS
    err = horizontal_errors([e.week for e in fixes], [e.tow for e in fixes], [e.solution["lat_deg"] for e in fixes],
                            [e.solution["lon_deg"] for e in fixes], [e.solution["height_m"] for e in fixes])
    assert len(err) >= 400  # the ground truth covers 485 s of the drive
    assert np.median(err) < HK_MEDIAN_2D_BOUND_M
    for e in fixes:
        used = e.sats[e.sats["used"] == 1]
        assert np.all(used["elevation_deg"] >= 10.0) and np.all(used["weight"] > 0)
        assert set(np.unique(used["gnss_id"])) <= {0, 3}  # the nav files hold GPS and BeiDou only


@needs_hk
def test_hk_cli_against_ground_truth(hk_cli):
    records, plots = hk_cli
    assert len(records) == HK_EPOCHS
    fixes = [r for r in records if r["fix"]]
    assert len(fixes) >= 0.9 * HK_EPOCHS
    err = horizontal_errors(*([r[k] for r in fixes] for k in ("week", "tow", "lat", "lon", "height")))
    assert len(err) >= 400 and np.median(err) < HK_MEDIAN_2D_BOUND_M
    for r in fixes:
        assert r["nsat_used"] == sum(s["used"] for s in r["sats"])
    for name in ("skyplot.png", "position.png"):
        assert_png(plots / name)


@needs_hk
def test_hk_csv_counts_untracked_satellites(hk_cli):
    records, _ = hk_cli
    assert any(not s["tracked"] for r in records for s in r["sats"])  # satellites known from ephemeris
    proc = run_cli(HK_OBS, "--nav", *HK_NAV, "-q", "--format", "csv")
    assert proc.returncode == 0
    _csv_matches_jsonl(proc.stdout.decode(), records)


@needs_hk
def test_rinex_without_nav_waits_for_ephemeris():
    records = jsonl(run_cli(HK_OBS, "-q"))
    assert len(records) == HK_EPOCHS
    assert {r["reason"] for r in records} == {NO_EPHEMERIS} and not any(r["fix"] for r in records)


@pytest.mark.parametrize("source", [pytest.param(HK_OBS, id="rinex-obs", marks=needs_hk),
                                    pytest.param(BUNDLED_LOG, id="ubx")])
@pytest.mark.parametrize("nav", ["missing", "not-rinex"])
def test_bad_nav_file(tmp_path, source, nav):
    path = tmp_path / "missing.nav" if nav == "missing" else BUNDLED_LOG
    line = one_error_line(run_cli(source, "--nav", path))
    assert str(path) in line


# -- bad options -----------------------------------------------------------------------------

BAD_OPTIONS = [("--mode", "foo"), ("--systems", "XZ"), ("--elevation-mask", "95"), ("--weighting", "x")]


@pytest.mark.parametrize("option", BAD_OPTIONS, ids=[f"{o}={v}" for o, v in BAD_OPTIONS])
def test_bad_option_is_one_error_line(option):
    proc = run_cli(BUNDLED_LOG, *option)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and proc.stdout == b"" and "Traceback" not in err
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith("skyvis-stream: error: ")
    assert err.strip().splitlines()[-1] == errors[0]
    assert option[0] in errors[0]


def test_bad_choice_prints_only_the_error_line():
    one_error_line(run_cli(BUNDLED_LOG, "--mode", "foo"))


# -- every shared UBX log with RAWX ----------------------------------------------------------

# The bundled log is also in ../shared/data/ubx: one entry per file name.
RAWX_LOGS = [p for p in {p.name: p for p in shared_ubx_files() + [BUNDLED_LOG]}.values() if ubx_counts(p)[RAWX] > 0]


RAWX_LOG_PARAMS = [pytest.param(p, id=p.name) for p in RAWX_LOGS] + (
    [] if shared_ubx_files() else
    [pytest.param(None, id="shared-data-absent", marks=pytest.mark.skip(reason="../shared/data/ubx absent"))])


@pytest.mark.parametrize("path", RAWX_LOG_PARAMS)
def test_rawx_logs_replay(path):
    counts = ubx_counts(path)
    records = jsonl(run_cli(path, "-q"))
    assert len(records) == counts[RAWX]
    if counts[SFRBX] == 0:  # no navigation data in the log: nothing to position with
        assert {r["reason"] for r in records} == {NO_EPHEMERIS}
        assert not any(r["fix"] for r in records)
    else:
        assert any(r["fix"] for r in records)

