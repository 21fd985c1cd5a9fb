# SPDX-License-Identifier: BSD-3-Clause
"""skyvis.replay(): iterate the epochs of a recorded UBX log or RINEX observation file."""
from __future__ import annotations

import dataclasses
import io
import itertools
import os
import stat
from typing import Any, BinaryIO, Callable, Iterable, Iterator, Optional, Sequence, Union

from skyvis.engine import Engine, EpochResult
from skyvis.errors import ParseError, SourceError
from skyvis.gpstime import gps_minus_utc
from skyvis.sources import PathLike, open_source

#: Read size: large enough that per-call overhead vanishes, small enough to stream.
CHUNK_SIZE = 1 << 16

_DAMAGE_COUNTERS = ("bad_checksum", "oversize", "truncated", "malformed_payloads")


def _damage(engine: Engine) -> dict:
    stats = engine.stats()
    return {key: stats[key] for key in _DAMAGE_COUNTERS + ("frames",)}


def _check_damage(engine: Engine, name: str, before: dict) -> None:
    """ParseError for damage in this input: the engine's counters beyond where they stood when
    its replay began (a reused engine carries an earlier log's)."""
    now = _damage(engine)
    for key in _DAMAGE_COUNTERS:
        if now[key] > before[key]:
            raise ParseError(f"{name}: {key.replace('_', ' ')} after {now['frames'] - before['frames']} valid frames")


def _is_regular_file(source: Any) -> bool:
    if hasattr(source, "read"):
        return False
    path = os.fspath(source)
    try:
        return path != "-" and stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def _is_rewindable(source: Any) -> bool:
    """A binary file object that can be read twice: in memory, or a regular file."""
    if not hasattr(source, "read"):
        return False
    try:
        if not source.seekable():
            return False
        if isinstance(source, io.BytesIO):
            return True
        return stat.S_ISREG(os.fstat(source.fileno()).st_mode)
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return False


def is_rinex_obs(source: Any) -> bool:
    """True for a path whose first line is a RINEX header (plain or gzip) of any file type, a
    Hatanaka header, or a Unix-compressed (.Z) file: the RINEX reader then takes it, and says
    clearly what it cannot read (a navigation file, Hatanaka, .Z, RINEX 2) instead of the UBX
    reader's "no UBX frames"."""
    if not _is_regular_file(source):
        return False
    if isinstance(source, (str, os.PathLike)):
        with open(source, "rb") as raw:
            if raw.read(2) == b"\x1f\x9d":
                return True
    with open_source(source) as src:
        head = src.read(80)
    return b"RINEX VERSION / TYPE" in head or b"CRINEX VERS" in head


def prescan_ephemerides(source: PathLike, engine: Engine,
                        stop: Optional[Callable[[], bool]] = None) -> Optional[tuple[int, float]]:
    """First pass over a file: decode only its navigation data and give ``engine`` each
    satellite's first set, so the first epochs can use sets broadcast a little later (as RTKLIB
    does when it converts a log to RINEX navigation before positioning). The first, not the
    last: the store keeps one set per satellite, and a GPS set broadcast two hours later is
    stale at the start; the replay's own decoding moves each satellite on to newer sets.
    Returns the (week, tow) of the log's first epoch, or None when it has none. ``stop``: as
    :func:`replay`'s, ends the pass early."""
    scan = Engine(positioning=False)
    first = None
    with open_source(source) as src:
        while not (stop is not None and stop()) and (chunk := src.read(CHUNK_SIZE)):
            epochs = scan.feed(chunk)
            engine.copy_ephemerides_from(scan, missing_only=True)
            first = first or next(((e.week, e.tow) for e in epochs if e.week), None)
        epochs = scan.flush()
        engine.copy_ephemerides_from(scan, missing_only=True)
        first = first or next(((e.week, e.tow) for e in epochs if e.week), None)
    return first


def replay(
    source: Union[PathLike, BinaryIO],
    *,
    nav: Union[None, PathLike, Sequence[PathLike]] = None,
    engine: Optional[Engine] = None,
    prescan: Optional[bool] = None,
    on_error: str = "skip",
    require_frames: bool = True,
    progress: Optional[Callable[[int, Optional[int], Engine], None]] = None,
    stop: Optional[Callable[[], bool]] = None,
    **engine_options: Any,
) -> Iterator[EpochResult]:
    """Yield every epoch of a UBX log (a path, plain or gzip, "-" for stdin, or a binary file
    object) or of a RINEX 3 observation file.

    nav: a RINEX 3 navigation file or a list of them: the sets nearest the first epoch are
        loaded before it, and the window moves on with the epochs (the store keeps one set per
        satellite).
    prescan: read a UBX file's navigation data in a first pass (default: for regular files and
        for file objects that can be read twice — a regular file or BytesIO, rewound after it;
        impossible for stdin, pipes and serial ports).
    on_error: "skip" (default) counts damaged frames in ``engine.stats()`` and goes on — only
        the damaged frames are lost; "raise" raises ParseError at the first one.
    require_frames: raise SourceError at the end if the input held no UBX frame at all.
    progress: called after every chunk as progress(bytes_done, bytes_total_or_None, engine).
    stop: called before each chunk (UBX) or epoch (RINEX) is read, and every 0.2 s while
        stdin or a FIFO has no bytes for the next read; once it returns True the replay ends as
        at the end of the input, so every epoch the engine has counted is still yielded (the
        CLI's Ctrl-C).
    engine_options: passed to :class:`Engine` (mode, weighting, elevation_mask_deg, systems, ...)
        when no ``engine`` is given.
    """
    # The arguments are checked here, at the call, not at the first next() of a generator.
    if on_error not in ("skip", "raise"):
        raise ValueError(f"on_error must be 'skip' or 'raise', not {on_error!r}")
    if engine is not None and engine_options:
        raise ValueError("give either an engine or engine options, not both")
    if prescan not in (None, True, False):
        raise TypeError(f"prescan must be None, True or False, not {prescan!r}")
    for name, f in (("progress", progress), ("stop", stop)):
        if f is not None and not callable(f):
            raise TypeError(f"{name} must be callable, not {type(f).__name__}")
    if isinstance(nav, (str, bytes, os.PathLike)):
        nav = [nav]  # one file
    try:
        nav = list(nav or ())
    except TypeError:
        raise TypeError(f"nav must be a RINEX navigation file path or a list of them, not {type(nav).__name__} "
                        f"{nav!r}") from None
    for path in nav:
        if not isinstance(path, (str, bytes, os.PathLike)):
            raise TypeError(f"nav must be RINEX navigation file paths, not {type(path).__name__} {path!r}")
    if isinstance(source, io.TextIOBase):
        raise TypeError("source is a text file object: open the log in binary mode ('rb')")
    if isinstance(source, bytes) and (b"\0" in source or len(source) > 4096):
        raise TypeError("source is the bytes of a log, not a path: pass io.BytesIO(data), or Engine.feed(data)")
    if not (isinstance(source, (str, bytes, os.PathLike)) or hasattr(source, "read")):
        raise TypeError(f"source must be a path, '-' (stdin) or a binary file object, not {type(source).__name__} "
                        f"{source!r}")
    if prescan and hasattr(source, "read") and not _is_rewindable(source):
        raise ValueError("prescan reads the input twice: not possible for this file object (a pipe or stream)")
    if engine is not None and not isinstance(engine, Engine):
        raise TypeError(f"engine must be a skyvis.Engine, not {type(engine).__name__}")
    engine = engine or Engine(**engine_options)
    return _replay(source, nav, engine, prescan, on_error, require_frames, progress, stop or (lambda: False))


def _replay(source, nav: list, engine: Engine, prescan: Optional[bool], on_error: str, require_frames: bool,
            progress, stop: Callable[[], bool]) -> Iterator[EpochResult]:
    """:func:`replay` once its arguments are checked."""
    rinex = is_rinex_obs(source)
    if rinex:
        yield from _replay_rinex(source, engine, nav, progress, stop)
        return
    try:
        yield from _replay_ubx(source, nav, engine, prescan, on_error, require_frames, progress, stop)
    except (GeneratorExit, ParseError):
        # Closed early (a break) or refused (on_error="raise"): neither its pending epoch nor a
        # frame it was cut in may reach the engine's next input, and a stop is no damage.
        # (A KeyboardInterrupt leaves them: the CLI writes the pending epoch.)
        engine.discard_pending()
        raise


def _replay_ubx(source, nav: list, engine: Engine, prescan: Optional[bool], on_error: str, require_frames: bool,
                progress, stop: Callable[[], bool]) -> Iterator[EpochResult]:
    first = None
    before = _damage(engine)
    rewind = _is_rewindable(source)
    if prescan if prescan is not None else (_is_regular_file(source) or rewind):
        start = source.tell() if rewind else None
        first = prescan_ephemerides(source, engine, stop)
        if start is not None:
            source.seek(start)
    # The store keeps one set per satellite: load the sets nearest the first epoch, then move
    # the window on with the epochs (as for RINEX observations, but without clearing: the log's
    # own sets stay unless a file has newer ones).
    centre = None if first is None else first[0] * 604800.0 + first[1] + NAV_RELOAD_S / 2
    if centre is not None or not nav:
        load_nav_files(engine, nav, centre)
    else:
        load_nav_files(Engine(positioning=False), nav, None)  # a bad file fails before the input is read
    with open_source(source, stop) as src:
        chunks: Iterable[bytes] = iter(lambda: b"" if stop() else src.read(CHUNK_SIZE), b"")
        if nav and centre is None:
            # A stream, or no first pass: read on until the first epoch gives the time to load
            # the sets nearest it (every set would leave each satellite its last of the day),
            # then replay what was read.
            read, scan, size = [], Engine(positioning=False), 0
            for chunk in chunks:
                read.append(chunk)
                size += len(chunk)
                t = next((e.week * 604800.0 + e.tow for e in scan.feed(chunk) if e.week), None)
                if t is not None:
                    centre = t + NAV_RELOAD_S / 2
                    break
                if size >= MAX_BYTES_BEFORE_FIRST_EPOCH:
                    break  # no epoch in sight: every set, as before
            load_nav_files(engine, nav, centre)  # centre None: no epoch (yet)
            chunks = itertools.chain(read, chunks)
        for chunk in chunks:
            epochs = engine.feed(chunk)
            if on_error == "raise":
                _check_damage(engine, src.name, before)
            if progress is not None:
                progress(src.position() or 0, src.size, engine)
            yield from epochs
            # Half the RINEX path's step: a chunk's epochs run before the next reload can happen.
            t = next((e.week * 604800.0 + e.tow for e in reversed(epochs) if e.week), None)
            if nav and centre is not None and t is not None and abs(t - centre) > NAV_RELOAD_S / 2:
                centre = t + NAV_RELOAD_S / 2
                load_nav_files(engine, nav, centre)
        yield from engine.flush()
        if src.cut is not None:  # the frames before the damage were kept, as for a plain file
            engine.input_damage[src.name] = {"gzip_stream_ended_early": 1}
            if on_error == "raise":
                raise ParseError(f"{src.name}: the gzip stream ends early ({src.cut})")
        if on_error == "raise":
            _check_damage(engine, src.name, before)
        stats = engine.stats()
        if require_frames and stats["frames"] == 0 and not stop():  # stopped: nothing read yet, perhaps
            cut = "" if src.cut is None else f" before its gzip stream ends early: {src.cut}"
            raise SourceError(f"no UBX frames in {src.name} ({stats['bytes_in']} bytes read{cut})")


#: RINEX navigation files are reloaded around the epoch time when it moves this far [s].
NAV_RELOAD_S = 600.0
#: A stream is held back at most this long [bytes] waiting for its first epoch's time.
MAX_BYTES_BEFORE_FIRST_EPOCH = 8 << 20


def load_nav_files(engine: Engine, nav: Sequence, centre_s: Optional[float]) -> None:
    """Load the navigation files' sets nearest centre_s (GPS seconds; None: every set): every
    file's own window first, then the fallback for satellites still without a set, so the order
    of the files does not matter."""
    centre = None if centre_s is None else (int(centre_s // 604800), centre_s % 604800)
    for path in nav:
        engine.load_rinex_nav(path, centre=centre, fallback=False)
    if centre is not None:
        for path in nav:
            engine.fill_from_rinex_nav(path, centre)


def _replay_rinex(source: PathLike, engine: Engine, nav: list,
                  progress: Optional[Callable[[int, Optional[int], Engine], None]],
                  stop: Callable[[], bool]) -> Iterator[EpochResult]:
    """RINEX observations through the same engine. The navigation files are loaded with the
    sets nearest the current epoch and reloaded as the epochs move on, so a long file never
    runs out of valid ephemerides."""
    from skyvis import rinex_obs

    # Fail early on a bad navigation file, on a scratch engine: every set (and any day's header)
    # must not reach this one, which loads the sets nearest each epoch below.
    load_nav_files(Engine(positioning=False), nav, None)
    centre = None
    with rinex_obs.read_obs(source) as reader:
        # RINEX epochs are GPS time with no receiver leap second: take the observation or
        # navigation header's LEAP SECONDS, else the IERS table's value for the epoch, else
        # leave UTC unknown (never GPS time called UTC).
        header_leap = reader.header.leap_s
        header_leap = header_leap if header_leap is not None else next(
            (s for s in (rinex_obs.nav_leap_seconds(p) for p in nav) if s is not None), None)
        try:
            for i, epoch in enumerate(reader):
                if stop():
                    break
                t = epoch.week * 604800.0 + epoch.tow
                if nav and (centre is None or abs(t - centre) > NAV_RELOAD_S):
                    centre = t + NAV_RELOAD_S / 2
                    engine.clear_ephemerides()
                    load_nav_files(engine, nav, centre)
                leap = header_leap if header_leap is not None else gps_minus_utc(epoch.week, epoch.tow)
                for e in engine.process_measurements(epoch.week, epoch.tow, epoch.meas):
                    yield dataclasses.replace(e, leap_s=leap, leap_s_valid=leap is not None)
                if progress is not None and i % 50 == 0:
                    progress(i, None, engine)
        finally:
            damage = {k: reader.stats[k] for k in RINEX_DAMAGE_COUNTERS if reader.stats[k]}
            if damage:
                engine.input_damage[os.fspath(source)] = damage
            if reader.unread_codes:
                engine.input_unread[os.fspath(source)] = sorted(reader.unread_codes)


#: What the RINEX observation reader skipped: reported in Engine.stats()["inputs"].
RINEX_DAMAGE_COUNTERS = ("malformed_lines", "truncated_epochs", "read_errors", "unknown_systems", "out_of_order_epochs")
