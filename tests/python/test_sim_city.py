# SPDX-License-Identifier: BSD-3-Clause
"""City model and exact skymask: analytic canyons, a brute-force ray marcher over the real
Shibuya PLATEAU model, GeoPackage parsing against sqlite/shapely/pyproj, plane coordinates."""
from __future__ import annotations

import math
import sqlite3
import struct

import numpy as np
import pytest
from matplotlib.path import Path as MplPath

from conftest import SHARED
from marcher import building_paths, march, nearest_base
from skyvis.errors import SourceError
from skyvis.sim import City, Prism, load_sites, sky_visibility
from skyvis.sim.city import parse_gpkg_polygons
from skyvis.sim.geodesy_jp import (JPRCS_ZONE_ORIGINS_DEG, geodetic_to_jprcs,
                                   jprcs_to_geodetic)

SHIBUYA = SHARED / "buildings" / "shibuya_plateau"
BUILDINGS = SHIBUYA / "phase2_geometry_buildings.gpkg"
BRIDGES = SHIBUYA / "phase2_geometry_bridges.gpkg"
SITES = SHIBUYA / "phase2_site_list.csv"
needs_shibuya = pytest.mark.skipif(not BUILDINGS.exists(), reason="../shared/data/buildings absent")

AZ_DEG = np.arange(1, 361, dtype=float)  # element i ↔ azimuth i + 1


@pytest.fixture(scope="module")
def shibuya():
    if not BUILDINGS.exists():
        pytest.skip("../shared/data/buildings/shibuya_plateau absent")
    return City.from_geopackage(BUILDINGS)


# --- analytic canyons ------------------------------------------------------------------------


@pytest.mark.parametrize("street_az", [0.0, 37.0, 90.0, 123.4, 350.5])
def test_infinite_canyon_matches_atan_h_over_perpendicular_distance(street_az):
    width, h_left, h_right, rx_h = 18.0, 30.0, 12.0, 1.5
    # 100 km long: the ends matter only within 0.01° of the street direction, where both the
    # canyon and the formula give 0°.
    city = City.canyon(width, h_left, h_right, street_azimuth_deg=street_az, length_m=100e3)
    mask = city.skymask_enu(0.0, 0.0, rx_h)
    s = np.sin(np.radians(AZ_DEG - street_az))
    h = np.where(s > 0, h_right, h_left) - rx_h  # right of the heading is azimuth + 90°
    expected = np.degrees(np.arctan(h * np.abs(s) / (width / 2)))
    assert np.abs(mask - expected).max() < 0.05


def _canyon_by_ray_box(street_az, width, h_left, h_right, length, depth, gaps, rx_h):
    """Slab-method ray/box intersection in street coordinates (s along, c to the right)."""
    half = length / 2
    boxes = []
    for side, h, sign in (("left", h_left, -1), ("right", h_right, 1)):
        pieces = [(-half, half)]
        for g0, g1, g_side in gaps:
            if g_side in (side, "both"):
                pieces = [q for a, b in pieces for q in ((a, min(b, g0)), (max(a, g1), b)) if q[1] > q[0]]
        c0, c1 = sorted((sign * width / 2, sign * (width / 2 + depth)))
        boxes += [(a, b, c0, c1, h) for a, b in pieces]
    out = np.zeros(360)
    for i, az in enumerate(AZ_DEG):
        us, uc = math.cos(math.radians(az - street_az)), math.sin(math.radians(az - street_az))
        for a, b, c0, c1, h in boxes:
            t_in, t_out = 0.0, math.inf
            for u, lo, hi in ((us, a, b), (uc, c0, c1)):
                if abs(u) < 1e-15:
                    if not lo <= 0.0 <= hi:
                        t_in = math.inf
                    continue
                t0, t1 = sorted((lo / u, hi / u))
                t_in, t_out = max(t_in, t0), min(t_out, t1)
            if t_in <= t_out and t_in > 0:
                out[i] = max(out[i], math.degrees(math.atan2(h - rx_h, t_in)))
    return out


@pytest.mark.parametrize("street_az", [0.0, 37.0, 90.0, 301.7])
def test_short_canyon_with_gaps_matches_ray_box(street_az):
    gaps = [(-6.0, 8.0, "right"), (30.0, 45.0, "both"), (-80.0, -60.0, "left")]
    args = (street_az, 16.0, 25.0, 40.0, 240.0, 12.0, gaps, 1.5)
    city = City.canyon(16.0, 25.0, 40.0, street_azimuth_deg=street_az, length_m=240.0,
                       gaps=gaps, depth_m=12.0)
    mask = city.skymask_enu(0.0, 0.0, 1.5)
    assert np.abs(mask - _canyon_by_ray_box(*args)).max() < 0.05


def test_box_straddling_north_is_continuous_across_360():
    # Front face y = 20 m from x = −10 to +10 m, 20 m tall: seen from the origin at 1.5 m.
    city = City.from_prisms([([(-10, 20), (10, 20), (10, 35), (-10, 35)], 0.0, 20.0)])
    mask = city.skymask_enu(0.0, 0.0, 1.5)
    az = AZ_DEG
    ray_y = np.cos(np.radians(az))
    hits = (ray_y > 0) & (np.abs(np.tan(np.radians(az))) * 20.0 <= 10.0)
    expected = np.where(hits, np.degrees(np.arctan(18.5 * np.abs(ray_y) / 20.0)), 0.0)
    assert np.abs(mask - expected).max() < 1e-9
    assert mask[359] == pytest.approx(math.degrees(math.atan(18.5 / 20.0)))  # 360° = north
    assert mask[0] == pytest.approx(mask[358])  # 1° and 359° are mirror images


def test_the_skyline_is_cast_at_exactly_the_azimuth_asked():
    """Found in review: satellites were judged against the 1° skymask sample beside them, which
    can lie across a building's edge. Here the box's east edge is at azimuth 179.5° from the
    receiver (x = 20·tan 0.5°): a satellite at 179.6° is in front of the building, at 179.4°
    clear of it, while the 180° sample (element 179), which the rule read for 179.4°, says
    building."""
    x_edge = 20.0 * math.tan(math.radians(0.5))
    city = City.from_prisms([([(-10, -20), (x_edge, -20), (x_edge, -35), (-10, -35)], 0.0, 20.0)])
    az = np.array([179.4, 179.6, 180.0, 200.0, 10.0, 179.6 - 360.0])
    sky = city.skyline_enu(0.0, 0.0, az, 1.5)
    # The front face y = −20 m, 18.5 m above the receiver: along azimuth a it is met at
    # x = −20·tan a, 20 / |cos a| away.
    x = -20.0 * np.tan(np.radians(az))
    hits = (np.cos(np.radians(az)) < 0) & (x >= -10.0) & (x <= x_edge)
    front = np.degrees(np.arctan(18.5 * np.abs(np.cos(np.radians(az))) / 20.0))
    assert np.allclose(sky, np.where(hits, front, 0.0), atol=1e-9)
    assert sky[0] == 0.0 and sky[1] > 40.0 and sky[5] == pytest.approx(sky[1])  # either side; wrapped
    mask = city.skymask_enu(0.0, 0.0, 1.5)
    assert mask[179] == pytest.approx(sky[2]) and mask[179] > 40.0  # what 179.4° was judged by
    assert np.allclose(city.skyline_enu(0.0, 0.0, np.arange(1.0, 361.0), 1.5), mask, atol=1e-9)


def test_slab_overhead_beside_and_inside():
    deck = ([(-50, -4), (50, -4), (50, 4), (-50, 4)], 6.0, 7.0)  # 8 m wide walkway, 6–7 m up
    city = City.from_prisms([deck])
    assert np.all(city.skymask_enu(0.0, 0.0) == 90.0)  # standing under it
    mask = city.skymask_enu(0.0, 10.0)  # 6 m north of its north edge
    assert mask[179] == pytest.approx(math.degrees(math.atan(5.5 / 6.0)))
    assert city.skymask_enu(0.0, 0.0, height_above_ground_m=8.0).max() == 0.0  # on top of it
    with pytest.raises(ValueError, match="inside building"):
        city.skymask_enu(0.0, 0.0, height_above_ground_m=6.5)


def test_courtyard_sees_its_own_walls():
    outer = [(-30, -30), (30, -30), (30, 30), (-30, 30)]
    hole = [(-10, -10), (10, -10), (10, 10), (-10, 10)]
    city = City.from_prisms([([outer, hole], 0.0, 21.5)])
    mask = city.skymask_enu(0.0, 0.0)
    expected = np.degrees(np.arctan(20.0 / (10.0 / np.maximum(np.abs(np.sin(np.radians(AZ_DEG))),
                                                               np.abs(np.cos(np.radians(AZ_DEG)))))))
    assert np.abs(mask - expected).max() < 1e-9


# --- sky visibility --------------------------------------------------------------------------


def test_sky_visibility_limits_and_errors():
    assert sky_visibility(np.zeros(360)) == 1.0
    assert sky_visibility(np.full(360, 90.0)) == 0.0
    assert sky_visibility(np.full(360, 45.0)) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        sky_visibility(np.zeros(359))
    with pytest.raises(ValueError):
        sky_visibility(np.full(360, 91.0))


def test_sky_visibility_of_an_infinite_canyon():
    # Symmetric canyon, h_rel/(w/2) = k: boundary(Δ) = atan(k |sin Δ|) (Δ from the street axis).
    k = (20.0 - 1.5) / 10.0
    mask = City.canyon(20.0, 20.0, 20.0, street_azimuth_deg=0.0, length_m=100e3).skymask_enu(0, 0)
    sampled = np.degrees(np.arctan(k * np.abs(np.sin(np.radians(AZ_DEG)))))
    assert sky_visibility(mask) == pytest.approx(1.0 - sampled.sum() / (90 * 360), abs=1e-6)
    fine = (np.arange(3_600_000) + 0.5) * 1e-4  # midpoint rule over the continuous azimuth
    continuous = 1.0 - np.degrees(np.arctan(k * np.abs(np.sin(np.radians(fine))))).mean() / 90.0
    assert sky_visibility(mask) == pytest.approx(continuous, abs=2e-4)


# --- brute-force ray marcher over Shibuya ----------------------------------------------------


def outdoor_points(city, paths, n: int, rng) -> list:
    """n random points of the model's inner area that no footprint contains."""
    x0, y0, x1, y1 = city.extent_enu()
    points = []
    while len(points) < n:
        x, y = rng.uniform(x0 + 40, x1 - 40), rng.uniform(y0 + 40, y1 - 40)
        if not any(p[0].contains_point((x, y)) for p in paths):
            points.append((x, y))
    return points


def check_against_marcher(city, paths, x: float, y: float, az, elevation) -> int:
    """Exact skyline elevations at az against the marcher; returns the rays re-marched finer."""
    x0, y0, x1, y1 = city.extent_enu()
    z0 = nearest_base(city, x, y) + 1.5
    r_max = max(math.hypot(cx - x, cy - y) for cx in (x0, x1) for cy in (y0, y1))
    coarse = march(paths, x, y, z0, az, 1.004, r_max)  # step 0.4 % of the range
    # Marcher samples are real obstacle points: the exact boundary is never below them.
    assert np.all(elevation >= coarse - 0.5)
    # A ray that grazes a corner crosses the footprint over less than one step and the coarse
    # marcher misses it: re-march those rays alone with 200× finer steps.
    bad = np.flatnonzero(np.abs(elevation - coarse) >= 0.5)
    if len(bad):
        fine = march(paths, x, y, z0, az[bad], 1.00002, r_max)
        assert np.abs(elevation[bad] - fine).max() < 0.05, (x, y, az[bad])
    return len(bad)


@needs_shibuya
def test_skymask_matches_brute_force_marcher_at_random_shibuya_points(shibuya):
    paths = building_paths(shibuya)
    refined = sum(check_against_marcher(shibuya, paths, x, y, AZ_DEG, shibuya.skymask_enu(x, y, 1.5))
                  for x, y in outdoor_points(shibuya, paths, 20, np.random.default_rng(20260517)))
    assert refined < 0.01 * 20 * 360  # grazing rays are rare, not a systematic disagreement


@needs_shibuya
def test_skyline_matches_brute_force_marcher_between_whole_degrees(shibuya):
    """City.skyline_enu at azimuths between the 1° rays, where the simulator judges each
    satellite: it meets each azimuth only with the edges of its 1° bin, so a bin index that
    missed an edge would put the skyline below the marcher's obstacle points."""
    paths = building_paths(shibuya)
    rng = np.random.default_rng(20261224)
    for x, y in outdoor_points(shibuya, paths, 8, rng):
        az = np.concatenate([rng.uniform(0.0, 360.0, 60), [0.0, 359.999999, 360.0, -0.5, 720.25]])
        sky = shibuya.skyline_enu(x, y, az, 1.5)
        horizon = shibuya.horizon_enu(x, y, 1.5)  # one horizon, asked twice, answers the same
        assert np.array_equal(horizon.skyline(az), sky) and np.array_equal(horizon.skyline(az), sky)
        check_against_marcher(shibuya, paths, x, y, az, sky)


# --- GeoPackage parsing ----------------------------------------------------------------------


@needs_shibuya
def test_building_count_and_height_policy_counts(shibuya):
    con = sqlite3.connect(BUILDINGS)
    (n,) = con.execute("SELECT COUNT(*) FROM bld_clip_week3").fetchone()
    measured = [h for (h,) in con.execute(
        "SELECT measuredHeight FROM bld_clip_week3 WHERE measuredHeight > 0")]
    (n_storeys,) = con.execute(
        "SELECT COUNT(*) FROM bld_clip_week3 WHERE NOT measuredHeight > 0 "
        "AND storeysAboveGround BETWEEN 1 AND 9998").fetchone()
    con.close()
    assert n == 802 == len(shibuya.prisms)
    assert shibuya.height_sources == {"measured": len(measured), "storeys": n_storeys,
                                      "median": n - len(measured) - n_storeys}
    assert shibuya.height_sources == {"measured": 793, "storeys": 2, "median": 7}
    heights = np.array([p.top_m - p.base_m for p in shibuya.prisms])
    assert np.sum(np.isclose(heights, np.median(measured))) >= 7
    dropped = City.from_geopackage(BUILDINGS, unknown_height_policy="drop")
    assert len(dropped.prisms) == 793 and dropped.height_sources["dropped"] == 9
    fixed = City.from_geopackage(BUILDINGS, unknown_height_policy=12.0)
    assert fixed.height_sources == {"measured": 793, "fixed": 9}


def _wkb_body(blob: bytes) -> bytes:
    """The WKB after a GeoPackage header (GeoPackage 1.3 §2.1.3.1.1: 8 bytes + envelope)."""
    return bytes(blob[8 + {0: 0, 1: 32, 2: 48, 3: 48, 4: 64}[(blob[3] >> 1) & 7]:])


@needs_shibuya
def test_footprint_areas_and_bases_against_shapely_and_pyproj(shibuya):
    shapely_wkb = pytest.importorskip("shapely.wkb")
    pyproj = pytest.importorskip("pyproj")
    geod = pyproj.Geod(ellps="GRS80")
    con = sqlite3.connect(BUILDINGS)
    blobs = [b for (b,) in con.execute("SELECT geom FROM bld_clip_week3 ORDER BY fid")]
    con.close()
    for blob, prism in zip(blobs, shibuya.prisms):
        geom = shapely_wkb.loads(_wkb_body(blob))
        area = abs(geod.geometry_area_perimeter(geom)[0])
        # Rings are oriented solid-left, so the signed shoelace sum subtracts the holes.
        ours = sum(0.5 * np.sum(r[:, 0] * np.roll(r[:, 1], -1) - np.roll(r[:, 0], -1) * r[:, 1])
                   for r in prism.rings_enu_m)
        assert ours == pytest.approx(area, rel=1e-4, abs=0.01)
        z = np.concatenate([np.asarray(p.exterior.coords)[:, 2] for p in geom.geoms])
        assert prism.base_m == pytest.approx(z.mean(), abs=1e-9)


@needs_shibuya
def test_bridges_are_loaded_as_surfaces_without_duplicates():
    shapely_wkb = pytest.importorskip("shapely.wkb")
    con = sqlite3.connect(BRIDGES)
    (n, n_distinct) = con.execute("SELECT COUNT(*), COUNT(DISTINCT geom) FROM bridge_fixed").fetchone()
    blobs = [b for (b,) in con.execute("SELECT DISTINCT geom FROM bridge_fixed")]
    con.close()
    faces = sum(len(shapely_wkb.loads(_wkb_body(b)).geoms) for b in blobs)
    city = City.from_geopackage(BUILDINGS, bridges_path=BRIDGES)
    assert (n, n_distinct) == (28, 17)
    assert city.duplicate_features_dropped == n - n_distinct
    assert len(city.surfaces) == faces


def _gpkg_blob(wkb: bytes, envelope: int = 0, big_endian_header: bool = False) -> bytes:
    flags = (envelope << 1) | (0 if big_endian_header else 1)
    env = b"\0" * {0: 0, 1: 32, 2: 48}[envelope]
    return b"GP\0" + bytes([flags]) + struct.pack(">i" if big_endian_header else "<i", 6668) + env + wkb


def _ring_wkb(e: str, pts) -> bytes:
    return struct.pack(e + "I", len(pts)) + b"".join(struct.pack(e + "d" * len(p), *p) for p in pts)


def test_wkb_variants_parse():
    square = [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)]
    iso_2d = b"\x01" + struct.pack("<II", 3, 1) + _ring_wkb("<", square)
    (poly,) = parse_gpkg_polygons(_gpkg_blob(iso_2d, envelope=1))
    assert poly[0].shape == (5, 2)
    square_z = [p + (7.0,) for p in square]
    member = b"\x00" + struct.pack(">II", 1003, 1) + _ring_wkb(">", square_z)
    iso_multi_z = b"\x01" + struct.pack("<II", 1006, 2) + member + member
    polys = parse_gpkg_polygons(_gpkg_blob(iso_multi_z, envelope=2, big_endian_header=True))
    assert len(polys) == 2 and polys[1][0][2, 2] == 7.0
    ewkb_z_srid = b"\x00" + struct.pack(">IiI", 0xA0000003, 6668, 1) + _ring_wkb(">", square_z)
    assert parse_gpkg_polygons(_gpkg_blob(ewkb_z_srid))[0][0][3].tolist() == [0.0, 1.0, 7.0]
    assert parse_gpkg_polygons(b"GP\0" + bytes([0x11]) + b"\0\0\0\0") == []  # empty flag


@pytest.mark.parametrize("blob", [
    b"", b"XX\0\x01\0\0\0\0", b"GP\0\x01\0\0\0\0",  # empty, bad magic, no WKB body
    _gpkg_blob(b"\x01" + struct.pack("<Idd", 1, 0.0, 0.0)),  # a Point
    _gpkg_blob(b"\x01" + struct.pack("<III", 3, 1, 1000) + b"\0" * 16),  # ring past the end
    _gpkg_blob(b"\x07" + struct.pack("<II", 3, 0)),  # bad byte order
])
def test_bad_geometry_is_a_value_error(blob):
    with pytest.raises(ValueError):
        parse_gpkg_polygons(blob)


def test_missing_and_wrong_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        City.from_geopackage(tmp_path / "nope.gpkg")
    with pytest.raises(SourceError, match="directory"):
        City.from_geopackage(tmp_path)
    plain = tmp_path / "plain.sqlite"
    sqlite3.connect(plain).execute("CREATE TABLE t (x)").connection.close()
    with pytest.raises(SourceError, match="not a GeoPackage"):
        City.from_geopackage(plain)
    with pytest.raises(FileNotFoundError):
        load_sites(tmp_path / "sites.csv")
    with pytest.raises(ValueError, match="unknown_height_policy"):
        City.from_geopackage(tmp_path / "nope.gpkg", unknown_height_policy="guess")


# --- points, frames, ground ------------------------------------------------------------------


@needs_shibuya
def test_point_inside_a_building_is_rejected(shibuya):
    ring = shibuya.prisms[0].rings_enu_m[0]
    inside = MplPath(ring)
    # A point just inside the first corner, along the bisector of its two edges.
    a, b, c = ring[-1], ring[0], ring[1]
    bis = (a - b) / np.linalg.norm(a - b) + (c - b) / np.linalg.norm(c - b)
    for step in (0.05, -0.05):
        p = b + step * bis / np.linalg.norm(bis)
        if inside.contains_point(p):
            break
    lat, lon = shibuya.to_geodetic(p[0], p[1])
    with pytest.raises(ValueError, match="inside building"):
        shibuya.skymask(lat, lon)


@needs_shibuya
def test_geodetic_and_local_entry_points_agree(shibuya):
    lat, lon = shibuya.to_geodetic(12.3, -45.6)
    e, n = shibuya.to_enu(lat, lon)
    assert (e, n) == (pytest.approx(12.3, abs=1e-6), pytest.approx(-45.6, abs=1e-6))
    # The city frame is the local tangent plane at the model's reference: pymap3d's ENU of the
    # same point.
    pm = pytest.importorskip("pymap3d")
    e_ref, n_ref, _ = pm.geodetic2enu(lat, lon, 0.0, shibuya.reference_lat_deg, shibuya.reference_lon_deg, 0.0)
    assert (e, n) == (pytest.approx(e_ref, abs=1e-6), pytest.approx(n_ref, abs=1e-6))


def test_geodetic_entry_puts_a_wall_at_its_bearing():
    # One 20 m × 20 m block, 30 m high, 40–60 m east of a reference in Tokyo; the receiver given
    # by latitude/longitude (pymap3d's inverse of ENU (0, 0)) sees its near face, 40 m east.
    pm = pytest.importorskip("pymap3d")
    sq = np.array([(40, -10), (60, -10), (60, 10), (40, 10)], dtype=float)
    city = City([Prism((sq,), 0.0, 30.0, "block")], reference_lat_deg=35.66, reference_lon_deg=139.70)
    lat, lon, _ = pm.enu2geodetic(0.0, 0.0, 0.0, 35.66, 139.70, 0.0)
    mask = city.skymask(lat, lon, 1.5)
    assert mask[89] == pytest.approx(math.degrees(math.atan(28.5 / 40.0)), abs=1e-6)  # due east
    assert mask[269] == 0.0 and mask[359] == 0.0  # west and north: open
    # 5 m north of the reference the face still stands 40 m east; its south-west corner, 15 m
    # south of the receiver, is at bearing 180° − atan2(40, 15) = 110.6°, the block's last.
    lat, lon, _ = pm.enu2geodetic(0.0, 5.0, 0.0, 35.66, 139.70, 0.0)
    mask = city.skymask(lat, lon, 1.5)
    assert mask[89] == pytest.approx(math.degrees(math.atan(28.5 / 40.0)), abs=1e-6)
    assert mask[109] > 0.0 and mask[111] == 0.0  # azimuth 110° behind the block, 112° clear of it


def test_ground_is_the_base_of_the_nearest_footprint():
    sq = np.array([(0, 0), (10, 0), (10, 10), (0, 10)], dtype=float)
    low = Prism((sq,), 10.0, 30.0, "low")
    high = Prism((sq + [40, 0],), 14.0, 20.0, "high")
    city = City([low, high], ground_m=None)
    assert city.ground_height_m(15.0, 5.0) == 10.0
    assert city.ground_height_m(33.0, 5.0) == 14.0
    mask = city.skymask_enu(15.0, 5.0, 1.5)  # receiver 11.5 m; low's wall 5 m west, 18.5 m up
    assert mask[269] == pytest.approx(math.degrees(math.atan(18.5 / 5.0)))


# --- plane rectangular coordinates and sites -------------------------------------------------


def test_plane_coordinates_against_pyproj_all_zones():
    pyproj = pytest.importorskip("pyproj")
    rng = np.random.default_rng(5)
    for zone in JPRCS_ZONE_ORIGINS_DEG:
        north, east = rng.uniform(-250e3, 250e3, 50), rng.uniform(-250e3, 250e3, 50)
        # EPSG:6669+ axis order is northing (X), easting (Y); EPSG:6668 is lat, lon.
        lat_ref, lon_ref = pyproj.Transformer.from_crs(6668 + zone, 6668).transform(north, east)
        lat, lon = jprcs_to_geodetic(north, east, zone)
        assert np.abs(lat - lat_ref).max() < 1e-9 and np.abs(lon - lon_ref).max() < 1e-9
        n2, e2 = geodetic_to_jprcs(lat_ref, lon_ref, zone)
        assert np.abs(n2 - north).max() < 1e-4 and np.abs(e2 - east).max() < 1e-4


def test_plane_origin_and_round_trip():
    lat, lon = jprcs_to_geodetic(0.0, 0.0, 9)
    assert (lat, lon) == (pytest.approx(36.0, abs=1e-12), pytest.approx(139 + 50 / 60, abs=1e-12))
    north, east = geodetic_to_jprcs(*jprcs_to_geodetic(-37979.8, -11820.4, 9), 9)
    assert (north, east) == (pytest.approx(-37979.8, abs=1e-6), pytest.approx(-11820.4, abs=1e-6))


@needs_shibuya
def test_sites_count_and_lie_in_the_model(shibuya):
    sites = load_sites(SITES)
    assert len(sites) == 45
    assert {s.site_class for s in sites} == {"open", "street", "alley"}
    x0, y0, x1, y1 = shibuya.extent_enu()
    for s in sites:
        e, n = shibuya.to_enu(s.lat_deg, s.lon_deg)
        assert x0 < e < x1 and y0 < n < y1
    pyproj = pytest.importorskip("pyproj")
    t = pyproj.Transformer.from_crs(6677, 6668, always_xy=True)  # x = easting, y = northing
    with open(SITES) as f:
        rows = [line.split(",") for line in f.read().splitlines()[1:]]
    for s, row in zip(sites, rows):
        lon, lat = t.transform(float(row[2]), float(row[3]))
        assert (s.lat_deg, s.lon_deg) == (pytest.approx(lat, abs=1e-9), pytest.approx(lon, abs=1e-9))
