# SPDX-License-Identifier: BSD-3-Clause
"""Paper 000's spline estimator rule by rule, against a reference written here from the paper's
text and skyvis' documented reading of it: 10° selection windows (each azimuth in exactly one,
[lo, lo + 10°)), Table 2's gap categories and virtual satellites, eqs. 3–4's weights, eq. 2
solved densely, eq. 5 blended. A mutation audit found the C++ could swap eqs. 3 and 4, put a
window's edge in two windows, move Table 2's virtual points or its 85° default, and every test
still passed.

Where the paper leaves a choice open, the reference takes skyvis' (spline_estimator.hpp,
DESIGN.md), so these are pinned as skyvis' reading, not as the paper's words:
- Table 2 gives its categories as 0–60°, 60–120°, 120–360°, sharing their ends; a gap of exactly
  60° or 120° is middle;
- a middle gap's "two virtual satellites by linear interpolation" stand at ⅓ and ⅔ of it; a large
  gap's default satellites stand one per window width, evenly;
- windows start at 0°; p = 1e-5 (the paper tunes it "heuristically"); outlines clipped to 0–90°;
- eq. 5 is normalised by w + 1/w (DESIGN.md), so the constant w = 1 (skyvis' default for eq. 6's
  ratio) gives the midpoint (s + b) / 2.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import skyvis.skymask as sm
from test_skymask import dense_cyclic_spline

# Without skyvis' additions (envelope passes, coverage-scaled gaps, dense-set settings; tested
# elsewhere) and without eq. 7's rectification, which the reference does not redo.
PAPER_ONLY = dict(envelope_passes=0, rectify_iterations=0, gap_reference_coverage=0.0, dense_directions=0,
                  scene_weight=1.0)
K, P, WINDOW, MIN_SELECTED, MIDDLE, LARGE = 100.0, 1e-5, 10.0, 5, 60.0, 120.0
SKY_DEFAULT, NO_SKY, BUILDING_DEFAULT = 85.0, 90.0, 5.0


def weight(el: float, sky: bool) -> float:
    f = min(max(el, 0.0), 90.0) / 90.0
    return K * math.sqrt(1.0 - f if sky else f)  # eq. 3 (LOS) / eq. 4 (NLOS)


def outline(az, el, los, sky: bool):
    """One outline, or None when fewer than MIN_SELECTED satellites are selected."""
    chosen = []
    for w in range(36):
        lo, hi = w * WINDOW, (w + 1) * WINDOW
        inside = [i for i in range(len(az)) if los[i] == sky and lo <= az[i] < hi]
        if inside:
            chosen.append((min if sky else max)(inside, key=lambda i: el[i]))
    if len(chosen) < MIN_SELECTED:
        return None
    pts = [(az[i], el[i]) for i in chosen]
    virtual = []
    for k, (a0, e0) in enumerate(pts):
        a1, e1 = pts[(k + 1) % len(pts)]
        if k + 1 == len(pts):
            a1 += 360.0
        gap = a1 - a0 if a1 > a0 else 360.0
        if gap < MIDDLE:
            continue
        if gap <= LARGE:  # two virtual satellites, linearly interpolated
            virtual += [(a0 + t * gap, e0 + t * (e1 - e0)) for t in (1 / 3, 2 / 3)]
        else:  # one per window's width, at the default elevation
            parts = math.ceil(gap / WINDOW)
            virtual += [(a0 + gap * m / parts, SKY_DEFAULT if sky else BUILDING_DEFAULT) for m in range(1, parts)]
    everything = pts + virtual
    values = dense_cyclic_spline([a for a, _ in everything], [e for _, e in everything],
                                 [weight(e, sky) for _, e in everything], P)
    return np.clip(values, 0.0, 90.0), len(chosen), len(virtual)


def reference(az, el, los):
    sky = outline(az, el, los, True)
    building = outline(az, el, los, False)
    b = np.full(360, BUILDING_DEFAULT) if building is None else building[0]
    s = np.full(360, NO_SKY) if sky is None else sky[0]
    return (s + b) / 2.0, sky, building  # eq. 5 normalised, w = 1


def integer_sky(seed: int, n: int):
    # Whole-degree azimuths and elevations, as NAV-SAT reports them: many fall on window edges.
    rng = np.random.default_rng(seed)
    az = rng.integers(0, 36, n) * 10.0 + rng.choice([0.0, 0.0, 3.0, 7.0], n)
    el = rng.integers(5, 86, n).astype(float)
    skyline = 35 + 20 * np.sin(np.radians(az) * 3)
    return az, el, el > skyline


def gap_sky():
    # LOS satellites 60°, 120° and 121° apart (and 10° in between); NLOS ones with a 90° gap.
    los_az = [0.0, 60.0, 180.0, 190.0, 200.0, 321.0]
    los_el = [40.0, 55.0, 35.0, 60.0, 45.0, 50.0]
    nlos_az = [15.0, 25.0, 115.0, 125.0, 215.0, 235.0, 300.0]
    nlos_el = [20.0, 30.0, 25.0, 10.0, 30.0, 15.0, 22.0]
    az = np.array(los_az + nlos_az)
    el = np.array(los_el + nlos_el)
    return az, el, np.array([True] * len(los_az) + [False] * len(nlos_az))


@pytest.mark.parametrize("case", ["gaps", 1, 2, 3, 4, 5, 6])
def test_the_spline_follows_paper_000_rule_by_rule(case):
    az, el, los = gap_sky() if case == "gaps" else integer_sky(case, 30)
    want, sky, building = reference(list(az), list(el), list(los))
    assert sky is not None and building is not None  # both outlines fitted, none a default
    mask, info = sm.estimate(az, el, los, method="spline", info=True, **PAPER_ONLY)
    assert info["sky_selected"] == sky[1] and info["building_selected"] == building[1]
    assert info["sky_virtual"] == sky[2] and info["building_virtual"] == building[2]
    np.testing.assert_allclose(mask, want, atol=2e-3)


def test_a_window_edge_belongs_to_one_window():
    # LOS satellites at 10°, 30°, …, 350°: each at the lower edge of its own window and the upper
    # edge of the one before, which must not select it too.
    az = np.arange(10.0, 360.0, 20.0)
    _, info = sm.estimate(az, np.full(az.size, 45.0), np.ones(az.size, bool), method="spline", info=True)
    assert info["sky_selected"] == az.size == 18


def test_the_defaults_are_the_papers():
    # Paper 000: 10° windows, 5 satellites, Table 2's 60° / 120° with 85° (sky) and 5°
    # (building) virtual satellites, k = 100 (eqs. 3–4), 3° ele_bias (eq. 7); paper 001: p ≥ 0.7.
    d = sm.SPLINE_DEFAULTS
    assert (d["window_deg"], d["min_selected"], d["middle_gap_deg"], d["large_gap_deg"]) == (10.0, 5, 60.0, 120.0)
    assert (d["sky_default_deg"], d["building_default_deg"], d["k"], d["ele_bias_deg"]) == (85.0, 5.0, 100.0, 3.0)
    assert sm.SVM_DEFAULTS["p_min"] == 0.7
