# SPDX-License-Identifier: BSD-3-Clause
"""Real serial I/O through a pseudo-terminal pair: a writer replays a recorded log at its
recorded rate into the master end; skyvis-stream reads the slave end like a receiver's port."""
from __future__ import annotations

import json
import os
import pty
import struct
import subprocess
import sys
import time
import tty

import pytest

from conftest import BUNDLED_LOG, SHARED_UBX, read_bytes, reference_scan


def paced_chunks(data: bytes) -> list[tuple[float, bytes]]:
    """Split a log at its RXM-RAWX frames: (seconds after the first epoch, bytes of that epoch)."""
    rawx = [(off, struct.unpack("<d", payload[:8])[0])
            for off, cls, mid, payload in reference_scan(data, 8176) if (cls, mid) == (0x02, 0x15)]
    starts = [0] + [off for off, _tow in rawx[1:]] + [len(data)]
    t0 = rawx[0][1]
    return [(tow - t0, data[starts[k]:starts[k + 1]]) for k, (_off, tow) in enumerate(rawx)]


def test_serial_pty_same_epochs_as_file_then_loss_is_reported(tmp_path):
    source = SHARED_UBX / "f9_rawx_14s.ubx"
    data = read_bytes(source) if source.exists() else read_bytes(BUNDLED_LOG)
    if not source.exists():
        data = data[: reference_scan(data, 8176)[14 * 16][0]]  # bundled log: its first 14 epochs
    chunks = paced_chunks(data)
    assert len(chunks) == 14
    replay_file = tmp_path / "sent.ubx"
    replay_file.write_bytes(data)

    master, slave = pty.openpty()
    tty.setraw(slave)  # binary-clean line discipline before any byte is written
    port = os.ttyname(slave)
    live_file = tmp_path / "live.jsonl"  # a file, not a pipe: a full pipe would stall the reader
    cli = subprocess.Popen(
        [sys.executable, "-m", "skyvis.cli.stream", port, "--baudrate", "115200", "--timeout", "0.2",
         "--reconnect-timeout", "2", "-q", "-o", str(live_file)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        time.sleep(1.5)  # let the CLI open the port
        t_start = time.monotonic()
        for t, chunk in chunks:
            delay = t - (time.monotonic() - t_start)
            if delay > 0:
                time.sleep(delay)
            os.write(master, chunk)
        time.sleep(1.0)  # let the reader drain the pty before hanging up
        os.close(slave)
        os.close(master)
        t_closed = time.monotonic()
        _out, err = cli.communicate(timeout=30)
        elapsed = time.monotonic() - t_closed
    finally:
        if cli.poll() is None:
            cli.kill()
    err = err.decode()
    assert cli.returncode == 1, err
    assert "lost" in err and "Traceback" not in err
    assert elapsed >= 1.5  # it retried for the reconnect window before giving up

    live = [json.loads(line) for line in live_file.read_text().splitlines()]
    file_run = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", str(replay_file), "-q"],
                              capture_output=True, timeout=60)
    replayed = [json.loads(line) for line in file_run.stdout.decode().splitlines()]
    assert len(replayed) == 14
    assert [r["tow"] for r in live] == [r["tow"] for r in replayed]
    assert live == replayed


def test_ctrl_c_while_the_port_is_being_reconnected_ends_the_run(tmp_path):
    """A first Ctrl-C during the reconnect window ends the run (exit 130) instead of being held
    until the window runs out and reported as a lost port (exit 1)."""
    import signal

    master, slave = pty.openpty()
    tty.setraw(slave)
    cli = subprocess.Popen([sys.executable, "-m", "skyvis.cli.stream", os.ttyname(slave), "--timeout", "0.2",
                            "--reconnect-timeout", "60", "-o", str(tmp_path / "out.jsonl")],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        time.sleep(1.5)  # let the CLI open the port
        os.write(master, read_bytes(BUNDLED_LOG)[:3000])
        time.sleep(0.5)
        os.close(slave)
        os.close(master)  # the port goes
        assert b"reconnecting" in cli.stderr.readline()
        cli.send_signal(signal.SIGINT)
        err = cli.communicate(timeout=45)[1].decode()
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 130, err
    assert "not back within" not in err and "Traceback" not in err


def test_serial_missing_port_is_one_line_error():
    proc = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", "/dev/ttyDOESNOTEXIST0"],
                          capture_output=True, timeout=30)
    assert proc.returncode == 2
    err = proc.stderr.decode()
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("rate, expected", [("0", "--baudrate must be a positive"),
                                             ("2147483648", "cannot open serial port")])
def test_an_impossible_baud_rate_is_one_line_error(rate, expected):
    """A rate beyond a C int made pyserial raise OverflowError: a traceback and exit 1."""
    master, slave = pty.openpty()
    try:
        proc = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", os.ttyname(slave), "--baudrate", rate],
                              capture_output=True, timeout=30)
    finally:
        os.close(slave)
        os.close(master)
    err = proc.stderr.decode()
    assert proc.returncode == 2 and expected in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_stopped_serial_stream_flushes_its_pending_epoch():
    """stop=… ends the stream at the next read with the epoch the engine still held."""
    from skyvis.serial_source import open_serial

    import threading

    data = read_bytes(BUNDLED_LOG)[:20000]  # ~10 epochs
    master, slave = pty.openpty()
    tty.setraw(slave)
    # A pty holds ~4 KiB: the writer runs beside the reader.
    writer = threading.Thread(target=lambda: [os.write(master, data[k:k + 1024]) for k in range(0, len(data), 1024)],
                              daemon=True)
    try:
        seen: list = []
        stream = open_serial(os.ttyname(slave), timeout=0.2, stop=lambda: len(seen) >= 2)
        writer.start()
        for epoch in stream:
            seen.append(epoch)
        assert len(seen) == stream.engine.stats()["epochs"] >= 3
        assert stream.engine.flush() == []  # the pending one came out already
    finally:
        writer.join(timeout=10)
        os.close(slave)
        os.close(master)


def _serial_run(tmp_path, data: bytes, *args) -> list[dict]:
    """The log written at once into a pty; skyvis-stream on the other end until the port goes."""
    master, slave = pty.openpty()
    tty.setraw(slave)
    out = tmp_path / f"serial{len(list(tmp_path.iterdir()))}.jsonl"
    cli = subprocess.Popen([sys.executable, "-m", "skyvis.cli.stream", os.ttyname(slave), "--timeout", "0.2",
                            "--reconnect-timeout", "1", "-q", "-o", str(out), *args],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        time.sleep(1.5)
        for k in range(0, len(data), 4096):
            os.write(master, data[k:k + 4096])
            time.sleep(0.005)
        time.sleep(1.5)
        os.close(slave)
        os.close(master)
        _out, err = cli.communicate(timeout=30)
    finally:
        if cli.poll() is None:
            cli.kill()
    assert cli.returncode == 1 and "Traceback" not in err.decode(), err.decode()
    return [json.loads(line) for line in out.read_text().splitlines()]


def test_a_navigation_file_later_than_the_log_does_not_lock_out_its_own_sets(tmp_path):
    """Found in review: on a serial port --nav loaded every set, so sets broadcast later than the
    receiver's time (here G01 and G02 at 22:00 for a 14:28 log) refused the receiver's own as
    older and the two satellites were never used. The port now loads the sets nearest the
    computer's clock: a replayed log of another day takes none, and runs as without the file."""
    nav = (BUNDLED_LOG.with_suffix(".nav")).read_text().splitlines(keepends=True)
    late = []
    for k, line in enumerate(nav):
        if line.startswith(("G01 2026 04 13 16 00 00", "G02 2026 04 13 16 00 00")):
            line = line.replace(" 16 00 00", " 22 00 00")
        if k > 0 and nav[k - 3][:3] in ("G01", "G02") and nav[k - 3][4:20] == "2026 04 13 16 00":
            line = line.replace(" .144000000000D+06", " .165600000000D+06", 1)  # toe: Monday 22:00
        late.append(line)
    late_nav = tmp_path / "late.nav"
    late_nav.write_text("".join(late))
    assert late_nav.read_text().count(" 22 00 00") == 2 and late_nav.read_text().count(".165600000000D+06") == 2
    data = read_bytes(BUNDLED_LOG)

    def used_g01_g02(records):
        return sum(any(s["gnss"] == "GPS" and s["sv"] in (1, 2) and s["used"] for s in r["sats"]) for r in records)

    plain = _serial_run(tmp_path, data)
    with_nav = _serial_run(tmp_path, data, "--nav", str(late_nav))
    assert len(plain) == len(with_nav) == 75
    assert used_g01_g02(plain) > 20
    assert used_g01_g02(with_nav) == used_g01_g02(plain)
