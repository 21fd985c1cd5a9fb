# SPDX-License-Identifier: BSD-3-Clause
"""skyvis-stream: run the engine on a UBX log, a RINEX 3 observation file, stdin or a serial
receiver and write one record per epoch (JSON lines, CSV, NMEA or a summary), optionally plots.

Exit codes: 0 success; 1 the serial port was lost and did not come back; 2 bad input or
arguments (missing path, directory, no UBX frames, unreadable file); 130 interrupted.
"""
from __future__ import annotations

import argparse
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
from skyvis.replay import replay
from skyvis.serial_source import DEFAULT_BAUDRATE, DEFAULT_RECONNECT_S, open_serial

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


def _systems(value: str) -> str:
    try:
        systems_mask(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value.upper()


class _Parser(argparse.ArgumentParser):
    """Argument errors as the one line every other error gets (no usage block)."""

    def error(self, message: str) -> None:
        sys.stderr.write(f"{PROG}: error: {message} (see --help)\n")
        sys.exit(EXIT_INPUT)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Stream u-blox UBX (file, .ubx.gz, stdin '-', or serial port) through skyvis.",
    )
    p.add_argument("source", help="UBX log (.ubx, .ubx.gz), RINEX 3 observation file, '-' for stdin, "
                                  "or a serial port / pyserial URL")
    p.add_argument("--format", choices=["jsonl", "csv", "csv-meas", "nmea", "summary"], default="jsonl",
                   help="output: jsonl (one object per epoch), csv (one row per satellite), csv-meas (one row "
                        "per signal), nmea (GGA+GSA+GSV+RMC), summary (default jsonl)")
    p.add_argument("--nav", nargs="+", metavar="FILE", default=[],
                   help="RINEX 3 navigation files: the sets nearest each epoch are used (a serial port: "
                        "the newest of each satellite)")
    p.add_argument("--mode", choices=MODES, default="wls", help="solver: ls (equal weights), wls (default) or wls-ne (WLS without the satellites classified NLOS)")
    p.add_argument("--weighting", choices=WEIGHTINGS, default="cn0-elevation",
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
    p.add_argument("--cn0-threshold", type=float, default=35.0, metavar="DBHZ",
                   help="C/N0 below which a signal is NLOS for --classifier cn0 (default 35 dB-Hz)")
    p.add_argument("--cn0-threshold-signal", action="append", default=[], metavar="GNSS:SIG=DBHZ",
                   help="threshold of one signal, e.g. GPS:L2CL=30 (repeatable)")
    p.add_argument("--skymask", choices=SKYMASK_METHODS, default="spline",
                   help="skymask estimator from the labelled satellites: spline (paper 000, default), svm "
                        "(paper 001) or off")
    p.add_argument("--skymask-window", type=float, default=0.0, metavar="S",
                   help="accumulate the satellites of the last S seconds for the skymask (default 0: each "
                        "epoch on its own; a fix that moves resets the window)")
    p.add_argument("--skymask-label-margin", type=float, metavar="SCORE",
                   help="leave satellites whose classifier score is within SCORE of the decision out of the "
                        "skymask (default: 5 dB for --classifier cn0, 0 for svm)")
    p.add_argument("--skymask-param", action="append", default=[], metavar="KEY=VALUE",
                   help="estimator parameter, e.g. p=1e-6 or sigma_deg=10 (repeatable; names in skyvis.skymask)")
    p.add_argument("--truth", metavar="FILE",
                   help="simulator truth (.truth.jsonl): the skyplot draws the true skymask beside the estimate")
    p.add_argument("--tle", nargs="+", metavar="FILE", default=[],
                   help="two-line element files: LEO satellites (SGP4) join the skymask as extra points; their "
                        "visibility comes from --truth (receivers do not measure LEO yet)")
    p.add_argument("--tle-time", metavar="UTC",
                   help="UTC of the LEO sky at the first epoch, e.g. 2024-07-16T12:00:00Z (default: the truth "
                        "file's LEO time, else the log's own time)")
    p.add_argument("--tle-max", type=int, default=200, metavar="N",
                   help="LEO points per epoch at most (the subset spread most evenly over the sky; default 200)")
    p.add_argument("--no-prescan", action="store_true",
                   help="for a UBX file: do not read its navigation data in a first pass (then early epochs "
                        "wait for ephemerides as a live receiver does)")
    p.add_argument("--plot", metavar="DIR", help="write skyplot.png and position.png into DIR at the end")
    p.add_argument("--reference", metavar="FILE",
                   help="reference trajectory CSV (week,tow,lat,lon,h or headered tow/lat/lon/height) for "
                        "the error plot")
    p.add_argument("-o", "--output", help="write to FILE instead of stdout")
    p.add_argument("--baudrate", type=int, default=DEFAULT_BAUDRATE, help=f"serial baud rate (default {DEFAULT_BAUDRATE})")
    p.add_argument("--timeout", type=_positive, default=1.0, help="serial read timeout [s] (default 1)")
    p.add_argument(
        "--reconnect-timeout", type=_positive, default=DEFAULT_RECONNECT_S,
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
        ids = [(g, k) for g in range(8) for k in range(16)
               if _core.gnss_name(g).lower() == gnss.lower() and _core.signal_name(g, k).lower() == sig.lower()]
        if not ids:
            raise SkyvisError(f"--cn0-threshold-signal {spec!r}: no signal {sig!r} of {gnss!r}")
        out[ids[0]] = threshold
    return out


def _skymask_params(specs: list[str]) -> dict:
    """{name: float} from "KEY=VALUE" items."""
    out = {}
    for spec in specs:
        key, sep, value = spec.partition("=")
        try:
            if not sep:
                raise ValueError
            out[key.strip()] = float(value)
        except ValueError:
            raise SkyvisError(f"--skymask-param {spec!r}: expected KEY=NUMBER, e.g. p=1e-6") from None
    return out


def _read_truth(path: str):
    """The true skymask of a simulator truth file (its first epoch: the receiver is static) and
    the GPS seconds of its LEO sky at that epoch (None when it has none)."""
    import json

    try:
        with open(path, encoding="utf-8") as f:
            first = json.loads(f.readline())
        mask = first["skymask"]
        if len(mask) != 360:
            raise ValueError(f"skymask has {len(mask)} values, not 360")
        leo_time = first.get("leo_time_s")
        return mask, (float(leo_time) if leo_time is not None else None)
    except OSError as exc:
        raise SkyvisError(f"cannot read truth {path}: {exc.strerror or exc}") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise SkyvisError(f"{path}: not a simulator truth file ({exc})") from None


def _leo_source(args: argparse.Namespace, true_skymask, truth_leo_time):
    from skyvis.gpstime import parse_utc, utc_to_gps
    from skyvis.leo_source import LeoSkySource
    from skyvis.sim.leo import load_tles
    from skyvis.sim.simulator import LEAP_S

    if true_skymask is None:
        raise SkyvisError("--tle needs --truth FILE: LEO visibility comes from the simulator until receivers "
                          "measure LEO signals")
    if args.tle_max < 1:
        raise SkyvisError(f"--tle-max must be >= 1, not {args.tle_max}")
    leo_time = truth_leo_time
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
    return LeoSkySource(tles, true_skymask, leo_time_s=leo_time, max_points=args.tle_max)


def _error(message: str) -> None:
    sys.stderr.write(f"{PROG}: error: {message}\n")


def _open_output(path: Optional[str]) -> IO[str]:
    if path is None or path == "-":
        return sys.stdout
    try:
        return open(path, "w", encoding="utf-8", newline="")
    except OSError as exc:
        raise SkyvisError(f"cannot write {path}: {exc.strerror}") from None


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
    if not -90.0 <= args.elevation_mask < 90.0:
        raise SkyvisError(f"--elevation-mask must be in [-90, 90) degrees, not {args.elevation_mask:g}")
    if args.svm_model and args.classifier != "svm":
        raise SkyvisError("--svm-model needs --classifier svm")
    try:
        engine = Engine(mode=args.mode, weighting=args.weighting, elevation_mask_deg=args.elevation_mask,
                        systems=args.systems, raim=not args.no_raim, classifier=args.classifier,
                        cn0_threshold=args.cn0_threshold,
                        cn0_thresholds=_signal_thresholds(args.cn0_threshold_signal), svm_model=args.svm_model,
                        skymask=args.skymask, skymask_params=_skymask_params(args.skymask_param),
                        skymask_window_s=args.skymask_window, skymask_label_margin=args.skymask_label_margin)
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
    true_skymask, truth_leo_time = _read_truth(args.truth) if args.truth else (None, None)
    if args.tle:
        engine.set_sky_point_source(_leo_source(args, true_skymask, truth_leo_time))
    elif args.tle_time:
        raise SkyvisError("--tle-time needs --tle")
    serial_mode = _is_serial(args.source)
    progress = None
    if not serial_mode and not args.no_progress and args.source != "-" and sys.stderr.isatty():
        progress = Progress()
    if serial_mode:
        for path in args.nav:
            engine.load_rinex_nav(path)
        epochs = open_serial(
            args.source, args.baudrate, timeout=args.timeout, reconnect_s=args.reconnect_timeout,
            engine=engine, on_event=lambda msg: sys.stderr.write(f"{PROG}: {msg}\n"),
        )
    else:
        epochs = replay(args.source, engine=engine, progress=progress, nav=args.nav,
                        prescan=False if args.no_prescan else None)
    out = _open_output(args.output)
    writer = _writer(args.format, out)
    records: list[dict] = []
    code = EXIT_OK
    try:
        try:
            for epoch in epochs:
                writer.write(epoch)
                if args.plot:
                    records.append(epoch_record(epoch))
        except SerialLost as exc:
            _error(str(exc))
            code = EXIT_LOST
        except KeyboardInterrupt:
            for epoch in engine.flush():
                writer.write(epoch)
            code = EXIT_INTERRUPTED
        finally:
            if progress is not None:
                progress.finish()
        # A bad input (SourceError above) gets exactly one error line: no summary, no counters.
        _finish(writer, engine, args)
        if args.plot:
            from skyvis.plot import write_plots

            for path in write_plots(records, args.plot, reference=reference, true_skymask=true_skymask):
                if not args.quiet:
                    sys.stderr.write(f"{PROG}: wrote {path}\n")
    finally:
        if out is not sys.stdout:
            out.close()
    return code


def main(argv: Optional[list[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except SkyvisError as exc:
        _error(str(exc))
        return EXIT_INPUT
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # Output closed early (e.g. piped into head): stop quietly.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    signal.signal(signal.SIGPIPE, signal.SIG_DFL) if hasattr(signal, "SIGPIPE") else None
    sys.exit(main())
