# SPDX-License-Identifier: BSD-3-Clause
"""WGS-84 geodetic ↔ ECEF ↔ local ENU for plotting and evaluation (numpy, vectorised).

Ellipsoid constants: NIMA TR8350.2 (3rd ed.) §3.2. Geodetic → ECEF: TR8350.2 eq. 4-14; ECEF →
geodetic by iterating that relation for the latitude.
ECEF → ENU: the rotation R(φ, λ) of ESA Navipedia "Transformations between ECEF and ENU
coordinates"; east = −sinλ·dx + cosλ·dy, north = −sinφ·cosλ·dx − sinφ·sinλ·dy + cosφ·dz,
up = cosφ·cosλ·dx + cosφ·sinλ·dy + sinφ·dz.
"""
from __future__ import annotations

import numpy as np

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


def geodetic_to_ecef(lat_deg, lon_deg, height_m) -> np.ndarray:
    """ECEF [m], shape (..., 3), of geodetic latitude/longitude [deg] and ellipsoidal height [m]."""
    lat = np.radians(np.asarray(lat_deg, dtype=float))
    lon = np.radians(np.asarray(lon_deg, dtype=float))
    h = np.asarray(height_m, dtype=float)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)  # prime-vertical radius
    x = (n + h) * np.cos(lat) * np.cos(lon)
    y = (n + h) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + h) * np.sin(lat)
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(ecef_m) -> np.ndarray:
    """Geodetic (lat [deg], lon [deg], h [m]), shape (..., 3), of ECEF [m]: fixed-point iteration
    on the latitude (φ ← atan2(z + e²N sinφ, p)), converged to < 1e-12 rad in 5 steps away from
    the poles."""
    x, y, z = np.moveaxis(np.asarray(ecef_m, dtype=float), -1, 0)
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(6):
        n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
        lat = np.arctan2(z + WGS84_E2 * n * np.sin(lat), p)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    cos_lat = np.cos(lat)
    h = np.where(np.abs(cos_lat) > 1e-9, p / np.where(cos_lat == 0, 1, cos_lat) - n,
                 np.abs(z) - n * (1.0 - WGS84_E2))
    return np.stack([np.degrees(lat), np.degrees(np.arctan2(y, x)), h], axis=-1)


def ecef_to_enu(ecef_m, lat0_deg, lon0_deg, height0_m) -> np.ndarray:
    """East/north/up [m], shape (..., 3), of ECEF points relative to a geodetic origin.

    The origin may be one point or one per row (broadcast), e.g. an interpolated reference.
    """
    d = np.asarray(ecef_m, dtype=float) - geodetic_to_ecef(lat0_deg, lon0_deg, height0_m)
    lat = np.radians(np.asarray(lat0_deg, dtype=float))
    lon = np.radians(np.asarray(lon0_deg, dtype=float))
    sl, cl, sp, cp = np.sin(lon), np.cos(lon), np.sin(lat), np.cos(lat)
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    e = -sl * dx + cl * dy
    n = -sp * cl * dx - sp * sl * dy + cp * dz
    u = cp * cl * dx + cp * sl * dy + sp * dz
    return np.stack(np.broadcast_arrays(e, n, u), axis=-1)


def geodetic_to_enu(lat_deg, lon_deg, height_m, lat0_deg, lon0_deg, height0_m) -> np.ndarray:
    """East/north/up [m], shape (..., 3), of geodetic points relative to a geodetic origin."""
    return ecef_to_enu(geodetic_to_ecef(lat_deg, lon_deg, height_m), lat0_deg, lon0_deg, height0_m)
