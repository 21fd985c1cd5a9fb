# SPDX-License-Identifier: BSD-3-Clause
"""Plots, reference trajectories, ENU and error statistics (skyvis.plot, skyvis.geodesy)."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from conftest import BUNDLED_LOG, SHARED

import skyvis
from skyvis.geodesy import ecef_to_geodetic, geodetic_to_ecef, geodetic_to_enu
from skyvis.plot import (
    enu_errors,
    error_stats,
    horizontal_errors,
    interpolate_reference,
    load_reference,
    position_plot,
    sat_label,
    skyplot,
    write_plots,
)

GROUND_TRUTH = SHARED / "rinex" / "hk_tst_2019_urban_drive" / "groundTruth_TST.csv"
needs_ground_truth = pytest.mark.skipif(not GROUND_TRUTH.is_file(), reason=f"{GROUND_TRUTH} absent")

# WGS-84 (NIMA TR8350.2), written out here so the test does not reuse the module's constants
A_M = 6378137.0
E2 = 6.69437999014e-3


def east_shift_deg(lat_deg, h_m, east_m):
    """Longitude change [deg] that moves a point east_m along its parallel (radius (N+h)cosφ)."""
    lat = math.radians(lat_deg)
    n = A_M / math.sqrt(1 - E2 * math.sin(lat) ** 2)
    return math.degrees(east_m / ((n + h_m) * math.cos(lat)))


def synthetic_reference(n=120, week=2051, tow0=46701.0):
    """A 1 Hz drive through Tsim Sha Tsui: (week, tow, lat, lon, h) rows."""
    k = np.arange(n)
    return np.column_stack([np.full(n, week), tow0 + k, 22.30115538 + 2e-5 * k,
                            114.17900033 + 1.5e-5 * np.sin(k / 9.0), 6.6 + 0.02 * k])


def sats_for_epoch(i):
    out = []
    for j, (gnss, sv) in enumerate([("GPS", 5), ("GPS", 13), ("Galileo", 11), ("BeiDou", 23),
                                    ("GLONASS", 7), ("QZSS", 2), ("GPS", 29), ("Galileo", 30)]):
        tracked = not (j == 6 or (j == 3 and i % 10 < 3))
        out.append({"gnss": gnss, "sv": sv, "az": (45.0 * j + 0.3 * i) % 360, "el": 10.0 + 9.0 * j + 0.05 * i,
                    "cn0": 30.0 + j if tracked else None, "res": 0.4, "w": 1.0, "used": tracked and j != 2,
                    "tracked": tracked, "label": "LOS"})
    out.append({"gnss": "GPS", "sv": 31, "az": 10.0, "el": -4.0, "cn0": None, "res": None, "w": None,
                "used": False, "tracked": False, "label": None})  # below the horizon: not drawn
    out.append({"gnss": "BeiDou", "sv": 40, "az": None, "el": None, "cn0": 25.0, "res": None, "w": None,
                "used": False, "tracked": True, "label": None})  # no ephemeris yet: not drawn
    return out


def records_from(ref, east_m, receiver=True, no_fix=()):
    """Epoch records whose skyvis solution is the reference moved east_m[i] metres east."""
    east_m = np.broadcast_to(np.asarray(east_m, dtype=float), (len(ref),))
    records = []
    for i, (week, tow, lat, lon, h) in enumerate(ref):
        fix = i not in no_fix
        records.append({
            "week": int(week), "tow": float(tow), "time_utc": None, "leap_s": 18,
            "fix": fix, "reason": None if fix else "not enough satellites", "mode": "wls",
            "lat": lat if fix else None, "lon": lon + east_shift_deg(lat, h, east_m[i]) if fix else None,
            "height": h if fix else None, "ecef": None, "clock_bias_m": {"GPS": 10.0},
            "nsat_used": 7, "pdop": 1.9, "hdop": 1.0, "vdop": 1.6,
            "receiver": {"lat_deg": lat + 1e-5 * math.sin(i / 5), "lon_deg": lon, "height_m": h + 1.0,
                         "fix_type": 3, "fix_ok": True, "num_sv": 20} if receiver else None,
            "sats": sats_for_epoch(i), "meas": [],
        })
    return records


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def check_png(path):
    from matplotlib.image import imread

    img = imread(path)
    width, height = png_size(path)
    assert img.shape[:2] == (height, width)
    assert width >= 500 and height >= 500
    assert not np.all(img == img[0, 0])  # something was drawn
    return img


# --- reference trajectories ----------------------------------------------------------------------

@needs_ground_truth
def test_load_reference_reads_every_row_of_the_ground_truth():
    ref = load_reference(GROUND_TRUTH)
    lines = [line for line in GROUND_TRUTH.read_text().splitlines() if line.strip()]
    assert ref.shape == (len(lines), 5)
    np.testing.assert_array_equal(ref, np.loadtxt(GROUND_TRUTH, delimiter=",", ndmin=2))


@needs_ground_truth
def test_interpolation_at_a_rows_own_tow_returns_that_row():
    ref = load_reference(GROUND_TRUTH)
    got = interpolate_reference(ref, ref[:, 0], ref[:, 1])
    np.testing.assert_array_equal(got, ref[:, 2:])
    for k in (0, len(ref) // 2, len(ref) - 1):
        np.testing.assert_array_equal(interpolate_reference(ref, int(ref[k, 0]), ref[k, 1]), ref[k, 2:])


def test_interpolation_between_rows_outside_the_span_and_across_gaps():
    ref = synthetic_reference(10)
    ref = np.delete(ref, [5, 6], axis=0)  # rows at tow0+4 and tow0+7 are now 3 s apart
    tow0 = ref[0, 1]
    mid = interpolate_reference(ref, 2051, tow0 + 1.25)
    np.testing.assert_allclose(mid, ref[1, 2:] + 0.25 * (ref[2, 2:] - ref[1, 2:]), rtol=0, atol=1e-12)
    assert np.isnan(interpolate_reference(ref, 2051, tow0 - 0.5)).all()
    assert np.isnan(interpolate_reference(ref, 2051, ref[-1, 1] + 0.5)).all()
    assert np.isnan(interpolate_reference(ref, 2051, tow0 + 5.0)).all()  # inside the 3 s gap
    np.testing.assert_array_equal(interpolate_reference(ref, 2051, tow0 + 4.0), ref[4, 2:])  # gap edge
    assert np.isnan(interpolate_reference(ref, 2052, tow0 + 1.0)).all()  # a week later


def test_interpolation_across_the_antimeridian():
    ref = np.array([[2051, 100.0, -16.5, 179.99999, 10.0], [2051, 101.0, -16.5, -179.99997, 12.0]])
    lat, lon, h = interpolate_reference(ref, 2051, 100.5)
    assert lon == pytest.approx(-179.99999, abs=1e-9) and h == pytest.approx(11.0) and lat == -16.5


def test_load_reference_with_a_header(tmp_path):
    ref = synthetic_reference(5)
    path = tmp_path / "ref.csv"
    rows = "\n".join(f"{t:.3f}; {lat:.9f}; {lon:.9f}; {h:.4f}" for _, t, lat, lon, h in ref)
    path.write_text("# exported from a post-processing tool\nGPS_TOW (s); Latitude [deg]; Longitude [deg]; Height\n"
                    + rows + "\n")
    got = load_reference(path)
    assert got.shape == (5, 5) and np.isnan(got[:, 0]).all()
    np.testing.assert_allclose(got[:, 1:], np.round(ref[:, 1:], 9), atol=1e-4)
    np.testing.assert_allclose(interpolate_reference(got, 9999, ref[2, 1]), got[2, 2:])  # tow alone

    path.write_text("LAT,Lon,h,Week,ToW\n" + "\n".join(f"{r[2]},{r[3]},{r[4]},{int(r[0])},{r[1]}" for r in ref))
    np.testing.assert_array_equal(load_reference(path), ref)

    path.write_text("tow,lat,lon,altitude\n1,2,3,4\n")
    with pytest.raises(ValueError, match="no h column"):
        load_reference(path)
    path.write_text("2051,46701,22.3,114.1,6.5\n2051,46702,x,114.1,6.5\n")
    with pytest.raises(ValueError, match=":2:"):
        load_reference(path)


# --- geodesy ---------------------------------------------------------------------------------------

def test_enu_against_pymap3d():
    pm = pytest.importorskip("pymap3d")
    rng = np.random.default_rng(7)
    lat0, lon0, h0 = 22.30115538, 114.17900033, 6.6
    lat = lat0 + rng.uniform(-0.05, 0.05, 50)
    lon = lon0 + rng.uniform(-0.05, 0.05, 50)
    h = h0 + rng.uniform(-50, 300, 50)
    got = geodetic_to_enu(lat, lon, h, lat0, lon0, h0)
    want = np.column_stack(pm.geodetic2enu(lat, lon, h, lat0, lon0, h0))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


@pytest.mark.parametrize("lat", [89.0, 90.0, -90.0, -89.999999999])
def test_ecef_to_geodetic_at_the_poles_against_pymap3d(lat):
    # At a pole the height comes from z; its (1 − e²) term had no test (a mutation audit).
    pm = pytest.importorskip("pymap3d")
    for h in (0.0, 2500.0, -40.0):
        ecef = np.array(pm.geodetic2ecef(lat, 20.0, h))
        got = ecef_to_geodetic(ecef)
        assert got[0] == pytest.approx(lat, abs=1e-9) and got[2] == pytest.approx(h, abs=1e-3)
        np.testing.assert_allclose(geodetic_to_ecef(lat, 20.0, h), ecef, rtol=0, atol=1e-6)


def test_enu_of_a_point_1km_north_along_the_meridian():
    # Meridian radius of curvature M = a(1−e²)/(1−e² sin²φ)^1.5; 1 km of arc is 1000/M rad.
    lat0 = 45.0
    m = A_M * (1 - E2) / (1 - E2 * math.sin(math.radians(lat0)) ** 2) ** 1.5
    lat1 = lat0 + math.degrees(1000.0 / m)
    e, n, u = geodetic_to_enu(lat1, 7.0, 0.0, lat0, 7.0, 0.0)
    assert e == pytest.approx(0.0, abs=1e-9)
    assert n == pytest.approx(1000.0, abs=1e-3)  # chord vs arc differs by ~1e-6 m
    assert u == pytest.approx(-1000.0 ** 2 / (2 * m), abs=1e-3)  # the ellipsoid drops away


# --- error statistics ------------------------------------------------------------------------------

def test_a_constant_3m_east_offset_gives_3m_mean_error():
    ref = synthetic_reference()
    records = records_from(ref, 3.0)
    enu = enu_errors(records, ref)
    np.testing.assert_allclose(enu[:, 0], 3.0, atol=1e-6)
    np.testing.assert_allclose(enu[:, 1:], 0.0, atol=1e-6)
    st = error_stats(horizontal_errors(records, ref))
    assert st["n"] == len(ref)
    assert st["mean"] == pytest.approx(3.0, abs=1e-6)
    assert st["rms"] == pytest.approx(3.0, abs=1e-6)
    assert st["p95"] == pytest.approx(3.0, abs=1e-6)


def test_error_stats_match_numpy_on_known_offsets():
    ref = synthetic_reference()
    offsets = 0.5 + (np.arange(len(ref)) * 7 % 23) * 0.75  # known, uneven 2D errors [m]
    no_fix = {3, 50, 51}
    records = records_from(ref, offsets, no_fix=no_fix)
    err = horizontal_errors(records, ref)
    assert np.isnan(err[sorted(no_fix)]).all()
    known = np.delete(offsets, sorted(no_fix))
    st = error_stats(err)
    assert st["n"] == len(known)
    assert st["mean"] == pytest.approx(np.mean(known), abs=1e-6)
    assert st["rms"] == pytest.approx(np.sqrt(np.mean(known ** 2)), abs=1e-6)
    assert st["p95"] == pytest.approx(np.percentile(known, 95), abs=1e-6)
    # the same reference given as (tow, lat, lon, h) rows or as a callable
    np.testing.assert_allclose(horizontal_errors(records, ref[:, 1:]), err, equal_nan=True)
    fn = lambda week, tow: interpolate_reference(ref, week, tow)  # noqa: E731
    np.testing.assert_allclose(horizontal_errors(records, fn), err, equal_nan=True)
    assert error_stats([])["n"] == 0 and math.isnan(error_stats([math.nan])["mean"])


# --- plots -----------------------------------------------------------------------------------------

def test_sat_labels():
    assert [sat_label(g, s) for g, s in [("GPS", 5), ("Galileo", 11), ("BeiDou", 23), ("GLONASS", 7),
                                         ("QZSS", 2), ("SBAS", 131)]] == ["G05", "E11", "C23", "R07", "J02", "S131"]


def test_skyplot_png_with_and_without_skymask(tmp_path):
    records = records_from(synthetic_reference(60), 0.0)
    a = check_png(skyplot(records, tmp_path / "sky.png", title="test"))
    mask = 15.0 + 25.0 * np.abs(np.sin(np.radians(np.arange(1, 361) * 2)))
    b = check_png(skyplot(records, tmp_path / "sky_mask.png", skymask=mask))
    assert a.shape == b.shape and not np.array_equal(a, b)


def test_skyplot_crosses_the_satellites_labelled_nlos(tmp_path):
    records = records_from(synthetic_reference(60), 0.0)
    los = check_png(skyplot(records, tmp_path / "los.png", title="t"))
    for s in records[-1]["sats"]:
        if (s["gnss"], s["sv"]) == ("GPS", 13):
            s["label"] = "NLOS"
    nlos = check_png(skyplot(records, tmp_path / "nlos.png", title="t"))
    assert los.shape == nlos.shape
    # In the polar axes (above the legend, which gains an entry) the cross adds black pixels
    # and takes none away.
    top = int(0.75 * los.shape[0])
    black = lambda img: (img[:top, :, :3].max(axis=-1) < 0.15)  # noqa: E731
    assert np.sum(black(nlos) & ~black(los)) > 10 and np.sum(black(los) & ~black(nlos)) < 5  # measured 21 and 0


def test_position_plot_pngs(tmp_path):
    ref = synthetic_reference()
    records = records_from(ref, 2.0, no_fix={10, 11, 12, 80})
    plain = check_png(position_plot(records, tmp_path / "pos.png"))
    with_ref = check_png(position_plot(records, tmp_path / "pos_ref.png", reference=ref))
    assert with_ref.shape[0] > plain.shape[0]  # error and CDF panels added
    check_png(position_plot(records_from(ref, 2.0, receiver=False), tmp_path / "pos_norx.png", reference=ref[:, 1:]))


def test_plots_of_no_epochs_still_write_pngs(tmp_path):
    assert png_size(skyplot([], tmp_path / "s.png"))[0] > 0
    assert png_size(position_plot([], tmp_path / "p.png"))[0] > 0


@needs_ground_truth
def test_write_plots_against_the_ground_truth_file(tmp_path):
    ref = load_reference(GROUND_TRUTH)[:200]
    paths = write_plots(records_from(ref, 3.0), tmp_path / "new" / "dir", reference=GROUND_TRUTH)
    assert [p.name for p in paths] == ["skyplot.png", "position.png"]
    for p in paths:
        check_png(p)


def test_write_plots_takes_a_replays_epochs(tmp_path):
    """The README's example: the EpochResults of a replay, not only JSON-lines records."""
    from skyvis.plot import write_plots

    paths = write_plots(skyvis.replay(BUNDLED_LOG), tmp_path)
    assert [p.name for p in paths] == ["skyplot.png", "position.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_a_title_across_a_gps_week_names_both_weeks():
    from skyvis.plot import _default_title

    one = _default_title("skyplot", [{"week": 2323, "tow": 604680.0}, {"week": 2323, "tow": 604790.0}])
    assert one == "skyvis skyplot: week 2323 TOW 604680–604790 s (2 epochs)"
    across = _default_title("skyplot", [{"week": 2323, "tow": 604680.0}, {"week": 2324, "tow": 119.0}])
    assert across == "skyvis skyplot: week 2323 TOW 604680–week 2324 TOW 119 s (2 epochs)"
