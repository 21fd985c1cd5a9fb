# SPDX-License-Identifier: BSD-3-Clause
"""skyvis-stream output formats and sources, checked against pyubx2's decode of the same log."""
from __future__ import annotations

import csv
import gzip
import io
import json
import subprocess
import sys

from pyubx2 import UBX_PROTOCOL, UBXReader

import skyvis
from conftest import BUNDLED_LOG, SHARED_UBX, read_bytes


def run_cli(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)],
                          capture_output=True, input=stdin, timeout=300)


def rawx_from_pyubx2(data: bytes):
    reader = UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL, validate=1)
    return [p for _r, p in reader if p is not None and p.identity == "RXM-RAWX"]


def test_jsonl_matches_pyubx2():
    proc = run_cli(BUNDLED_LOG)
    assert proc.returncode == 0
    records = [json.loads(line) for line in proc.stdout.decode().splitlines()]
    rawx = rawx_from_pyubx2(read_bytes(BUNDLED_LOG))
    assert len(records) == len(rawx) == 75
    for rec, msg in zip(records, rawx):
        assert rec["week"] == msg.week and rec["tow"] == msg.rcvTow
        assert len(rec["meas"]) == msg.numMeas
        for k, sig in enumerate(rec["meas"], start=1):
            assert sig["pr"] == getattr(msg, f"prMes_{k:02d}")
            assert sig["sv"] == getattr(msg, f"svId_{k:02d}")
            assert sig["cn0"] == getattr(msg, f"cno_{k:02d}")
            # trkStat's bits (this log's half-cycle bits 2 and 3 differ in 1323 of 2822 signals)
            assert (sig["pr_valid"], sig["cp_valid"], sig["half_cyc"]) == tuple(
                bool(getattr(msg, f"{name}_{k:02d}")) for name in ("prValid", "cpValid", "halfCyc"))
            # default classifier: paper 000 eq. 9 at 35 dB-Hz on the satellite's L1 signal
            gnss, sig_id = getattr(msg, f"gnssId_{k:02d}"), getattr(msg, f"sigId_{k:02d}")
            if gnss in (0, 2, 3, 6) and (sig_id == 0 or (gnss in (2, 3) and sig_id == 1)):
                assert sig["label"] == ("NLOS" if getattr(msg, f"cno_{k:02d}") < 35 else "LOS")
        # one satellite row per distinct tracked satellite of the RAWX
        tracked = {(getattr(msg, f"gnssId_{k:02d}"), getattr(msg, f"svId_{k:02d}")) for k in range(1, msg.numMeas + 1)}
        rows = [s for s in rec["sats"] if s["tracked"]]
        assert len(rows) == len(tracked)
    # The DOPs of one fix agree with each other (PDOP² = HDOP² + VDOP²: a VDOP that were the
    # HDOP would not; rounded to 0.01 each).
    fixes = [r for r in records if r["fix"]]
    assert fixes and all(abs(r["pdop"] ** 2 - r["hdop"] ** 2 - r["vdop"] ** 2) < 0.03 * r["pdop"] for r in fixes)
    assert any(abs(r["hdop"] - r["vdop"]) > 0.1 for r in fixes)
    # counters on stderr at the end
    assert "RXM-RAWX" in proc.stderr.decode() and "bad checksum 0" in proc.stderr.decode()
    # GPS week 2414, tow 138487.999, leap 18 → 2026-04-13 14:27:49.999 UTC
    assert records[0]["time_utc"] == "2026-04-13T14:27:49.999Z"


def test_csv_one_row_per_measurement(tmp_path):
    out = tmp_path / "out.csv"
    proc = run_cli(BUNDLED_LOG, "--format", "csv-meas", "--output", out)
    assert proc.returncode == 0 and proc.stdout == b""
    rows = list(csv.DictReader(out.open()))
    rawx = rawx_from_pyubx2(read_bytes(BUNDLED_LOG))
    assert len(rows) == sum(m.numMeas for m in rawx)
    assert float(rows[0]["pr"]) == rawx[0].prMes_01


def test_stdin_and_gzip_equal_file(tmp_path):
    data = read_bytes(BUNDLED_LOG)
    gz = tmp_path / "log.ubx.gz"
    gz.write_bytes(gzip.compress(data))
    plain = run_cli(BUNDLED_LOG, "-q").stdout
    assert run_cli(gz, "-q").stdout == plain
    # stdin cannot be read twice, so it streams like a live receiver: equal to --no-prescan.
    streamed = run_cli(BUNDLED_LOG, "-q", "--no-prescan").stdout
    assert run_cli("-", "-q", stdin=data).stdout == streamed
    assert streamed != plain  # the prescan gives the first epochs their ephemerides


def test_python_replay_matches_cli():
    epochs = list(skyvis.replay(BUNDLED_LOG))
    assert [e.tow for e in epochs] == [m.rcvTow for m in rawx_from_pyubx2(read_bytes(BUNDLED_LOG))]
    assert epochs[0].meas.dtype == skyvis.engine.MEASUREMENT_DTYPE


def test_receiver_fix_attached_from_nav_pvt():
    path = SHARED_UBX / "zed_f9t_rawx_navsat_5min.ubx.gz"
    if not path.exists():
        import pytest
        pytest.skip("../shared/data absent")
    data = read_bytes(path)
    reader = UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL, validate=1)
    pvts = [p for _r, p in reader if p is not None and p.identity == "NAV-PVT"]
    epochs = list(skyvis.replay(path))
    assert len(epochs) == len(pvts) == 299
    for e, pvt in zip(epochs, pvts):  # RAWX precedes NAV-PVT of the same epoch in this log
        assert e.receiver is not None and e.receiver["source"] == "NAV-PVT"
        assert abs(e.receiver["lat_deg"] - pvt.lat) < 1e-9 and abs(e.receiver["lon_deg"] - pvt.lon) < 1e-9
        assert abs(pvt.iTOW / 1000 - e.tow) < 0.05
        assert e.sky_view is not None and len(e.sky_view) > 0


def test_the_receivers_fix_is_written_at_its_messages_resolution():
    # JSON lines carried the float conversion's noise (lon −121.31403019999999, hAcc
    # 0.7330000400543213); they now equal NAV-PVT's scaled integers as pyubx2 reads them.
    path = SHARED_UBX / "zed_f9t_rawx_navsat_5min.ubx.gz"
    if not path.exists():
        import pytest
        pytest.skip("../shared/data absent")
    reader = UBXReader(io.BytesIO(read_bytes(path)), protfilter=UBX_PROTOCOL, validate=1)
    pvts = [p for _r, p in reader if p is not None and p.identity == "NAV-PVT"]
    proc = run_cli(path, "-q")
    records = [json.loads(line)["receiver"] for line in proc.stdout.decode().splitlines()]
    assert len(records) == len(pvts) == 299
    for rx, pvt in zip(records, pvts):
        assert rx["lat_deg"] == round(pvt.lat, 9) and rx["lon_deg"] == round(pvt.lon, 9)
        assert rx["height_m"] == round(pvt.height / 1000, 3)
        assert rx["h_acc_m"] == round(pvt.hAcc / 1000, 3) and rx["v_acc_m"] == round(pvt.vAcc / 1000, 3)
        assert rx["pdop"] == round(pvt.pDOP, 2)


def test_csv_carries_the_receivers_fix(tmp_path):
    # rx_lat / rx_lon / rx_height per epoch are NAV-PVT's, as pyubx2 reads them.
    path = SHARED_UBX / "zed_f9t_rawx_navsat_5min.ubx.gz"
    if not path.exists():
        import pytest
        pytest.skip("../shared/data absent")
    reader = UBXReader(io.BytesIO(read_bytes(path)), protfilter=UBX_PROTOCOL, validate=1)
    pvts = {round(p.iTOW / 1000): p for _r, p in reader if p is not None and p.identity == "NAV-PVT"}  # 1 Hz
    out = tmp_path / "sats.csv"
    assert run_cli(path, "--format", "csv", "-o", out, "-q").returncode == 0
    rows = list(csv.DictReader(out.open()))
    assert len({r["tow"] for r in rows}) == len(pvts) == 299
    for r in rows:
        pvt = pvts[round(float(r["tow"]))]
        assert float(r["rx_lat"]) == round(pvt.lat, 9) and float(r["rx_lon"]) == round(pvt.lon, 9)
        assert float(r["rx_height"]) == round(pvt.height / 1000, 3)


def test_csv_sky_visibility_is_the_json_lines_one(tmp_path):
    out = tmp_path / "sats.csv"
    assert run_cli(BUNDLED_LOG, "--format", "csv", "-o", out, "-q").returncode == 0
    records = map(json.loads, run_cli(BUNDLED_LOG, "-q").stdout.decode().splitlines())
    visibility = {r["tow"]: r["sky_visibility"] for r in records}
    rows = list(csv.DictReader(out.open()))
    for r in rows:
        want = visibility[float(r["tow"])]
        assert (r["sky_visibility"] == "") if want is None else float(r["sky_visibility"]) == want
    assert any(r["sky_visibility"] and len(r["sky_visibility"].split(".")[1]) == 4 for r in rows)  # 4 decimals


def test_the_summary_counts_the_first_pass_ephemerides():
    """The first pass hands its sets to the replay; the summary counts them as stored. The
    bundled log holds exactly 3 complete GPS ephemerides (../shared/data/README.md: "Only 3
    GPS ephemerides complete"), with or without the first pass."""
    for extra in ((), ("--no-prescan",)):
        out = run_cli(BUNDLED_LOG, "--format", "summary", *extra).stdout.decode()
        gps = next(line for line in out.splitlines() if line.strip().startswith("GPS") and "subframes" in line)
        assert "ephemerides   3 stored" in gps, gps


def test_csv_booleans_are_one_and_zero_like_the_fix_column(tmp_path):
    out = tmp_path / "sats.csv"
    assert run_cli(BUNDLED_LOG, "--format", "csv", "--output", out, "-q").returncode == 0
    rows = list(csv.DictReader(out.open()))
    for column in ("fix", "used", "tracked", "ephemeris", "skymask"):
        assert {r[column] for r in rows} <= {"0", "1", ""}, column
    assert {r["used"] for r in rows} == {"0", "1"}
