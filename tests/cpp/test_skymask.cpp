// SPDX-License-Identifier: BSD-3-Clause
/// @brief The skymask's point normalisation in C++ (Python wraps azimuths itself, so its tests
///        never reach this code): circular azimuth, clamped and refused elevations, an estimate
///        that does not depend on how many turns an azimuth was given with, and the distinct
///        directions the point-count rules count, the count of points a mask contradicts, and the
///        combined estimate as the mean of the spline's and the SVM's.
#include <doctest/doctest.h>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>

#include "skyvis/skymask/combined_estimator.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/skymask/spline_estimator.hpp"

using skyvis::Status;
using skyvis::kSkymaskBins;
using skyvis::skymask::distinct_directions;
using skyvis::skymask::inconsistent_points;
using skyvis::skymask::mask_at;
using skyvis::skymask::normalise_points;
using skyvis::skymask::SkyPoint;
using skyvis::skymask::SplineEstimator;
using skyvis::skymask::SplineParams;
using skyvis::skymask::SvmEstimator;
using skyvis::skymask::SvmSkymaskParams;

TEST_CASE("normalise_points_wraps_azimuth_and_checks_elevation") {
  const SkyPoint in[] = {{370.0f, 10.0f, true}, {-10.0f, 20.0f, false}, {-720.0f, 30.0f, true},
                         {360.0f, 40.0f, false}, {725.5f, -5.0f, true}, {0.0f, 90.0f, false}};
  SkyPoint out[6];
  REQUIRE(normalise_points(in, 6, out, 6) == Status::Ok);
  const float az[] = {10.0f, 350.0f, 0.0f, 0.0f, 5.5f, 0.0f};
  const float el[] = {10.0f, 20.0f, 30.0f, 40.0f, 0.0f, 90.0f};  // below the horizon: 0°
  for (int i = 0; i < 6; ++i) {
    CHECK(out[i].azimuth_deg == doctest::Approx(az[i]).epsilon(1e-6));
    CHECK(out[i].azimuth_deg >= 0.0f);
    CHECK(out[i].azimuth_deg < 360.0f);
    CHECK(out[i].elevation_deg == el[i]);
    CHECK(out[i].los == in[i].los);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (const SkyPoint bad : {SkyPoint{nan, 10.0f, true}, SkyPoint{inf, 10.0f, true}, SkyPoint{10.0f, nan, true},
                             SkyPoint{10.0f, 90.5f, true}, SkyPoint{10.0f, -91.0f, false}}) {
    SkyPoint o;
    CHECK(normalise_points(&bad, 1, &o, 1) == Status::InvalidArgument);
  }
  CHECK(normalise_points(in, 6, out, 5) == Status::CapacityExceeded);
}

TEST_CASE("distinct_directions_counts_occupied_5_degree_cells") {
  // Two points in one cell are one direction; the cell edges are 5° apart from 0° in both
  // azimuth and elevation; 90° elevation and 359.9° azimuth fall in the last row and column.
  const SkyPoint pts[] = {{10.1f, 20.1f, true},  {14.9f, 24.9f, false}, {15.0f, 24.9f, true},
                          {14.9f, 25.0f, true},  {359.9f, 90.0f, false}, {359.9f, 85.0f, true},
                          {0.0f, 0.0f, false}};
  CHECK(distinct_directions(pts, 0) == 0);
  CHECK(distinct_directions(pts, 2) == 1);
  CHECK(distinct_directions(pts, 4) == 3);
  CHECK(distinct_directions(pts, 6) == 4);
  CHECK(distinct_directions(pts, 7) == 5);
  // 72 × 18 cells: one point at each centre is one direction each.
  static SkyPoint grid[72 * 18];
  std::size_t n = 0;
  for (int a = 0; a < 72; ++a)
    for (int e = 0; e < 18; ++e)
      grid[n++] = {static_cast<float>(a) * 5.0f + 2.5f, static_cast<float>(e) * 5.0f + 2.5f, e > 8};
  CHECK(distinct_directions(grid, n) == 72 * 18);
}

TEST_CASE("inconsistent_points_counts_los_below_and_nlos_above_the_interpolated_boundary") {
  // mask[j] = 0.25·j: 0° at azimuth 1° … 89.75° at 360°, then linearly back to 0° at 361° = 1°.
  float mask[kSkymaskBins];
  for (std::size_t j = 0; j < kSkymaskBins; ++j) mask[j] = 0.25f * static_cast<float>(j);
  CHECK(mask_at(mask, 41.0f) == doctest::Approx(10.0f));
  CHECK(mask_at(mask, 41.5f) == doctest::Approx(10.125f));
  CHECK(mask_at(mask, 0.5f) == doctest::Approx(0.5f * 89.75f));  // between 360° (89.75°) and 1° (0°)
  CHECK(mask_at(mask, 360.5f) == doctest::Approx(mask_at(mask, 0.5f)));
  const SkyPoint pts[] = {
      {41.0f, 10.0f, true},    // on the boundary: consistent either way
      {41.0f, 10.0f, false},
      {41.0f, 9.9f, true},     // LOS below: wrong
      {41.0f, 10.1f, false},   // NLOS above: wrong
      {41.0f, 10.1f, true},    // LOS above, NLOS below: right
      {41.0f, 9.9f, false},
      {0.5f, 44.0f, true},     // across the wrap, the boundary is ~44.9°: wrong
      {0.5f, 44.0f, false},
  };
  CHECK(inconsistent_points(pts, 0, mask) == 0);
  CHECK(inconsistent_points(pts, 2, mask) == 0);
  CHECK(inconsistent_points(pts, 4, mask) == 2);
  CHECK(inconsistent_points(pts, 6, mask) == 2);
  CHECK(inconsistent_points(pts, 8, mask) == 3);
}

TEST_CASE("an_estimate_does_not_depend_on_the_turns_an_azimuth_was_given_with") {
  // A wall across north (350°–10° at 70°, 25° elsewhere) sampled by 48 satellites; the same
  // satellites given with azimuths one turn up and two turns down.
  SkyPoint base[48], up[48], down[48];
  for (int i = 0; i < 48; ++i) {
    const float az = 7.5f * static_cast<float>(i) + 1.0f;
    const float el = 5.0f + std::fmod(37.0f * static_cast<float>(i), 80.0f);
    const bool wall = az >= 350.0f || az <= 10.0f;
    base[i] = {az, el, el > (wall ? 70.0f : 25.0f)};
    up[i] = {az + 360.0f, el, base[i].los};
    down[i] = {az - 720.0f, el, base[i].los};
  }
  SkyPoint a[48], b[48], c[48];
  REQUIRE(normalise_points(base, 48, a, 48) == Status::Ok);
  REQUIRE(normalise_points(up, 48, b, 48) == Status::Ok);
  REQUIRE(normalise_points(down, 48, c, 48) == Status::Ok);
  SplineEstimator est;
  float ma[kSkymaskBins], mb[kSkymaskBins], mc[kSkymaskBins];
  REQUIRE(est.estimate(a, 48, SplineParams{}, ma) == Status::Ok);
  REQUIRE(est.estimate(b, 48, SplineParams{}, mb) == Status::Ok);
  REQUIRE(est.estimate(c, 48, SplineParams{}, mc) == Status::Ok);
  for (std::size_t i = 0; i < kSkymaskBins; ++i) {
    CHECK(mb[i] == doctest::Approx(ma[i]).epsilon(1e-4));
    CHECK(mc[i] == doctest::Approx(ma[i]).epsilon(1e-4));
  }
  // The wall is seen where it is: higher across north than across south.
  CHECK(ma[359] > ma[179] + 20.0f);
}

TEST_CASE("the_combined_estimate_is_the_mean_of_the_spline_and_the_svm") {
  SkyPoint pts[40];
  for (int i = 0; i < 40; ++i) {
    const float az = 9.0f * static_cast<float>(i) + 4.0f;
    const float el = 3.0f + std::fmod(41.0f * static_cast<float>(i), 85.0f);
    // Every seventh label flipped: no boundary satisfies them all, so the count has work to do.
    pts[i] = {az, el, (el > 30.0f + 15.0f * std::sin(az * 0.0349f)) != (i % 7 == 3)};
  }
  SplineEstimator spline;
  auto svm = std::make_unique<SvmEstimator>();
  SplineParams sp;
  SvmSkymaskParams vp;
  vp.C = 5.0f;
  float a[kSkymaskBins], b[kSkymaskBins], c[kSkymaskBins];
  REQUIRE(spline.estimate(pts, 40, sp, a) == Status::Ok);
  REQUIRE(svm->estimate(pts, 40, vp, b) == Status::Ok);
  skyvis::skymask::CombinedInfo info;
  REQUIRE(skyvis::skymask::estimate_combined(spline, *svm, pts, 40, sp, vp, c, &info) == Status::Ok);
  for (std::size_t i = 0; i < kSkymaskBins; ++i) CHECK(c[i] == doctest::Approx(0.5f * (a[i] + b[i])).epsilon(1e-5));
  CHECK(info.inconsistent_points == inconsistent_points(pts, 40, c));
  CHECK(info.inconsistent_points > 0);
  CHECK(info.spline.los + info.spline.nlos == 40);
  CHECK(info.svm.los + info.svm.nlos == 40);
  // Either estimator's refusal is the combined estimate's.
  SplineParams bad_spline;
  bad_spline.p = 2.0;
  CHECK(skyvis::skymask::estimate_combined(spline, *svm, pts, 40, bad_spline, vp, c) == Status::InvalidArgument);
  SvmSkymaskParams bad_svm;
  bad_svm.sigma_deg = 3.0f;
  CHECK(skyvis::skymask::estimate_combined(spline, *svm, pts, 40, sp, bad_svm, c) == Status::InvalidArgument);
}

TEST_CASE("the_firmware_defaults_are_the_papers") {
  // The engine's Python side passes its own SPLINE_DEFAULTS; a firmware build takes these.
  // Paper 000: 10° windows, 5 satellites, Table 2's 60° / 120° gaps with 85° virtual LOS and 5°
  // virtual NLOS satellites, k = 100 (eqs. 3–4), ele_bias 3° (eq. 7); paper 001: p ≥ 0.7.
  const SplineParams s;
  CHECK(s.window_deg == 10.0f);
  CHECK(s.min_selected == 5);
  CHECK(s.middle_gap_deg == 60.0f);
  CHECK(s.large_gap_deg == 120.0f);
  CHECK(s.sky_default_deg == 85.0f);
  CHECK(s.building_default_deg == 5.0f);
  CHECK(s.k == 100.0f);
  CHECK(s.ele_bias_deg == 3.0f);
  CHECK(SvmSkymaskParams{}.p_min == doctest::Approx(0.7));
}
