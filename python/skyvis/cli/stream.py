# SPDX-License-Identifier: BSD-3-Clause
"""skyvis-stream: run the engine on a UBX log, a RINEX 3 observation file, stdin or a serial
receiver and write one record per epoch (JSON lines, CSV, NMEA or a summary), optionally plots.

Exit codes: 0 success; 1 the serial port was lost and did not come back; 2 bad input or
arguments (missing path, directory, no UBX frames, unreadable file); 130 interrupted.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import io
import os
import re
import signal
import stat
import sys
from typing import IO, Optional

from skyvis import __version__
from skyvis.cli.progress import Progress
from skyvis.engine import CLASSIFIERS, MODES, SKYMASK_METHODS, WEIGHTINGS, Engine, systems_mask
from skyvis.errors import SerialLost, SkyvisError
from skyvis.output import CsvWriter, JsonLinesWriter, NmeaEpochWriter, SummaryWriter, epoch_record, format_counters
from skyvis.plot import PLOT_FILES, SYSTEM_LETTERS
from skyvis.replay import is_rinex_obs, replay
from skyvis.serial_source import DEFAULT_BAUDRATE, DEFAULT_RECONNECT_S, open_serial
from skyvis.sim.truth import MEDIAN_EPOCHS

PROG = "skyvis-stream"
EXIT_OK, EXIT_LOST, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


def _is_serial(source: str) -> bool:
    if re.fullmatch(r"COM\d+", source, re.IGNORECASE) or re.match(r"^[a-z0-9+]+://", source):
        return True
    try:
        return stat.S_ISCHR(os.stat(source).st_mode) and not source.startswith("/dev/std")
    except OSError:
        return source.startswith("/dev/tty")  # a port that is unplugged right now


def _positive(value: str) -> float:
    v = float(value)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, not {value}")
    return v


def _timeout(value: str) -> float:
    v = float(value)
    if not 0 < v <= 3600:  # 0 would poll the port in a busy loop
        raise argparse.ArgumentTypeError(f"must be in (0, 3600] seconds, not {value}")
    return v


def _systems(value: str) -> str:
    try:
        systems_mask(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value.upper()


class _Parser(argparse.ArgumentParser):
    """Argument errors as the one line every other error gets (no usage block)."""

    argv: list[str] = []  # what parse_args was given, for the hint below

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        self.argv = list(sys.argv[1:] if args is None else args)
        return super().parse_args(args, namespace)

    def error(self, message: str) -> None:
        if "required: source" in message and any(a in self.argv for a in ("--nav", "--tle")):
            message += " (--nav and --tle take every file after them: put the source first, or end the list with --)"
        sys.stderr.write(f"{PROG}: error: {message} (see --help)\n")
        sys.exit(EXIT_INPUT)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Stream u-blox UBX (file, .ubx.gz, stdin '-', or serial port) or a RINEX 3 observation file "
                    "through skyvis.",
    )
    p.add_argument("source", help="UBX log (.ubx, .ubx.gz), RINEX 3 observation file, '-' for stdin, "
                                  "or a serial port / pyserial URL")
    p.add_argument("--format", choices=["jsonl", "csv", "csv-meas", "nmea", "summary"], default="jsonl",
                   help="output: jsonl (one object per epoch), csv (one row per satellite), csv-meas (one row "
                        "per signal), nmea (GGA+GSA+GSV+RMC), summary (default jsonl)")
    p.add_argument("--nav", nargs="+", action="extend", metavar="FILE", default=[],
                   help="RINEX 3 navigation files: the sets nearest each epoch are used (a serial port: "
                        "those nearest the computer's clock); repeatable")
    p.add_argument("--mode", choices=MODES, default="wls", help="solver: ls (equal weights), wls (default) or wls-ne (WLS without the satellites classified NLOS)")
    p.add_argument("--weighting", choices=WEIGHTINGS,
                   help="WLS weights: cn0-elevation (Realini & Reguzzoni, default) or elevation (RTKLIB model)")
    p.add_argument("--elevation-mask", type=float, default=10.0, metavar="DEG",
                   help="satellites below are not used in the solution (default 10)")
    p.add_argument("--systems", default="GRECJ", type=_systems,
                   help="constellations to use, RINEX letters: G GPS, R GLONASS, E Galileo, C BeiDou, J QZSS "
                        "(default GRECJ)")
    p.add_argument("--no-raim", action="store_true", help="no chi-square fault detection and exclusion")
    p.add_argument("--classifier", choices=CLASSIFIERS, default="cn0",
                   help="LOS/NLOS classifier: cn0 (C/N0 threshold, paper 000 eq. 9; default), svm (RBF SVM on "
                        "C/N0, elevation, normalised residual, pseudorange-rate consistency) or none")
    p.add_argument("--svm-model", metavar="FILE",
                   help="SVM model for --classifier svm (default: the model shipped with skyvis)")
    p.add_argument("--cn0-threshold", type=float, metavar="DBHZ",
                   help="C/N0 below which a signal is NLOS for --classifier cn0 (default 35 dB-Hz)")
    p.add_argument("--cn0-threshold-signal", action="append", default=[], metavar="GNSS:SIG=DBHZ",
                   help="threshold of one signal, e.g. GPS:L2CL=30 (repeatable)")
    p.add_argument("--skymask", choices=SKYMASK_METHODS,
                   help="skymask estimator from the labelled satellites: spline (paper 000, default), svm "
                        "(paper 001), combined (the mean of the two boundaries) or off (the default with "
                        "--classifier none: nothing is labelled)")
    p.add_argument("--skymask-window", type=float, metavar="S",
                   help="accumulate the satellites of the last S seconds for the skymask (default 0: each "
                        "epoch on its own; a fix that moves resets the window)")
    p.add_argument("--skymask-label-margin", type=float, metavar="SCORE",
                   help="leave satellites whose classifier score is within SCORE of the decision out of the "
                        "skymask (default: 5 dB for --classifier cn0, 0 for svm)")
    p.add_argument("--skymask-param", action="append", default=[], metavar="KEY=VALUE",
                   help="estimator parameter, e.g. p=1e-6 (spline) or sigma_deg=10 (svm); combined takes "
                        "either's (repeatable; names in skyvis.skymask)")
    p.add_argument("--truth", metavar="FILE",
                   help="simulator truth of this log (.truth.jsonl): the skyplot draws its true skymask at the "
                        "epoch of the estimate it draws (the last), or warns and leaves it out when the file is the "
                        "truth of another time or place; --tle labels LEO satellites by each epoch's own truth "
                        "(there another time or place is an error)")
    p.add_argument("--tle", nargs="+", action="extend", metavar="FILE", default=[],
                   help="two-line element files: LEO satellites (SGP4) join the skymask as extra points; their "
                        "visibility comes from --truth (receivers do not measure LEO yet)")
    p.add_argument("--tle-time", metavar="UTC",
                   help="UTC of the LEO sky at the first epoch, e.g. 2024-07-16T12:00:00Z (default: the truth "
                        "file's LEO time, else the log's own time; element sets more than 30 days from it are "
                        "an error)")
    p.add_argument("--tle-max", type=int, metavar="N",
                   help="LEO points per epoch at most (the subset spread most evenly over the sky; default 200)")
    p.add_argument("--no-prescan", action="store_true",
                   help="for a UBX file: do not read its navigation data in a first pass (then early epochs "
                        "wait for ephemerides as a live receiver does)")
    p.add_argument("--plot", metavar="DIR", help="write skyplot.png and position.png into DIR at the end")
    p.add_argument("--reference", metavar="FILE",
                   help="reference trajectory CSV (week,tow,lat,lon,h or headered tow/lat/lon/height) for "
                        "the error plot")
    p.add_argument("-o", "--output", help="write to FILE instead of stdout")
    p.add_argument("--baudrate", type=int, help=f"serial baud rate (default {DEFAULT_BAUDRATE})")
    p.add_argument("--timeout", type=_timeout, help="serial read timeout [s] (default 1)")
    p.add_argument(
        "--reconnect-timeout", type=_positive,
        help=f"how long to retry a lost serial port before exiting [s] (default {DEFAULT_RECONNECT_S:g})",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")
    p.add_argument("-q", "--quiet", action="store_true", help="no counters on stderr at the end")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return p


def _signal_thresholds(specs: list[str]) -> dict:
    """{(gnssId, sigId): dB-Hz} from "GPS:L2CL=30" items (names as in the outputs)."""
    from skyvis import _core

    out = {}
    for spec in specs:
        try:
            sig_part, value = spec.split("=")
            gnss, sig = sig_part.split(":")
            threshold = float(value)
        except ValueError:
            raise SkyvisError(f"--cn0-threshold-signal {spec!r}: expected GNSS:SIGNAL=DBHZ, e.g. GPS:L2CL=30") from None
        if not 0.0 <= threshold <= 100.0:
            raise SkyvisError(f"--cn0-threshold-signal {spec!r}: the threshold must be in [0, 100] dB-Hz")
        ids = [(g, k) for g in range(8) for k in range(16)
               if _core.gnss_name(g).lower() == gnss.lower() and _core.signal_name(g, k).lower() == sig.lower()]
        if not ids:
            raise SkyvisError(f"--cn0-threshold-signal {spec!r}: no signal {sig!r} of {gnss!r}")
        if ids[0] in out:  # the last would win silently
            name = f"{_core.gnss_name(ids[0][0])}:{_core.signal_name(*ids[0])}"
            raise SkyvisError(f"--cn0-threshold-signal {spec!r}: {name} is given twice")
        out[ids[0]] = threshold
    return out


#: Estimator parameters whose values are names, not numbers.
_TEXT_PARAMS = ("readout",)


def _skymask_params(specs: list[str]) -> dict:
    """{name: float, or str for _TEXT_PARAMS} from "KEY=VALUE" items."""
    out = {}
    for spec in specs:
        key, sep, value = spec.partition("=")
        key = key.strip()
        try:
            if not sep:
                raise ValueError
            if key in out:
                raise SkyvisError(f"--skymask-param {key} is given twice: give each parameter once")
            out[key] = value.strip() if key in _TEXT_PARAMS else float(value)
        except ValueError:
            raise SkyvisError(f"--skymask-param {spec!r}: expected KEY=NUMBER, e.g. p=1e-6 "
                              "(or readout=crossing|p-band)") from None
    return out


def _read_truth(path: str):
    """The simulator truth file: every epoch's time, position and true skymask (skyvis.sim.truth)."""
    from skyvis.sim.truth import SimTruth

    try:
        return SimTruth(path)
    except OSError as exc:
        raise SkyvisError(f"cannot read truth {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise SkyvisError(str(exc)) from None


def _leo_source(args: argparse.Namespace, truth):
    from skyvis.gpstime import parse_utc, utc_to_gps
    from skyvis.leo_source import LeoSkySource
    from skyvis.sim.leo import load_tles
    from skyvis.sim.simulator import LEAP_S

    if truth is None:
        raise SkyvisError("--tle needs --truth FILE (a skyvis-sim .truth.jsonl): no receiver here measures LEO "
                          "signals, so their visibility comes from the simulator's city model; on a real log "
                          "there is none to take")
    if args.tle_max is None:
        args.tle_max = 200
    if args.tle_max < 1:
        raise SkyvisError(f"--tle-max must be >= 1, not {args.tle_max}")
    leo_time = truth.leo_time_s
    if args.tle_time:
        try:
            week, tow = utc_to_gps(parse_utc(args.tle_time), LEAP_S)
        except ValueError:
            raise SkyvisError(f"--tle-time {args.tle_time!r}: expected ISO 8601 UTC, e.g. 2024-07-16T12:00:00Z") from None
        leo_time = week * 604800.0 + tow
    try:
        tles = load_tles(args.tle)
    except (OSError, ValueError) as exc:
        raise SkyvisError(f"--tle: {exc}") from None
    try:
        # Visibility from the truth epoch of each log epoch (a moving receiver's changes), which
        # also refuses a truth file of another time or place.
        return LeoSkySource(tles, truth.mask_at, leo_time_s=leo_time, max_points=args.tle_max)
    except ValueError as exc:
        raise SkyvisError(f"--tle: {exc}") from None


def _error(message: str) -> None:
    sys.stderr.write(f"{PROG}: error: {message}\n")


def _open_output(path: Optional[str]) -> IO[str]:
    if path is None or path == "-":
        if sys.stdout is None:
            raise SkyvisError("standard output is closed: give -o FILE")
        return sys.stdout
    try:
        return open(path, "w", encoding="utf-8", newline="")
    except OSError as exc:
        raise SkyvisError(f"cannot write {path}: {exc.strerror}") from None


def _input_paths(args: argparse.Namespace) -> list[str]:
    paths = [args.source, *args.nav, *args.tle, args.truth, args.reference, args.svm_model]
    return [p for p in paths if p and p != "-"]


def _check_output(args: argparse.Namespace) -> None:
    """Before the replay (the file itself is opened at the first record): -o must be writable,
    and not one of the inputs, which opening it would truncate."""
    if not args.output or args.output == "-":
        return
    if os.path.isdir(args.output):
        raise SkyvisError(f"cannot write {args.output}: Is a directory")
    if args.output.endswith(("/", os.sep)):  # names a directory that is not there
        raise SkyvisError(f"cannot write {args.output}: No such directory {os.path.abspath(args.output)}")
    parent = os.path.dirname(os.path.abspath(args.output))
    if not os.path.isdir(parent):
        raise SkyvisError(f"cannot write {args.output}: No such directory {parent}")
    if not os.access(args.output if os.path.exists(args.output) else parent, os.W_OK):
        raise SkyvisError(f"cannot write {args.output}: Permission denied")
    if args.plot:  # the plots are written after the output, over it
        for name in PLOT_FILES:
            if os.path.normcase(os.path.realpath(args.output)) == os.path.normcase(
                    os.path.realpath(os.path.join(args.plot, name))):
                raise SkyvisError(f"-o {args.output} is the plot {name} of --plot {args.plot}: "
                                  "refusing to overwrite it")
    if not os.path.exists(args.output):
        return
    if args.source == "-" and sys.stdin is not None:  # `skyvis-stream - -o log.ubx < log.ubx`
        try:
            same = os.path.samestat(os.fstat(sys.stdin.fileno()), os.stat(args.output))
        except (OSError, ValueError, io.UnsupportedOperation):
            same = False
        if same:
            raise SkyvisError(f"-o {args.output} is the file on standard input: refusing to overwrite it")
    for path in _input_paths(args):
        try:
            same = os.path.samefile(args.output, path)
        except OSError:
            continue
        if same:
            raise SkyvisError(f"-o {args.output} is the input {path}: refusing to overwrite it")


def _skymask_options_given(args: argparse.Namespace) -> list[str]:
    """The skymask options the user gave (an estimator other than off included)."""
    return [name for name, on in (("--skymask " + str(args.skymask), args.skymask not in (None, "off")),
                                  ("--skymask-window", args.skymask_window is not None),
                                  ("--skymask-label-margin", args.skymask_label_margin is not None),
                                  ("--skymask-param", bool(args.skymask_param)), ("--tle", bool(args.tle)))
            if on]


def _check_options(args: argparse.Namespace, serial_mode: bool) -> None:
    """Options that would have no effect with the others given are errors, not ignored."""
    if args.format == "nmea" and not args.plot:  # NMEA sentences carry no skymask
        given = _skymask_options_given(args)
        if given:
            raise SkyvisError(f"{given[0]} has no effect on --format nmea (its sentences carry no skymask): "
                              "add --plot DIR to draw it, or leave it out")
    if args.format == "nmea" and not args.plot and args.mode != "wls-ne":  # nor LOS/NLOS labels
        given = [name for name, on in (("--classifier svm", args.classifier == "svm"),
                                       ("--cn0-threshold", args.cn0_threshold is not None),
                                       ("--cn0-threshold-signal", bool(args.cn0_threshold_signal))) if on]
        if given:
            raise SkyvisError(f"{given[0]} has no effect on --format nmea (its sentences carry no LOS/NLOS "
                              "labels; they reach the fix only with --mode wls-ne): add --mode wls-ne or --plot DIR, "
                              "or leave it out")
    if args.classifier == "none":  # the skymask takes the classifier's labels: without, nothing
        given = _skymask_options_given(args)
        if given:
            raise SkyvisError(f"{given[0]} needs LOS/NLOS labels: not with --classifier none")
        args.skymask = "off"
    elif args.skymask is None:
        args.skymask = "spline"
    if args.classifier != "cn0":
        if args.cn0_threshold is not None:
            raise SkyvisError(f"--cn0-threshold applies to --classifier cn0, not {args.classifier}")
        if args.cn0_threshold_signal:
            raise SkyvisError(f"--cn0-threshold-signal applies to --classifier cn0, not {args.classifier}")
    if args.skymask == "off":
        for given, name in ((args.skymask_window is not None, "--skymask-window"),
                            (args.skymask_label_margin is not None, "--skymask-label-margin"),
                            (bool(args.tle), "--tle")):
            if given:
                raise SkyvisError(f"{name} needs a skymask estimator, not --skymask off")
    if args.reference and not args.plot:
        raise SkyvisError("--reference is drawn in the error plot: it needs --plot DIR")
    if args.truth and not (args.plot or args.tle):
        raise SkyvisError("--truth does nothing here: it is read only with --plot (to draw the true skymask) "
                          "or --tle (for the LEO satellites' visibility); add one of them, or leave --truth out")
    if args.tle_max is not None and not args.tle:
        raise SkyvisError("--tle-max needs --tle")
    for given, name in ((args.baudrate, "--baudrate"), (args.timeout, "--timeout"),
                        (args.reconnect_timeout, "--reconnect-timeout")):
        if given is not None and not serial_mode:
            raise SkyvisError(f"{name} applies to a serial port, not {args.source}")
    if args.baudrate is not None and args.baudrate <= 0:
        raise SkyvisError(f"--baudrate must be a positive number of bits per second, not {args.baudrate}")
    if args.timeout is None:
        args.timeout = 1.0
    if args.reconnect_timeout is None:
        args.reconnect_timeout = DEFAULT_RECONNECT_S
    if args.mode == "ls" and args.weighting is not None:
        raise SkyvisError("--weighting sets the WLS weights: --mode ls weighs every measurement equally")
    if args.weighting is None:
        args.weighting = "cn0-elevation"
    if args.no_prescan and (serial_mode or args.source == "-" or is_rinex_obs(args.source)):
        raise SkyvisError("--no-prescan applies to a UBX file (streams and RINEX files have no first pass)")


class _StopOnInterrupt:
    """The first Ctrl-C asks the source to end as at the end of its input, so every epoch the
    engine has already counted is written (a KeyboardInterrupt would drop the rest of a chunk's
    epochs); every source polls it, a silent pipe too, so the input ends within a read timeout.
    A second one asks the same and to skip what would follow the input (the plots), still
    without dropping an epoch; a third interrupts at once, and so does the first before the
    source is read at all (an open() waiting for a FIFO's writer). Only over Python's own default
    handler: an ignored SIGINT (a background job of a script) stays ignored, and a host's own
    handler stays its own; inert off the main thread (no signal handlers there)."""

    def __init__(self) -> None:
        self.requested = False
        self.hurry = False  # the second Ctrl-C
        self.asked = False  # the source has asked (it is being read)
        self._previous = None

    def __enter__(self) -> "_StopOnInterrupt":
        self._previous = None
        try:
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                self._previous = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread
            pass
        return self

    def _handle(self, signum, frame) -> None:
        if not self.asked:  # nothing read yet (a FIFO waiting for its writer): nothing to keep
            raise KeyboardInterrupt
        if self.requested:
            self.hurry = True
            signal.signal(signal.SIGINT, self._previous)
        self.requested = True

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)

    def __call__(self) -> bool:
        self.asked = True
        return self.requested


class _Output:
    """The output file, opened at the first record: an input that fails before it leaves an
    existing file as it was. Write errors (disk full, a closed pipe aside) are one-line errors."""

    def __init__(self, args: argparse.Namespace) -> None:
        self._args = args
        self.out: Optional[IO[str]] = None
        self.writer = None

    def _guard(self, fn, *a, **kw):
        try:
            return fn(*a, **kw)
        except BrokenPipeError:
            raise
        except OSError as exc:
            if self.out is sys.stdout:  # what stays in its buffer would fail again at exit
                _discard(sys.stdout)
            raise SkyvisError(f"cannot write {self._args.output or 'to standard output'}: "
                              f"{exc.strerror or exc}") from None

    def _open(self):
        if self.writer is None:
            self.out = _open_output(self._args.output)
            self.writer = _writer(self._args.format, self.out)
        return self.writer

    def write(self, epoch) -> None:
        def write_now():  # each epoch out as it is decoded: a live reader waits for no block
            self._open().write(epoch)
            self.out.flush()

        self._guard(write_now)

    def finish(self, engine: Engine) -> None:
        self._guard(lambda: _finish(self._open(), engine, self._args))
        self._guard(self.out.flush)  # stdout too: a full disk said here, not at exit
        if self.out is not None and self.out is not sys.stdout:
            out, self.out = self.out, None
            self._guard(out.close)

    def close(self) -> None:
        if self.out is not None and self.out is not sys.stdout:
            try:
                self.out.close()
            except OSError:
                pass


def _warn_damaged_inputs(engine: Engine, args: argparse.Namespace) -> None:
    """Records of RINEX inputs that were skipped (the UBX counters cover the log itself); shown
    with --quiet too, which silences the counters only."""
    for path, counts in engine.input_damage.items():
        if counts.get("gzip_stream_ended_early"):
            sys.stderr.write(f"{PROG}: warning: {path}: the gzip stream ends early; the frames before the cut "
                             "were used\n")
            continue
        what = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in counts.items() if k != "first_error_line")
        where = f", the first at line {counts['first_error_line']}" if counts.get("first_error_line") else ""
        sys.stderr.write(f"{PROG}: warning: {path}: damaged input skipped ({what}{where})\n")


_SYSTEM_NAMES = {letter: name for name, letter in SYSTEM_LETTERS.items()}  # --systems letter → name


def _warn_unused_inputs(engine: Engine, args: argparse.Namespace, serial_mode: bool, measured_systems) -> None:
    """Inputs that gave nothing, said once each on stderr (shown with --quiet too). A log of
    frames without one RXM-RAWX epoch is a warning, not an error: its summary (the frames it
    holds) is still what was asked for."""
    stats = engine.stats()
    if not serial_mode and stats["frames"] > 0 and stats["epochs"] == 0:
        kinds = ", ".join(f"{name} {n}" for _, _, name, n in sorted(stats["messages"], key=lambda m: -m[3])[:4])
        sys.stderr.write(f"{PROG}: warning: {args.source} holds no UBX-RXM-RAWX epoch ({stats['frames']} frames: "
                         f"{kinds}): skyvis needs the receiver's raw measurements (enable RXM-RAWX)\n")
    for path in args.nav or ():
        if not engine.nav_same_day.get(os.fspath(path), True):
            sys.stderr.write(f"{PROG}: warning: --nav {path} holds no ephemeris within a day of the log "
                             "(another day's file?): nothing of it was used, its header's ionosphere neither\n")
    for path, codes in engine.input_unread.items():
        sys.stderr.write(f"{PROG}: warning: {path}: observation codes no skyvis signal reads, not used: "
                         f"{' '.join(codes)}\n")
    if not serial_mode and stats["frames"] == 0 and stats["epochs"] == 0 and is_rinex_obs(args.source):
        sys.stderr.write(f"{PROG}: warning: {args.source} holds no observation epoch\n")
    counts = engine.ephemeris_count()
    if any(counts.values()):  # systems measured that no ephemeris serves (none at all: said below)
        from skyvis import _core

        selected = {_SYSTEM_NAMES[c] for c in (args.systems or "GRECJ").upper() if c in _SYSTEM_NAMES}
        names = {_core.gnss_name(g) for g in measured_systems}
        for name in sorted(n for n in names & selected if counts.get(n, 1) == 0):
            sys.stderr.write(f"{PROG}: warning: {name} measurements but no {name} ephemeris in "
                             f"{'the --nav files' if args.nav else 'the log'}: {name} is not used\n")
    if stats["epochs"] > 0 and stats["epochs_with_fix"] == 0 and not any(counts.values()):
        hint = "" if args.nav else ": give --nav with RINEX navigation files of the log's day"
        sfrbx = sum(n for _, _, name, n in stats["messages"] if name == "RXM-SFRBX")
        where = ("the observation file" if stats["frames"] == 0 else "the log (no RXM-SFRBX)" if sfrbx == 0
                 else f"the log (its {sfrbx} RXM-SFRBX frames complete none: a set takes 18-36 s of them)")
        where += " nor in the --nav files" if args.nav else ""
        sys.stderr.write(f"{PROG}: warning: no broadcast ephemeris for any satellite in {where}{hint}; "
                         "no epoch has a position\n")


def _finish(writer, engine: Engine, args: argparse.Namespace) -> None:
    stats = engine.stats()
    if isinstance(writer, SummaryWriter):
        writer.close(source_name=args.source, stats=stats, mon_ver=engine.mon_ver())
    else:
        writer.close()
        if not args.quiet:
            sys.stderr.write(format_counters(stats))


def _writer(fmt: str, out: IO[str]):
    if fmt == "csv":
        return CsvWriter(out)
    if fmt == "csv-meas":
        return CsvWriter(out, rows="meas")
    return {"jsonl": JsonLinesWriter, "nmea": NmeaEpochWriter, "summary": SummaryWriter}[fmt](out)


def run(args: argparse.Namespace) -> int:
    serial_mode = _is_serial(args.source)
    _check_options(args, serial_mode)
    _check_output(args)
    if not -90.0 <= args.elevation_mask < 90.0:
        raise SkyvisError(f"--elevation-mask must be in [-90, 90) degrees, not {args.elevation_mask:g}")
    if args.svm_model and args.classifier != "svm":
        raise SkyvisError("--svm-model needs --classifier svm")
    try:
        engine = Engine(mode=args.mode, weighting=args.weighting, elevation_mask_deg=args.elevation_mask,
                        systems=args.systems, raim=not args.no_raim, classifier=args.classifier,
                        cn0_threshold=35.0 if args.cn0_threshold is None else args.cn0_threshold,
                        cn0_thresholds=_signal_thresholds(args.cn0_threshold_signal), svm_model=args.svm_model,
                        skymask=args.skymask, skymask_params=_skymask_params(args.skymask_param),
                        skymask_window_s=args.skymask_window or 0.0, skymask_label_margin=args.skymask_label_margin)
    except ValueError as exc:
        raise SkyvisError(str(exc)) from None
    if args.plot:  # fail before a long replay, not after it
        try:
            os.makedirs(args.plot, exist_ok=True)
        except OSError as exc:
            raise SkyvisError(f"cannot create plot directory {args.plot}: {exc.strerror or exc}") from None
        if not os.access(args.plot, os.W_OK):
            raise SkyvisError(f"plot directory {args.plot} is not writable")
    reference = None
    if args.reference:
        from skyvis.plot import load_reference

        try:
            reference = load_reference(args.reference)
        except (OSError, ValueError) as exc:
            raise SkyvisError(f"cannot read reference {args.reference}: {exc}") from None
    truth = _read_truth(args.truth) if args.truth else None
    if args.tle:
        engine.set_sky_point_source(_leo_source(args, truth))
    elif args.tle_time:
        raise SkyvisError("--tle-time needs --tle")
    progress = None
    if not serial_mode and not args.no_progress and args.source != "-" and sys.stderr.isatty():
        progress = Progress()
    stop = _StopOnInterrupt()
    if serial_mode:
        # A live receiver's epochs are now: the sets nearest the computer's clock (every set
        # would leave sets later than a replayed log's time, which refuse its own as older).
        from skyvis.gpstime import gps_minus_utc, utc_to_gps
        from skyvis.replay import load_nav_files

        now = _dt.datetime.now(_dt.timezone.utc)
        week, tow = utc_to_gps(now, 18)
        week, tow = utc_to_gps(now, gps_minus_utc(week, tow) or 18)
        load_nav_files(engine, args.nav, week * 604800.0 + tow)
        epochs = open_serial(
            args.source, args.baudrate or DEFAULT_BAUDRATE, timeout=args.timeout, reconnect_s=args.reconnect_timeout,
            engine=engine, on_event=lambda msg: sys.stderr.write(f"{PROG}: {msg}\n"), stop=stop,
        )
    else:
        epochs = replay(args.source, engine=engine, progress=progress, nav=args.nav,
                        prescan=False if args.no_prescan else None, stop=stop)
    output = _Output(args)
    records: list[dict] = []
    measured_systems: set = set()  # systems with measurements, for the "no ephemeris of X" warning
    code = EXIT_OK
    try:
        try:
            with stop:
                for epoch in epochs:
                    output.write(epoch)
                    measured_systems.update(int(g) for g in set(epoch.meas["gnss_id"].tolist()))
                    if args.plot:
                        records.append(epoch_record(epoch))
            if stop.requested:
                code = EXIT_INTERRUPTED
        except SerialLost as exc:
            _error(str(exc))
            code = EXIT_LOST
        except KeyboardInterrupt:  # the third Ctrl-C
            for epoch in engine.flush():
                output.write(epoch)
            code = EXIT_INTERRUPTED
        finally:
            if progress is not None:
                progress.finish()
        # A bad input (SourceError above) gets exactly one error line: no summary, no counters.
        output.finish(engine)
        _warn_damaged_inputs(engine, args)
        if args.tle and 0 < truth.positions_checked < MEDIAN_EPOCHS:  # a short log: the median check at its end
            try:
                truth.check_median()
            except ValueError as exc:
                sys.stderr.write(f"{PROG}: warning: {exc}: its LEO labels are another place's\n")
        _warn_unused_inputs(engine, args, serial_mode, measured_systems)
        if args.plot and stop.hurry:
            sys.stderr.write(f"{PROG}: interrupted twice: no plots written\n")
        elif args.plot:
            from skyvis.plot import reference_coverage, write_plots

            if reference is not None and records and reference_coverage(records, reference) == 0:
                sys.stderr.write(f"{PROG}: warning: {args.reference} covers none of the {len(records)} epochs: "
                                 "position.png is drawn without it\n")
                reference = None  # its error panels would be empty axes

            true_skymask = None  # the truth at the epoch whose estimate the skyplot draws (the last)
            if truth is not None and records:
                plot_truth = _read_truth(args.truth)  # its own position checks, from the first fix
                try:
                    true_skymask = plot_truth.mask_for(records)
                except ValueError as exc:
                    sys.stderr.write(f"{PROG}: warning: {exc}: skyplot.png is drawn without a true skymask\n")
                if true_skymask is not None and plot_truth.positions_checked == 0:
                    sys.stderr.write(f"{PROG}: warning: no epoch has a fix to check {args.truth} against: its true "
                                     "skymask is drawn unchecked\n")
            for path in write_plots(records, args.plot, reference=reference, true_skymask=true_skymask):
                if not args.quiet:
                    sys.stderr.write(f"{PROG}: wrote {path}\n")
    finally:
        output.close()
    return code


def _discard(stream) -> None:
    """Point a standard stream's descriptor at /dev/null: what its buffer still holds is then
    written there at exit instead of failing again ("Exception ignored ...", exit 120)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stream.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        pass


def main(argv: Optional[list[str]] = None) -> int:
    if sys.stderr is None:  # started with stderr closed (2>&-): its messages go nowhere
        sys.stderr = open(os.devnull, "w")
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except SkyvisError as exc:
        _error(str(exc))
        return EXIT_INPUT
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader closed the output or stderr early (piped into head): stop quietly, however
        # the tool was started.
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                _discard(stream)
        return EXIT_OK


def console_main() -> int:
    """The skyvis-stream program: main(), and then a Ctrl-C (the second of two quick ones) no
    longer turns the run's exit code into a death by SIGINT. Not for in-process callers of
    main(), whose SIGINT stays theirs."""
    try:
        return main()
    finally:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


if __name__ == "__main__":
    sys.exit(console_main())
