# SPDX-License-Identifier: BSD-3-Clause
"""LEO satellites as a side input of the engine's skymask stage (paper 001 §3: LEO fixes the
geometry GNSS alone lacks).

Directions come from two-line element sets by SGP4 (skyvis.sim.leo) at the engine's position of
the epoch. Visibility comes from a skymask — today the simulator's true one, because receivers
do not report LEO signals yet; a receiver that measures LEO will supply measured visibility in
its place. ::

    source = LeoSkySource(load_tles(paths), true_mask, leo_time_s=...)
    engine.set_sky_point_source(source)
"""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from skyvis.geodesy import ecef_to_geodetic
from skyvis.sim.leo import LeoConstellation, Tle, los_above_skymask

WEEK_S = 604800.0
#: LEO points per epoch: paper 001 Table 3 has 170–190 LEO satellites over Hong Kong; the 2024
#: Starlink shells alone put ~330 above a Tokyo horizon, more than the skymask capacity.
DEFAULT_MAX_POINTS = 200


def spread_subset(az_deg, el_deg, n: int) -> np.ndarray:
    """Indices (ascending) of at most n directions spread evenly over the sky: greedy
    farthest-point sampling on the unit sphere from the highest one. Geometry only — the
    visibility plays no part, so the choice does not favour either class."""
    az = np.radians(np.asarray(az_deg, dtype=float))
    el = np.radians(np.asarray(el_deg, dtype=float))
    if az.size <= n:
        return np.arange(az.size)
    x = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    chosen = [int(np.argmax(el))]
    dist = 1.0 - x @ x[chosen[0]]
    for _ in range(n - 1):
        j = int(np.argmax(dist))
        chosen.append(j)
        dist = np.minimum(dist, 1.0 - x @ x[j])
    return np.sort(np.array(chosen))


class LeoSkySource:
    """Callable ``(week, tow, rx_ecef_m) -> (az_deg, el_deg, los)`` for
    :meth:`skyvis.Engine.set_sky_point_source`.

    ``leo_time_s``: GPS seconds at which the LEO sky is taken for the first epoch (LEO time =
    leo_time_s + (t − first epoch)); None: the epoch's own time. ``max_points``: when more
    satellites are above ``min_el_deg``, the subset spread most evenly over the sky
    (:func:`spread_subset`) is kept."""

    def __init__(self, tles: Sequence[Tle], visibility_mask: Sequence[float], leo_time_s: Optional[float] = None,
                 max_points: int = DEFAULT_MAX_POINTS, min_el_deg: float = 0.0) -> None:
        mask = np.asarray(visibility_mask, dtype=float).ravel()
        if mask.size != 360 or not np.all(np.isfinite(mask)):
            raise ValueError("the visibility skymask needs 360 finite values")
        if max_points < 1:
            raise ValueError(f"max_points must be >= 1, not {max_points}")
        self.constellation = LeoConstellation(tles)
        self.mask = mask
        self.leo_time_s = leo_time_s
        self.max_points = int(max_points)
        self.min_el_deg = float(min_el_deg)
        self._first_s: Optional[float] = None

    def leo_time(self, week: int, tow: float) -> float:
        t = week * WEEK_S + tow
        if self._first_s is None:
            self._first_s = t
        return t if self.leo_time_s is None else self.leo_time_s + (t - self._first_s)

    def __call__(self, week: int, tow: float, rx_ecef_m):
        if rx_ecef_m is None:  # no position this epoch: no directions
            return None
        t = self.leo_time(week, tow)
        lat, lon, h = ecef_to_geodetic(np.asarray(rx_ecef_m, dtype=float))
        _, az, el = self.constellation.az_el(int(t // WEEK_S), t % WEEK_S, lat, lon, h)
        keep = np.flatnonzero(el >= self.min_el_deg)
        keep = keep[spread_subset(az[keep], el[keep], self.max_points)]
        az, el = az[keep], el[keep]
        return az, el, los_above_skymask(self.mask, az, el)
