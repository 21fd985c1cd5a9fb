// SPDX-License-Identifier: BSD-3-Clause
/// @brief The skymask accumulator's step API (begin_epoch / add_point / update_position), which
///        the engine's stage and side inputs use and Python's Accumulator.add does not reach.
#include <doctest/doctest.h>

#include "skyvis/skymask/accumulator.hpp"

using skyvis::Status;
using skyvis::skymask::Accumulator;
using skyvis::skymask::AccumulatorParams;
using skyvis::skymask::SkyPoint;

namespace {

Accumulator make(float window_s) {
  Accumulator acc;
  AccumulatorParams p;
  p.window_s = window_s;
  p.motion_confirm = 1;
  REQUIRE(acc.configure(p) == Status::Ok);
  return acc;
}

}  // namespace

TEST_CASE("a_window_cleared_inside_an_epoch_keeps_the_points_that_follow") {
  // Found in review: clearing reset the point count but not the "earlier epochs" mark, so a
  // point near a cleared one refreshed a dead slot and was lost.
  const double origin[3] = {0, 0, 0}, moved[3] = {100, 0, 0};
  for (int how = 0; how < 2; ++how) {
    Accumulator acc = make(900.0f);
    (void)acc.update_position(origin);
    REQUIRE(acc.begin_epoch(0.0));
    REQUIRE(acc.add_point(SkyPoint{10.0f, 30.0f, true}) == Status::Ok);
    REQUIRE(acc.begin_epoch(1.0));
    if (how == 0) {
      CHECK(acc.update_position(moved));  // the receiver moved: the window is cleared
    } else {
      acc.clear();
      REQUIRE(acc.begin_epoch(1.0));
    }
    REQUIRE(acc.add_point(SkyPoint{10.2f, 30.1f, true}) == Status::Ok);  // within 1° of the cleared one
    CHECK(acc.size() == 1);
    CHECK(acc.points()[0].azimuth_deg == doctest::Approx(10.2f));
  }
}

TEST_CASE("boundary_bins_need_at_least_two_degrees") {
  Accumulator acc;
  AccumulatorParams p;
  p.boundary_bin_deg = 1.0f;
  CHECK(acc.configure(p) == Status::InvalidArgument);
  p.boundary_bin_deg = 2.0f;
  CHECK(acc.configure(p) == Status::Ok);
  p.boundary_bin_deg = 0.0f;
  CHECK(acc.configure(p) == Status::Ok);
}

TEST_CASE("add_point_says_whether_a_full_store_kept_the_point") {
  // 3° bins: fill the store with each bin's tightest bounds (LOS at 1°, NLOS at 89°) and
  // filler points, then offer a point that bounds nothing and one that is tighter.
  Accumulator acc = make(900.0f);
  REQUIRE(acc.begin_epoch(0.0));
  std::size_t n = 0;
  for (int b = 0; b < 120 && n < skyvis::kMaxSkymaskPoints; ++b, n += 2) {
    REQUIRE(acc.add_point(SkyPoint{3.0f * static_cast<float>(b) + 1.5f, 1.0f, true}) == Status::Ok);
    REQUIRE(acc.add_point(SkyPoint{3.0f * static_cast<float>(b) + 1.5f, 89.0f, false}) == Status::Ok);
  }
  for (float az = 0.7f; n < skyvis::kMaxSkymaskPoints; az += 4.5f, ++n)
    REQUIRE(acc.add_point(SkyPoint{az, 45.0f, true}) == Status::Ok);
  REQUIRE(acc.size() == skyvis::kMaxSkymaskPoints);
  REQUIRE(acc.begin_epoch(1.0));
  bool kept = true;
  REQUIRE(acc.add_point(SkyPoint{100.0f, 30.0f, true}, &kept) == Status::Ok);  // above the bin's 1° LOS
  CHECK_FALSE(kept);
  REQUIRE(acc.add_point(SkyPoint{100.0f, 0.5f, true}, &kept) == Status::Ok);  // below it: the new bound
  CHECK(kept);
}

TEST_CASE("a_move_with_nothing_stored_is_no_reset") {
  Accumulator acc = make(900.0f);  // motion_confirm 1
  const double origin[3] = {0, 0, 0}, moved[3] = {100, 0, 0};
  (void)acc.update_position(origin);
  CHECK_FALSE(acc.update_position(moved));  // the anchor follows, but there was nothing to clear
  CHECK(acc.motion_resets() == 0);
  REQUIRE(acc.begin_epoch(0.0));
  REQUIRE(acc.add_point(SkyPoint{10.0f, 30.0f, true}) == Status::Ok);
  const double back[3] = {0, 0, 0};
  CHECK(acc.update_position(back));
  CHECK(acc.motion_resets() == 1);
  CHECK(acc.size() == 0);
}

TEST_CASE("a_new_recording_is_not_taken_for_motion_from_the_old_ones_place") {
  // Found in review: time going back cleared the points but kept the old recording's anchor,
  // so the new place (233 m off in a concatenated log) cleared the new recording again once
  // motion_confirm fixes had seen it. The stage's order: position, then the epoch.
  Accumulator acc;
  AccumulatorParams p;
  p.window_s = 900.0f;  // motion_confirm as configured by default (3)
  REQUIRE(acc.configure(p) == Status::Ok);
  REQUIRE(p.motion_confirm > 1);
  const double old_place[3] = {0, 0, 0}, new_place[3] = {233, 0, 0};
  for (int k = 0; k < 5; ++k) {
    (void)acc.update_position(old_place);
    REQUIRE(acc.begin_epoch(100.0 + k));
    REQUIRE(acc.add_point(SkyPoint{10.0f * static_cast<float>(k), 30.0f, true}) == Status::Ok);
  }
  for (int k = 0; k < 2 * p.motion_confirm; ++k) {
    CHECK_FALSE(acc.update_position(new_place));
    REQUIRE(acc.begin_epoch(static_cast<double>(k)));  // 0 s: earlier than 104 s
    REQUIRE(acc.add_point(SkyPoint{100.0f + 10.0f * static_cast<float>(k), 30.0f, true}) == Status::Ok);
  }
  CHECK(acc.time_resets() == 1);
  CHECK(acc.motion_resets() == 0);
  CHECK(acc.size() == static_cast<std::size_t>(2 * p.motion_confirm));
  // And motion from the new place is still seen.
  const double moved[3] = {233, 100, 0};
  bool cleared = false;
  for (int k = 0; k < p.motion_confirm; ++k) cleared = acc.update_position(moved) || cleared;
  CHECK(cleared);
  CHECK(acc.motion_resets() == 1);
}
