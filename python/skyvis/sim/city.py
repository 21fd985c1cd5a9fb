# SPDX-License-Identifier: BSD-3-Clause
"""City model (extruded footprints, overhead slabs, 3D bridge surfaces) and its exact skymask.

Frame: a local east/north tangent plane around a reference point (skyvis.geodesy, WGS-84; JGD2011
uses GRS80, whose flattening differs by 1.6e-11 — nothing at city scale). Heights are the model's
own z values (PLATEAU: Tokyo Peil orthometric height [m]); Earth curvature (d²/2R = 2 cm at 500 m)
is ignored.

Skymask bin definition. Element i (0…359) of a skymask is the boundary elevation [deg] of the ray
at azimuth exactly (i + 1)° clockwise from north (element 359 = 360° = north): the largest
elevation at which the vertical half-plane of that azimuth through the receiver meets any obstacle,
floored at 0° (horizon). Obstacles thinner than the 1° spacing between rays can fall between two
samples; that is the definition, not an error.

Exactness. An obstacle's cross-section with the half-plane is a set of segments whose ends lie on
the obstacle's edges (or on the receiver's vertical axis: then the obstacle is overhead and the
boundary is 90° in every azimuth). Along a straight segment the elevation seen from a point off it
is monotone, so the maximum is at an end: the crossing of an edge with the ray. Every edge is
intersected analytically with exactly the integer-degree rays inside the azimuth arc it subtends
(no marching). For a prism (constant top) only the top edges that face the receiver can hold the
maximum — a ray that leaves a footprint through a back edge entered it through a nearer front edge
at the same height — so back-facing edges are skipped; bridge surfaces keep every edge.

Sky visibility: DESIGN.md, paper 000 eq. (1) as corrected: Σ_az (90° − boundary(az)) / (90°·360°).
"""
from __future__ import annotations

import csv
import math
import re
import sqlite3
import struct
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional, Sequence, Union

import numpy as np

from skyvis.errors import SourceError
from skyvis.geodesy import WGS84_A_M, WGS84_E2, geodetic_to_enu
from skyvis.sim.geodesy_jp import jprcs_to_geodetic, jprcs_zone_of_epsg

SKYMASK_BINS = 360
STOREY_HEIGHT_M = 3.0  # PLATEAU LOD1 practice when only storeysAboveGround is known
UNKNOWN_MEASURED_HEIGHT = -9999.0  # PLATEAU "no value" code for measuredHeight
UNKNOWN_STOREYS = 9999  # PLATEAU "no value" code for storeysAboveGround
INSIDE_TOLERANCE_M = 1e-3  # a receiver closer than this to a wall counts as inside the building

# Geographic CRSs whose GeoPackage WKB stores x = longitude, y = latitude [deg] (JGD2000, WGS 84,
# JGD2011). GeoPackage 1.3 §2.1.3.1.1: coordinates are always x/y (easting/northing, lon/lat).
_GEOGRAPHIC_EPSG = {4612, 4326, 6668}

_AZ_DEG = np.arange(SKYMASK_BINS, dtype=float)  # table index k ↔ azimuth k° (0 ≡ 360)
_SIN_AZ = np.sin(np.radians(_AZ_DEG))
_COS_AZ = np.cos(np.radians(_AZ_DEG))


def _ray_elevation_deg(ux, uy, ax, ay, bx, by, za, zb) -> np.ndarray:
    """Elevation [deg] of the top of edge A→B (heights za, zb above the receiver) where the
    horizontal ray along (ux, uy) = (sin az, cos az) from the receiver meets it."""
    dx, dy = bx - ax, by - ay
    # Ray t·u meets edge A + s·D: s = (A × u) / (u × D).
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((ax * uy - ay * ux) / (ux * dy - uy * dx), 0.0, 1.0)
    s = np.nan_to_num(s, nan=0.0)
    return np.degrees(np.arctan2(za + s * (zb - za), np.hypot(ax + s * dx, ay + s * dy)))


def sky_visibility(mask_deg) -> float:
    """Sky visibility in [0, 1] of a 360-bin skymask [deg]: Σ (90° − boundary) / (90°·360°).

    DESIGN.md (paper 000 eqs. 1/8 as corrected: the printed sum is the blocked fraction).
    """
    mask = np.asarray(mask_deg, dtype=float)
    if mask.shape != (SKYMASK_BINS,):
        raise ValueError(f"a skymask has {SKYMASK_BINS} bins, got shape {mask.shape}")
    if not np.all(np.isfinite(mask)) or mask.min() < 0.0 or mask.max() > 90.0:
        raise ValueError("skymask elevations must be finite and within [0, 90] deg")
    return float(np.sum(90.0 - mask) / (90.0 * SKYMASK_BINS))


# ---------------------------------------------------------------------------------------------
# Data model
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Prism:
    """A vertical prism: footprint rings in the local frame, solid between base_m and top_m.

    `rings_enu_m`: (n, 2) east/north [m] arrays without the closing vertex, oriented so that the
    solid lies to the left of every directed edge (exterior counter-clockwise, holes clockwise).
    A building has its base on the ground; a prism whose base is above the receiver is an
    overhead slab (bridge deck, walkway, viaduct).
    """

    rings_enu_m: tuple
    base_m: float
    top_m: float
    name: str = ""


@dataclass(frozen=True)
class Surface:
    """A planar 3D polygon (one face of a bridge model): rings (n, 3) east/north/up [m]."""

    rings_enu_m: tuple
    name: str = ""


@dataclass(frozen=True)
class Site:
    """A surveyed test site: id, class (open / street / alley …), JGD2011 latitude/longitude."""

    site_id: str
    site_class: str
    lat_deg: float
    lon_deg: float
    height_m: Optional[float] = None


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _open_ring(ring) -> np.ndarray:
    """Ring as a float array without a repeated closing vertex; ValueError below 3 vertices."""
    ring = np.asarray(ring, dtype=float)
    if ring.ndim != 2 or ring.shape[1] < 2:
        raise ValueError(f"a ring is an (n, 2|3) array of vertices, got shape {ring.shape}")
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    if len(ring) < 3:
        raise ValueError("a ring needs at least 3 distinct vertices")
    return ring


def _is_single_ring(polygon) -> bool:
    """True for one ring of (x, y) vertices, False for a list of rings."""
    first = polygon[0]
    return np.isscalar(first[0]) if len(first) else False


def _oriented_polygon(rings: Sequence[np.ndarray]) -> list:
    """Exterior (first ring) counter-clockwise, holes clockwise: the solid lies left of each edge."""
    out = []
    for k, ring in enumerate(rings):
        ring = _open_ring(ring)[:, :2]
        ccw = _signed_area(ring) > 0.0
        if ccw != (k == 0):
            ring = ring[::-1]
        out.append(np.ascontiguousarray(ring))
    return out


def _ring_edges(rings: Iterable[np.ndarray]):
    """(x0, y0, x1, y1[, z0, z1]) arrays of all directed edges of closed rings."""
    starts, ends = [], []
    for ring in rings:
        starts.append(ring)
        ends.append(np.roll(ring, -1, axis=0))
    if not starts:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(starts), np.concatenate(ends)


# ---------------------------------------------------------------------------------------------
# The city
# ---------------------------------------------------------------------------------------------


class City:
    """Prisms (buildings, slabs) and 3D surfaces (bridges) in a local ENU frame, with exact skymasks.

    Build with :meth:`from_geopackage`, :meth:`from_prisms` or :meth:`canyon`. Attributes:
    `prisms`, `surfaces`, `reference_lat_deg`, `reference_lon_deg`, `height_sources` (count of
    buildings per height-policy branch), `duplicate_features_dropped`.
    """

    def __init__(self, prisms: Sequence[Prism], surfaces: Sequence[Surface] = (), *,
                 reference_lat_deg: float = 0.0, reference_lon_deg: float = 0.0,
                 ground_m: Optional[float] = 0.0, height_sources: Optional[dict] = None,
                 duplicate_features_dropped: int = 0):
        """`ground_m`: a flat ground height [m], or None to take the base of the nearest prism."""
        self.prisms = list(prisms)
        self.surfaces = list(surfaces)
        self.reference_lat_deg = float(reference_lat_deg)
        self.reference_lon_deg = float(reference_lon_deg)
        self.ground_m = None if ground_m is None else float(ground_m)
        self.height_sources = dict(height_sources or {})
        self.duplicate_features_dropped = int(duplicate_features_dropped)
        if self.ground_m is None and not self.prisms:
            raise ValueError("a city without prisms needs a flat ground_m")
        self._compile()

    # -- construction -----------------------------------------------------------------------

    def _compile(self) -> None:
        """Flatten every edge into numpy arrays once, so a skymask is a few vectorised passes."""
        p_start, p_end, p_idx = [], [], []
        for k, prism in enumerate(self.prisms):
            a, b = _ring_edges(prism.rings_enu_m)
            p_start.append(a)
            p_end.append(b)
            p_idx.append(np.full(len(a), k))
        self._p_a = np.concatenate(p_start) if p_start else np.zeros((0, 2))
        self._p_b = np.concatenate(p_end) if p_end else np.zeros((0, 2))
        self._p_idx = np.concatenate(p_idx) if p_idx else np.zeros(0, dtype=int)
        self._p_base = np.array([p.base_m for p in self.prisms], dtype=float)
        self._p_top = np.array([p.top_m for p in self.prisms], dtype=float)

        s_start, s_end, s_idx, planes = [], [], [], []
        for k, surf in enumerate(self.surfaces):
            a, b = _ring_edges(surf.rings_enu_m)
            s_start.append(a)
            s_end.append(b)
            s_idx.append(np.full(len(a), k))
            ext = surf.rings_enu_m[0]
            # Newell's normal of the exterior ring (robust for slightly non-planar faces).
            nxt = np.roll(ext, -1, axis=0)
            normal = np.array([
                np.sum((ext[:, 1] - nxt[:, 1]) * (ext[:, 2] + nxt[:, 2])),
                np.sum((ext[:, 2] - nxt[:, 2]) * (ext[:, 0] + nxt[:, 0])),
                np.sum((ext[:, 0] - nxt[:, 0]) * (ext[:, 1] + nxt[:, 1])),
            ])
            planes.append(np.concatenate([ext.mean(axis=0), normal]))
        s_a = np.concatenate(s_start) if s_start else np.zeros((0, 3))
        s_b = np.concatenate(s_end) if s_end else np.zeros((0, 3))
        self._s_a, self._s_b = s_a, s_b
        self._s_idx = np.concatenate(s_idx) if s_idx else np.zeros(0, dtype=int)
        self._s_plane = np.array(planes).reshape(-1, 6)

        # Skymask edges: prism top edges (back-face culled per query) + unique surface edges.
        s_key = np.round(np.concatenate([s_a, s_b], axis=1), 4)
        if len(s_key):
            canon = np.where(self._edge_is_reversed(s_key)[:, None],
                             np.concatenate([s_key[:, 3:], s_key[:, :3]], axis=1), s_key)
            _, keep = np.unique(canon, axis=0, return_index=True)
            s_a, s_b = s_a[np.sort(keep)], s_b[np.sort(keep)]
        top = self._p_top[self._p_idx]
        self._m_x0 = np.concatenate([self._p_a[:, 0], s_a[:, 0]])
        self._m_y0 = np.concatenate([self._p_a[:, 1], s_a[:, 1]])
        self._m_x1 = np.concatenate([self._p_b[:, 0], s_b[:, 0]])
        self._m_y1 = np.concatenate([self._p_b[:, 1], s_b[:, 1]])
        self._m_z0 = np.concatenate([top, s_a[:, 2]])
        self._m_z1 = np.concatenate([top, s_b[:, 2]])
        self._m_cull = np.concatenate([np.ones(len(top), bool), np.zeros(len(s_a), bool)])

    @staticmethod
    def _edge_is_reversed(key: np.ndarray) -> np.ndarray:
        """True where the end vertex sorts before the start vertex (lexicographic x, y, z)."""
        rev = np.zeros(len(key), dtype=bool)
        undecided = np.ones(len(key), dtype=bool)
        for c in range(3):
            lt, gt = key[:, c + 3] < key[:, c], key[:, c + 3] > key[:, c]
            rev |= undecided & lt
            undecided &= ~(lt | gt)
        return rev

    @classmethod
    def from_prisms(cls, prisms, *, reference: tuple = (0.0, 0.0), ground_m: float = 0.0) -> "City":
        """A city of (polygon_xy_m, base_m, top_m) prisms on flat ground at `ground_m` [m].

        `polygon_xy_m` is one (n, 2) east/north ring [m] or a list of rings (exterior, holes…).
        A prism with base_m above the ground is an overhead slab (bridge deck, walkway).
        `reference` is the (lat, lon) [deg] of the local origin, used by :meth:`skymask`.
        """
        out = []
        for k, item in enumerate(prisms):
            polygon, base_m, top_m = item[:3]
            name = item[3] if len(item) > 3 else f"prism {k}"
            if not top_m > base_m:
                raise ValueError(f"prism {k}: top_m ({top_m}) must exceed base_m ({base_m})")
            rings = [polygon] if _is_single_ring(polygon) else list(polygon)
            out.append(Prism(tuple(_oriented_polygon(rings)), float(base_m), float(top_m), str(name)))
        return cls(out, reference_lat_deg=reference[0], reference_lon_deg=reference[1],
                   ground_m=ground_m)

    @classmethod
    def canyon(cls, street_width_m: float, height_left_m: float, height_right_m: float,
               street_azimuth_deg: float = 0.0, length_m: float = 2000.0, gaps=(), *,
               depth_m: float = 20.0, reference: tuple = (0.0, 0.0)) -> "City":
        """A straight street canyon: two rows of prisms along a street through the origin.

        The street runs along `street_azimuth_deg` (clockwise from north), centred on the origin,
        from −length_m/2 to +length_m/2; walls stand at ±street_width_m/2 from the centreline,
        rows are `depth_m` deep, ground is 0 m. "left"/"right" are as seen walking along the
        street azimuth. `gaps`: (start_m, end_m, side) intervals along the street (metres from the
        origin, negative behind it) with no building on side "left", "right" or "both". A side of
        height ≤ 0 is open.
        """
        if not (street_width_m > 0 and length_m > 0 and depth_m > 0):  # NaN fails too
            raise ValueError("street_width_m, length_m and depth_m must be positive")
        if not all(math.isfinite(v) for v in (height_left_m, height_right_m, street_azimuth_deg, length_m, depth_m)):
            raise ValueError("canyon heights, azimuth, length and depth must be finite")
        cuts = {"left": [], "right": []}
        for gap in gaps:
            start, end, side = gap
            if not end > start:
                raise ValueError(f"gap {gap}: end_m must exceed start_m")
            if side not in ("left", "right", "both"):
                raise ValueError(f"gap {gap}: side must be 'left', 'right' or 'both'")
            for s in (("left", "right") if side == "both" else (side,)):
                cuts[s].append((float(start), float(end)))
        az = math.radians(street_azimuth_deg)
        along = np.array([math.sin(az), math.cos(az)])
        right = np.array([math.cos(az), -math.sin(az)])  # azimuth + 90°
        half = 0.5 * length_m
        prisms = []
        for side, height, sign in (("left", height_left_m, -1.0), ("right", height_right_m, 1.0)):
            if height <= 0:
                continue
            segments = [(-half, half)]
            for g0, g1 in sorted(cuts[side]):
                segments = [piece for s0, s1 in segments
                            for piece in ((s0, min(s1, g0)), (max(s0, g1), s1)) if piece[1] > piece[0]]
            near, far = sign * 0.5 * street_width_m, sign * (0.5 * street_width_m + depth_m)
            for s0, s1 in segments:
                ring = np.array([s0 * along + near * right, s1 * along + near * right,
                                 s1 * along + far * right, s0 * along + far * right])
                prisms.append((ring, 0.0, float(height), f"{side} {s0:.1f}…{s1:.1f} m"))
        return cls.from_prisms(prisms, reference=reference, ground_m=0.0)

    @classmethod
    def from_geopackage(cls, path, reference: Optional[tuple] = None,
                        unknown_height_policy: Union[str, float] = "storeys", *,
                        layer: Optional[str] = None, bridges_path=None,
                        storey_height_m: float = STOREY_HEIGHT_M) -> "City":
        """Buildings from a GeoPackage of footprints at ground elevation with PLATEAU attributes.

        Each (Multi)Polygon[Z] feature becomes one prism from its footprint z (mean of its
        vertices; 0 for 2D data) up by its height. `reference` (lat, lon) [deg] of the local
        origin; default: the area-weighted centroid of all footprints. Height per building:
        `measuredHeight` when > 0 (PLATEAU writes −9999 for unknown); otherwise by
        `unknown_height_policy`:

        - "storeys" (default): storeysAboveGround × storey_height_m (3 m) when 1 ≤ storeys < 9999,
          else the median measured height of the model;
        - "median": the median measured height of the model;
        - "drop": leave the building out;
        - a number: that height [m].

        `height_sources` counts buildings per branch ("measured", "storeys", "median", "fixed",
        "dropped"). `bridges_path`: an optional second GeoPackage of 3D bridge surfaces
        (MultiPolygonZ faces), loaded as :class:`Surface` obstacles; byte-identical duplicate
        features are dropped and counted in `duplicate_features_dropped`.
        """
        if not (unknown_height_policy in ("storeys", "median", "drop")
                or isinstance(unknown_height_policy, (int, float))):
            raise ValueError(f"unknown_height_policy must be 'storeys', 'median', 'drop' or a "
                             f"height in metres, got {unknown_height_policy!r}")
        layer_data = _read_gpkg_layer(path, layer)
        to_latlon = layer_data.to_latlon
        polygons_ll, heights, storeys, names = [], [], [], []
        for row in layer_data.rows:
            polys = row["geometry"]
            if not polys:
                continue
            polygons_ll.append([[np.column_stack([to_latlon(r), r[:, 2:3]]) for r in poly]
                                for poly in polys])
            heights.append(row.get("measuredHeight"))
            storeys.append(row.get("storeysAboveGround"))
            names.append(str(row.get("id") or row["fid"]))

        if reference is None:
            reference = _area_centroid_latlon(polygons_ll)
        lat0, lon0 = float(reference[0]), float(reference[1])

        measured = [float(h) for h in heights if _valid_height(h)]
        median_m = float(np.median(measured)) if measured else 10.0
        sources: Counter = Counter()
        prisms = []
        for polys, h, n_st, name in zip(polygons_ll, heights, storeys, names):
            if _valid_height(h):
                height_m, src = float(h), "measured"
            elif unknown_height_policy == "drop":
                sources["dropped"] += 1
                continue
            elif unknown_height_policy == "storeys" and _valid_storeys(n_st):
                height_m, src = int(n_st) * storey_height_m, "storeys"
            elif unknown_height_policy in ("storeys", "median"):
                height_m, src = median_m, "median"
            else:
                height_m, src = float(unknown_height_policy), "fixed"
            sources[src] += 1
            rings_enu, zs = [], []
            for poly in polys:
                enu_poly = []
                for ring in poly:
                    enu = geodetic_to_enu(ring[:, 0], ring[:, 1], 0.0, lat0, lon0, 0.0)
                    enu_poly.append(enu[:, :2])
                    if ring.shape[1] > 2:
                        zs.append(ring[:, 2])
                rings_enu.extend(_oriented_polygon(enu_poly))
            base_m = float(np.mean(np.concatenate(zs))) if zs else 0.0
            prisms.append(Prism(tuple(rings_enu), base_m, base_m + height_m, name))
        if not prisms:
            raise SourceError(f"{path}: layer {layer_data.name!r} holds no polygon footprints")

        surfaces, dropped = [], 0
        if bridges_path is not None:
            bridge_data = _read_gpkg_layer(bridges_path, None)
            seen = set()
            for row in bridge_data.rows:
                if row["wkb"] in seen:
                    dropped += 1
                    continue
                seen.add(row["wkb"])
                for poly in row["geometry"]:
                    rings = []
                    for ring in poly:
                        if ring.shape[1] < 3:
                            raise SourceError(f"{bridges_path}: bridge surfaces need z coordinates")
                        ring = _open_ring(ring)
                        ll = bridge_data.to_latlon(ring)
                        enu = geodetic_to_enu(ll[:, 0], ll[:, 1], 0.0, lat0, lon0, 0.0)
                        rings.append(np.column_stack([enu[:, :2], ring[:, 2]]))
                    surfaces.append(Surface(tuple(rings), str(row.get("id") or row["fid"])))
        return cls(prisms, surfaces, reference_lat_deg=lat0, reference_lon_deg=lon0,
                   ground_m=None, height_sources=dict(sources), duplicate_features_dropped=dropped)

    # -- frames -----------------------------------------------------------------------------

    def to_enu(self, lat_deg, lon_deg):
        """East, north [m] in the city frame of latitude, longitude [deg]."""
        enu = geodetic_to_enu(lat_deg, lon_deg, 0.0, self.reference_lat_deg,
                              self.reference_lon_deg, 0.0)
        return enu[..., 0], enu[..., 1]

    def to_geodetic(self, east_m, north_m):
        """Latitude, longitude [deg] of city-frame east, north [m] (Newton on :meth:`to_enu`)."""
        east, north = np.asarray(east_m, dtype=float), np.asarray(north_m, dtype=float)
        lat0 = math.radians(self.reference_lat_deg)
        w = math.sqrt(1.0 - WGS84_E2 * math.sin(lat0) ** 2)
        m_rad = WGS84_A_M * (1.0 - WGS84_E2) / w ** 3  # meridian radius of curvature
        n_rad = WGS84_A_M / w  # prime-vertical radius of curvature
        lat = self.reference_lat_deg + np.degrees(north / m_rad)
        lon = self.reference_lon_deg + np.degrees(east / (n_rad * math.cos(lat0)))
        for _ in range(3):
            e, n = self.to_enu(lat, lon)
            lat = lat + np.degrees((north - n) / m_rad)
            lon = lon + np.degrees((east - e) / (n_rad * math.cos(lat0)))
        return lat, lon

    def extent_enu(self):
        """(min_east, min_north, max_east, max_north) [m] of all prism footprints."""
        xy = np.concatenate([self._p_a, self._p_b]) if len(self._p_a) else np.zeros((1, 2))
        return (float(xy[:, 0].min()), float(xy[:, 1].min()),
                float(xy[:, 0].max()), float(xy[:, 1].max()))

    # -- queries ----------------------------------------------------------------------------

    def _prism_distances(self, x0: float, y0: float):
        """Per-edge horizontal distance [m] from (x0, y0) to every prism edge."""
        a, b = self._p_a, self._p_b
        d = b - a
        rel = np.array([x0, y0]) - a
        len2 = np.einsum("ij,ij->i", d, d)
        t = np.clip(np.einsum("ij,ij->i", rel, d) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        return np.hypot(rel[:, 0] - t * d[:, 0], rel[:, 1] - t * d[:, 1])

    @staticmethod
    def _inside(a, b, idx, count, x0, y0) -> np.ndarray:
        """Even-odd point-in-polygon of (x0, y0) for every polygon of an edge set (bool per polygon)."""
        ya, yb = a[:, 1], b[:, 1]
        straddle = (ya > y0) != (yb > y0)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[:, 0] + (y0 - ya) * (b[:, 0] - a[:, 0]) / (yb - ya)
        hits = straddle & (x_cross > x0)
        return np.bincount(idx[hits], minlength=count) % 2 == 1

    def ground_height_m(self, east_m: float, north_m: float) -> float:
        """Ground height [m] at a point: the flat ground, or the base of the nearest footprint.

        The PLATEAU footprints sit at ground elevation and the model has no terrain, so the
        ground under a receiver is taken as the base of the footprint nearest to it (horizontal
        distance to its outline; 0 inside it).
        """
        if self.ground_m is not None:
            return self.ground_m
        dist = self._prism_distances(float(east_m), float(north_m))
        return float(self._p_base[self._p_idx[int(np.argmin(dist))]])

    def skymask(self, lat_deg: float, lon_deg: float, height_above_ground_m: float = 1.5) -> np.ndarray:
        """Skymask [deg], shape (360,), element i at azimuth (i + 1)°, of a receiver at lat/lon [deg].

        See the module docstring for the bin definition. ValueError if the point is inside a
        building (or inside a slab).
        """
        east, north = self.to_enu(lat_deg, lon_deg)
        return self.skymask_enu(float(east), float(north), height_above_ground_m)

    def skymask_enu(self, east_m: float, north_m: float, height_above_ground_m: float = 1.5) -> np.ndarray:
        """Skymask [deg], shape (360,), of a receiver at city-frame east/north [m]."""
        return self.horizon_enu(east_m, north_m, height_above_ground_m).skymask()

    def skyline_enu(self, east_m: float, north_m: float, az_deg, height_above_ground_m: float = 1.5) -> np.ndarray:
        """Elevation [deg] of the skyline at each of the azimuths ``az_deg`` of a receiver at
        city-frame east/north [m] (:meth:`Horizon.skyline`); ValueError inside a building."""
        return self.horizon_enu(east_m, north_m, height_above_ground_m).skyline(az_deg)

    def horizon_enu(self, east_m: float, north_m: float, height_above_ground_m: float = 1.5) -> "Horizon":
        """The edges that make the skyline of a receiver at city-frame east/north [m], found once
        for any number of skymasks and skylines from that point (a static receiver's every
        epoch). ValueError if the point is inside a building (or inside a slab)."""
        return Horizon(self._horizon_edges(east_m, north_m, height_above_ground_m))

    def _horizon_edges(self, east_m: float, north_m: float, height_above_ground_m: float):
        """The footprint edges that can make the skyline of a receiver at east/north [m],
        relative to it: (ax, ay, bx, by, za, zb, lo, hi) — their ends, heights above the receiver
        and azimuth arcs [deg, lo ≤ hi < lo + 180] — or None under an overhang (90° sky)."""
        x0, y0 = float(east_m), float(north_m)
        if not all(math.isfinite(v) for v in (x0, y0, float(height_above_ground_m))):
            raise ValueError(f"receiver position must be finite, not east {east_m}, north {north_m}, "
                             f"height {height_above_ground_m}")
        z0 = self.ground_height_m(x0, y0) + float(height_above_ground_m)
        if self._covered(x0, y0, z0):
            return None

        ax, ay = self._m_x0 - x0, self._m_y0 - y0
        bx, by = self._m_x1 - x0, self._m_y1 - y0
        cross = ax * by - ay * bx  # < 0: the edge runs clockwise seen from the receiver
        scale = np.hypot(ax, ay) * np.hypot(bx, by)
        keep = ((np.maximum(self._m_z0, self._m_z1) > z0)  # below the receiver: ≤ 0°, floored
                & (np.abs(cross) > 1e-12 * scale)  # radial edge: its ends belong to other edges
                & ((cross < 0.0) | ~self._m_cull))  # back face of a prism: never the maximum
        ax, ay, bx, by = ax[keep], ay[keep], bx[keep], by[keep]
        za, zb = self._m_z0[keep] - z0, self._m_z1[keep] - z0

        az_a = np.degrees(np.arctan2(ax, ay))
        az_b = np.degrees(np.arctan2(bx, by))
        sweep = (az_b - az_a + 180.0) % 360.0 - 180.0  # signed arc (< 180° as cross ≠ 0)
        return ax, ay, bx, by, za, zb, np.minimum(az_a, az_a + sweep), np.maximum(az_a, az_a + sweep)

    def check_outside(self, east_m: float, north_m: float, up_m: float) -> None:
        """ValueError (naming the building) if the point is inside a solid; cheaper than a skymask."""
        self._covered(float(east_m), float(north_m), float(up_m))

    def _covered(self, x0: float, y0: float, z0: float) -> bool:
        """True if an obstacle is straight overhead; ValueError if the point is inside a solid."""
        if len(self.prisms):
            inside = self._inside(self._p_a, self._p_b, self._p_idx, len(self.prisms), x0, y0)
            dist = self._prism_distances(x0, y0)
            near = np.zeros(len(self.prisms), dtype=bool)
            near[self._p_idx[dist < INSIDE_TOLERANCE_M]] = True
            solid = (inside | near) & (self._p_base - INSIDE_TOLERANCE_M <= z0) & (
                z0 <= self._p_top + INSIDE_TOLERANCE_M)
            if solid.any():
                k = int(np.flatnonzero(solid)[0])
                p = self.prisms[k]
                raise ValueError(
                    f"receiver at ({x0:.2f} m E, {y0:.2f} m N, {z0:.2f} m up) is inside building "
                    f"{p.name!r} (footprint contains the point; solid from {p.base_m:.2f} to "
                    f"{p.top_m:.2f} m): a skymask is defined only outside buildings")
            if np.any(inside & (self._p_base > z0)):
                return True
        if len(self.surfaces):
            inside = self._inside(self._s_a, self._s_b, self._s_idx, len(self.surfaces), x0, y0)
            for k in np.flatnonzero(inside):
                cx, cy, cz, nx, ny, nz = self._s_plane[k]
                if abs(nz) > 1e-9 * math.sqrt(nx * nx + ny * ny + nz * nz):
                    if cz - (nx * (x0 - cx) + ny * (y0 - cy)) / nz > z0:
                        return True
        return False


class Horizon:
    """The footprint edges that can make one receiver position's skyline (City.horizon_enu),
    relative to it; None under an overhang (90° sky)."""

    def __init__(self, edges) -> None:
        self._edges = edges
        self._bins = None  # per 1° azimuth bin, the edges whose arc reaches into it (CSR)

    def skymask(self) -> np.ndarray:
        """Skymask [deg], shape (360,): the module docstring's bins, each ray cast exactly."""
        if self._edges is None:
            return np.full(SKYMASK_BINS, 90.0)
        ax, ay, bx, by, za, zb, lo, hi = self._edges
        k_first = np.ceil(lo - 1e-9).astype(np.int64)  # rays at integer degrees inside [lo, hi]
        k_last = np.floor(hi + 1e-9).astype(np.int64)
        n_rays = np.maximum(k_last - k_first + 1, 0)
        total = int(n_rays.sum())
        mask = np.zeros(SKYMASK_BINS)
        if total == 0:
            return mask
        edge = np.repeat(np.arange(len(n_rays)), n_rays)
        first_pair = np.cumsum(n_rays) - n_rays
        k = (k_first[edge] + np.arange(total) - first_pair[edge]) % SKYMASK_BINS
        np.maximum.at(mask, (k - 1) % SKYMASK_BINS,
                      _ray_elevation_deg(_SIN_AZ[k], _COS_AZ[k], ax[edge], ay[edge], bx[edge], by[edge],
                                         za[edge], zb[edge]))
        return mask

    def skyline(self, az_deg) -> np.ndarray:
        """Elevation [deg] of the skyline at each of the azimuths ``az_deg`` [deg, any, not only
        whole degrees]: the skymask's rays, cast exactly where asked (a satellite's direction:
        the 1° skymask sample beside it can lie on the other side of a building's edge). 0°
        where nothing rises above the receiver, 90° under an overhang."""
        az = np.asarray(az_deg, dtype=float).reshape(-1)
        if self._edges is None:
            return np.full(az.shape, 90.0)
        ax, ay, bx, by, za, zb, lo, hi = self._edges
        out = np.zeros(az.shape)
        if az.size == 0 or lo.size == 0:
            return out
        # Candidate pairs (azimuth, edge) from the azimuth's 1° bin, then those with the azimuth
        # inside the edge's arc [lo, hi] (circularly): each azimuth meets only the few edges of
        # its bin, not all of them (a Shibuya point has ~2 500).
        start, edges = self._bin_index()
        finite = np.isfinite(az)  # NaN / ±inf meet no edge: 0°
        b = np.floor(np.mod(np.where(finite, az, 0.0), 360.0)).astype(np.int64) % SKYMASK_BINS
        count = np.where(finite, start[b + 1] - start[b], 0)
        i = np.repeat(np.arange(az.size), count)
        first = np.cumsum(count) - count
        j = edges[start[b][i] + np.arange(i.size) - first[i]]
        inside = (az[i] - lo[j] + 1e-9) % 360.0 <= (hi[j] - lo[j]) + 2e-9
        i, j = i[inside], j[inside]
        rad = np.radians(az[i])
        np.maximum.at(out, i, _ray_elevation_deg(np.sin(rad), np.cos(rad), ax[j], ay[j], bx[j], by[j], za[j], zb[j]))
        return out

    def _bin_index(self):
        """(start, edges): the edges reaching into bin b [b°, b + 1°) are edges[start[b]:start[b + 1]].
        Each arc is widened by a bin on both sides, so the exact test in skyline() sees every
        edge it would pass."""
        if self._bins is None:
            lo, hi = self._edges[6], self._edges[7]
            b_first = np.floor(lo).astype(np.int64) - 1
            n_bins = np.floor(hi).astype(np.int64) + 1 - b_first + 1  # hi - lo < 180°
            edge = np.repeat(np.arange(lo.size), n_bins)
            first_pair = np.cumsum(n_bins) - n_bins
            b = (b_first[edge] + np.arange(edge.size) - first_pair[edge]) % SKYMASK_BINS
            order = np.argsort(b, kind="stable")
            start = np.zeros(SKYMASK_BINS + 1, dtype=np.int64)
            np.cumsum(np.bincount(b, minlength=SKYMASK_BINS), out=start[1:])
            self._bins = (start, edge[order])
        return self._bins


# ---------------------------------------------------------------------------------------------
# GeoPackage reading (stdlib sqlite3; GeoPackage 1.3 §2.1.3 binary header + OGC WKB)
# ---------------------------------------------------------------------------------------------


def _valid_height(h) -> bool:
    return h is not None and isinstance(h, (int, float)) and h > 0.0 and h != UNKNOWN_MEASURED_HEIGHT


def _valid_storeys(n) -> bool:
    return isinstance(n, (int, float)) and 1 <= n < UNKNOWN_STOREYS


@dataclass
class _Layer:
    name: str
    rows: list
    to_latlon: object


def _read_gpkg_layer(path, layer: Optional[str]) -> _Layer:
    """Features of one layer: fid, attributes, raw WKB and polygons ([rings (n, dims)] per part)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"GeoPackage not found: {path}")
    if path.is_dir():
        raise SourceError(f"{path} is a directory; pass the .gpkg file inside it")
    try:
        con = sqlite3.connect(path.resolve().as_uri() + "?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise SourceError(f"{path}: cannot open as SQLite: {exc}") from exc
    try:
        try:
            layers = [r[0] for r in con.execute(
                "SELECT table_name FROM gpkg_contents WHERE data_type = 'features'")]
        except sqlite3.DatabaseError as exc:
            raise SourceError(f"{path}: not a GeoPackage (no gpkg_contents table): {exc}") from exc
        if layer is None:
            if len(layers) != 1:
                raise SourceError(f"{path}: {len(layers)} feature layers {layers}; pass layer=")
            layer = layers[0]
        elif layer not in layers:
            raise SourceError(f"{path}: no feature layer {layer!r} (has {layers})")
        geom_row = con.execute(
            "SELECT column_name, srs_id FROM gpkg_geometry_columns WHERE table_name = ?",
            (layer,)).fetchone()
        if geom_row is None:
            raise SourceError(f"{path}: layer {layer!r} has no gpkg_geometry_columns entry")
        geom_col, srs_id = geom_row
        srs_row = con.execute(
            "SELECT organization, organization_coordsys_id FROM gpkg_spatial_ref_sys "
            "WHERE srs_id = ?", (srs_id,)).fetchone()
        if srs_row is None:
            raise SourceError(f"{path}: srs_id {srs_id} missing from gpkg_spatial_ref_sys")
        org, org_id = srs_row
        to_latlon = _crs_to_latlon(str(org), int(org_id), path)
        columns = [r[1] for r in con.execute(f'PRAGMA table_info("{layer}")')]
        pk = next((r[1] for r in con.execute(f'PRAGMA table_info("{layer}")') if r[5]), "rowid")
        attrs = [c for c in ("id", "measuredHeight", "storeysAboveGround") if c in columns]
        select = ", ".join(f'"{c}"' for c in [pk, geom_col] + attrs)
        rows = []
        for values in con.execute(f'SELECT {select} FROM "{layer}" ORDER BY "{pk}"'):
            fid, blob = values[0], values[1]
            row = {"fid": fid, "wkb": blob, **dict(zip(attrs, values[2:]))}
            try:
                row["geometry"] = parse_gpkg_polygons(blob) if blob is not None else []
            except ValueError as exc:
                raise SourceError(f"{path}: feature {fid}: bad geometry: {exc}") from exc
            rows.append(row)
    finally:
        con.close()
    return _Layer(layer, rows, to_latlon)


def _crs_to_latlon(org: str, code: int, path: Path):
    """A function (n, dims) CRS coordinates → (n, 2) latitude, longitude [deg]."""
    if org.upper() == "EPSG" and code in _GEOGRAPHIC_EPSG:
        return lambda ring: np.column_stack([ring[:, 1], ring[:, 0]])
    if org.upper() == "EPSG" and 6669 <= code <= 6687:
        zone = jprcs_zone_of_epsg(code)

        def plane(ring):  # GeoPackage x = easting (survey Y), y = northing (survey X)
            lat, lon = jprcs_to_geodetic(ring[:, 1], ring[:, 0], zone)
            return np.column_stack([lat, lon])
        return plane
    raise SourceError(f"{path}: unsupported CRS {org}:{code} (geographic EPSG "
                      f"{sorted(_GEOGRAPHIC_EPSG)} or JGD2011 plane rectangular 6669–6687)")


_WKB_POLYGON, _WKB_MULTIPOLYGON = 3, 6
_ENVELOPE_BYTES = {0: 0, 1: 32, 2: 48, 3: 48, 4: 64}


def parse_gpkg_polygons(blob: bytes) -> list:
    """Polygons of a GeoPackage geometry blob: a list of polygons, each a list of (n, dims) rings.

    Header (GeoPackage 1.3 §2.1.3.1.1): "GP", version, flags (bit 0 byte order, bits 1–3
    envelope code, bit 4 empty, bit 5 extended type), int32 srs_id, envelope. Body: WKB
    Polygon / MultiPolygon in ISO form (type + 1000·{Z=1, M=2, ZM=3}) or EWKB form
    (0x80000000 Z, 0x40000000 M, 0x20000000 SRID flags). Empty geometry → [].
    """
    blob = bytes(blob)
    if len(blob) < 8 or blob[:2] != b"GP":
        raise ValueError("missing GeoPackage 'GP' magic")
    flags = blob[3]
    if flags & 0x20:
        raise ValueError("extended GeoPackage geometry types are not supported")
    envelope = (flags >> 1) & 0x07
    if envelope not in _ENVELOPE_BYTES:
        raise ValueError(f"invalid envelope code {envelope}")
    if flags & 0x10:
        return []
    try:
        polygons, _ = _parse_wkb(blob, 8 + _ENVELOPE_BYTES[envelope])
    except (struct.error, IndexError) as exc:
        raise ValueError(f"truncated WKB: {exc}") from exc
    return polygons


def _wkb_type(blob: bytes, offset: int):
    order = blob[offset]
    if order not in (0, 1):
        raise ValueError(f"bad WKB byte order {order} at {offset}")
    endian = "<" if order == 1 else ">"
    (raw,) = struct.unpack_from(endian + "I", blob, offset + 1)
    offset += 5
    has_z, has_m = bool(raw & 0x80000000), bool(raw & 0x40000000)
    if raw & 0x20000000:  # EWKB SRID: skip it, the GeoPackage header holds the CRS
        offset += 4
    base = raw & 0x0FFFFFFF
    iso_dims, base = divmod(base, 1000)
    has_z |= iso_dims in (1, 3)
    has_m |= iso_dims in (2, 3)
    return endian, base, 2 + has_z + has_m, offset


def _parse_wkb(blob: bytes, offset: int):
    endian, kind, dims, offset = _wkb_type(blob, offset)
    if kind == _WKB_POLYGON:
        poly, offset = _parse_polygon_body(blob, offset, endian, dims)
        return [poly], offset
    if kind == _WKB_MULTIPOLYGON:
        (count,) = struct.unpack_from(endian + "I", blob, offset)
        offset += 4
        polys = []
        for _ in range(count):
            sub_endian, sub_kind, sub_dims, offset = _wkb_type(blob, offset)
            if sub_kind != _WKB_POLYGON:
                raise ValueError(f"MultiPolygon member of WKB type {sub_kind}")
            poly, offset = _parse_polygon_body(blob, offset, sub_endian, sub_dims)
            polys.append(poly)
        return polys, offset
    raise ValueError(f"WKB geometry type {kind} is not a (Multi)Polygon")


def _parse_polygon_body(blob: bytes, offset: int, endian: str, dims: int):
    (n_rings,) = struct.unpack_from(endian + "I", blob, offset)
    offset += 4
    rings = []
    for _ in range(n_rings):
        (n_pts,) = struct.unpack_from(endian + "I", blob, offset)
        offset += 4
        size = 8 * dims * n_pts
        if offset + size > len(blob):
            raise ValueError("WKB ring runs past the end of the blob")
        ring = np.frombuffer(blob, dtype=endian + "f8", count=dims * n_pts, offset=offset)
        rings.append(ring.reshape(n_pts, dims)[:, : min(dims, 3)].astype(float))
        offset += size
    return rings, offset


def _area_centroid_latlon(polygons_ll) -> tuple:
    """Area-weighted centroid (lat, lon) [deg] of all footprints (planar in degrees: affine-exact
    to first order over a city block, which is all a frame origin needs)."""
    area_sum, cx, cy = 0.0, 0.0, 0.0
    for polys in polygons_ll:
        for poly in polys:
            for k, ring in enumerate(poly):
                ring = _open_ring(ring)
                x, y = ring[:, 1], ring[:, 0]  # lon, lat
                xn, yn = np.roll(x, -1), np.roll(y, -1)
                c = x * yn - xn * y
                a = 0.5 * c.sum()
                sign = 1.0 if k == 0 else -1.0  # holes subtract
                area_sum += sign * abs(a)
                cx += sign * abs(a) * ((x + xn) * c).sum() / (6.0 * a)
                cy += sign * abs(a) * ((y + yn) * c).sum() / (6.0 * a)
    if area_sum <= 0.0:
        raise SourceError("footprints have no area; pass reference=(lat, lon)")
    return cy / area_sum, cx / area_sum


# ---------------------------------------------------------------------------------------------
# Surveyed sites
# ---------------------------------------------------------------------------------------------


def load_sites(path) -> list:
    """Sites of a CSV with `site_id`, `class` and plane coordinates `center_x_<EPSG>` (easting),
    `center_y_<EPSG>` (northing) in a JGD2011 plane rectangular zone (EPSG 6669–6687), or `lat`,
    `lon` columns; an optional `height`/`z` column [m]. Returns :class:`Site` objects."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"site list not found: {path}")
    with path.open(newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        fields = reader.fieldnames or []
        rows = list(reader)
    x_col = next((c for c in fields if re.fullmatch(r"(center_)?x_\d+", c)), None)
    y_col = next((c for c in fields if re.fullmatch(r"(center_)?y_\d+", c)), None)
    h_col = next((c for c in fields if c.lower() in ("height", "height_m", "z")), None)
    id_col = next((c for c in fields if c.lower() in ("site_id", "id", "name")), None)
    if id_col is None:
        raise SourceError(f"{path}: no site_id / id / name column in {fields}")
    sites = []
    if x_col and y_col:
        epsg = int(x_col.rsplit("_", 1)[1])
        if int(y_col.rsplit("_", 1)[1]) != epsg:
            raise SourceError(f"{path}: {x_col} and {y_col} name different CRSs")
        zone = jprcs_zone_of_epsg(epsg)
        east = np.array([float(r[x_col]) for r in rows])
        north = np.array([float(r[y_col]) for r in rows])
        lat, lon = jprcs_to_geodetic(north, east, zone)
    elif "lat" in fields and "lon" in fields:
        lat = np.array([float(r["lat"]) for r in rows])
        lon = np.array([float(r["lon"]) for r in rows])
    else:
        raise SourceError(f"{path}: no center_x_<EPSG>/center_y_<EPSG> or lat/lon columns")
    for k, r in enumerate(rows):
        h = r.get(h_col) if h_col else None
        sites.append(Site(r[id_col], r.get("class", ""), float(lat[k]), float(lon[k]),
                          float(h) if h not in (None, "") else None))
    return sites
