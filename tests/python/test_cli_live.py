# SPDX-License-Identifier: BSD-3-Clause
"""skyvis-stream as a stage of a live pipeline: output per epoch, Ctrl-C on a silent pipe, a
reader or a stderr that goes away, a disk that fills at the end (found in an operator's review)."""
from __future__ import annotations

import io
import os
import select
import signal
import subprocess
import sys
import time

import pytest
from pyubx2 import UBX_PROTOCOL, UBXReader

from conftest import BUNDLED_LOG, read_bytes

CLI = [sys.executable, "-m", "skyvis.cli.stream"]


def _env():
    env = dict(os.environ)
    env.pop("PYTHONUNBUFFERED", None)  # an operator's shell does not set it
    return env


def _read_until(stream, enough, seconds: float) -> str:
    """What arrives on a pipe until enough(text) or `seconds` have passed."""
    got, deadline = b"", time.monotonic() + seconds
    while time.monotonic() < deadline and not enough(got.decode(errors="replace")):
        if select.select([stream], [], [], 0.05)[0]:
            chunk = os.read(stream.fileno(), 1 << 16)
            if not chunk:
                break
            got += chunk
    return got.decode(errors="replace")


def _counted_epochs(err: str) -> int:
    return int(next(ln for ln in err.splitlines() if ln.startswith("epochs:")).split()[1].rstrip(","))


@pytest.mark.parametrize("fmt", ["nmea", "csv", "jsonl"])
def test_each_epoch_is_written_while_the_input_is_still_open(fmt):
    # A third of the log, then the pipe stays open and silent: its epochs must come out now,
    # not at the end of the input (NMEA's small lines waited in an 8 KB buffer till EOF; this
    # log's JSON lines are longer than that buffer, so jsonl passed before too: a guard).
    sent = read_bytes(BUNDLED_LOG)[: len(read_bytes(BUNDLED_LOG)) // 3]
    # Every epoch but the last is complete (the log has no NAV-EOE: an epoch ends at the next
    # RXM-RAWX), counted by pyubx2.
    reader = UBXReader(io.BytesIO(sent), protfilter=UBX_PROTOCOL)
    complete = sum(1 for _raw, msg in reader if msg is not None and msg.identity == "RXM-RAWX") - 1
    proc = subprocess.Popen([*CLI, "-", "--format", fmt, "-q"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_env())
    try:
        proc.stdin.write(sent)
        proc.stdin.flush()
        epochs = {"nmea": lambda text: text.count("GGA,"),
                  "csv": lambda text: len({ln.split(",")[1] for ln in text.splitlines()[1:] if ln.count(",") > 20}),
                  "jsonl": lambda text: text.count("\n")}[fmt]
        early = _read_until(proc.stdout, lambda text: epochs(text) >= complete, 30.0)
        assert complete > 10 and epochs(early) >= complete, early[-300:]
    finally:
        proc.kill()
        proc.communicate()


def test_ctrl_c_ends_a_silent_pipe_with_its_epochs_written(tmp_path):
    # The upstream stays open but sends nothing: the first SIGINT must still end the input
    # (it waited in a blocked read until a second one).
    out = tmp_path / "out.jsonl"
    proc = subprocess.Popen([*CLI, "-", "-o", str(out)], stdin=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    proc.stdin.write(read_bytes(BUNDLED_LOG)[:80000])
    proc.stdin.flush()
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.05)
    time.sleep(1.5)  # all of it decoded: the tool now waits on the silent pipe
    proc.send_signal(signal.SIGINT)
    t = time.monotonic()
    try:
        rc = proc.wait(timeout=10)
    finally:
        proc.kill()
    err = proc.stderr.read().decode()
    assert rc == 130 and time.monotonic() - t < 5.0, err
    assert 0 < out.read_text().count("\n") == _counted_epochs(err)


def test_two_quick_ctrl_c_keep_every_counted_epoch(tmp_path):
    # A second SIGINT a millisecond after the first dropped the epochs of the chunk being
    # decoded (162 lines for 167 counted).
    big = tmp_path / "big.ubx"
    big.write_bytes(read_bytes(BUNDLED_LOG) * 40)
    out = tmp_path / "out.jsonl"
    proc = subprocess.Popen([*CLI, str(big), "-o", str(out), "--no-prescan"], stderr=subprocess.PIPE, env=_env())
    deadline = time.monotonic() + 120.0
    while proc.poll() is None and time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.001)
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=120)[1].decode()
    assert proc.returncode == 130, err
    assert 0 < out.read_text().count("\n") == _counted_epochs(err) < 40 * 75
    assert "Traceback" not in err


def test_a_closed_stderr_does_not_stop_the_run(tmp_path):
    # `2>&-`: sys.stderr is None; the run crashed before its first line, with exit 1.
    proc = subprocess.run([*CLI, str(BUNDLED_LOG)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                          env=_env(), timeout=300, preexec_fn=lambda: os.close(2))
    assert proc.returncode == 0
    assert proc.stdout.count(b"\n") == 75


def test_a_reader_that_goes_away_ends_the_run_quietly_with_0():
    # `| head -1`, started as `python -m` (it died of SIGPIPE, 141) or as the console script.
    for fmt in ("jsonl", "nmea", "summary"):
        proc = subprocess.run(f"{' '.join(CLI)} {BUNDLED_LOG} --format {fmt} | head -c 10 >/dev/null; "
                              "echo ${PIPESTATUS[0]} >&2", shell=True, executable="/bin/bash",
                              capture_output=True, env=_env(), timeout=300)
        lines = proc.stderr.decode().strip().splitlines()
        assert lines[-1] == "0", lines
        assert "Traceback" not in proc.stderr.decode() and "Exception ignored" not in proc.stderr.decode()

def test_a_stderr_reader_that_goes_away_leaves_the_output_complete(tmp_path):
    # stderr's reader gone before the counters (exit 120 before): still 0, every epoch written.
    out = tmp_path / "out.jsonl"
    proc = subprocess.run(f"{' '.join(CLI)} {BUNDLED_LOG} -o {out} 2>&1 | true; echo ${{PIPESTATUS[0]}}",
                          shell=True, executable="/bin/bash", capture_output=True, env=_env(), timeout=300)
    assert proc.stdout.decode().strip() == "0"
    assert out.read_text().count("\n") == 75


def test_ctrl_c_while_a_fifo_waits_for_its_writer_stops_at_once(tmp_path):
    # open() of a FIFO blocks until a writer comes: nothing is read yet, so the first SIGINT
    # ends the run (it took three: the first two only asked the unopened source to stop).
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    proc = subprocess.Popen([*CLI, str(fifo), "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    wchan, deadline = f"/proc/{proc.pid}/wchan", time.monotonic() + 30.0
    while time.monotonic() < deadline and proc.poll() is None:  # until it blocks in the FIFO's open()
        try:
            with open(wchan) as f:
                where = f.read().strip()
        except OSError:
            where = "0"
        if where == "wait_for_partner":
            break
        if where == "0" and time.monotonic() > deadline - 25.0:  # no wchan to read: 5 s must do
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert out == b"" and b"Traceback" not in err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("fmt", ["summary", "jsonl"])
def test_a_full_disk_at_the_end_is_one_error_line_and_exit_2(fmt):
    # The summary is written at the end only: its failure came at exit, as exit 120 and an
    # "Exception ignored" traceback after the error line (jsonl, failing at its first epoch,
    # was right before too: a guard).
    with open("/dev/full", "w") as full:
        proc = subprocess.run([*CLI, str(BUNDLED_LOG), "--format", fmt, "-q"], stdout=full, stderr=subprocess.PIPE,
                              env=_env(), timeout=300)
    err = proc.stderr.decode().strip().splitlines()
    assert proc.returncode == 2
    assert err == ["skyvis-stream: error: cannot write to standard output: No space left on device"]


def test_an_output_path_naming_a_missing_directory_says_so(tmp_path):
    proc = subprocess.run([*CLI, str(BUNDLED_LOG), "-o", f"{tmp_path}/nope/"], capture_output=True, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.decode().strip() == f"skyvis-stream: error: cannot write {tmp_path}/nope/: No such directory " \
                                           f"{tmp_path}/nope"


def test_subframes_that_complete_no_ephemeris_are_not_called_absent(tmp_path):
    # The first 20 kB of the log hold RXM-SFRBX frames but no whole ephemeris: the warning said
    # "(no RXM-SFRBX)".
    cut = tmp_path / "cut.ubx"
    cut.write_bytes(read_bytes(BUNDLED_LOG)[:20000])
    proc = subprocess.run([*CLI, str(cut), "-q"], capture_output=True, timeout=300)
    err = proc.stderr.decode()
    assert proc.returncode == 0
    assert "no RXM-SFRBX" not in err and "RXM-SFRBX frames complete none" in err
