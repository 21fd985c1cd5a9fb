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

from typing import Callable, Optional, Sequence, Union

import numpy as np

from skyvis.geodesy import ecef_to_geodetic
from skyvis.sim.leo import LeoConstellation, Tle, gps_to_utc_jd, los_above_skymask

WEEK_S = 604800.0
#: SGP4 from public element sets drifts by kilometres a day for LEO: sets further than this from
#: the time they are propagated to [days] put the satellites degrees off (or below the Earth).
MAX_TLE_AGE_DAYS = 30.0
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

    ``visibility``: the skymask the satellites' visibility is read from — 360 values, or a
    callable ``(week, tow, rx_ecef_m) -> mask`` for one that changes (a moving receiver's truth,
    :class:`skyvis.sim.truth.SimTruth`.mask_at). ``leo_time_s``: GPS seconds at which the LEO
    sky is taken for the first epoch (LEO time = leo_time_s + (t − first epoch)); None: the
    epoch's own time. The first call raises ValueError when the median element set is more
    than ``max_age_days`` from that time. ``max_points``: when more satellites are above
    ``min_el_deg``, the subset spread most evenly over the sky (:func:`spread_subset`) is kept."""

    def __init__(self, tles: Sequence[Tle], visibility: Union[Sequence[float], Callable],
                 leo_time_s: Optional[float] = None, max_points: int = DEFAULT_MAX_POINTS, min_el_deg: float = 0.0,
                 max_age_days: float = MAX_TLE_AGE_DAYS) -> None:
        if callable(visibility):
            self.mask, self._mask_at = None, visibility
        else:
            self.mask, self._mask_at = _check_mask(visibility), None
        if max_points < 1:
            raise ValueError(f"max_points must be >= 1, not {max_points}")
        if not len(tles):
            raise ValueError("no element sets")
        self.constellation = LeoConstellation(tles)
        self._epochs_jd = np.array([t.epoch_jd + t.epoch_fr for t in tles])
        self.max_age_days = float(max_age_days)
        self.leo_time_s = leo_time_s
        self.max_points = int(max_points)
        self.min_el_deg = float(min_el_deg)
        self._first_s: Optional[float] = None

    def leo_time(self, week: int, tow: float) -> float:
        t = week * WEEK_S + tow
        if self._first_s is None:
            self._first_s = t
        return t if self.leo_time_s is None else self.leo_time_s + (t - self._first_s)

    def age_days(self, t_gps_s: float) -> float:
        """Median |element-set epoch − the given GPS time| [days]."""
        jd, fr = gps_to_utc_jd(int(t_gps_s // WEEK_S), t_gps_s % WEEK_S, self.constellation.leap_s)
        return float(np.median(np.abs(self._epochs_jd - (float(jd) + float(fr)))))

    def __call__(self, week: int, tow: float, rx_ecef_m):
        if rx_ecef_m is None:  # no position this epoch: no directions
            return None
        first = self._first_s is None
        t = self.leo_time(week, tow)
        if first and self.age_days(t) > self.max_age_days:
            raise ValueError(f"the element sets are {self.age_days(t):.0f} days from the LEO time (GPS week "
                             f"{int(t // WEEK_S)}, tow {t % WEEK_S:.0f} s): SGP4 holds for days, not months; "
                             "give the time of their sky (--tle-time) or sets of the log's date")
        mask = self.mask if self._mask_at is None else _check_mask(self._mask_at(week, tow, rx_ecef_m))
        lat, lon, h = ecef_to_geodetic(np.asarray(rx_ecef_m, dtype=float))
        _, az, el = self.constellation.az_el(int(t // WEEK_S), t % WEEK_S, lat, lon, h)
        keep = np.flatnonzero(el >= self.min_el_deg)
        keep = keep[spread_subset(az[keep], el[keep], self.max_points)]
        az, el = az[keep], el[keep]
        return az, el, los_above_skymask(mask, az, el)


def _check_mask(mask) -> np.ndarray:
    m = np.asarray(mask, dtype=float).ravel()
    if m.size != 360 or not np.all(np.isfinite(m)):
        raise ValueError("the visibility skymask needs 360 finite values")
    return m
