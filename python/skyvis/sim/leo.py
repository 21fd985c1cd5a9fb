# SPDX-License-Identifier: BSD-3-Clause
"""Satellites from two-line element sets, propagated with SGP4, in ECEF and as az/el from a site.

TLE format: CelesTrak "NORAD Two-Line Element Set Format" (69 columns; column 69 is a checksum,
the sum of the digits of columns 1–68 plus one for each '-', modulo 10). Propagation: the `sgp4`
package (Vallado's C++ SGP4, WGS-72 constants, as used to fit the element sets). Frames: SGP4
yields TEME; TEME → PEF is a rotation about z by the IAU-82 GMST, Vallado, Crawford, Hujsak &
Kelso, "Revisiting Spacetrack Report #3", AIAA 2006-6753, Appendix C. Polar motion (PEF → ITRF)
is ignored: |xp|, |yp| stay below ~0.5″ (2.4 µrad), i.e. ≲ 10–15 m at LEO radius and ~0.001° of
elevation from the ground, far below the ~1 km (growing km/day) error of SGP4 on public TLEs.
UT1 − UTC is a parameter (default 0 s); leaving it out (|UT1 − UTC| < 0.9 s) rotates the orbit
by up to ~450 m along the equator at LEO radius (≲ 0.03° seen from the ground).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence, Union

import numpy as np
from sgp4.api import SGP4_ERRORS, WGS72, Satrec, SatrecArray

from skyvis.geodesy import ecef_to_enu

TLE_LINE_LENGTH = 69
GPS_EPOCH_JD = 2444244.5  # 1980-01-06 00:00 UTC
SECONDS_PER_DAY = 86400.0
DEFAULT_LEAP_S = 18  # GPS − UTC since 2017-01-01 (IERS Bulletin C)
J2000_JD = 2451545.0
# Earth rotation rate [rad/s] without LOD, the value of Vallado's teme2ecef (AIAA 2006-6753).
EARTH_ROTATION_RAD_S = 7.29211514670698e-05


@dataclass(frozen=True)
class Tle:
    """One element set: the two 69-column lines, the satellite name ('' in 2-line files) and the
    NORAD catalogue number (columns 3–7, Alpha-5 decoded by sgp4)."""

    name: str
    line1: str
    line2: str
    catalog_number: int
    epoch_jd: float  # TLE epoch, UTC Julian date: whole day (x.5) [day] ...
    epoch_fr: float  # ... plus this fraction [day], split as sgp4 does to keep precision


def tle_checksum(line: str) -> int:
    """Checksum of columns 1–68: sum of digits, '-' counts 1, everything else 0, modulo 10."""
    return sum(int(c) if c.isdigit() else (c == "-") for c in line[:68]) % 10


# Numeric fields checked before sgp4 sees them (its C++ reader takes letters as zeros):
# (line, name, first column, last column, kind); columns 1-based as in the format description.
_TLE_FIELDS = (
    (1, "epoch", 19, 32, "float"), (1, "mean motion derivative", 34, 43, "float"),
    (1, "mean motion 2nd derivative", 45, 52, "exp"), (1, "BSTAR", 54, 61, "exp"),
    (2, "inclination", 9, 16, "float"), (2, "right ascension of the node", 18, 25, "float"),
    (2, "eccentricity", 27, 33, "digits"), (2, "argument of perigee", 35, 42, "float"),
    (2, "mean anomaly", 44, 51, "float"), (2, "mean motion", 53, 63, "float"),
)
_EXP_FIELD = re.compile(r"[ +-]?\d{5}[+-]\d")  # implied decimal point: " 19503-1" = 0.19503e-1


def _field_ok(text: str, kind: str) -> bool:
    if kind == "digits":
        return text.isdigit()
    if kind == "exp":
        return _EXP_FIELD.fullmatch(text) is not None
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def parse_tle(line1: str, line2: str, name: str = "", where: str = "TLE") -> Tle:
    """Validate and parse one element set; `where` prefixes error messages (e.g. 'file:12').

    Raises ValueError (one line) on a wrong length, line number, checksum, a non-numeric field,
    mismatched catalogue numbers, or elements that SGP4 initialisation rejects.
    """
    lines = (line1.rstrip("\r\n "), line2.rstrip("\r\n "))
    for k, line in enumerate(lines, start=1):
        if len(line) != TLE_LINE_LENGTH:
            raise ValueError(f"{where}: TLE line {k} has {len(line)} characters, "
                             f"expected {TLE_LINE_LENGTH}: {line!r}")
        if line[0] != str(k) or line[1] != " ":
            raise ValueError(f"{where}: TLE line {k} does not start with '{k} ': {line!r}")
        if not line[68].isdigit():
            raise ValueError(f"{where}: TLE line {k} checksum column 69 is not a digit: {line!r}")
        if int(line[68]) != tle_checksum(line):
            raise ValueError(f"{where}: TLE line {k} checksum is {line[68]}, "
                             f"computed {tle_checksum(line)}: {line!r}")
    for k, field, first, last, kind in _TLE_FIELDS:
        text = lines[k - 1][first - 1:last]
        if not _field_ok(text if kind == "exp" else text.strip(), kind):
            raise ValueError(f"{where}: TLE line {k} {field} (columns {first}-{last}) "
                             f"is malformed: {text!r}")
    if lines[0][2:7] != lines[1][2:7]:
        raise ValueError(f"{where}: TLE catalogue numbers differ between lines 1 and 2: "
                         f"{lines[0][2:7]!r} vs {lines[1][2:7]!r}")
    try:
        sat = Satrec.twoline2rv(lines[0], lines[1], WGS72)
    except (ValueError, RuntimeError) as exc:  # unparsable numeric fields
        raise ValueError(f"{where}: TLE fields unreadable: {exc}".replace("\n", " ")) from None
    if sat.error != 0:
        raise ValueError(f"{where}: SGP4 rejects the elements of {lines[0][2:7].strip()}: "
                         f"{SGP4_ERRORS.get(sat.error, sat.error)}")
    return Tle(name=name.strip(), line1=lines[0], line2=lines[1], catalog_number=int(sat.satnum),
               epoch_jd=sat.jdsatepoch, epoch_fr=sat.jdsatepochF)


def _shown(text: str, limit: int = 70) -> str:
    """A line for an error message: quoted, at most `limit` characters."""
    return repr(text if len(text) <= limit else text[:limit] + "…")


def load_tles(paths: Union[str, Path, Iterable[Union[str, Path]]]) -> list[Tle]:
    """Element sets from 2-line or 3-line (name + 2 lines; a '0 ' name prefix is dropped) files.

    Blank lines are skipped. When a satellite appears more than once (e.g. gnss.txt and
    gps-operational.txt) the newest epoch is kept; order is that of first appearance.
    Raises ValueError naming file and line on any malformed element set.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    by_number: dict[int, Tle] = {}
    for path in paths:
        path = Path(path)
        rows = [(i, s.rstrip("\r\n ")) for i, s in
                enumerate(path.read_text(encoding="ascii", errors="replace").splitlines(), 1)]
        rows = [(i, s) for i, s in rows if s.strip()]
        k = 0
        while k < len(rows):
            lineno, text = rows[k]
            name = ""
            if not text.startswith(("1 ", "2 ")):  # name line of a 3-line set
                name = text[2:] if text.startswith("0 ") else text
                k += 1
                if k == len(rows):
                    raise ValueError(f"{path}:{lineno}: name line {_shown(text.strip())} "
                                     "is not followed by TLE line 1")
                lineno, text = rows[k]
            if not text.startswith("1 "):
                raise ValueError(f"{path}:{lineno}: expected TLE line 1, got {_shown(text)}"
                                 + ("" if text.isprintable() else " (not a text file of element sets?)"))
            if k + 1 == len(rows) or not rows[k + 1][1].startswith("2 "):
                raise ValueError(f"{path}:{lineno}: TLE line 1 is not followed by line 2")
            tle = parse_tle(text, rows[k + 1][1], name, where=f"{path}:{lineno}")
            old = by_number.get(tle.catalog_number)
            if old is None or (tle.epoch_jd, tle.epoch_fr) > (old.epoch_jd, old.epoch_fr):
                by_number[tle.catalog_number] = tle
            k += 2
    return list(by_number.values())


# CelesTrak names (gnss.txt) of the satellites a multi-GNSS receiver such as the u-blox F9 ranges
# to: GPS, GLONASS ("COSMOS"), Galileo ("(PRN Exx)"), BeiDou and QZSS; not SBAS, not NavIC.
_RECEIVER_GNSS_NAME = re.compile(r"^(GPS |COSMOS |BEIDOU|QZS-)|\(PRN E\d+\)")


def receiver_gnss(tles: Iterable[Tle]) -> list[Tle]:
    """The GPS, GLONASS, Galileo, BeiDou and QZSS element sets of a CelesTrak GNSS file, by name."""
    return [t for t in tles if _RECEIVER_GNSS_NAME.search(t.name)]


def gps_to_utc_jd(week: int, tow_s, leap_s: float = DEFAULT_LEAP_S) -> tuple[np.ndarray, np.ndarray]:
    """UTC Julian date split as (whole day + 0.5, fraction [day]) of GPS week / time of week [s].

    UTC = GPS − leap_s (IS-GPS-200 §20.3.3.5.2.4); the split keeps µs precision for sgp4.
    """
    s = np.asarray(tow_s, dtype=float) - leap_s
    days = np.floor(s / SECONDS_PER_DAY)
    return GPS_EPOCH_JD + 7.0 * week + days, (s - days * SECONDS_PER_DAY) / SECONDS_PER_DAY


def gmst82_rad(jd_ut1, fraction_ut1=0.0) -> np.ndarray:
    """Greenwich mean sidereal time [rad], IAU-82 (Aoki et al. 1982), of a UT1 Julian date.

    θ = 67310.54841 s + (876600 h + 8640184.812866 s)·T + 0.093104 s·T² − 6.2e−6 s·T³,
    T = (JD_UT1 − 2451545.0) / 36525, as Vallado's gstime (AIAA 2006-6753 Appendix C). The date
    may be split in two parts (whole, fraction) to keep precision.
    """
    whole = np.asarray(jd_ut1, dtype=float)
    frac = np.asarray(fraction_ut1, dtype=float)
    t = ((whole - J2000_JD) + frac) / 36525.0
    # 876600 h·T [s of time] = (JD − 2451545) days = whole turns + frac(JD): taken as the
    # fraction of the Julian date directly so that the large term does not eat precision.
    g_s = 67310.54841 + (8640184.812866 + (0.093104 - 6.2e-6 * t) * t) * t
    turns = np.mod(whole, 1.0) + np.mod(frac, 1.0) + g_s / SECONDS_PER_DAY
    return np.mod(turns, 1.0) * 2.0 * math.pi


def teme_to_ecef(r_teme, v_teme, jd_ut1, fraction_ut1=0.0):
    """TEME → PEF (used as ECEF/ITRF, polar motion ignored) position and velocity.

    r_ecef = R3(θ_GMST) r_teme,  v_ecef = R3(θ_GMST) v_teme − ω⊕ × r_ecef
    (AIAA 2006-6753 Appendix C, teme2ecef without polar motion and LOD). Shapes (..., 3), any
    length unit; velocity in that unit per second. Time broadcasts against the leading axes.
    """
    r = np.asarray(r_teme, dtype=float)
    v = np.asarray(v_teme, dtype=float)
    th = gmst82_rad(jd_ut1, fraction_ut1)
    c, s = np.cos(th), np.sin(th)
    x = c * r[..., 0] + s * r[..., 1]
    y = -s * r[..., 0] + c * r[..., 1]
    vx = c * v[..., 0] + s * v[..., 1] + EARTH_ROTATION_RAD_S * y
    vy = -s * v[..., 0] + c * v[..., 1] - EARTH_ROTATION_RAD_S * x
    r_out = np.stack(np.broadcast_arrays(x, y, r[..., 2]), axis=-1)
    v_out = np.stack(np.broadcast_arrays(vx, vy, v[..., 2]), axis=-1)
    return r_out, v_out


class LeoConstellation:
    """A set of TLE satellites propagated together (sgp4 SatrecArray) at GPS times.

    `ids` are NORAD catalogue numbers (int64 array); `names` in the same order. Satellites that
    SGP4 cannot propagate at the requested time (decayed, eccentricity out of range — usually a
    TLE far from its epoch) are left out of the returned arrays.
    """

    def __init__(self, tles: Sequence[Tle], leap_s: float = DEFAULT_LEAP_S, dut1_s: float = 0.0):
        """`leap_s` [s]: GPS − UTC. `dut1_s` [s]: UT1 − UTC (IERS Bulletin A), 0 if unknown."""
        self.tles = list(tles)
        self.ids = np.array([t.catalog_number for t in self.tles], dtype=np.int64)
        self.names = [t.name for t in self.tles]
        self.leap_s = leap_s
        self.dut1_s = dut1_s
        self._sats = [Satrec.twoline2rv(t.line1, t.line2, WGS72) for t in self.tles]
        self._array = SatrecArray(self._sats) if self._sats else None

    def __len__(self) -> int:
        return len(self.tles)

    def propagate_teme(self, jd_utc, fr_utc):
        """Raw SGP4 at one UTC Julian date (whole, fraction): (error codes [N], r [N,3] km,
        v [N,3] km/s) in TEME for every satellite; rows with a nonzero error code are NaN."""
        n = len(self._sats)
        if n == 0:
            return np.zeros(0, np.uint8), np.zeros((0, 3)), np.zeros((0, 3))
        jd = np.array([float(jd_utc)])
        fr = np.array([float(fr_utc)])
        e, r, v = self._array.sgp4(jd, fr)
        return e[:, 0], r[:, 0, :], v[:, 0, :]

    def states_ecef(self, week: int, tow_s: float):
        """(ids [N], position [N,3] m, velocity [N,3] m/s) in ECEF at GPS week / time of week."""
        jd, fr = gps_to_utc_jd(week, tow_s, self.leap_s)
        e, r_km, v_km_s = self.propagate_teme(jd, fr)
        ok = e == 0
        r, v = teme_to_ecef(r_km[ok] * 1e3, v_km_s[ok] * 1e3, jd, fr + self.dut1_s / SECONDS_PER_DAY)
        return self.ids[ok], r, v

    def positions_ecef(self, week: int, tow_s: float):
        """(ids [N], position [N,3] m) in ECEF (WGS-84 / ITRF, polar motion ignored)."""
        ids, r, _ = self.states_ecef(week, tow_s)
        return ids, r

    def az_el(self, week: int, tow_s: float, lat_deg: float, lon_deg: float, h_m: float):
        """(ids [N], azimuth [N] deg from north through east in [0, 360), elevation [N] deg) of
        every satellite from a WGS-84 geodetic site [deg, deg, m ellipsoidal height]."""
        ids, r = self.positions_ecef(week, tow_s)
        enu = ecef_to_enu(r, lat_deg, lon_deg, h_m)
        az = np.mod(np.degrees(np.arctan2(enu[:, 0], enu[:, 1])), 360.0)
        el = np.degrees(np.arctan2(enu[:, 2], np.hypot(enu[:, 0], enu[:, 1])))
        return ids, az, el

    def visible(self, week: int, tow_s: float, lat_deg: float, lon_deg: float, h_m: float,
                min_el_deg: float = 0.0):
        """az_el() restricted to satellites at or above `min_el_deg` [deg]."""
        ids, az, el = self.az_el(week, tow_s, lat_deg, lon_deg, h_m)
        keep = el >= min_el_deg
        return ids[keep], az[keep], el[keep]


def los_above_skymask(mask_deg, az_deg, el_deg) -> np.ndarray:
    """Line of sight of directions against a skymask (element i for azimuth i+1°): above the
    boundary of the 1° sector that holds the azimuth (the simulator's rule for LEO truth)."""
    mask = np.asarray(mask_deg, dtype=float)
    idx = (np.ceil(np.asarray(az_deg, dtype=float)).astype(int) - 1) % 360
    return np.asarray(el_deg, dtype=float) > mask[idx]
