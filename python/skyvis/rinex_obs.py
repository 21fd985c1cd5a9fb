# SPDX-License-Identifier: BSD-3-Clause
"""RINEX 3 observation files → the engine's per-epoch measurement table.

Reads RINEX 3.00–3.05 (and 4.xx, whose observation records are unchanged) observation files,
plain or gzip-compressed, epoch by epoch (RINEX 3.05 §5 and Tables A2–A7)::

    from skyvis.rinex_obs import read_obs
    with read_obs("COM3_190428_124409.obs") as reader:
        for epoch in reader:
            print(epoch.week, epoch.tow, len(epoch.meas))
        print(reader.stats)

Every (satellite, signal) with a pseudorange or a carrier phase becomes one row of
:data:`skyvis.engine.MEASUREMENT_DTYPE`, numbered as u-blox numbers it (gnssId, svId, sigId,
freqId; u-blox F9 interface description, "GNSS identifiers" and "Signal identifiers"), so the
table looks like the one the engine builds from UBX-RXM-RAWX.

What RINEX does not carry, and what the rows hold instead:

- ``pseudorange_m``, ``carrier_phase_cyc``, ``doppler_hz``, ``cn0_dbhz``: NaN when the file has
  no value (blank or 0.0); ``pr_valid`` = pseudorange present and > 0, ``cp_valid`` = phase
  present.
- ``half_cyc`` keeps RAWX's meaning, "half-cycle ambiguity resolved": 1 when the phase is
  present and LLI bit 1 ("half-cycle ambiguity possible") is clear. ``sub_half_cyc`` is 0:
  RINEX phases already include any half-cycle correction.
- ``locktime_s``: RINEX has no lock time. It is rebuilt as the time since the signal's phase arc
  began in this file: 0 at the first epoch, at an epoch whose LLI bit 0 (loss of lock) is set,
  and at the first epoch after one without phase for the signal. Unlike RAWX it is not capped
  at 64.5 s, and it is a lower bound (lock may have started before the file).
- ``pr_std_m``, ``cp_std_cyc``, ``do_std_hz`` and the stage fields are NaN, ``label`` -1,
  ``used`` 0, ``tracked`` 1.
- ``freq_id`` (GLONASS only) = k + 7 with k from the header's GLONASS SLOT / FRQ #; 0 when the
  header does not list the slot (then the carrier frequency of the row is unknown).

Errors: a file that cannot be read as a RINEX 3 observation file (RINEX 2, Hatanaka, navigation
file, garbage, epochs not in GPS time) raises :class:`skyvis.errors.SkyvisError` with a one-line
message. Damage inside the data section is counted in ``reader.stats`` and skipped
(``on_error="skip"``) or raised as :class:`skyvis.errors.ParseError` (``on_error="raise"``).
"""
from __future__ import annotations

import datetime as _dt
import gzip
import io
import math
import os
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Optional, TextIO, Tuple, Union

import numpy as np

from skyvis.engine import MEASUREMENT_DTYPE
from skyvis.errors import ParseError, SkyvisError, SourceError

PathLike = Union[str, "os.PathLike[str]"]

SECONDS_PER_WEEK = 604800.0
_GPS_EPOCH_ORDINAL = _dt.date(1980, 1, 6).toordinal()
_NAN = math.nan

#: u-blox gnssId of each RINEX system letter (RINEX 3.05 §3.5; u-blox "GNSS identifiers").
GNSS_ID = {"G": 0, "S": 1, "E": 2, "C": 3, "J": 5, "R": 6, "I": 7}

#: u-blox sigId of each RINEX (system, band + attribute), for the signals u-blox receivers track.
#: "X" (combined data + pilot tracking) maps to the pilot signal. BeiDou band 1 and B1I D1/D2
#: depend on the RINEX version and PRN; see :func:`ublox_signal`.
_SIG_ID: Dict[Tuple[str, str], int] = {
    ("G", "1C"): 0,  # L1C/A
    ("G", "2L"): 3,  # L2C (L)
    ("G", "2X"): 3,
    ("G", "2S"): 4,  # L2C (M)
    ("G", "2M"): 4,  # RTKLIB 2.4.3's convbin writes u-blox L2CM as C2M
    ("G", "5I"): 6,  # L5 I
    ("G", "5Q"): 7,  # L5 Q
    ("G", "5X"): 7,
    ("S", "1C"): 0,  # L1C/A
    ("E", "1C"): 0,  # E1 C (pilot)
    ("E", "1X"): 0,
    ("E", "1B"): 1,  # E1 B (data)
    ("E", "5I"): 3,  # E5a I
    ("E", "5Q"): 4,  # E5a Q
    ("E", "5X"): 4,
    ("E", "7I"): 5,  # E5b I
    ("E", "7Q"): 6,  # E5b Q
    ("E", "7X"): 6,
    ("J", "1C"): 0,  # L1C/A
    ("J", "1Z"): 1,  # L1S (SAIF)
    ("J", "2S"): 4,  # L2C (M)
    ("J", "2L"): 5,  # L2C (L)
    ("J", "2X"): 5,
    ("J", "5I"): 8,  # L5 I
    ("J", "5Q"): 9,  # L5 Q
    ("J", "5X"): 9,
    ("R", "1C"): 0,  # L1OF
    ("R", "2C"): 2,  # L2OF
    ("I", "5A"): 0,  # NavIC L5 SPS
    ("C", "5P"): 7,  # B2a pilot
    ("C", "5X"): 7,
    ("C", "5D"): 8,  # B2a data
}

_BDS_B1I = 0  # B1I D1; +1 for D2 (GEO)
_BDS_B2I = 2  # B2I D1; +1 for D2 (GEO)
_BDS_B1C_PILOT = 5
_BDS_B1C_DATA = 6


def bds_is_geo(prn: int) -> bool:
    """BeiDou GEO satellites broadcast D2 navigation data (BDS-SIS-ICD B1I 3.0 §5.2)."""
    return prn <= 5 or 59 <= prn <= 63


def ublox_signal(system: str, code: str, prn: int, version: float) -> Optional[int]:
    """u-blox sigId of the RINEX observation code's signal, e.g. ("C", "2I", 7, 3.03) → 0.

    ``code`` is band + attribute ("1C", "7Q"); None when u-blox has no such signal.
    BeiDou B1I is band 2 in RINEX 3.01 and 3.03+ but band 1 in 3.02 (RINEX 3.03 release notes:
    "BeiDou B1 observation codes back to the RINEX 3.01 convention"); from 3.04 band 1 is B1C,
    so only the ambiguous C1X depends on the version. GEO PRNs get the D2 sigIds.
    """
    if system != "C":
        return _SIG_ID.get((system, code))
    d2 = 1 if bds_is_geo(prn) else 0
    band, attr = code[0], code[1:]
    if (band == "2" and attr in ("I", "Q", "X")) or (band == "1" and attr in ("I", "Q")):
        return _BDS_B1I + d2
    if band == "1" and attr == "X":
        return _BDS_B1C_PILOT if version >= 3.035 else _BDS_B1I + d2
    if band == "1" and attr == "P":
        return _BDS_B1C_PILOT
    if band == "1" and attr == "D":
        return _BDS_B1C_DATA
    if band == "7" and attr in ("I", "X"):
        return _BDS_B2I + d2
    return _SIG_ID.get((system, code))


def ublox_sv_id(system: str, prn: int) -> int:
    """u-blox svId of a RINEX satellite: QZSS Jnn is PRN 192+nn → svId nn; SBAS Snn is PRN
    100+nn → svId 100+nn; the others keep the RINEX number (GLONASS: slot)."""
    return prn + 100 if system == "S" else prn


def gps_week_tow(year: int, month: int, day: int, hour: int, minute: int,
                 second: float) -> Tuple[int, float]:
    """GPS week and seconds of week [s] of a calendar date-time read in GPS time."""
    days = _dt.date(year, month, day).toordinal() - _GPS_EPOCH_ORDINAL
    week, dow = divmod(days, 7)
    return week, dow * 86400.0 + hour * 3600.0 + minute * 60.0 + second


def leap_seconds_field(line: str, beidou_file: bool = False) -> int:
    """GPS − UTC [s] of a LEAP SECONDS header line (RINEX 3: I6 current leap seconds). Marked
    "BDS" in columns 25–27, or in a BeiDou-only file (3.02 writers leave it unmarked, as the
    navigation loader also assumes), it is BDT − UTC, 14 s less."""
    value = int(line[0:6])
    return value + 14 if line[24:27] == "BDS" or beidou_file else value


def nav_leap_seconds(path: PathLike) -> Optional[int]:
    """GPS − UTC [s] from a RINEX navigation file's header, or None when it has no LEAP SECONDS
    line (or cannot be read: the navigation loader reports that)."""
    try:
        with open(path, encoding="ascii", errors="replace") as f:
            beidou = False
            for _, line in zip(range(500), f):
                label = line[60:80].strip()
                if label == "RINEX VERSION / TYPE":
                    beidou = line[40:41] == "C"
                elif label == "LEAP SECONDS":
                    return leap_seconds_field(line, beidou)
                if label == "END OF HEADER":
                    return None
    except (OSError, ValueError):
        return None
    return None


@dataclass(frozen=True)
class ObsHeader:
    """What skyvis uses from a RINEX 3 observation header."""

    version: float
    satellite_system: str                    # "M" mixed, or one system letter
    obs_types: Dict[str, Tuple[str, ...]]    # per system letter: ("C1C", "L1C", ...)
    approx_xyz_m: Optional[Tuple[float, float, float]]  # APPROX POSITION XYZ [m], ECEF
    glonass_k: Dict[int, int]                # GLONASS slot → frequency number k (-7..+6)
    time_system: str                         # of the epochs: "GPS" (or "QZS", the same scale)
    interval_s: Optional[float]              # INTERVAL [s]
    first_obs: Optional[Tuple[int, int, int, int, int, float]]  # TIME OF FIRST OBS
    obs_scale: Dict[Tuple[str, str], float] = field(default_factory=dict)  # OBS SCALE FACTOR
    leap_s: Optional[int] = None             # LEAP SECONDS: GPS − UTC [s], when the header has it


@dataclass(frozen=True)
class ObsEpoch:
    """One observation epoch: GPS time and the measurement table (MEASUREMENT_DTYPE)."""

    week: int                       # GPS week
    tow: float                      # GPS seconds of week [s]
    flag: int                       # 0 OK, 1 power failure since the previous epoch
    clock_offset_s: Optional[float]  # receiver clock offset [s], if the file has it
    meas: np.ndarray


_HATANAKA = "Hatanaka-compressed RINEX (.crx) is not supported; decompress with crx2rnx"
_RINEX2 = "RINEX 2 observation files are not supported; convert with gfzrnx or RTKLIB convbin"


def _open_text(path: PathLike) -> TextIO:
    """The file as text lines, gunzipped when it starts with the gzip magic."""
    name = os.fspath(path)
    if os.path.isdir(name):
        raise SourceError(f"{name}: is a directory, not a RINEX observation file")
    try:
        raw = open(name, "rb")
    except OSError as e:
        raise SourceError(f"{name}: cannot open ({e.strerror or e})") from None
    magic = raw.peek(2)[:2] if hasattr(raw, "peek") else b""
    if magic == b"\x1f\x9d":
        raw.close()
        raise SkyvisError(f"{name}: Unix-compressed (.Z) files are not supported; gunzip it first")
    binary = raw
    if magic == b"\x1f\x8b":
        raw.close()
        binary = gzip.open(name, "rb")  # owns its file: closing the text wrapper closes it
    return io.TextIOWrapper(binary, encoding="ascii", errors="replace", newline=None)


class _HeaderBuilder:
    """Mutable header state: filled by the header, updated by epoch-flag 3/4 header records."""

    def __init__(self) -> None:
        self.version = 0.0
        self.satellite_system = ""
        self.obs_types: Dict[str, List[str]] = {}
        self.approx_xyz_m: Optional[Tuple[float, float, float]] = None
        self.glonass_k: Dict[int, int] = {}
        self.time_system = ""
        self.interval_s: Optional[float] = None
        self.first_obs: Optional[Tuple[int, int, int, int, int, float]] = None
        self.obs_scale: Dict[Tuple[str, str], float] = {}
        self.leap_s: Optional[int] = None
        self._last_sys = ""      # SYS / # / OBS TYPES continuation lines
        self._scale_cont: Optional[Tuple[str, float]] = None

    def apply(self, line: str) -> None:
        """One header line (RINEX 3.05 Table A2); raises ValueError on a malformed value."""
        label = line[60:80].strip()
        if label == "SYS / # / OBS TYPES":
            sys_ = line[0]
            if sys_ != " ":
                self._last_sys = sys_
                self.obs_types[sys_] = []
            elif not self._last_sys:
                raise ValueError("SYS / # / OBS TYPES continuation without a system")
            types = self.obs_types[self._last_sys]
            for i in range(13):
                t = line[7 + 4 * i : 10 + 4 * i].strip()
                if t:
                    types.append(t)
        elif label == "GLONASS SLOT / FRQ #":
            for i in range(8):
                sat = line[4 + 7 * i : 7 + 7 * i]
                if sat.strip() and sat[0] == "R":
                    self.glonass_k[int(sat[1:3])] = int(line[8 + 7 * i : 10 + 7 * i])
        elif label == "APPROX POSITION XYZ":
            self.approx_xyz_m = (float(line[0:14]), float(line[14:28]), float(line[28:42]))
        elif label == "INTERVAL":
            self.interval_s = float(line[0:10])
        elif label == "TIME OF FIRST OBS":
            self.first_obs = (int(line[0:6]), int(line[6:12]), int(line[12:18]),
                              int(line[18:24]), int(line[24:30]), float(line[30:43]))
            self.time_system = line[48:51].strip()
        elif label == "LEAP SECONDS":
            self.leap_s = leap_seconds_field(line)
        elif label == "OBS SCALE FACTOR":
            if line[0] != " ":
                self._scale_cont = (line[0], float(int(line[2:6])))
            if self._scale_cont is not None:
                sys_, factor = self._scale_cont
                for i in range(12):
                    t = line[11 + 4 * i : 14 + 4 * i].strip()
                    if t:
                        self.obs_scale[(sys_, t)] = factor

    def freeze(self) -> ObsHeader:
        return ObsHeader(self.version, self.satellite_system,
                         {s: tuple(t) for s, t in self.obs_types.items()}, self.approx_xyz_m,
                         dict(self.glonass_k), self.time_system, self.interval_s,
                         self.first_obs, dict(self.obs_scale), self.leap_s)


def _check_first_line(name: str, line: str) -> Tuple[float, str]:
    label = line[60:80].strip()
    if label.startswith("CRINEX VERS") or name.lower().endswith((".crx", ".crx.gz")):
        raise SkyvisError(f"{name}: {_HATANAKA}")
    if label != "RINEX VERSION / TYPE":
        raise SkyvisError(f"{name}: not a RINEX observation file (no RINEX VERSION / TYPE line)")
    try:
        version = float(line[0:9])
    except ValueError:
        raise SkyvisError(f"{name}: not a RINEX observation file (bad version {line[0:9]!r})") \
            from None
    if line[20] in "NGHL" or "NAV" in line[20:40].upper():
        raise SkyvisError(f"{name}: a RINEX {version:g} navigation file, not observations: --nav takes "
                          "navigation files (RINEX 3)")
    if line[20] != "O":
        raise SkyvisError(f"{name}: not a RINEX observation file (file type {line[20]!r})")
    if version < 3.0:
        raise SkyvisError(f"{name}: {_RINEX2}")
    if version >= 5.0:
        raise SkyvisError(f"{name}: RINEX version {version:.2f} is not supported")
    return version, line[40]


# Longest first line still taken for a header line: a binary file without newlines is not read
# into memory whole before it is rejected.
_MAX_HEADER_LINE = 512

_ACCEPTED_TIME_SYSTEMS = ("GPS", "QZS")  # QZSST is steered to GPST (IS-QZSS-PNT §3.2.1)


def _read_header(name: str, f: TextIO) -> Tuple[_HeaderBuilder, int]:
    """Parse the header; returns it and the number of header lines."""
    first = f.readline(_MAX_HEADER_LINE).rstrip("\r\n").ljust(80)
    if not first.strip():
        raise SkyvisError(f"{name}: not a RINEX observation file (empty or blank first line)")
    h = _HeaderBuilder()
    h.version, h.satellite_system = _check_first_line(name, first)
    n = 1
    for line in f:
        n += 1
        line = line.rstrip("\r\n").ljust(80)
        if line[60:73] == "END OF HEADER":
            break
        try:
            h.apply(line)
        except (ValueError, IndexError):
            raise SkyvisError(f"{name}:{n}: malformed header line {line[60:80].strip()!r}") \
                from None
    else:
        raise SkyvisError(f"{name}: RINEX header has no END OF HEADER line")
    if not h.obs_types:
        raise SkyvisError(f"{name}: RINEX header has no SYS / # / OBS TYPES line")
    if not h.time_system:
        # RINEX 3.05 Table A2: blank only in single-system files, meaning that system's time.
        h.time_system = {"G": "GPS", "J": "QZS"}.get(h.satellite_system, "")
    if h.time_system not in _ACCEPTED_TIME_SYSTEMS:
        shown = h.time_system or f"none given for system {h.satellite_system!r}"
        raise SkyvisError(f"{name}: epochs are in time system {shown}; only GPS time is supported")
    return h, n


def read_header(path: PathLike) -> ObsHeader:
    """The header of a RINEX 3 observation file (plain or gzip)."""
    name = os.fspath(path)
    with _open_text(path) as f:
        try:
            return _read_header(name, f)[0].freeze()
        except (EOFError, OSError, gzip.BadGzipFile) as e:
            raise SkyvisError(f"{name}: cannot read ({e})") from None


# Column layout of the observation records (RINEX 3.05 Table A3): satellite id in columns
# 1-3, then per observation F14.3, LLI (I1), signal strength (I1).
_FIELD = 16


class _SignalPlan:
    """Where one signal's observations sit in a satellite line of one system."""

    __slots__ = ("code", "ic", "il", "id", "is_", "sig_mo", "sig_geo",
                 "sc_c", "sc_l", "sc_d", "sc_s")

    def __init__(self, code: str) -> None:
        self.code = code
        self.ic = self.il = self.id = self.is_ = -1
        self.sig_mo: Optional[int] = None
        self.sig_geo: Optional[int] = None
        self.sc_c = self.sc_l = self.sc_d = self.sc_s = 1.0


def _plans(h: _HeaderBuilder) -> Dict[str, Tuple[int, List[_SignalPlan]]]:
    """Per system: number of observation types and the signals a row can come from."""
    out: Dict[str, Tuple[int, List[_SignalPlan]]] = {}
    for sys_, types in h.obs_types.items():
        by_code: Dict[str, _SignalPlan] = {}
        for i, t in enumerate(types):
            if len(t) != 3 or t[0] not in "CLDS":
                continue
            p = by_code.setdefault(t[1:], _SignalPlan(t[1:]))
            scale = h.obs_scale.get((sys_, t), 1.0)
            if t[0] == "C":
                p.ic, p.sc_c = i, scale
            elif t[0] == "L":
                p.il, p.sc_l = i, scale
            elif t[0] == "D":
                p.id, p.sc_d = i, scale
            else:
                p.is_, p.sc_s = i, scale
        plans = []
        for p in by_code.values():
            if p.ic < 0 and p.il < 0:
                continue  # Doppler or C/N0 alone makes no row
            if sys_ == "C":
                p.sig_mo = ublox_signal(sys_, p.code, 6, h.version)
                p.sig_geo = ublox_signal(sys_, p.code, 1, h.version)
            else:
                p.sig_mo = p.sig_geo = ublox_signal(sys_, p.code, 1, h.version)
            plans.append(p)
        out[sys_] = (len(types), plans)
    return out


# The columns a RINEX file fills, in the order _build() makes them; every other column of
# MEASUREMENT_DTYPE gets the value the engine gives a fresh row (NaN, 0, label -1, tracked 1).
_FILLED = ("pseudorange_m", "carrier_phase_cyc", "doppler_hz", "cn0_dbhz", "locktime_s",
           "gnss_id", "sv_id", "sig_id", "freq_id", "pr_valid", "cp_valid", "half_cyc")
_FILLED_DTYPE = np.dtype([(n, MEASUREMENT_DTYPE.fields[n][0]) for n in _FILLED])
_DEFAULTS = {n: (_NAN if MEASUREMENT_DTYPE.fields[n][0].kind == "f" else 0)
             for n in MEASUREMENT_DTYPE.names if n not in _FILLED}
_DEFAULTS.update(label=-1, tracked=1)


def _table(rows: List[tuple]) -> np.ndarray:
    filled = np.array(rows, dtype=_FILLED_DTYPE)
    out = np.empty(len(rows), dtype=MEASUREMENT_DTYPE)
    for name in _FILLED:
        out[name] = filled[name]
    for name, value in _DEFAULTS.items():
        out[name] = value
    return out


def _value(line: str, i: int) -> float:
    """Observation i of a padded satellite line; NaN when blank or 0.0 (RINEX: missing).
    ValueError for a field that is not an F14.3 number: not finite (F14.3 cannot hold inf or
    nan), or without its decimal point in column 11 of the field (a line cut mid-number, whose
    digits would read as another value)."""
    s = line[3 + _FIELD * i : 17 + _FIELD * i]
    if s.isspace():
        return _NAN
    if s[10] != ".":
        raise ValueError(f"observation {s.strip()!r} is not an F14.3 number")
    v = float(s)
    if not math.isfinite(v):
        raise ValueError(f"observation {s.strip()!r}")
    return v if v != 0.0 else _NAN


def _lli(line: str, i: int) -> int:
    c = line[17 + _FIELD * i]
    return 0 if c == " " else int(c)


class ObsReader:
    """Iterator over the epochs of one RINEX 3 observation file; see :func:`read_obs`.

    ``header`` is the file header, ``stats`` counts what was read and skipped: epochs, rows,
    event_records (epoch flags 2-5), special_lines (their lines), cycle_slip_records (flag 6),
    cycle_slip_lines, malformed_lines, truncated_epochs (fewer satellite lines than announced),
    read_errors (a cut or damaged gzip stream ended the file), unknown_signals (obs codes with
    no u-blox signal, once per header), unknown_systems (satellite lines of a system without
    OBS TYPES or u-blox gnssId), out_of_order_epochs (an epoch at or before the previous one's
    time: skipped, as RTKLIB keeps one record per time in order).
    """

    def __init__(self, path: PathLike, on_error: str = "skip") -> None:
        if on_error not in ("skip", "raise"):
            raise ValueError(f"on_error must be 'skip' or 'raise', not {on_error!r}")
        self.name = os.fspath(path)
        self._on_error = on_error
        self.stats = {k: 0 for k in (
            "epochs", "rows", "event_records", "special_lines", "cycle_slip_records",
            "cycle_slip_lines", "malformed_lines", "truncated_epochs", "read_errors",
            "unknown_signals", "unknown_systems", "out_of_order_epochs")}
        self._last_t: Optional[float] = None  # GPS seconds of the last epoch given
        #: System letter + RINEX signal code ("G1W") of every observation type no u-blox signal
        #: here maps (its rows are not read).
        self.unread_codes: set = set()
        self._f = _open_text(path)
        try:
            self._h, self._line_no = _read_header(self.name, self._f)
        except (EOFError, OSError, gzip.BadGzipFile) as e:
            self._f.close()
            raise SkyvisError(f"{self.name}: cannot read ({e})") from None
        except BaseException:
            self._f.close()
            raise
        self.header = self._h.freeze()
        self._set_plans()
        self._arcs: Dict[Tuple[str, int, str], Tuple[float, int]] = {}
        self._gen = self._epochs()

    # -- iterator protocol -------------------------------------------------------------------
    def __iter__(self) -> "ObsReader":
        return self

    def __next__(self) -> ObsEpoch:
        return next(self._gen)

    def close(self) -> None:
        self._gen.close()
        self._f.close()

    def __enter__(self) -> "ObsReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- parsing ---------------------------------------------------------------------------
    def _set_plans(self) -> None:
        self._plans = _plans(self._h)
        unknown = [(sys_, p.code) for sys_, plans in self._plans.items() for p in plans[1] if p.sig_mo is None]
        self.stats["unknown_signals"] += len(unknown)
        self.unread_codes.update(f"{sys_}{code}" for sys_, code in unknown)

    def _damage(self, what: str) -> None:
        self.stats[what] += 1
        if self._on_error == "raise":
            raise ParseError(f"{self.name}:{self._line_no}: {what.replace('_', ' ')}")

    def _lines(self) -> Iterator[str]:
        try:
            for line in self._f:
                self._line_no += 1
                yield line.rstrip("\r\n")
        except (EOFError, OSError, gzip.BadGzipFile):
            self._damage("read_errors")  # cut or damaged gzip stream: the rest is lost

    def _epochs(self) -> Iterator[ObsEpoch]:
        try:
            yield from self._read_epochs()
        finally:  # at the end, on close(), or when an abandoned reader is collected
            self._f.close()

    def _read_epochs(self) -> Iterator[ObsEpoch]:
        lines = self._lines()
        pending: Optional[str] = None
        while True:
            line = pending if pending is not None else next(lines, None)
            pending = None
            if line is None:
                return
            if not line.startswith(">"):
                if line.strip():
                    self._damage("malformed_lines")
                continue
            head = line.ljust(56)
            try:
                flag = int(head[31])
                count = int(head[32:35])
            except ValueError:
                self._damage("malformed_lines")
                continue
            if flag >= 2:
                self.stats["cycle_slip_records" if flag == 6 else "event_records"] += 1
                for _ in range(count):
                    sl = next(lines, None)
                    if sl is None:
                        self._damage("truncated_epochs")
                        return
                    self.stats["cycle_slip_lines" if flag == 6 else "special_lines"] += 1
                    if flag in (3, 4) and len(sl) > 60:
                        self._header_record(sl)
                continue
            try:
                week, tow = gps_week_tow(int(head[2:6]), int(head[7:9]), int(head[10:12]),
                                         int(head[13:15]), int(head[16:18]), float(head[18:29]))
                if week < 0:
                    raise ValueError("epoch before the GPS epoch (1980-01-06)")
                clk = head[41:56]
                clock_offset_s = float(clk) if clk.strip() else None
            except ValueError:
                self._damage("malformed_lines")
                continue
            sat_lines = []
            for _ in range(count):
                sl = next(lines, None)
                if sl is None or sl.startswith(">"):
                    break
                sat_lines.append(sl)
            if len(sat_lines) < count:
                self._damage("truncated_epochs")
                if sl is None:
                    return
                pending = sl
                continue
            t_abs = week * SECONDS_PER_WEEK + tow
            if self._last_t is not None and t_abs <= self._last_t + 1e-6:  # a repeat, or time going back
                self._damage("out_of_order_epochs")
                continue
            self._last_t = t_abs
            yield self._build(week, tow, flag, clock_offset_s, sat_lines)

    def _header_record(self, line: str) -> None:
        """A header line inside an epoch-flag 3/4 event: applied, and the plans rebuilt."""
        line = line.ljust(80)
        try:
            self._h.apply(line)
        except (ValueError, IndexError):
            self._damage("malformed_lines")
            return
        if line[60:80].strip() in ("SYS / # / OBS TYPES", "OBS SCALE FACTOR"):
            self._set_plans()

    def _build(self, week: int, tow: float, flag: int, clock_offset_s: Optional[float],
               sat_lines: List[str]) -> ObsEpoch:
        rows = []
        epoch_no = self.stats["epochs"]
        t_abs = week * SECONDS_PER_WEEK + tow
        arcs = self._arcs
        glonass_k = self._h.glonass_k
        plans_by_sys = self._plans
        for sl in sat_lines:
            sys_ = sl[:1]
            entry = plans_by_sys.get(sys_)
            gnss_id = GNSS_ID.get(sys_)
            if not sys_ or sys_ not in "GRECJSI":  # not a satellite line at all (a blank one too)
                self._damage("malformed_lines")
                continue
            if entry is None or gnss_id is None:
                self.stats["unknown_systems"] += 1
                continue
            n_types, plans = entry
            line = sl.ljust(3 + _FIELD * n_types)
            try:
                prn = int(line[1:3])
                sat_rows = []
                for p in plans:
                    sig = p.sig_mo
                    if sys_ == "C" and bds_is_geo(prn):
                        sig = p.sig_geo
                    if sig is None:
                        continue
                    pr = _value(line, p.ic) / p.sc_c if p.ic >= 0 else _NAN
                    cp = _value(line, p.il) / p.sc_l if p.il >= 0 else _NAN
                    pr_ok = pr > 0.0
                    cp_ok = cp == cp
                    if not (pr_ok or cp_ok):
                        continue
                    do = _value(line, p.id) / p.sc_d if p.id >= 0 else _NAN
                    cn0 = _value(line, p.is_) / p.sc_s if p.is_ >= 0 else _NAN
                    lli = _lli(line, p.il) if cp_ok else 0
                    key = (sys_, prn, p.code)
                    if cp_ok:
                        arc = arcs.get(key)
                        if arc is None or lli & 1 or arc[1] != epoch_no - 1:
                            arc = (t_abs, epoch_no)
                        arcs[key] = (arc[0], epoch_no)
                        lock_s = t_abs - arc[0]
                    else:
                        arcs.pop(key, None)
                        lock_s = 0.0
                    freq_id = glonass_k.get(prn, -7) + 7 if sys_ == "R" else 0
                    sat_rows.append((
                        pr if pr_ok else _NAN, cp, do, cn0, lock_s, gnss_id,
                        ublox_sv_id(sys_, prn), sig, freq_id, 1 if pr_ok else 0,
                        1 if cp_ok else 0, 1 if cp_ok and not lli & 2 else 0))
            except ValueError:
                self._damage("malformed_lines")
                continue
            rows.extend(sat_rows)
        self.stats["epochs"] += 1
        self.stats["rows"] += len(rows)
        return ObsEpoch(week, tow, flag, clock_offset_s, _table(rows))


def read_obs(path: PathLike, *, on_error: str = "skip") -> ObsReader:
    """Epochs of a RINEX 3 observation file (plain or gzip), as :class:`ObsEpoch`.

    Header problems raise :class:`SkyvisError` at once. on_error: "skip" (default) counts
    malformed lines, truncated epochs and the like in ``reader.stats`` and goes on; "raise"
    raises :class:`ParseError` at the first one.
    """
    return ObsReader(path, on_error=on_error)
