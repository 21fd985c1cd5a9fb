# SPDX-License-Identifier: BSD-3-Clause
"""GPS time ↔ UTC (IS-GPS-200 §20.3.3.5.2.4: UTC = GPS − ΔtLS)."""
from __future__ import annotations

import datetime as _dt

GPS_EPOCH = _dt.datetime(1980, 1, 6, tzinfo=_dt.timezone.utc)
SECONDS_PER_WEEK = 604800.0


def gps_to_utc(week: int, tow_s: float, leap_s: int) -> _dt.datetime:
    """UTC instant of GPS week/time of week, given GPS−UTC leap seconds."""
    return GPS_EPOCH + _dt.timedelta(seconds=week * SECONDS_PER_WEEK + tow_s - leap_s)


def format_utc(t: _dt.datetime) -> str:
    """ISO 8601 with millisecond resolution and a Z suffix."""
    return t.strftime("%Y-%m-%dT%H:%M:%S.") + f"{t.microsecond // 1000:03d}Z"


def utc_to_gps(t: _dt.datetime, leap_s: int) -> tuple[int, float]:
    """GPS (week, time of week [s]) of a UTC instant (naive datetimes are taken as UTC)."""
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.timezone.utc)
    seconds = (t - GPS_EPOCH).total_seconds() + leap_s
    week = int(seconds // SECONDS_PER_WEEK)
    return week, seconds - week * SECONDS_PER_WEEK


def parse_utc(text: str) -> _dt.datetime:
    """ISO 8601 UTC ("2024-07-16T12:00:00Z", offset or naive = UTC); ValueError otherwise."""
    t = _dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    return t if t.tzinfo is not None else t.replace(tzinfo=_dt.timezone.utc)


#: GPS − UTC [s] from each UTC instant on (IERS Bulletin C; GPS time began at 0 s in 1980).
LEAP_SECONDS = (
    (_dt.datetime(1981, 7, 1), 1), (_dt.datetime(1982, 7, 1), 2), (_dt.datetime(1983, 7, 1), 3),
    (_dt.datetime(1985, 7, 1), 4), (_dt.datetime(1988, 1, 1), 5), (_dt.datetime(1990, 1, 1), 6),
    (_dt.datetime(1991, 1, 1), 7), (_dt.datetime(1992, 7, 1), 8), (_dt.datetime(1993, 7, 1), 9),
    (_dt.datetime(1994, 7, 1), 10), (_dt.datetime(1996, 1, 1), 11), (_dt.datetime(1997, 7, 1), 12),
    (_dt.datetime(1999, 1, 1), 13), (_dt.datetime(2006, 1, 1), 14), (_dt.datetime(2009, 1, 1), 15),
    (_dt.datetime(2012, 7, 1), 16), (_dt.datetime(2015, 7, 1), 17), (_dt.datetime(2017, 1, 1), 18),
)
#: The table holds up to here: IERS Bulletin C 70 (July 2025) announced no leap second for the
#: end of December 2025, so none can take effect before the end of June 2026.
LEAP_SECONDS_KNOWN_UNTIL = _dt.datetime(2026, 7, 1)


def gps_minus_utc(week: int, tow_s: float) -> "int | None":
    """GPS − UTC [s] at GPS week / time of week from :data:`LEAP_SECONDS`, or None after
    :data:`LEAP_SECONDS_KNOWN_UNTIL` (a leap second may have been added since)."""
    gps = GPS_EPOCH.replace(tzinfo=None) + _dt.timedelta(seconds=week * SECONDS_PER_WEEK + tow_s)
    leap = 0
    for start, value in LEAP_SECONDS:
        if gps - _dt.timedelta(seconds=value) >= start:
            leap = value
    return leap if gps - _dt.timedelta(seconds=leap) < LEAP_SECONDS_KNOWN_UNTIL else None
