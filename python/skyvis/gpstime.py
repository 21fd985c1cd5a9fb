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
