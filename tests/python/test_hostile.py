# SPDX-License-Identifier: BSD-3-Clause
"""Hostile input through the Python API and the CLI: only damaged frames may be lost.

The reference is the plain byte-by-byte scan in conftest (resume right after each valid frame);
pyubx2 itself can raise on damaged input, so it cannot be the reference here.
"""
from __future__ import annotations

import io
import random
import subprocess
import sys

import pytest

import skyvis
from conftest import BUNDLED_LOG, ROOT, SHARED, SHARED_UBX, make_frame, read_bytes, reference_scan
from skyvis import _core, ubx

MAX = _core.MAX_UBX_PAYLOAD


def frames_of(data: bytes) -> list[tuple[int, int, bytes]]:
    return [(f["msg_class"], f["msg_id"], f["payload"]) for f in ubx.decode_frames(data)]


def ref_frames(data: bytes) -> list[tuple[int, int, bytes]]:
    return [(c, i, p) for _off, c, i, p in reference_scan(data, MAX)]


def epochs_by_chunks(data: bytes, cuts: list[int]):
    eng = skyvis.Engine()
    out, start = [], 0
    for cut in cuts + [len(data)]:
        out += eng.feed(data[start:cut])
        start = cut
    return out + eng.flush(), eng.stats()


def test_empty():
    eng = skyvis.Engine()
    assert eng.feed(b"") == [] and eng.flush() == []
    assert eng.stats()["frames"] == 0


def test_random_bytes():
    rng = random.Random(7)
    data = bytearray(rng.getrandbits(8) for _ in range(300_000))
    for k in range(0, len(data) - 1, 1009):  # plant sync pairs so candidates are started
        data[k : k + 2] = b"\xb5\x62"
    data = bytes(data)
    assert frames_of(data) == ref_frames(data)
    eng = skyvis.Engine()
    eng.feed(data)
    eng.flush()
    stats = eng.stats()
    assert stats["bytes_in"] == len(data)


def test_oversize_length():
    good = make_frame(0x01, 0x35, bytes(8))
    bogus = b"\xb5\x62\x02\x15\xff\xff" + bytes(10)
    eng = skyvis.Engine()
    eng.feed(bogus + good)
    eng.flush()
    s = eng.stats()
    assert s["oversize"] == 1 and s["frames"] == 1


def test_wrong_checksum():
    bad = bytearray(make_frame(0x01, 0x07, bytes(92)))
    bad[-1] ^= 0xFF
    good = make_frame(0x01, 0x07, bytes(range(92)))
    assert frames_of(bytes(bad) + good) == [(0x01, 0x07, bytes(range(92)))]


def test_two_frames_back_to_back():
    a, b = make_frame(0x0A, 0x04, bytes(40)), make_frame(0x01, 0x20, bytes(16))
    assert [f[:2] for f in frames_of(a + b)] == [(0x0A, 0x04), (0x01, 0x20)]


def test_frame_split_at_every_byte_boundary():
    data = read_bytes(BUNDLED_LOG)
    off, _c, _i, payload = reference_scan(data, MAX)[0]  # the first RAWX
    frame = data[off : off + 8 + len(payload)]
    whole, _ = epochs_by_chunks(frame, [])
    assert len(whole) == 1
    for cut in range(len(frame) + 1):
        epochs, stats = epochs_by_chunks(frame, [cut])
        assert len(epochs) == 1 and stats["bad_checksum"] == 0, cut
        assert epochs[0].meas["pseudorange_m"].tolist() == whole[0].meas["pseudorange_m"].tolist()


def test_log_cut_mid_frame():
    data = read_bytes(BUNDLED_LOG)
    frames = reference_scan(data, MAX)
    off, _c, _i, payload = frames[-1]
    cut = data[: off + 6 + len(payload) // 2]
    assert frames_of(cut) == ref_frames(cut)
    eng = skyvis.Engine()
    epochs = eng.feed(cut) + eng.flush()
    assert eng.stats()["truncated"] == 1
    assert len(epochs) == 75  # the cut frame is an SFRBX after the last RAWX


def test_every_1000th_byte_flipped():
    data = bytearray(read_bytes(BUNDLED_LOG))
    for k in range(999, len(data), 1000):
        data[k] ^= 0xFF
    data = bytes(data)
    expected = ref_frames(data)
    assert frames_of(data) == expected
    expected_rawx = sum(1 for c, i, _p in expected if (c, i) == (0x02, 0x15))
    epochs, stats = epochs_by_chunks(data, list(range(4096, len(data), 4096)))
    assert len(epochs) == expected_rawx
    assert stats["bad_checksum"] > 0
    assert stats["frames"] == len(expected)


def test_on_error_raise(tmp_path):
    data = bytearray(read_bytes(BUNDLED_LOG))
    data[5000] ^= 0xFF
    path = tmp_path / "damaged.ubx"
    path.write_bytes(bytes(data))
    assert len(list(skyvis.replay(path))) >= 74
    with pytest.raises(skyvis.ParseError):
        list(skyvis.replay(path, on_error="raise"))


def run_cli(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)],
                          capture_output=True, input=stdin, timeout=120)


def _one_clean_error_line(proc):
    err = proc.stderr.decode()
    assert proc.returncode != 0
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("skyvis-stream: error: ")
    assert proc.stdout == b""


def test_cli_missing_path(tmp_path):
    _one_clean_error_line(run_cli(tmp_path / "nope.ubx"))


def test_cli_directory(tmp_path):
    _one_clean_error_line(run_cli(tmp_path, "--format", "summary"))


@pytest.mark.parametrize("content", [b"", b"just some text\nno frames here\n" * 50,
                                     b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 40],
                         ids=["empty", "text", "png"])
def test_cli_file_without_ubx(tmp_path, content):
    path = tmp_path / "input.bin"
    path.write_bytes(content)
    _one_clean_error_line(run_cli(path))


def test_cli_stdin_without_ubx():
    _one_clean_error_line(run_cli("-", stdin=b"hello"))


def test_cli_unwritable_output(tmp_path):
    _one_clean_error_line(run_cli(BUNDLED_LOG, "-o", tmp_path / "missing-dir" / "out.jsonl"))


# -- damaged but checksum-valid frames, damaged side inputs, outputs that cannot be written ------

def _rawx_frames(data: bytes) -> list[tuple[int, bytes]]:
    """(offset, payload) of every RXM-RAWX frame, by the plain scan."""
    return [(off, p) for off, c, i, p in reference_scan(data, MAX) if (c, i) == (0x02, 0x15)]


def _with_rawx_field(data: bytes, k: int, offset: int, fmt: str, value: float) -> bytes:
    """The log with one field of its k-th RAWX payload replaced and the checksum remade."""
    import struct

    off, payload = _rawx_frames(data)[k]
    p = bytearray(payload)
    struct.pack_into(fmt, p, offset, value)
    frame = make_frame(0x02, 0x15, bytes(p))
    return data[:off] + frame + data[off + len(frame):]


@pytest.mark.parametrize("rcv_tow", [float("nan"), float("inf"), -1.0, 1e300])
def test_a_rawx_time_outside_the_week_loses_only_its_epoch(tmp_path, rcv_tow):
    data = read_bytes(BUNDLED_LOG)
    n = len(_rawx_frames(data))
    path = tmp_path / "tow.ubx"
    path.write_bytes(_with_rawx_field(data, 30, 0, "<d", rcv_tow))  # rcvTow: R8 at 0
    epochs = list(skyvis.replay(path))
    assert len(epochs) == n - 1
    proc = run_cli(path, "--format", "summary")
    assert proc.returncode == 0 and b"Traceback" not in proc.stderr
    assert f"epochs: {n - 1}" in proc.stdout.decode() and "malformed payload 1" in proc.stdout.decode()


@pytest.mark.parametrize("pr", [1e300, float("inf"), -2.0e7])
def test_an_impossible_pseudorange_is_invalid_and_the_json_stays_json(tmp_path, pr):
    import json

    data = read_bytes(BUNDLED_LOG)
    path = tmp_path / "pr.ubx"
    path.write_bytes(_with_rawx_field(data, 30, 16, "<d", pr))  # first measurement's prMes: R8 at 16
    proc = run_cli(path, "-q")
    assert proc.returncode == 0
    def no_constants(c):
        raise ValueError(f"not JSON: {c}")
    records = [json.loads(line, parse_constant=no_constants) for line in proc.stdout.decode().splitlines()]
    hit = records[30]["meas"][0]
    assert hit["pr_valid"] is False and records[30]["fix"]


def test_output_that_is_the_input_is_refused_and_the_log_kept(tmp_path):
    path = tmp_path / "log.ubx"
    path.write_bytes(BUNDLED_LOG.read_bytes())
    _one_clean_error_line(run_cli(path, "-o", path))
    assert path.read_bytes() == BUNDLED_LOG.read_bytes()
    keep = tmp_path / "keep.jsonl"
    keep.write_text("earlier results\n")
    _one_clean_error_line(run_cli(tmp_path / "missing.ubx", "-o", keep))  # fails before -o is opened
    assert keep.read_text() == "earlier results\n"


def test_a_full_disk_is_one_error_line():
    _one_clean_error_line(run_cli(BUNDLED_LOG, "-o", "/dev/full"))


def test_a_cut_gzip_log_keeps_every_complete_frame(tmp_path):
    import gzip

    data = read_bytes(BUNDLED_LOG)
    packed = gzip.compress(data)
    cut = tmp_path / "cut.ubx.gz"
    cut.write_bytes(packed[: len(packed) * 9 // 10])
    plain = tmp_path / "plain.ubx"
    with gzip.open(cut, "rb") as f:  # independent: what zlib can inflate of the cut stream
        out = b""
        try:
            while chunk := f.read1(1 << 14):
                out += chunk
        except EOFError:
            pass
    plain.write_bytes(out)
    from_cut, from_plain = run_cli(cut, "-q"), run_cli(plain, "-q")
    assert from_cut.returncode == 0 and from_cut.stdout == from_plain.stdout
    assert 40 < len(from_cut.stdout.splitlines()) < 75
    assert b"the gzip stream ends early" in from_cut.stderr
    # Cut before its first whole frame: the one error line says why there are none.
    head = tmp_path / "head.ubx.gz"
    head.write_bytes(packed[:100])
    for proc in (run_cli(head), run_cli("-", stdin=packed[:100])):
        _one_clean_error_line(proc)
        assert b"no UBX frames" in proc.stderr and b"before its gzip stream ends early" in proc.stderr


def test_fifo_and_gzip_on_stdin_equal_the_file(tmp_path):
    import gzip
    import os
    import threading

    expected = run_cli(BUNDLED_LOG, "--no-prescan", "-q").stdout
    assert run_cli("-", "-q", stdin=gzip.compress(BUNDLED_LOG.read_bytes())).stdout == expected
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    writer = threading.Thread(target=lambda: fifo.write_bytes(BUNDLED_LOG.read_bytes()))
    writer.start()
    proc = run_cli(fifo, "-q")
    writer.join()
    assert proc.returncode == 0 and proc.stdout == expected  # a FIFO is not prescanned


@pytest.mark.parametrize("args, message", [
    (["--classifier", "svm", "--cn0-threshold", "20"], "--cn0-threshold applies to --classifier cn0"),
    (["--classifier", "none", "--cn0-threshold-signal", "GPS:L1C/A=30"], "applies to --classifier cn0"),
    (["--cn0-threshold-signal", "GPS:L2CL=500"], "must be in [0, 100] dB-Hz"),
    (["--cn0-threshold-signal", "GPS:L1C/A=nan"], "must be in [0, 100] dB-Hz"),
    (["--skymask", "off", "--skymask-window", "900"], "--skymask-window needs a skymask estimator"),
    (["--skymask", "off", "--skymask-label-margin", "3"], "--skymask-label-margin needs a skymask estimator"),
    (["--reference", "@REF@"], "--reference is drawn in the error plot"),
    (["--truth", "@TRUTH@"], "--truth does nothing here"),
    (["--tle-max", "5"], "--tle-max needs --tle"),
    (["--baudrate", "9600"], "--baudrate applies to a serial port"),
    (["--timeout", "0"], "must be in (0, 3600] seconds"),
    (["--timeout", "5"], "--timeout applies to a serial port"),
    (["--reconnect-timeout", "99"], "--reconnect-timeout applies to a serial port"),
    (["--mode", "ls", "--weighting", "elevation"], "--mode ls weighs every measurement equally"),
    (["--format", "nmea", "--skymask", "svm"], "--skymask svm has no effect on --format nmea"),
    (["--format", "nmea", "--skymask-window", "900"], "--skymask-window has no effect on --format nmea"),
    (["--format", "nmea", "--skymask-param", "p=1e-6"], "--skymask-param has no effect on --format nmea"),
    (["--skymask-param", "p=1e-6", "--skymask-param", "p=2e-6"], "--skymask-param p is given twice"),
    (["--format", "nmea", "--cn0-threshold", "50"], "--cn0-threshold has no effect on --format nmea"),
    (["--format", "nmea", "--classifier", "svm"], "--classifier svm has no effect on --format nmea"),
    (["--format", "nmea", "--cn0-threshold-signal", "GPS:L2CL=30"], "--cn0-threshold-signal has no effect"),
    (["--cn0-threshold-signal", "GPS:L2CL=10", "--cn0-threshold-signal", "gps:l2cl=90"], "GPS:L2CL is given twice"),
    (["--plot", "@DIR@", "-o", "@SKYPLOT@"], "is the plot skyplot.png of --plot"),
    (["--skymask-param", "min_selected=1e20"], "spline parameters out of range (min_selected=1e+20)"),
    (["--plot", "@DIR@", "--truth", "@LOG@"], "not a simulator truth file (JSON lines): it holds bytes that"),
], ids=lambda a: " ".join(a) if isinstance(a, list) else "")
def test_options_that_would_do_nothing_are_errors(tmp_path, args, message):
    ref = tmp_path / "ref.csv"
    ref.write_text("2300,100,35.0,139.0,40.0\n")
    truth = tmp_path / "t.truth.jsonl"
    truth.write_text('{"skymask": [' + ",".join(["10"] * 360) + "]}\n")
    places = {"@REF@": ref, "@TRUTH@": truth, "@DIR@": tmp_path, "@LOG@": BUNDLED_LOG,  # a log is not a truth
              "@SKYPLOT@": tmp_path / "skyplot.png"}
    args = [str(places.get(a, a)) for a in args]
    proc = run_cli(BUNDLED_LOG, *args)
    _one_clean_error_line(proc)
    assert message in proc.stderr.decode()


def test_no_prescan_on_a_stream_is_an_error():
    proc = run_cli("-", "--no-prescan", stdin=BUNDLED_LOG.read_bytes())
    _one_clean_error_line(proc)
    assert b"--no-prescan applies to a UBX file" in proc.stderr


def test_a_file_list_that_swallowed_the_source_says_so():
    proc = run_cli("--nav", "a.rnx", BUNDLED_LOG)
    _one_clean_error_line(proc)
    assert b"put the source first" in proc.stderr


@pytest.mark.parametrize("tow", [-1.0, 604800.5, 1e300, float("nan")])
def test_measurements_outside_the_week_are_refused(tow):
    import numpy as np

    from skyvis.engine import MEASUREMENT_DTYPE

    eng = skyvis.Engine()
    with pytest.raises(ValueError, match="time of week"):
        eng.process_measurements(2300, tow, np.zeros(0, dtype=MEASUREMENT_DTYPE))
    assert eng.stats()["epochs"] == 0


@pytest.mark.parametrize("args, message", [
    (["--nav", "/tmp"], "is a directory, not a RINEX navigation file"),
    # one message for every unusable window: negative, infinite, beyond the core's float
    (["--skymask-window", "1e308"], "window_s must be a finite number in [0, 1e+30), not 1e+308"),
    (["--skymask-window", "inf"], "window_s must be a finite number in [0, 1e+30), not inf"),
    (["--skymask-window", "-5"], "window_s must be a finite number in [0, 1e+30), not -5.0"),
])
def test_unusable_values_are_named_in_the_error(args, message):
    proc = run_cli(BUNDLED_LOG, *args)
    _one_clean_error_line(proc)
    assert message in proc.stderr.decode()


def test_an_unbuffered_file_object_replays_like_the_path():
    with open(BUNDLED_LOG, "rb", buffering=0) as raw:
        assert len(list(skyvis.replay(raw))) == 75


def test_gzip_on_a_pipe_that_delivers_one_byte_first():
    import gzip
    import time

    packed = gzip.compress(BUNDLED_LOG.read_bytes())
    proc = subprocess.Popen([sys.executable, "-m", "skyvis.cli.stream", "-", "-q"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdin.write(packed[:1])
    proc.stdin.flush()
    time.sleep(0.5)  # the tool's first read returns the one byte
    out, err = proc.communicate(packed[1:], timeout=120)
    assert proc.returncode == 0, err
    assert len(out.splitlines()) == 75


def test_output_that_is_the_file_on_stdin_is_refused(tmp_path):
    path = tmp_path / "log.ubx"
    path.write_bytes(BUNDLED_LOG.read_bytes())
    with open(path, "rb") as stdin:
        proc = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", "-", "-o", str(path)],
                              stdin=stdin, capture_output=True, timeout=120)
    _one_clean_error_line(proc)
    assert path.read_bytes() == BUNDLED_LOG.read_bytes()


def test_a_file_object_replays_as_its_path_does():
    # Found in review: only paths got the first pass over the navigation data, so an open file
    # or BytesIO of the same log gave 56 fixes instead of 75. A file object that can be read
    # twice now gets it too (and is rewound); one that cannot refuses prescan=True.
    import io
    import os

    data = BUNDLED_LOG.read_bytes()
    by_path = [(e.tow, e.fix) for e in skyvis.replay(BUNDLED_LOG)]
    assert sum(f for _, f in by_path) == 75
    with open(BUNDLED_LOG, "rb") as f:
        assert [(e.tow, e.fix) for e in skyvis.replay(f)] == by_path
    assert [(e.tow, e.fix) for e in skyvis.replay(io.BytesIO(data))] == by_path
    r, w = os.pipe()
    with os.fdopen(r, "rb") as pipe, os.fdopen(w, "wb") as _:
        with pytest.raises(ValueError, match="reads the input twice"):
            next(skyvis.replay(pipe, prescan=True))


OTHER_DAY_NAV = ROOT / "tests" / "data" / "zed_f9p_sfrbx_navpvt_19s.nav"  # 2020; the bundled log is 2026
HK = SHARED / "rinex" / "hk_tst_2019_urban_drive"


def test_another_days_navigation_file_is_said_and_changes_nothing():
    proc = run_cli(BUNDLED_LOG, "--nav", OTHER_DAY_NAV, "-q")
    assert proc.returncode == 0
    assert f"--nav {OTHER_DAY_NAV} holds no ephemeris within a day of the log" in proc.stderr.decode()
    assert proc.stdout == run_cli(BUNDLED_LOG, "-q").stdout
    # the log's own day: no warning
    assert b"warning" not in run_cli(BUNDLED_LOG, "--nav", BUNDLED_LOG.with_suffix(".nav"), "-q").stderr


@pytest.mark.skipif(not HK.is_dir(), reason="../shared/data absent")
def test_another_days_ionosphere_is_not_taken():
    # Hong Kong 2019 files carry GPS Klobuchar parameters in their header: loading them with a
    # 2026 log moved its fix by 0.6 m before.
    nav = [HK / "hksc1180.19n", HK / "hksc1180.19b"]
    alone = [e.solution["ecef_m"] for e in skyvis.replay(BUNDLED_LOG) if e.fix]
    with_nav = [e.solution["ecef_m"] for e in skyvis.replay(BUNDLED_LOG, nav=nav) if e.fix]
    assert len(alone) == 75 and alone == with_nav


@pytest.mark.skipif(not (SHARED_UBX / "spg510_glonass_navsat_300s.ubx").exists(), reason="../shared/data absent")
def test_a_log_without_raw_measurements_says_so():
    proc = run_cli(SHARED_UBX / "spg510_glonass_navsat_300s.ubx", "-q")
    assert proc.returncode == 0 and proc.stdout == b""  # its summary stays available (--format summary)
    assert b"warning" in proc.stderr and b"holds no UBX-RXM-RAWX epoch" in proc.stderr
    assert b"NAV-SAT 300" in proc.stderr


@pytest.mark.skipif(not HK.is_dir(), reason="../shared/data absent")
def test_observations_without_ephemerides_say_what_is_missing(tmp_path):
    lines = (HK / "COM3_190428_124409.obs").read_text(encoding="ascii", errors="replace").splitlines(keepends=True)
    end = next(i for i, line in enumerate(lines) if "END OF HEADER" in line)
    starts = [i for i in range(end + 1, len(lines)) if lines[i].startswith(">")]
    cut = tmp_path / "ten.obs"
    cut.write_text("".join(lines[:starts[10]]), encoding="ascii")
    proc = run_cli(cut, "-q")
    assert proc.returncode == 0
    assert b"no broadcast ephemeris for any satellite in the observation file: give --nav" in proc.stderr


def test_raim_that_did_not_run_has_no_verdict():
    import json

    proc = run_cli(BUNDLED_LOG, "--systems", "E", "-q")  # four or five Galileo satellites: no redundancy to test
    fixes = [r for r in map(json.loads, proc.stdout.decode().splitlines()) if r["fix"]]
    untested = [r for r in fixes if not r["raim"]["tested"]]
    assert untested and all(r["raim"]["passed"] is None and r["raim"]["dof"] == 0 for r in untested)
    tested = [r for r in map(json.loads, run_cli(BUNDLED_LOG, "-q").stdout.decode().splitlines()) if r["fix"]]
    assert tested and all(isinstance(r["raim"]["passed"], bool) for r in tested if r["raim"]["tested"])


@pytest.mark.skipif(not (SHARED_UBX / "zed_f9t_rawx_navsat_5min.ubx.gz").exists(), reason="../shared/data absent")
def test_no_held_position_without_an_azimuth():
    import json

    # A ZED-F9T log without navigation data: no satellite ever gets an az/el, so no position is
    # "held" for them (every epoch said true before).
    proc = run_cli(SHARED_UBX / "zed_f9t_rawx_navsat_5min.ubx.gz", "-q")
    records = [json.loads(line) for line in proc.stdout.decode().splitlines()]
    assert records and not any(r["held_position"] for r in records)
    assert all(s["el"] is None for r in records for s in r["sats"])


def test_a_reference_that_covers_no_epoch_leaves_the_plot_as_without_it(tmp_path):
    ref = tmp_path / "far.csv"
    ref.write_text("2000,100.0,50.0,10.0,100.0\n2000,101.0,50.0,10.0,100.0\n", encoding="ascii")
    with_ref = run_cli(BUNDLED_LOG, "-q", "--plot", tmp_path / "a", "--reference", ref)
    assert with_ref.returncode == 0 and b"position.png is drawn without it" in with_ref.stderr
    without = run_cli(BUNDLED_LOG, "-q", "--plot", tmp_path / "b")
    assert without.returncode == 0
    assert (tmp_path / "a" / "position.png").read_bytes() == (tmp_path / "b" / "position.png").read_bytes()


def test_an_ignored_sigint_stays_ignored(tmp_path):
    """A background job of a script runs with SIGINT ignored: the Ctrl-C handling must not
    take it over (a SIGINT mid-replay, and the run goes on to its end)."""
    import signal
    import time

    big = tmp_path / "big.ubx"
    big.write_bytes(read_bytes(BUNDLED_LOG) * 10)
    out = tmp_path / "out.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "skyvis.cli.stream", str(big), "-o", str(out), "--no-prescan"],
                            stderr=subprocess.PIPE, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    deadline = time.monotonic() + 120.0
    while proc.poll() is None and time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.02)
    assert proc.poll() is None  # still replaying when the signal comes
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=120)[1].decode()
    assert proc.returncode == 0, err
    assert out.read_text().count("\n") == 10 * 75


def test_a_replay_closed_early_leaves_its_engine_ready_for_the_next():
    """Found in review: after a break, the engine still held the log's pending epoch and the
    frame it was cut in, so the next replay on it began with an epoch of the first and a bad
    checksum (and on_error="raise" raised on a clean file). Damage is counted per replay."""
    engine = skyvis.Engine()
    first = skyvis.replay(BUNDLED_LOG, engine=engine)
    for _ in range(5):
        next(first)
    counted = engine.stats()["epochs"]  # the first chunk's (more than the five handed back)
    first.close()
    assert engine.stats()["epochs"] == counted  # a stop counts no further epoch (flush would)
    again = list(skyvis.replay(BUNDLED_LOG, engine=engine, on_error="raise"))
    fresh = list(skyvis.replay(BUNDLED_LOG))
    assert [e.tow for e in again] == [e.tow for e in fresh]
    stats = engine.stats()
    # A stop is no damage: no frame counted as cut, no epoch counted that was never handed back.
    assert stats["bad_checksum"] == stats["truncated"] == stats["bytes_skipped"] == 0
    assert stats["epochs"] == counted + len(fresh)
    damaged = bytearray(read_bytes(BUNDLED_LOG))
    damaged[5000] ^= 0xFF
    with pytest.raises(skyvis.ParseError):
        list(skyvis.replay(io.BytesIO(bytes(damaged)), engine=engine, on_error="raise"))
    list(skyvis.replay(BUNDLED_LOG, engine=engine, on_error="raise"))  # the earlier damage is not this log's


def test_a_stopped_replay_yields_every_epoch_the_engine_counted():
    """replay(stop=…) ends as at the end of the input: the rest of the chunk's epochs and the
    pending one come out, none counted and lost (the CLI's first Ctrl-C)."""
    data = read_bytes(BUNDLED_LOG) * 4
    engine, seen = skyvis.Engine(), []
    for ep in skyvis.replay(io.BytesIO(data), engine=engine, stop=lambda: len(seen) >= 1):
        seen.append(ep)
    total = len(list(skyvis.replay(io.BytesIO(data))))
    assert 1 < len(seen) < total
    assert len(seen) == engine.stats()["epochs"]
    with pytest.raises(TypeError, match="stop must be callable"):
        skyvis.replay(io.BytesIO(data), stop=True)


def test_ctrl_c_writes_every_epoch_the_counters_count(tmp_path):
    """The first SIGINT ends the replay at the next chunk: exit 130, and the JSON lines hold
    exactly the epochs the counters on stderr report (a KeyboardInterrupt dropped the rest of
    a 64 KiB chunk's epochs: 291 lines for 317 counted)."""
    import signal
    import time

    big = tmp_path / "big.ubx"
    big.write_bytes(read_bytes(BUNDLED_LOG) * 60)
    out = tmp_path / "out.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "skyvis.cli.stream", str(big), "-o", str(out), "--no-prescan"],
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120.0
    while proc.poll() is None and time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=120)[1].decode()
    lines = out.read_text().count("\n")
    counted = int(next(ln for ln in err.splitlines() if ln.startswith("epochs:")).split()[1].rstrip(","))
    assert proc.returncode == 130, err
    assert 0 < lines == counted < 60 * 75
    assert "Traceback" not in err
