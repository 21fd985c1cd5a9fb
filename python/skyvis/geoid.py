# SPDX-License-Identifier: BSD-3-Clause
"""Geoid undulation N (EGM96) for heights above mean sea level: H = h − N.

The grid (``data/egm96_1deg.i16``, written by tools/make_geoid_grid.py from PROJ's EGM96 15'
grid) holds EGM96 at every whole degree; bilinear between the nodes it stays within 0.22 m of
the 15' grid on average (1.7 m at the 99th percentile, points drawn uniform in latitude and
longitude; 7.9 m at worst, in the Andes and Himalaya). Plain Python, no numpy: the NMEA writer
uses it on recorded JSON lines too.
"""
from __future__ import annotations

import math
import sys
from array import array
from pathlib import Path
from typing import Optional

GRID_PATH = Path(__file__).with_name("data") / "egm96_1deg.i16"
_ROWS, _COLS = 181, 360  # lat −90…90° north, lon −180…179° east, 1° apart
_grid: Optional[array] = None


def _nodes() -> array:
    global _grid
    if _grid is None:
        g = array("h")
        g.frombytes(GRID_PATH.read_bytes())
        if sys.byteorder == "big":
            g.byteswap()  # stored little-endian
        if len(g) != _ROWS * _COLS:
            raise ValueError(f"{GRID_PATH}: {len(g)} nodes, not {_ROWS} x {_COLS}")
        _grid = g
    return _grid


def undulation_m(lat_deg: float, lon_deg: float) -> float:
    """EGM96 geoid height above the WGS-84 ellipsoid [m] at a geodetic latitude / longitude
    [deg], bilinear in the 1° grid (longitude wraps; latitude beyond ±90° is refused)."""
    if any(isinstance(v, (str, bytes, bool)) for v in (lat_deg, lon_deg)):
        raise TypeError(f"latitude and longitude are numbers [deg], not {lat_deg!r}, {lon_deg!r}")
    lat, lon = float(lat_deg), float(lon_deg)
    if not (math.isfinite(lat) and math.isfinite(lon)) or abs(lat) > 90.0:
        raise ValueError(f"no geoid height at latitude {lat_deg!r}, longitude {lon_deg!r}")
    g = _nodes()
    y = lat + 90.0
    x = (lon + 180.0) % 360.0
    i, j = min(int(y), _ROWS - 2), int(x) % _COLS
    fy, fx = y - i, x - int(x)
    j1 = (j + 1) % _COLS

    def node(r: int, c: int) -> float:
        return g[r * _COLS + c] / 100.0

    south = (1.0 - fx) * node(i, j) + fx * node(i, j1)
    north = (1.0 - fx) * node(i + 1, j) + fx * node(i + 1, j1)
    return (1.0 - fy) * south + fy * north
