# SPDX-License-Identifier: BSD-3-Clause
"""Skymask estimators (C++ core through skyvis.skymask): the periodic smoothing spline against a
dense solve of the same normal equations, convergence to a known skyline with dense sky
coverage, circular azimuth, and a defined result or a clear error for every degenerate input."""
from __future__ import annotations

import numpy as np
import pytest

import skyvis.skymask as sm
from skyvis import _core

from conftest import wrong_side

AZ = np.arange(1, 361)
SKYLINE = 30 + 25 * np.sin(np.radians(AZ) * 2)  # 5°–55°, two buildings and two streets


def dense_cyclic_spline(az, value, weight, p):
    """Independent: the full 360×360 normal equations of paper 000 eq. 2 on the 1° circle."""
    n = 360
    A, b = np.zeros((n, n)), np.zeros(n)
    for a, e, w in zip(az, value, weight):
        u = (a - 1) % 360
        j0 = int(np.floor(u)) % n
        t = u - np.floor(u)
        r = np.zeros(n)
        r[j0] += 1 - t
        r[(j0 + 1) % n] += t
        A += w * np.outer(r, r)
        b += w * e * r
    D = np.zeros((n, n))
    for j in range(n):
        D[j, (j - 1) % n] += 1
        D[j, j] -= 2
        D[j, (j + 1) % n] += 1
    A += (1 - p) / p * D.T @ D
    return np.linalg.solve(A, b)


@pytest.mark.parametrize("p", [1e-2, 1e-4, 1e-6, 1e-8])
def test_periodic_spline_equals_the_dense_solve(p):
    rng = np.random.default_rng(1)
    az = rng.uniform(-30, 400, 25).astype(np.float32)
    az[0] = 0.4  # between the last node (360°) and the first (1°): the wrap-around coupling
    val = rng.uniform(0, 90, 25).astype(np.float32)
    w = rng.uniform(1, 100, 25).astype(np.float32)
    ours = np.asarray(_core.periodic_spline(az, val, w, p))
    ref = dense_cyclic_spline(az.astype(float), val.astype(float), w.astype(float), p)
    assert np.max(np.abs(ours - ref)) < 1e-4 * max(1.0, np.max(np.abs(ref)))


def sampled_sky(n, seed):
    rng = np.random.default_rng(seed)
    az = rng.uniform(0, 360, n)
    el = np.degrees(np.arcsin(rng.uniform(0, 1, n)))  # uniform over the hemisphere
    return az, el, el > np.interp(az, AZ, SKYLINE, period=360)


@pytest.mark.parametrize("method, limit_deg", [("spline", 3.0), ("naive", 4.0)])
def test_estimate_converges_to_a_known_skyline_with_dense_coverage(method, limit_deg):
    az, el, los = sampled_sky(300, 3)
    est = sm.estimate(az, el, los, method=method)
    assert est.shape == (360,)
    assert np.mean(np.abs(est - SKYLINE)) < limit_deg
    assert abs(sm.sky_visibility(est) - sm.sky_visibility(SKYLINE)) < 0.02


def test_svm_estimate_follows_the_skyline():
    az, el, los = sampled_sky(300, 3)
    est = sm.estimate(az, el, los, method="svm")
    # Paper 001 Table 4 scale (8.8–13.0°), read at the decision's sign change (eq. 12).
    assert np.mean(np.abs(est - SKYLINE)) < 4.0
    assert np.corrcoef(est, SKYLINE)[0, 1] > 0.6


def test_svm_boundary_stands_where_its_points_are():
    # A wall centred on 135° (NLOS up to 50° within ±45°, 10° elsewhere), sampled symmetrically
    # about it: the mask must be symmetric about 135° too. Element i is azimuth i + 1°; a
    # mutation audit found the read-out one column off (the whole mask 1° round) passing every
    # test, the rotation tests being blind to a constant shift. Here it breaks the symmetry by 25°.
    off = np.arange(1.5, 180, 6.0)
    az = np.repeat(np.concatenate([135 + off, 135 - off]) % 360, 5)
    el = np.tile([5.0, 20.0, 35.0, 55.0, 75.0], off.size * 2)
    wall = np.where(np.abs((az - 135 + 180) % 360 - 180) < 45, 50.0, 10.0)
    mask = sm.estimate(az, el, el > wall, method="svm")
    d = np.arange(1, 90)
    right = np.interp((135 + d) % 360, AZ, mask, period=360)
    left = np.interp((135 - d) % 360, AZ, mask, period=360)
    assert np.abs(right - left).max() < 0.5
    assert mask[134] > 40.0 and mask[314] < 20.0  # the wall at 135°, open sky opposite


@pytest.mark.parametrize("plane", [45.25, 30.3])
def test_svm_boundary_between_mirrored_labels_is_their_mirror_plane(plane):
    # NLOS 3°, 9° and 20° below a plane, LOS as far above it, in every direction: the decision
    # changes sign on the plane, between two 1° samples of the read-out, whose zero it
    # interpolates (a mutation audit found the interpolation mirrored in its cell, 0.4–0.5° off
    # here, passing every test).
    az = np.repeat(np.arange(0.0, 360.0, 8.0), 6)
    offset = np.tile([3.0, 9.0, 20.0, -3.0, -9.0, -20.0], 45)
    mask = sm.estimate(az, plane + offset, offset > 0, method="svm")
    assert np.abs(mask - plane).max() < 0.1


def test_svm_adapts_to_distinct_directions_not_points():
    """σ = clamp(20°·(40/N)^⅓, 12°, 20°) and the anchor step (15° below 150, 30° from 150) count
    distinct 5° cells: 300 points on 30 short tracks (ten each within one cell, as accumulated
    epochs repeat a satellite's direction) are 30 directions; 300 points in 300 cells are 300."""
    rng = np.random.default_rng(4)
    cell_az, cell_el = rng.choice(72, 30, replace=False) * 5.0, rng.choice(np.arange(2, 16), 30) * 5.0
    track_az = np.repeat(cell_az, 10) + np.tile(np.linspace(0.5, 4.5, 10), 30)
    track_el = np.repeat(cell_el, 10) + np.tile(np.linspace(0.5, 4.5, 10), 30)
    _, info = sm.estimate(track_az, track_el, track_el > 40, method="svm", info=True)
    assert info["directions"] == 30
    assert info["sigma_deg"] == pytest.approx(20.0) and info["anchors"] == 2 * 24
    cells = rng.choice(72 * 18, 300, replace=False)
    az, el = (cells // 18) * 5.0 + 2.5, (cells % 18) * 5.0 + 2.5
    _, info = sm.estimate(az, el, el > 40, method="svm", info=True)
    assert info["directions"] == 300
    assert info["sigma_deg"] == pytest.approx(12.0) and info["anchors"] == 2 * 12
    assert sm.estimate(az, el, el > 40, method="spline", info=True)[1]["dense"]
    assert not sm.estimate(track_az, track_el, track_el > 40, method="spline", info=True)[1]["dense"]
    # Between the clamps and at the thresholds: σ = 20°·(40/N)^⅓ (15.9° at 80); anchors every 15°
    # up to 149, every 30° from 150; the spline's dense values from 180.
    for n, anchors, dense in ((80, 48, False), (149, 48, False), (150, 24, False), (179, 24, False), (180, 24, True)):
        a, e = (cells[:n] // 18) * 5.0 + 2.5, (cells[:n] % 18) * 5.0 + 2.5
        a, e = np.r_[a, a[:40] + 1.0], np.r_[e, e[:40] + 1.0]  # 40 cells twice: n directions, n + 40 points
        _, info = sm.estimate(a, e, e > 40, method="svm", info=True)
        assert info["directions"] == n and info["anchors"] == anchors
        assert info["sigma_deg"] == pytest.approx(20.0 * (40 / n) ** (1 / 3), rel=1e-5)
        assert sm.estimate(a, e, e > 40, method="spline", info=True)[1]["dense"] == dense


def test_spline_outlines_are_envelopes_of_their_bounds():
    """A flat 30° skyline bracketed every 10° by LOS at 33° and NLOS at 27°, except one window
    whose only LOS is at 80° and one whose only NLOS is at 2°: bounds that say little. The
    envelope passes take them out of their outline's fit, so the mask stays at 30° there; the
    paper's single fit lets them pull the outlines (and the mask) outward."""
    az = np.arange(5.0, 360.0, 10.0)
    los_el = np.full(az.size, 33.0)
    los_el[9] = 80.0  # the window 90°–100°
    nlos_el = np.full(az.size, 27.0)
    nlos_el[27] = 2.0  # the window 270°–280°
    points = (np.r_[az, az + 2.0], np.r_[los_el, nlos_el], np.r_[np.ones(az.size, bool), np.zeros(az.size, bool)])
    mask, info = sm.estimate(*points, method="spline", info=True)
    assert info["sky_satisfied"] == 1 and info["building_satisfied"] == 1
    assert np.max(np.abs(mask - 30.0)) < 0.5
    single = sm.estimate(*points, method="spline", envelope_passes=0)
    assert single[94] > 33.0 and single[276] < 29.0  # 95°: pulled up; 277°: pulled down


def test_spline_envelope_drops_the_loosest_bounds_first():
    """LOS at 30° every 10°, four of them at 40° (10° loose) and two at 85° (55° loose), NLOS at
    25°. When min_selected lets only four go, the two loosest are among them: the sky outline
    (a huge scene weight, no rectification) is back at 30° where they were."""
    az = np.arange(5.0, 360.0, 10.0)
    el = np.full(az.size, 30.0)
    el[[0, 2, 4, 6]] = 40.0  # 5°, 25°, 45°, 65°: first in azimuth
    el[[28, 32]] = 85.0  # 285°, 325°
    points = (np.r_[az, az + 2.0], np.r_[el, np.full(az.size, 25.0)],
              np.r_[np.ones(az.size, bool), np.zeros(az.size, bool)])
    sky_outline = dict(method="spline", min_selected=32, rectify_iterations=0, scene_weight=1e4, info=True)
    mask, info = sm.estimate(*points, **sky_outline)
    assert info["sky_satisfied"] == 4
    assert abs(mask[284] - 30.0) < 1.0 and abs(mask[324] - 30.0) < 1.0
    single, _ = sm.estimate(*points, **sky_outline, envelope_passes=0)
    assert single[284] > 35.0 and single[324] > 35.0



def test_spline_gap_limits_scale_with_the_window_coverage():
    """Table 2's 60° / 120° while at most 40 % of the 36 10° windows hold a point, narrower by
    0.4 / share above, at most halved; the paper's again for the dense (GNSS + LEO) parameters,
    which count distinct directions (5° cells), not points. Many points in few windows or few
    cells (accumulated tracks) leave the limits alone / stay single-epoch."""
    def one_point_per_window(windows, per_window=1, spread_el=False):
        az = np.repeat(np.arange(windows) * 10.0 + 5.0, per_window) + np.tile(np.linspace(-4, 4, per_window), windows)
        el = (np.tile(np.linspace(7.5, 82.5, per_window), windows) if spread_el
              else np.tile([20.0, 60.0], az.size)[: az.size])
        return az, el, el > 40

    for windows, per_window, spread, middle in ((10, 1, False, 60.0), (14, 1, False, 60.0), (18, 1, False, 48.0),
                                                (24, 1, False, 36.0), (36, 1, False, 30.0), (14, 10, False, 60.0),
                                                (36, 6, False, 30.0), (36, 6, True, 60.0)):
        az, el, los = one_point_per_window(windows, per_window, spread)
        mask, info = sm.estimate(az, el, los, method="spline", info=True)
        cells = len(set(zip((az // 5).astype(int), np.minimum(el // 5, 17).astype(int))))
        assert info["directions"] == cells
        assert info["window_coverage"] == pytest.approx(windows / 36)
        assert info["middle_gap_deg"] == pytest.approx(middle) and info["large_gap_deg"] == pytest.approx(2 * middle)
        assert info["dense"] == (cells >= 180)
    assert info["dense"]  # the last set: 216 points in 216 cells
    _, info = sm.estimate(*one_point_per_window(36), method="spline", gap_reference_coverage=0, info=True)
    assert info["middle_gap_deg"] == 60.0
    with pytest.raises(ValueError, match="spline"):
        sm.estimate(*one_point_per_window(36), method="spline", gap_reference_coverage=1.5)


def test_scaled_gaps_see_a_wall_no_los_satellite_crosses():
    """A 76°-wide 80° wall in a 20° skyline, 60 satellites uniform over the hemisphere (a
    five-system epoch, ~80 % of the windows hold one): no LOS satellite lies in front of the
    wall, and the gap its LOS neighbours leave is wider than the scaled large gap but not the
    paper's (120°). With the paper's
    limits the sky outline is interpolated from the low neighbours across the wall; with the
    scaled ones the gap gets the 85° default. Mean over 20 skies (independent truth: the skyline)."""
    wall = (AZ >= 100) & (AZ <= 175)
    skyline = np.where(wall, 80.0, 20.0)
    scaled, paper = [], []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        az, el = rng.uniform(0, 360, 60), np.degrees(np.arcsin(rng.uniform(0, 1, 60)))
        los = el > np.interp(az, AZ, skyline, period=360)
        scaled.append(np.mean(np.abs(sm.estimate(az, el, los, method="spline") - skyline)[wall]))
        paper.append(np.mean(np.abs(sm.estimate(az, el, los, method="spline", gap_reference_coverage=0)
                                    - skyline)[wall]))
    assert np.mean(scaled) < np.mean(paper) - 4.0  # measured 13.3° against 19.4°

@pytest.mark.parametrize("method", ["spline", "svm", "combined", "naive"])
def test_azimuth_is_circular(method):
    # A wall across north (340°–20°). Rotated by 180° (a whole number of the estimators' 10° and
    # 15° windows, so every window holds the same satellites) the scene puts the wall across
    # south, away from the ends of the array: the mask must be the same one rolled, so nothing
    # breaks where azimuth wraps. (C++'s own wrap of azimuths beyond a turn: test_skymask.cpp;
    # Python wraps them before they reach it.)
    rng = np.random.default_rng(3)
    az, el = rng.uniform(0, 360, 60), np.degrees(np.arcsin(rng.uniform(0, 1, 60)))
    wall = (AZ >= 340) | (AZ <= 20)
    los = el > np.interp(az, AZ, np.where(wall, 75.0, 20.0), period=360)
    a = sm.estimate(az, el, los, method=method)
    r = sm.estimate(az + 180.0, el, los, method=method)
    np.testing.assert_allclose(np.roll(a, 180), r, atol=1e-3)  # measured ≤ 6e-5°
    assert a[wall].mean() > a[~wall].mean() + 15.0  # the wall is seen across north
    # Any other rotation moves the windows against the satellites, so only approximately.
    az, el, los = sampled_sky(120, 5)
    a = sm.estimate(az, el, los, method=method)
    r = sm.estimate(az + 90.0, el, los, method=method)
    assert np.mean(np.abs(np.roll(a, 90) - r)) < 1.0


@pytest.mark.parametrize("method", ["spline", "svm", "combined", "naive"])
def test_degenerate_inputs_give_defined_results(method):
    empty = sm.estimate([], [], [], method=method)
    assert empty.shape == (360,) and np.all(np.isfinite(empty))
    all_los = sm.estimate([10, 100, 200, 300, 350], [20, 30, 40, 50, 60], [True] * 5, method=method)
    all_nlos = sm.estimate([10, 100, 200, 300, 350], [20, 30, 40, 50, 60], [False] * 5, method=method)
    one = sm.estimate([45.0], [30.0], [True], method=method)
    for m in (all_los, all_nlos, one):
        assert m.shape == (360,) and np.all((m >= 0) & (m <= 90))
    # Only LOS satellites: an open sky below them; only NLOS: more sky blocked than open.
    assert sm.sky_visibility(all_los) > sm.sky_visibility(all_nlos)
    if method in ("spline", "naive"):  # the SVM's boundary is smooth over its anchors, not forced below each LOS
        assert np.all(all_los[[9, 99, 199, 299, 349]] <= np.array([20, 30, 40, 50, 60]) + 1.0)


@pytest.mark.parametrize("method, params", [("spline", {}), ("svm", {}), ("svm", {"C": 0.05}), ("combined", {})])
def test_info_counts_the_points_the_boundary_contradicts(method, params):
    # A sampled skyline with a tenth of the labels flipped: no boundary satisfies them all.
    az, el, los = sampled_sky(80, 5)
    flip = np.random.default_rng(6).random(az.size) < 0.1
    los = los ^ flip
    mask, info = sm.estimate(az, el, los, method=method, info=True, **params)
    wrong, near = wrong_side(az, el, los, mask)
    key = "inconsistent_after" if method == "spline" else "inconsistent_points"  # spline: after eq. 7
    assert abs(info[key] - wrong) <= near
    assert wrong > 0


def test_combined_is_the_mean_of_the_spline_and_the_svm():
    # Each parameter goes to the estimator that has it (no name belongs to both); the details
    # are both estimators' own.
    assert not set(sm.SPLINE_DEFAULTS) & set(sm.SVM_DEFAULTS)
    az, el, los = sampled_sky(60, 8)
    for params in ({}, {"p": 3e-5, "C": 5.0}, {"window_deg": 15.0, "sigma_deg": 14.0, "readout": "p-band"}):
        spline_keys = {k: v for k, v in params.items() if k in sm.SPLINE_DEFAULTS}
        svm_keys = {k: v for k, v in params.items() if k in sm.SVM_DEFAULTS}
        a, a_info = sm.estimate(az, el, los, method="spline", info=True, **spline_keys)
        b, b_info = sm.estimate(az, el, los, method="svm", info=True, **svm_keys)
        c, info = sm.estimate(az, el, los, method="combined", info=True, **params)
        np.testing.assert_allclose(c, (a + b) / 2, atol=1e-4)
        assert info["spline"] == a_info and info["svm"] == b_info
    with pytest.raises(ValueError, match="unknown combined parameters: q"):
        sm.estimate(az, el, los, method="combined", q=1)
    with pytest.raises(ValueError, match="combined parameters out of range \\(sigma_deg=3"):
        sm.estimate(az, el, los, method="combined", sigma_deg=3)


def test_spline_defaults_without_information():
    mask, info = sm.estimate([], [], [], method="spline", info=True)
    assert np.all(mask == 90.0)  # no LOS point: no evidence of sky (no_sky_deg)
    assert info["sky_default"] and info["building_default"]
    mask, info = sm.estimate([10, 100, 200, 300, 350], [20, 30, 40, 50, 60], [True] * 5, method="spline", info=True)
    assert not info["sky_default"] and info["building_default"]
    np.testing.assert_allclose(mask, 5.0, atol=1e-4)  # the building default: open sky


@pytest.mark.parametrize("az, el, message", [
    ([np.nan], [10.0], "azimuth"),
    ([10.0], [np.nan], "elevation"),
    ([10.0], [95.0], "outside"),
    ([10.0, 20.0], [10.0], "differ"),
])
def test_bad_points_are_clear_errors(az, el, message):
    with pytest.raises(ValueError, match=message):
        sm.estimate(az, el, [True] * len(az))


def test_bad_method_parameter_and_capacity():
    with pytest.raises(ValueError, match="method"):
        sm.estimate([1.0], [2.0], [True], method="magic")
    with pytest.raises(ValueError, match="unknown spline parameters"):
        sm.estimate([1.0], [2.0], [True], smoothness=3)
    with pytest.raises(ValueError, match=r"spline parameters out of range \(p=2.0\)"):
        sm.estimate([1.0], [2.0], [True], p=2.0)
    n = _core.MAX_SKYMASK_POINTS + 1
    with pytest.raises(ValueError, match=f"{n} points: an estimate takes at most {n - 1}"):
        sm.estimate(np.zeros(n), np.ones(n), np.ones(n, bool))


def test_parameters_are_refused_rather_than_bent():
    # Found in review: each of these was accepted and changed nothing or something else.
    az, el, los = sampled_sky(40, 2)
    with pytest.raises(ValueError, match="min_selected must be a whole number"):
        sm.estimate(az, el, los, min_selected=2.7)  # was truncated to 2
    np.testing.assert_array_equal(sm.estimate(az, el, los, min_selected=3.0), sm.estimate(az, el, los, min_selected=3))
    for w in (float("nan"), float("inf"), -5.0, 0.0, 181.0):
        with pytest.raises(ValueError, match="naive window_deg"):
            sm.estimate(az, el, los, method="naive", window_deg=w)
    with pytest.raises(ValueError, match="p_min applies to readout='p-band'"):
        sm.estimate(az, el, los, method="svm", p_min=0.99)  # the crossing read-out has no p
    band = sm.estimate(az, el, los, method="svm", readout="p-band")
    assert not np.array_equal(band, sm.estimate(az, el, los, method="svm", readout="p-band", p_min=0.99))
    # The refused parameter is the one named, not p_min, which is only valid beside its read-out.
    for method, bad in (("svm", {"C": -1.0}), ("combined", {"p": 2.0})):
        with pytest.raises(ValueError, match=rf"{method} parameters out of range \({next(iter(bad))}=[^,]*\)$"):
            sm.estimate(az, el, los, method=method, readout="p-band", p_min=0.5, **bad)
    for bad in (np.full(360, -30.0), np.full(360, 120.0)):
        with pytest.raises(ValueError, match=r"outside \[0, 90\]"):
            sm.sky_visibility(bad)


def test_a_given_spline_parameter_holds_for_dense_point_sets():
    # From dense_directions distinct directions on the dense_* values replace window_deg, p, … — but
    # not one the caller set: p given alone changes a 250-point estimate as it changes a 40-point one.
    rng = np.random.default_rng(4)
    az, el = rng.uniform(0, 360, 250), np.degrees(np.arcsin(rng.uniform(0, 1, 250)))
    los = el > np.interp(az, AZ, SKYLINE, period=360)
    base = sm.estimate(az, el, los)
    stiff = sm.estimate(az, el, los, p=1e-2)
    assert np.abs(stiff - base).max() > 1.0
    np.testing.assert_array_equal(stiff, sm.estimate(az, el, los, p=1e-2, dense_p=1e-2))
    np.testing.assert_array_equal(base, sm.estimate(az, el, los, p=1e-2, dense_p=sm.SPLINE_DEFAULTS["dense_p"]))
    assert set(sm.DENSE_REPLACED) == {k[len("dense_"):] for k in sm.SPLINE_DEFAULTS
                                      if k.startswith("dense_") and k != "dense_directions"}


def test_sky_visibility_definition():
    assert sm.sky_visibility(np.zeros(360)) == 1.0
    assert sm.sky_visibility(np.full(360, 90.0)) == 0.0
    assert sm.sky_visibility(np.full(360, 45.0)) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        sm.sky_visibility(np.zeros(10))
    # the core agrees
    assert _core.sky_visibility(SKYLINE.astype(np.float32)) == pytest.approx(sm.sky_visibility(SKYLINE), abs=1e-6)


def satellite_tracks(n_sats, seconds, seed):
    """Independent synthetic constellation: satellites crossing the sky at ~0.5°/min (GNSS rate)
    with their LOS state from SKYLINE."""
    rng = np.random.default_rng(seed)
    az0, el0 = rng.uniform(0, 360, n_sats), np.degrees(np.arcsin(rng.uniform(0.05, 1, n_sats)))
    daz, delv = rng.uniform(-0.01, 0.01, n_sats), rng.uniform(-0.008, 0.008, n_sats)  # deg/s
    for t in range(seconds):
        az = (az0 + daz * t) % 360
        el = np.clip(el0 + delv * t, 0, 90)
        yield t, az, el, el > np.interp(az, AZ, SKYLINE, period=360)


def test_accumulation_beats_the_single_epoch():
    # Three independent skies: 15 minutes of tracks give the spline the geometry one epoch lacks.
    ratios = []
    for seed in (5, 6, 7):
        acc = sm.Accumulator(window_s=900)
        for t, az, el, los in satellite_tracks(30, 900, seed):
            acc.add(t, az, el, los)
        single = sm.estimate(az, el, los, method="spline")
        accumulated = acc.estimate(method="spline")
        assert 30 < len(acc) <= _core.MAX_SKYMASK_POINTS and acc.dropped_full == 0
        ratios.append(np.mean(np.abs(accumulated - SKYLINE)) / np.mean(np.abs(single - SKYLINE)))
    assert max(ratios) < 0.9 and np.mean(ratios) < 0.85, ratios


def test_accumulator_window_thinning_and_labels():
    acc = sm.Accumulator(window_s=10)
    for t in range(5):  # the same direction every epoch: one point, refreshed
        acc.add(t, [100.0], [40.0], [True])
    assert len(acc) == 1
    acc.add(5, [100.3], [40.2], [False])  # within 1°, other label: replaces
    assert len(acc) == 1 and not acc.points()[2][0]
    acc.add(6, [200.0], [20.0], [True])
    assert len(acc) == 2
    acc.add(17, [300.0], [10.0], [True])  # 100° last seen at 5 s, 200° at 6 s: both expired
    az, _, _ = acc.points()
    assert list(az) == [300.0]
    acc.add(3, [10.0], [10.0], [True])  # time went back: a new recording
    assert list(acc.points()[0]) == [10.0]
    zero = sm.Accumulator(window_s=0)
    zero.add(0, [10.0, 20.0], [10.0, 20.0], [True, True])
    zero.add(1, [30.0], [30.0], [False])
    assert list(zero.points()[0]) == [30.0]


def test_accumulator_time_repeated_is_not_time_going_back():
    # Two batches at one time (a repeated epoch, or a caller adding a second constellation):
    # only a time earlier than the last starts a new recording (a mutation audit found `<=`
    # passing every test).
    acc = sm.Accumulator(window_s=10)
    assert acc.add(5.0, [100.0], [40.0], [True]) is False
    assert acc.add(5.0, [200.0], [20.0], [False]) is False  # nothing cleared
    assert sorted(acc.points()[0].tolist()) == [100.0, 200.0]
    assert acc.add(4.0, [300.0], [30.0], [True]) is True  # earlier: cleared, counted
    assert acc.points()[0].tolist() == [300.0]


def test_accumulator_motion_reset_needs_consecutive_positions():
    acc = sm.Accumulator(window_s=900, motion_reset_m=30, motion_confirm=3)
    acc.add(0, [10.0, 50.0], [10.0, 50.0], [False, True])
    assert not acc.update_position([0, 0, 0])
    assert not acc.update_position([80, 0, 0])  # one urban jump
    assert not acc.update_position([5, 0, 0])
    assert len(acc) == 2
    assert [acc.update_position([60, 0, 0]) for _ in range(3)] == [False, False, True]
    assert len(acc) == 0 and acc.motion_resets == 1
    assert not acc.update_position([70, 0, 0])  # the anchor moved with the receiver


def test_accumulator_capacity_drops_the_oldest_and_counts():
    acc = sm.Accumulator(window_s=1e6, min_separation_deg=0.5, boundary_bin_deg=0)
    cap = _core.MAX_SKYMASK_POINTS
    for t in range(cap + 10):
        acc.add(t, [float(t % 360)], [10.0 + 60.0 * (t // 360)], [True])
    assert len(acc) == cap and acc.dropped_full == 10 and acc.thinned_full == 0
    # Point t has azimuth t (cap < 360): the ten oldest went, every later one stayed.
    assert sorted(acc.points()[0].tolist()) == [float(t) for t in range(10, cap + 10)]


@pytest.mark.parametrize("per_epoch, epochs", [(200, 60), (2000, 6)])
def test_full_accumulator_keeps_the_bounds_of_every_bin(per_epoch, epochs):
    """LEO-like load: 200 random points an epoch under a random skyline, 60 epochs (12,000 points
    into a store of 320), or 2,000 in one epoch (more than the store: they were refused). With 3°
    bins (240 bounds) the store must end holding, in every bin, exactly the lowest LOS and the
    highest NLOS elevation of the whole stream — computed here from the stream itself."""
    rng = np.random.default_rng(5)
    mask = 20.0 + 25.0 * np.abs(np.sin(np.radians(np.arange(360) * 3.0))) + rng.uniform(0, 10, 360)
    acc = sm.Accumulator(window_s=1e6, min_separation_deg=0.0, boundary_bin_deg=3.0)
    low_los, high_nlos = np.full(120, np.inf), np.full(120, -np.inf)
    for t in range(epochs):
        az = rng.uniform(0, 360, per_epoch)
        el = np.degrees(np.arcsin(rng.uniform(0, 1, per_epoch)))  # uniform on the hemisphere
        los = el > mask[np.ceil(az).astype(int) % 360 - 1]
        acc.add(float(t), az, el, los)
        # What float32 storage makes of the points, binned as the core does.
        az32, el32 = az.astype(np.float32), el.astype(np.float32)
        k = np.minimum((az32 / np.float32(3.0)).astype(int), 119)
        np.minimum.at(low_los, k[los], el32[los])
        np.maximum.at(high_nlos, k[~los], el32[~los])
    assert len(acc) == _core.MAX_SKYMASK_POINTS and acc.thinned_full > 10_000
    assert acc.dropped_full == 0  # 240 bounds fit: no bound was ever given up
    a, e, lo = acc.points()
    k = np.minimum((a / np.float32(3.0)).astype(int), 119)
    for b in range(120):
        kept_los, kept_nlos = e[(k == b) & lo], e[(k == b) & ~lo]
        if np.isfinite(low_los[b]):
            assert kept_los.min() == np.float32(low_los[b]), b
        if np.isfinite(high_nlos[b]):
            assert kept_nlos.max() == np.float32(high_nlos[b]), b


@pytest.mark.parametrize("params, message", [
    (dict(window_s=-1), "window_s"), (dict(motion_confirm=0), "motion_confirm"),
    (dict(window=3), "unknown accumulator parameters"), (dict(min_separation_deg=float("nan")), "min_separation"),
    (dict(boundary_bin_deg=1.0), "boundary_bin_deg"), (dict(boundary_bin_deg=-2.0), "boundary_bin_deg"),
])
def test_accumulator_bad_parameters(params, message):
    with pytest.raises(ValueError, match=message):
        sm.Accumulator(**params)
    acc = sm.Accumulator()
    with pytest.raises(ValueError, match="elevation"):
        acc.add(0, [1.0], [float("nan")], [True])
    with pytest.raises(ValueError, match="t_s"):
        acc.add(float("nan"), [1.0], [1.0], [True])


def test_svm_readout_is_checked():
    with pytest.raises(ValueError, match="readout"):
        sm.estimate([10.0], [20.0], [True], method="svm", readout="median")


def test_full_accumulator_never_thins_an_epoch_against_itself():
    """Thinning compares a new point with earlier epochs only. When full, a point of this epoch
    that takes a bound's place must not become an 'earlier' point the epoch's next points are
    thinned against (found in review: LOS 10° then 9.5° kept only 10°; LOS 10° then NLOS 10.3°
    kept only the NLOS)."""
    az = [1.0] + [10 + (i % 100) * 3.4 for i in range(319)]
    el = [20.0] + [2.0 + (i // 100) * 5 for i in range(319)]
    los = [True] + [False] * 319
    acc = sm.Accumulator(window_s=900, min_separation_deg=1.0, boundary_bin_deg=3.0)
    acc.add(0.0, az, el, los)
    assert len(acc) == _core.MAX_SKYMASK_POINTS
    acc.add(1.0, [1.0, 1.0], [10.0, 9.5], [True, True])
    a, e, lo = acc.points()
    assert sorted(e[(a < 3) & lo].tolist()) == [9.5]  # the lowest LOS is the bin's bound
    acc = sm.Accumulator(window_s=900, min_separation_deg=1.0, boundary_bin_deg=3.0)
    acc.add(0.0, az, el, los)
    acc.add(1.0, [1.0, 1.2], [10.0, 10.3], [True, False])
    a, e, lo = acc.points()
    bin0 = sorted((float(x), bool(y)) for x, y in zip(e[a < 3], lo[a < 3]))
    assert bin0 == [(10.0, True), (pytest.approx(10.3), False)]


def test_parameters_beyond_the_numerics_are_refused():
    # Found in review: σ = 5° underflowed the scores' recurrence (a LOS satellite at 80° over a
    # NLOS one at 50° gave 90° everywhere); p = 1 failed every epoch, p = 1e-18 gave 0°.
    az, el, los = np.array([100.0, 100.0]), np.array([80.0, 50.0]), np.array([True, False])
    for kw in (dict(method="svm", sigma_deg=5.0), dict(p=1.0), dict(p=1e-13)):
        with pytest.raises(ValueError, match="out of range"):
            sm.estimate(az, el, los, **kw)
    with pytest.raises(ValueError, match="out of range"):
        sm.estimate(az, el, los, method="svm", sigma_deg=6.99)  # the documented limit is 7°
    # At the smallest σ accepted, the boundary lies between the two satellites' elevations.
    assert 50.0 < sm.estimate(az, el, los, method="svm", sigma_deg=7.0)[99] < 80.0
    sm.estimate(az, el, los, p=1e-12)  # the smallest p: accepted


def test_height_swings_are_no_motion_given_the_vertical():
    # A fix in a canyon that swings 40 m in height and 10 m across, standing still: with the
    # local vertical only the 10 m count; in 3D the window would be cleared.
    from skyvis.geodesy import geodetic_to_ecef

    up = np.asarray(geodetic_to_ecef(22.3, 114.18, 0.0))
    up = up / np.linalg.norm(up)
    east = np.cross([0.0, 0.0, 1.0], up)
    east /= np.linalg.norm(east)
    base = np.asarray(geodetic_to_ecef(22.3, 114.18, 10.0))
    fixes = [base + h * up + 10.0 * east * (k % 2) for k, h in enumerate([0.0, 40.0, -40.0, 40.0, -40.0, 40.0])]
    for vertical, resets in ((up, 0), (None, 1)):
        acc = sm.Accumulator(window_s=600)
        acc.add(0.0, [10.0], [30.0], [True])
        for x in fixes:
            acc.update_position(x, up=vertical)
        assert acc.motion_resets == resets, vertical
    acc = sm.Accumulator(window_s=600)  # a horizontal move of 60 m still counts
    acc.add(0.0, [10.0], [30.0], [True])
    assert [acc.update_position(base + 60.0 * east * (k > 0), up=up) for k in range(4)] == [False, False, False, True]
    with pytest.raises(ValueError, match="up"):
        acc.update_position(base, up=[0.0, 0.0, 0.0])


def test_the_naive_baseline_takes_points_within_its_window_ends_included():
    # Issue 6: "the midpoint between the highest NLOS and the lowest LOS elevation within
    # ±15°". skyvis reads "within" as inclusive, and takes 0° without NLOS and 90° without LOS
    # (its convention, pinned here: a mutation audit found `>=` passing).
    mask = sm.estimate([100.0, 130.0], [40.0, 20.0], [True, False], method="naive")
    assert mask[113] == 20.0  # 114°: the LOS point only, and no NLOS (0°)
    assert mask[114] == 30.0  # 115°: both, each exactly 15° away
    assert mask[115] == 55.0  # 116°: the NLOS point only, and no LOS (90°)
