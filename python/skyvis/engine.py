# SPDX-License-Identifier: BSD-3-Clause
"""The streaming engine and its per-epoch result."""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any, Callable, Optional

import numpy as np

from skyvis import _args, _core
from skyvis.errors import SkyPointSourceError
from skyvis.gpstime import format_utc, gps_minus_utc, gps_to_utc

#: numpy dtype of EpochResult.meas (one row per tracked signal).
MEASUREMENT_DTYPE = _core.measurement_dtype()
#: numpy dtype of the receiver's NAV-SAT sky view rows.
NAVSAT_DTYPE = _core.navsat_dtype()
#: numpy dtype of EpochResult.sats (one row per satellite, tracked or known from ephemeris).
SATELLITE_DTYPE = _core.satellite_dtype()
#: numpy dtype of Engine.predict_satellites (the forward measurement model per satellite).
PREDICTION_DTYPE = _core.prediction_dtype()

#: u-blox gnssId of each RINEX system letter accepted by ``systems=``.
SYSTEM_LETTERS = {"G": 0, "E": 2, "C": 3, "J": 5, "R": 6}
MODES = ("ls", "wls", "wls-ne")
WEIGHTINGS = ("elevation", "cn0-elevation")
#: LOS/NLOS classifiers (C++ classify::Method order).
CLASSIFIERS = ("none", "cn0", "svm")
#: Skymask estimators (C++ skymask::Method order).
SKYMASK_METHODS = ("off", "spline", "svm", "combined")
#: The SVM model shipped with the package (trained by tools/train_classifier.py).
DEFAULT_SVM_MODEL = Path(__file__).with_name("data") / "los_nlos_svm.txt"


def systems_mask(systems: str) -> int:
    """Bit mask of u-blox gnssIds from RINEX letters, e.g. "GREC" (J = QZSS)."""
    mask = 0
    for letter in _args.text("systems", systems).upper():
        if letter not in SYSTEM_LETTERS:
            raise ValueError(f"unknown system {letter!r} in {systems!r}: use letters of {''.join(SYSTEM_LETTERS)}")
        mask |= 1 << SYSTEM_LETTERS[letter]
    if mask == 0:
        raise ValueError("systems must name at least one of G, R, E, C, J")
    return mask


def _per_signal_thresholds(thresholds: Optional[dict]) -> list[tuple[int, int, float]]:
    """[(gnssId, sigId, dB-Hz)] from {(gnssId, sigId): dB-Hz}; an unknown signal or a threshold
    outside [0, 100] dB-Hz is a ValueError (a threshold that applies to nothing is refused)."""
    if thresholds is None:
        return []
    if not isinstance(thresholds, dict):
        raise TypeError(f"cn0_thresholds must be a dict {{(gnssId, sigId): dB-Hz}}, not {type(thresholds).__name__}")
    out = []
    for key, value in thresholds.items():
        if not (isinstance(key, tuple) and len(key) == 2):
            raise TypeError(f"cn0_thresholds keys must be (gnssId, sigId) pairs, not {key!r}")
        g = _args.whole("cn0_thresholds gnssId", key[0], 0, 255)
        sig = _args.whole("cn0_thresholds sigId", key[1], 0, 255)
        if _core.signal_name(g, sig) == "?":
            raise ValueError(f"cn0_thresholds: no signal with gnssId {g}, sigId {sig}")
        out.append((g, sig, _args.real(f"cn0_thresholds[{key!r}] [dB-Hz]", value, 0.0, 100.0)))
    return out


def _centre(centre: Any) -> tuple[int, float]:
    """A navigation window's centre as (GPS week, time of week [s]), checked (a NaN loaded every
    set, leaving each satellite the day's last)."""
    try:
        week, tow = centre
    except (TypeError, ValueError):
        raise TypeError(f"centre must be (GPS week, time of week [s]), not {_args._show(centre)}") from None
    # Week 0 is the core's "no centre" (every set): not a centre.
    return _args.whole("centre week", week, 1, 65535), _args.real("centre time of week [s]", tow, 0.0, 604800.0)


def _nav_path(path: Any) -> None:
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise TypeError(f"a RINEX navigation file is a path, not {type(path).__name__} {_args._show(path)}")


@dataclass(frozen=True)
class EpochResult:
    """Everything the engine knows about one RXM-RAWX epoch.

    ``meas`` is a numpy structured array (dtype :data:`MEASUREMENT_DTYPE`), one row per tracked
    signal; ``sats`` (dtype :data:`SATELLITE_DTYPE`) one row per satellite, tracked or known
    from a valid ephemeris above the horizon (``tracked`` 0). Fields that no stage has filled
    are NaN and ``label`` is -1. ``solution`` is skyvis' own fix (``solution["fix"]``; when
    False, ``solution["reason"]`` says why); ``receiver`` is the receiver's own NAV-PVT fix.
    ``skymask`` (360 boundary elevations [deg], element i at azimuth i+1°) and
    ``sky_visibility`` [0, 1] come from the skymask stage (None when it is off or has no
    labelled satellite); ``skymask_info`` says what it rests on: ``points`` (``los_points`` of
    them LOS; side-input ``side_points`` new this epoch), ``uncertain_labels`` left out by the
    label margin, ``dropped_points`` pushed out of the full store this epoch, ``sky_default``
    (spline, and combined for its spline half: too few LOS satellites for a sky outline, so the
    boundary leans on its 90° default), ``inconsistent_points`` (of the points, LOS below the
    estimated boundary or NLOS above it), ``window_reset`` (the accumulation window started anew),
    ``method`` and ``status``. ``sats["in_skymask"]`` marks the satellites taken.
    """

    sequence: int
    week: int
    tow: float
    leap_s: Optional[int]  # None: unknown (a RINEX file whose headers do not give it)
    leap_s_valid: bool
    clock_reset: bool
    rawx_version: int
    meas: np.ndarray
    dropped_measurements: int
    solution: dict
    sats: np.ndarray
    dropped_sky_satellites: int
    receiver: Optional[dict]
    receiver_clock: Optional[dict]
    skymask: Optional[np.ndarray]
    sky_visibility: Optional[float]
    skymask_info: dict
    sky_view: Optional[np.ndarray]

    @classmethod
    def _from_core(cls, d: dict) -> "EpochResult":
        return cls(**d)

    @property
    def fix(self) -> bool:
        """True when skyvis computed a position for this epoch."""
        return bool(self.solution["fix"])

    @property
    def reason(self) -> Optional[str]:
        """Why there is no fix ("no ephemeris yet", ...), or None."""
        return self.solution["reason"]

    @property
    def utc_leap_s(self) -> Optional[int]:
        """The GPS − UTC leap second :attr:`time_utc` uses: the receiver's while it marks it
        valid (RAWX recStat; after a cold start it is the firmware's default until the receiver
        has read the broadcast one), else the IERS table's for the epoch (known to mid-2026),
        else None."""
        if self.leap_s_valid and self.leap_s is not None:
            return self.leap_s
        return gps_minus_utc(self.week, self.tow) if self.week else None

    @property
    def time_utc(self) -> Optional[str]:
        """ISO 8601 UTC of the epoch, or None while the receiver has no GPS week (cold start) or
        the leap second is unknown (:attr:`utc_leap_s`)."""
        leap = self.utc_leap_s
        if self.week == 0 or leap is None:
            return None
        return format_utc(gps_to_utc(self.week, self.tow, leap))


#: Compressed bytes a gzip navigation file is inflated by at a time: damage loses at most the
#: text of the chunk it lies in.
_GZIP_CHUNK = 4096


class Engine:
    """Fixed-memory C++ engine: feed bytes in any chunking, get epochs back.

    One engine is one receiver's stream: the navigation messages it has decoded (ephemerides,
    group delays, ionosphere and UTC parameters, pages still being assembled), the skymask
    window and its last fix carry over from one feed() to the next, and counters add up. For
    another log, take a new Engine (construction is cheap); the same one would let the first
    log's data into the second (a set dated later than the new log's is kept over them).

    >>> eng = Engine()
    >>> epochs = eng.feed(open("log.ubx", "rb").read()) + eng.flush()
    """

    def __init__(
        self,
        *,
        mode: str = "wls",
        weighting: str = "cn0-elevation",
        elevation_mask_deg: float = 10.0,
        systems: str = "GRECJ",
        raim: bool = True,
        raim_alpha: float = 1e-3,
        max_exclusions: int = 2,
        wls_ne_max_pdop: float = 10.0,
        ionosphere: bool = True,
        troposphere: bool = True,
        positioning: bool = True,
        classifier: str = "cn0",
        cn0_threshold: float = 35.0,
        cn0_thresholds: Optional[dict] = None,
        svm_model: Any = None,
        skymask: Optional[str] = None,
        skymask_params: Optional[dict] = None,
        skymask_window_s: float = 0.0,
        skymask_accumulate: Optional[dict] = None,
        skymask_label_margin: Optional[float] = None,
    ) -> None:
        """Positioning options (the C++ PositionConfig): ``mode`` "ls" (equal weights), "wls" or
        "wls-ne" (WLS without the satellites classified NLOS; the fix keeps them, and says so in
        ``solution["nlos_kept"]``, when the LOS ones alone cannot give a checked fix — see
        ``wls_ne_max_pdop`` below); ``weighting`` "elevation"
        (RTKLIB model) or "cn0-elevation" (Realini & Reguzzoni); ``systems`` RINEX letters of
        the constellations to use; RAIM false-alarm probability ``raim_alpha`` (1e-2, 1e-3 or
        1e-4) and at most ``max_exclusions`` exclusions. WLS-NE leaves the NLOS satellites out
        only when the LOS ones alone leave a redundant measurement and a PDOP of at most
        ``wls_ne_max_pdop``.

        LOS/NLOS classification: ``classifier`` "cn0" (NLOS below ``cn0_threshold`` dB-Hz, per
        signal from ``cn0_thresholds`` {(gnssId, sigId): dB-Hz}), "svm" (``svm_model``: a model
        file path or a fitted :class:`skyvis.svm.SVC`; default the packaged model) or "none".

        Skymask (every epoch, from the labelled satellites; non-tracked ones are NLOS):
        ``skymask`` "spline" (paper 000), "svm" (paper 001), "combined" (the mean of their
        boundaries) or "off"; None: "spline", or "off" with ``classifier`` "none", which labels
        nothing (an estimator asked for then is a ValueError); ``skymask_params`` the chosen
        estimator's parameters (:data:`skyvis.skymask.SPLINE_DEFAULTS` / ``SVM_DEFAULTS``;
        "combined" takes those of either); ``skymask_window_s`` > 0 accumulates the satellites of
        that many seconds (``skymask_accumulate``: the other :data:`skyvis.skymask.ACCUMULATOR_DEFAULTS`).
        Satellites whose classifier score lies within ``skymask_label_margin`` of the decision
        are left out of the skymask (their label is a guess); None: the classifier's — 5 dB for
        the C/N0 rule (paper 000 Table 4: NLOS 5–10 dB below LOS), 0 for the SVM."""
        if classifier not in CLASSIFIERS:
            raise ValueError(f"classifier must be one of {', '.join(CLASSIFIERS)}, not {classifier!r}")
        if mode == "wls-ne" and classifier == "none":
            raise ValueError("mode wls-ne excludes NLOS satellites: it needs a classifier (cn0 or svm)")
        if classifier == "none" and skymask not in (None, "off"):
            raise ValueError(f"skymask {skymask} needs LOS/NLOS labels: not with classifier none")
        if classifier == "none" and (skymask_params or skymask_window_s or skymask_accumulate
                                     or skymask_label_margin is not None):
            raise ValueError("skymask settings need LOS/NLOS labels: not with classifier none")
        if skymask is None:
            skymask = "off" if classifier == "none" else "spline"
        cn0_threshold = _args.real("C/N0 threshold (cn0_threshold) [dB-Hz]", cn0_threshold, 0.0, 100.0)
        per_signal = _per_signal_thresholds(cn0_thresholds)
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
        if weighting not in WEIGHTINGS:
            raise ValueError(f"weighting must be one of {', '.join(WEIGHTINGS)}, not {weighting!r}")
        elevation_mask_deg = _args.real("elevation_mask_deg", elevation_mask_deg, -90.0, 90.0, hi_open=True)
        alpha = _args.real("raim_alpha", raim_alpha)
        raim_alpha = next((a for a in (1e-2, 1e-3, 1e-4) if abs(alpha - a) <= 1e-6 * a), None)  # float32 too
        if raim_alpha is None:
            raise ValueError(f"raim_alpha must be 1e-2, 1e-3 or 1e-4, not {alpha}")
        max_exclusions = _args.whole("max_exclusions", max_exclusions, 0, 255)
        wls_ne_max_pdop = _args.real("wls_ne_max_pdop", wls_ne_max_pdop, 0.0, lo_open=True)
        raim, ionosphere, troposphere, positioning = (
            _args.flag(name, flag) for name, flag in (("raim", raim), ("ionosphere", ionosphere),
                                                       ("troposphere", troposphere), ("positioning", positioning)))
        self.options = dict(mode=mode, weighting=weighting, elevation_mask_deg=elevation_mask_deg,
                            systems=systems, raim=raim, raim_alpha=raim_alpha,
                            max_exclusions=max_exclusions, wls_ne_max_pdop=wls_ne_max_pdop, ionosphere=ionosphere,
                            troposphere=troposphere, positioning=positioning)
        self._skymask_svm_scratch = None
        self._sky_source = None
        #: Damage in inputs read outside the UBX core (RINEX navigation and observation files):
        #: {path: {counter: count}}, only files with damage; part of stats()["inputs"].
        self.input_damage: dict = {}
        self._gunzipped: dict = {}  # gzip navigation files: {path: their gunzipped temporary copy}
        self._gzip_cut: set = set()  # ... of them, those cut short
        #: RINEX observation codes no skyvis signal maps, so not read: {path: ["G1W", ...]}.
        self.input_unread: dict = {}
        #: RINEX navigation files loaded: {path: True when a load found a record within a day
        #: of its time}; False: another day's file, which gave nothing (not its header's
        #: ionosphere either).
        self.nav_same_day: dict = {}
        self._core = _core.Engine(
            enabled=positioning, mode=MODES.index(mode), weighting=WEIGHTINGS.index(weighting),
            elevation_mask_deg=float(elevation_mask_deg), systems=systems_mask(systems), raim=raim,
            raim_alpha=float(raim_alpha), max_exclusions=int(max_exclusions), wls_ne_max_pdop=float(wls_ne_max_pdop),
            ionosphere=ionosphere, troposphere=troposphere, classifier=CLASSIFIERS.index(classifier),
            cn0_threshold=float(cn0_threshold), cn0_thresholds=per_signal)
        self.options.update(classifier=classifier, cn0_threshold=cn0_threshold)
        if classifier == "svm":
            self.set_svm_model(DEFAULT_SVM_MODEL if svm_model is None else svm_model)
        self.set_skymask(skymask, skymask_params, skymask_window_s, skymask_accumulate, skymask_label_margin)

    def set_skymask(self, method: str = "spline", params: Optional[dict] = None, window_s: float = 0.0,
                    accumulate: Optional[dict] = None, label_margin: Optional[float] = None) -> None:
        """Skymask stage settings (see the constructor); ValueError for unknown methods or
        parameters. Changing the window clears the accumulated points."""
        from skyvis import skymask as sm

        if method not in SKYMASK_METHODS:
            raise ValueError(f"skymask must be one of {', '.join(SKYMASK_METHODS)}, not {method!r}")
        for what, given in (("skymask_params", params), ("skymask_accumulate", accumulate)):
            if given and not (isinstance(given, Mapping) and all(isinstance(k, str) for k in given)):
                raise TypeError(f"{what} must be a dict with parameter names (str) as keys, not "
                                f"{type(given).__name__} {_args._show(given)}")
        if method == "off" and params:
            raise ValueError("skymask parameters given with skymask off")
        if method != "off":
            sm.check_params(method, params or {})
        spline_given, svm_given = {}, {}
        if method == "spline":
            spline_given = params or {}
        elif method == "svm":
            svm_given = params or {}
        elif method == "combined":
            spline_given, svm_given = sm._split_combined(params or {})
        spline = sm._spline_params(spline_given)
        svm = sm._svm_params(svm_given)
        if label_margin is not None:
            label_margin = _args.real("skymask label margin", label_margin, 0.0)
        window_s = _args.real("skymask window_s", window_s, 0.0, 1e30, hi_open=True)  # the core holds a float
        if accumulate and "window_s" in accumulate:  # it would be overridden by the window given here
            raise ValueError("the skymask window is skymask_window_s (window_s here), "
                             "not skymask_accumulate['window_s']")
        acc = sm.Accumulator(**{**(accumulate or {}), "window_s": window_s}).params
        self._core.set_skymask(SKYMASK_METHODS.index(method), spline, svm, acc,
                               float("nan") if label_margin is None else float(label_margin))
        if method in ("svm", "combined") and self._skymask_svm_scratch is None:
            self._skymask_svm_scratch = _core.SkymaskSvmScratch()  # ~190 KiB, only when used
            self._core.set_skymask_svm_scratch(self._skymask_svm_scratch)
        self.options.update(skymask=method, skymask_params=dict(params or {}), skymask_window_s=window_s,
                            skymask_label_margin=self._core.skymask_label_margin)

    def set_sky_point_source(self, fn: Optional[Callable]) -> None:
        """Extra sky points per epoch (a side input such as LEO satellites):
        ``fn(week, tow, rx_ecef_m or None)`` returns ``(az_deg, el_deg, los)`` arrays (``los``
        boolean) or None. What it raises comes out of :meth:`feed` (and :meth:`flush`,
        :meth:`process_measurements`) after the epoch: KeyboardInterrupt, SystemExit and other
        non-Exception classes as they are; an Exception, or a malformed return value, as
        :class:`skyvis.errors.SkyPointSourceError` (a ValueError) with the original chained as
        ``__cause__``. The source is not called again within that call."""
        if fn is not None and not callable(fn):
            raise TypeError(f"a sky point source is a callable or None, not {type(fn).__name__}")
        self._sky_source = self._core.set_sky_point_source(fn)

    def _check_sky_source(self) -> None:
        """Raises what the side input raised inside feed(): KeyboardInterrupt and the like as
        they are, errors as SkyPointSourceError (a ValueError) with the cause chained."""
        error = self._sky_source.take_error() if self._sky_source is not None else None
        if error is None:
            return
        if isinstance(error, BaseException) and not isinstance(error, Exception):
            raise error
        if isinstance(error, BaseException):
            text = str(error) if isinstance(error, ValueError) and str(error) else f"{type(error).__name__}: {error}"
            raise SkyPointSourceError(f"sky point source: {text.rstrip(': ')}") from error
        raise SkyPointSourceError(f"sky point source: {error}")

    def set_svm_model(self, model: Any) -> None:
        """Install the SVM of ``classifier="svm"``: a model file path or a fitted SVC. Raises
        ValueError (saying which file and line) when it is not a usable LOS/NLOS model."""
        from skyvis.svm import SVC

        if isinstance(model, SVC):
            text, where = model.to_text(), "model"
        else:
            where = os.fspath(model)
            try:
                text = Path(where).read_text()
            except (OSError, UnicodeDecodeError) as e:
                raise ValueError(f"{where}: cannot read the SVM model: {getattr(e, 'strerror', None) or e}") from None
        try:
            self._core.set_svm_model(text)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
        self.options["svm_model"] = where

    def feed(self, data: Any) -> list[EpochResult]:
        """Feed bytes (bytes, bytearray, memoryview, mmap, a uint8 numpy array: any contiguous
        buffer of bytes; TypeError otherwise); returns completed epochs."""
        try:
            view = memoryview(data)  # any buffer: bytes, bytearray, mmap, array('B'), numpy
        except TypeError:
            raise TypeError(f"feed() takes bytes or another buffer of bytes, not {type(data).__name__}") from None
        if view.itemsize != 1 or not view.c_contiguous:
            raise TypeError("feed() takes a contiguous buffer of bytes (itemsize 1): copy a strided one "
                            "with bytes(...) first")
        out = self._core.feed(view)
        self._check_sky_source()
        return [EpochResult._from_core(d) for d in out]

    def flush(self) -> list[EpochResult]:
        """End of stream: returns the epoch still waiting for its navigation messages, if any."""
        out = self._core.flush()
        self._check_sky_source()
        return [EpochResult._from_core(d) for d in out]

    def discard_pending(self) -> None:
        """A stream stopped, not ended: drop an unfinished frame's bytes and the epoch still
        waiting for its messages, neither returned nor counted (flush() would count the frame as
        cut and the epoch as processed); the next feed() starts clean."""
        self._core.discard_pending()

    def process_measurements(self, week: int, tow: float, meas: np.ndarray) -> list[EpochResult]:
        """Run one epoch of measurements from elsewhere (RINEX observations) through the same
        stages; ``meas`` is a 1-D array of dtype :data:`MEASUREMENT_DTYPE` (TypeError otherwise:
        numpy would turn plain numbers into rows with every field that number). ValueError for a
        tow outside the week."""
        if not (isinstance(meas, np.ndarray) and meas.dtype == MEASUREMENT_DTYPE and meas.ndim == 1):
            kind = "another structured dtype" if isinstance(meas, np.ndarray) and meas.dtype.names else None
            got = (f"{meas.ndim}-D array of {kind or f'dtype {meas.dtype}'}" if isinstance(meas, np.ndarray)
                   else type(meas).__name__)
            raise TypeError(f"meas must be a 1-D array of dtype MEASUREMENT_DTYPE, not a {got}")
        week = _args.whole("week", week, 0, 65535)
        tow = _args.real("tow (time of week) [s]", tow, 0.0, 604800.0)
        out = [EpochResult._from_core(d)
               for d in self._core.process_measurements(week, tow, np.ascontiguousarray(meas))]
        self._check_sky_source()
        if out:  # the epoch run (last; a pending UBX epoch comes first) has no leap second of its own
            out[-1] = dataclasses.replace(out[-1], leap_s=None, leap_s_valid=False)
        return out

    def copy_ephemerides_from(self, other: "Engine", missing_only: bool = False) -> None:
        """Use the ephemerides another engine has decoded (see replay's ``prescan``);
        ``missing_only``: only for satellites and parameters this engine has none of."""
        if not isinstance(other, Engine):
            raise TypeError(f"copy_ephemerides_from takes another skyvis.Engine, not {type(other).__name__}")
        self._core.copy_ephemerides_from(other._core, _args.flag("missing_only", missing_only))

    def load_rinex_nav(self, path, centre: Optional[tuple[int, float]] = None, fallback: bool = True) -> dict:
        """Load the ephemerides and ionosphere parameters of a RINEX 3 navigation file; returns
        counts per system. With ``centre=(week, tow)`` only the sets broadcast nearest that time
        are loaded (the store keeps one set per satellite; a day-long file would leave its last):
        within half a broadcast interval, then (``fallback``) for a satellite with none that
        near, as in a short log's converted file, the nearest its age limit allows. With several
        files, load each without the fallback first and then :meth:`fill_from_rinex_nav` each,
        so a far set of one file never keeps out a near one of the next (skyvis.replay does).
        Raises SourceError when the file cannot be read or is not RINEX navigation data."""
        from skyvis.errors import SourceError

        week, tow = _centre(centre) if centre is not None else (0, 0.0)
        _nav_path(path)
        if os.path.isdir(path):
            raise SourceError(f"{path} is a directory, not a RINEX navigation file")
        try:
            counts = self._core.load_rinex_nav(self._plain_nav(path), int(week), float(tow))
        except ValueError as exc:
            raise SourceError(self._named(exc, path)) from None
        same_day = bool(counts.pop("same_day"))
        if centre is not None:  # a load of every set says nothing of the day
            key = os.fspath(path)
            self.nav_same_day[key] = self.nav_same_day.get(key, False) or same_day
        if counts["malformed"]:  # records skipped: reported, never silently lost
            self.input_damage[os.fspath(path)] = {"malformed_records": counts["malformed"],
                                                  "first_error_line": counts["first_error_line"]}
        if os.fspath(path) in self._gzip_cut:
            self.input_damage.setdefault(os.fspath(path), {})["gzip_cut_short"] = 1
        if centre is not None and fallback:
            for system, n in self.fill_from_rinex_nav(path, centre).items():
                counts[system] += n
        return counts

    def _plain_nav(self, path) -> str:
        """The path the core reads: the file itself, or for a gzip file (detected by content, as
        observation files are) its text gunzipped once into a temporary file kept while the
        engine lives."""
        import tempfile
        import zlib

        from skyvis.errors import SourceError

        key = os.fspath(path)
        if key in self._gunzipped:
            return self._gunzipped[key].name
        try:
            with open(key, "rb") as f:
                if f.read(2) != b"\x1f\x8b":
                    return key
            with open(key, "rb") as f:
                data = f.read()
            text = bytearray()
            # Member by member, in chunks, so that what a cut or damaged member held before its
            # end or damage counts; zero padding after the last member (tape blocks) is no damage.
            while data and data.strip(b"\0"):
                z = zlib.decompressobj(16 + zlib.MAX_WBITS)
                try:
                    for i in range(0, len(data), _GZIP_CHUNK):
                        text += z.decompress(data[i:i + _GZIP_CHUNK])
                        if z.eof:
                            break
                except zlib.error:
                    self._gzip_cut.add(key)
                    break
                if not z.eof:
                    self._gzip_cut.add(key)
                    break
                data = z.unused_data + data[i + _GZIP_CHUNK:]
        except OSError as exc:  # a missing file is the core's to say
            if isinstance(exc, FileNotFoundError):
                return key
            raise SourceError(f"{key}: cannot read ({exc.strerror or exc})") from None
        tmp = tempfile.NamedTemporaryFile(prefix="skyvis-nav-", suffix=".rnx")
        tmp.write(text)
        tmp.flush()
        self._gunzipped[key] = tmp
        return tmp.name

    def _named(self, exc: Exception, path) -> str:
        """The core's message about a gunzipped copy, naming the file the user gave."""
        tmp = self._gunzipped.get(os.fspath(path))
        return str(exc).replace(tmp.name, os.fspath(path)) if tmp is not None else str(exc)

    def fill_from_rinex_nav(self, path, centre: tuple[int, float]) -> dict:
        """For the satellites that still have no set: the one of a RINEX 3 navigation file
        nearest ``centre`` (to within a quarter of the age limit) that the age limits allow.
        Returns the satellites filled per system."""
        from skyvis.errors import SourceError

        week, tow = _centre(centre)
        _nav_path(path)
        try:
            counts = self._core.load_rinex_nav(self._plain_nav(path), week, tow, fallback=True)
        except ValueError as exc:
            raise SourceError(self._named(exc, path)) from None
        key = os.fspath(path)
        self.nav_same_day[key] = self.nav_same_day.get(key, False) or bool(counts["same_day"])
        return {k: v for k, v in counts.items() if k not in ("malformed", "first_error_line", "same_day")}

    def predict_satellites(self, week: int, tow: float, rx_ecef_m, systems: str = "GRECJ") -> np.ndarray:
        """Every satellite with a usable ephemeris as seen from ``rx_ecef_m`` at true GPS time
        (week, tow): position, geometric range and range rate, clock, az/el, Klobuchar and
        Saastamoinen delays — the model the positioning stage inverts (dtype
        :data:`PREDICTION_DTYPE`)."""
        try:
            rx = None if isinstance(rx_ecef_m, str) else np.asarray(rx_ecef_m, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            rx = None
        if rx is None or rx.size != 3 or not np.all(np.isfinite(rx)):
            raise ValueError(f"rx_ecef_m must be 3 finite ECEF coordinates [m], not {rx_ecef_m!r}")
        if np.linalg.norm(rx) < 1e6:  # no local horizon near the Earth's centre: every az/el undefined
            raise ValueError(f"rx_ecef_m {rx.tolist()} is within 1000 km of the Earth's centre: "
                             "not a receiver position")
        week = _args.whole("week", week, 0, 65535)
        tow = _args.real("tow (time of week) [s]", tow, 0.0, 604800.0)
        return self._core.predict_satellites(week, tow, rx.tolist(), systems_mask(systems))

    def clear_ephemerides(self) -> None:
        """Forget every ephemeris and the ionosphere and UTC parameters (counters are kept;
        navigation pages still being assembled and the rest of the stream's state are not
        cleared: a new log wants a new Engine)."""
        self._core.clear_ephemerides()

    def ephemeris_count(self) -> dict:
        """Satellites with a stored ephemeris, per system."""
        return self._core.ephemeris_count()

    def stats(self) -> dict:
        """Counters: bytes, frames per message type, checksum failures, drops over capacity;
        "inputs": damage found in RINEX inputs (:attr:`input_damage`)."""
        stats = self._core.stats()
        stats["inputs"] = {path: dict(c) for path, c in self.input_damage.items()}
        return stats

    def sky_view(self) -> Optional[np.ndarray]:
        """Latest UBX-NAV-SAT as a structured array (dtype :data:`NAVSAT_DTYPE`), or None."""
        return self._core.sky_view()

    def mon_ver(self) -> Optional[dict]:
        """Latest UBX-MON-VER strings, or None."""
        return self._core.mon_ver()
