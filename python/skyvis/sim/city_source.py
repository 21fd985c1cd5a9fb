# SPDX-License-Identifier: BSD-3-Clause
"""The simulator's view of a city: receiver placement, frames, true skymask and walls, built on
:class:`skyvis.sim.city.City` from a scenario's [city] table."""
from __future__ import annotations

import numpy as np

from skyvis.sim.city import City, Horizon
from skyvis.sim.scenario import Scenario, ScenarioError
from skyvis.sim.signal_model import Walls


#: How far outside the extent of a model's buildings a receiver may stand [m]: at its edge, one
#: side of the sky is open because the model ends there.
OUTSIDE_MODEL_M = 50.0


class SimCity:
    """Heights: the city frame's "up" is the model's height (PLATEAU: orthometric); the
    simulator takes it as the ellipsoidal height of the receiver. That shifts every point of the
    scene by the same geoid undulation, which changes no geometry."""

    def __init__(self, city: City) -> None:
        self.city = city
        self._walls = None

    def receiver_enu(self, lat_deg: float, lon_deg: float, height_above_ground_m: float, *,
                     where: str, check_inside: bool = True) -> np.ndarray:
        e, n = self.city.to_enu(lat_deg, lon_deg)
        e, n = float(e), float(n)
        if len(self.city.prisms):  # far off the model nothing blocks: an open sky that looks like a result
            x0, y0, x1, y1 = self.city.extent_enu()
            off = max(x0 - e, e - x1, y0 - n, n - y1, 0.0)
            if off > OUTSIDE_MODEL_M:
                raise ScenarioError(f"{where} ({lat_deg:.6f}, {lon_deg:.6f}) is {off:.0f} m outside the city model "
                                    f"(its buildings span {x1 - x0:.0f} m × {y1 - y0:.0f} m): check lat and lon "
                                    "(swapped?)")
        if check_inside:
            try:
                self.city.skymask_enu(e, n, height_above_ground_m)
            except ValueError as exc:
                raise ScenarioError(f"{where} ({lat_deg:.6f}, {lon_deg:.6f}): {exc}") from None
        return np.array([e, n, self.city.ground_height_m(e, n) + height_above_ground_m])

    def check_outside(self, enu, where: str) -> None:
        """ScenarioError if the ENU point is inside a building."""
        try:
            self.city.check_outside(*enu)
        except ValueError as exc:
            raise ScenarioError(f"{where}: {exc}") from None

    def to_geodetic(self, east_m: float, north_m: float, up_m: float) -> tuple[float, float, float]:
        lat, lon = self.city.to_geodetic(east_m, north_m)
        return float(lat), float(lon), float(up_m)

    def horizon_enu(self, east_m: float, north_m: float, up_m: float) -> Horizon:
        """What makes the skyline there (City.horizon_enu): its skymask and its elevation at any
        azimuth, the edges found once."""
        return self.city.horizon_enu(east_m, north_m, up_m - self.city.ground_height_m(east_m, north_m))

    def walls(self) -> Walls:
        """Every prism edge as a vertical wall. City rings keep the solid on the left of each
        directed edge, so the right-hand normal of the edge points out of the building."""
        if self._walls is None:
            p0, p1, zb, zt = [], [], [], []
            for prism in self.city.prisms:
                for ring in prism.rings_enu_m:
                    ring = np.asarray(ring, dtype=float)[:, :2]
                    p0.append(ring)
                    p1.append(np.roll(ring, -1, axis=0))
                    zb.append(np.full(len(ring), prism.base_m))
                    zt.append(np.full(len(ring), prism.top_m))
            if p0:
                self._walls = Walls(np.concatenate(p0), np.concatenate(p1), np.concatenate(zb), np.concatenate(zt))
            else:
                e = np.zeros((0, 2))
                self._walls = Walls(e, e, np.zeros(0), np.zeros(0))
        return self._walls


def open_city(scenario: Scenario) -> SimCity:
    c = scenario.city
    try:
        if "geopackage" in c:
            policy = c.get("unknown_height_m", "storeys")
            return SimCity(City.from_geopackage(c["geopackage"], unknown_height_policy=policy,
                                                bridges_path=c.get("bridges")))
        return SimCity(City.canyon(float(c["street_width_m"]), float(c["height_left_m"]),
                                   float(c["height_right_m"]), float(c.get("street_azimuth_deg", 0.0)),
                                   float(c.get("length_m", 2000.0)), reference=(float(c["lat"]), float(c["lon"]))))
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"[city]: {exc}") from None
