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
