// SPDX-License-Identifier: BSD-3-Clause
/// @brief Temporal accumulation of satellite directions for the skymask (beyond papers 000 and
///        001, which estimate epoch by epoch): a static or slowly moving receiver keeps the sky
///        points of the last `window_s` seconds, so the slow satellite tracks of 15 minutes give
///        the azimuth coverage a single epoch lacks.
///
/// Thinning: a new point within `min_separation_deg` (on the sky: Δel and Δaz·cos el) of a stored
/// point with the same label only refreshes that point's time; with the other label it replaces
/// it (the newer evidence wins). Otherwise it is stored. Points older than the window are
/// dropped at every add.
/// Full (LEO points fill the capacity within two epochs): with `boundary_bin_deg` > 0 the store
/// keeps what bounds the skymask. In each azimuth bin of that width the lowest LOS and the
/// highest NLOS point bound the boundary from above and below; a new point that does not beat
/// its bin's bound of its label is not kept, one that does replaces that bound, and one in a
/// bin without that label takes the place of a stored point that bounds nothing (counted as
/// thinned_full). Only when every stored point is a bound does the oldest go (dropped_full).
/// With boundary_bin_deg = 0 the oldest point always goes. 3° bins: their 240 bounds fit the
/// capacity; on the training sites 300 s of GNSS + LEO give 1.1 pp / 4.4° (spline) and
/// 1.2 pp / 3.5° (SVM) against 2.3 pp / 7.3° and 2.4 pp / 6.2° when the oldest goes (2° and 4°
/// bins: within 0.3°).
/// Motion: positions (any Cartesian frame, metres) are compared with the window's anchor; when
/// `motion_confirm` consecutive positions lie farther than `motion_reset_m`, the receiver has
/// moved — the window is cleared and the anchor moves there. Consecutive positions are required
/// because urban fixes jump by tens of metres without the receiver moving. Given the local
/// vertical, only the horizontal distance counts: a canyon's fixes swing most in height (the
/// Hong Kong drive's ±40 m; there 3D distances reset the window 6 times in 67 epochs standing
/// still, horizontal ones once), and a skyline changes with where the receiver stands, not with
/// a wrong height.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

struct AccumulatorParams {
  float window_s = 900.0f;          ///< keep points this long (0: only the newest epoch)
  float min_separation_deg = 1.0f;  ///< thinning distance on the sky
  float motion_reset_m = 30.0f;     ///< moved farther than this from the anchor → reset
  int motion_confirm = 3;           ///< … for this many consecutive positions
  float boundary_bin_deg = 3.0f;    ///< when full, keep each bin's bounds (0: drop the oldest)
};

/// Finest boundary bin: 360° / kBoundaryBins.
constexpr std::size_t kBoundaryBins = 180;

class Accumulator {
 public:
  /// InvalidArgument for a negative or non-finite window / separation / distance, confirm < 1.
  [[nodiscard]] Status configure(const AccumulatorParams& params);
  const AccumulatorParams& params() const { return params_; }

  /// Clears the points and the anchor (counters stay).
  void clear();

  /// Adds one epoch's points at time t_s [s, any origin, non-decreasing]. A time earlier than
  /// the newest stored one clears the window first (a new recording). Points must be normalised
  /// (normalise_points); InvalidArgument otherwise (nothing added).
  [[nodiscard]] Status add(double t_s, const SkyPoint* points, std::size_t n);

  /// The same in steps: begin_epoch(t) ages the window (false for a non-finite time), then
  /// add_point() per point (InvalidArgument when not normalised). `kept`: whether the point is
  /// in the store now (stored, or refreshing the stored one it lies on); false when a full store
  /// keeps better bounds of its bin instead.
  bool begin_epoch(double t_s);
  [[nodiscard]] Status add_point(const SkyPoint& p, bool* kept = nullptr);

  /// Motion detection from a receiver position [m]; true when it cleared stored points. `up`: the
  /// local vertical (a unit vector) whose component of the distance is left out, or nullptr
  /// (3D distance).
  bool update_position(const double position_m[3], const double* up = nullptr);

  const SkyPoint* points() const { return points_; }
  std::size_t size() const { return n_; }
  std::uint32_t dropped_full() const { return dropped_full_; }  ///< oldest points dropped at capacity
  /// Points not kept, or given up, at capacity because a stored point bounds the skymask better.
  std::uint32_t thinned_full() const { return thinned_full_; }
  /// New points stored so far (appended or in a bound's place; not refreshes or thinned ones).
  std::uint32_t stored() const { return stored_; }
  /// Windows with points cleared because the receiver moved.
  std::uint32_t motion_resets() const { return motion_resets_; }
  /// Windows with points cleared because an epoch's time was earlier than the newest point's.
  std::uint32_t time_resets() const { return time_resets_; }

 private:
  void expire(double t_s);
  bool insert(const SkyPoint& p);  ///< add_point without the checks; true when kept
  void erase(std::size_t i);
  void remove(std::size_t i);  ///< erase that keeps earlier epochs' points in front
  void drop_oldest();
  /// Full with boundary bins: stores p by the rules above; false when p is not kept.
  bool insert_bounded(const SkyPoint& p);
  std::size_t bin_of(const SkyPoint& p) const;
  /// The bound index of p's bin and label.
  std::int16_t& bound_of(const SkyPoint& p) { return p.los ? low_los_[bin_of(p)] : high_nlos_[bin_of(p)]; }
  /// True when p bounds its bin tighter than the stored point b (or b is none): lower for LOS,
  /// higher for NLOS.
  bool tighter(const SkyPoint& p, std::int16_t b) const {
    return b < 0 || (p.los ? p.elevation_deg < points_[b].elevation_deg : p.elevation_deg > points_[b].elevation_deg);
  }
  bool is_bound(std::size_t i) const;
  void rebuild_bounds();
  void moved(std::size_t from, std::size_t to);  ///< bound indices follow a point's move

  AccumulatorParams params_;
  SkyPoint points_[kMaxSkymaskPoints];
  float age_base_s_[kMaxSkymaskPoints] = {};  ///< time of each point relative to base_s_
  std::size_t n_ = 0;
  std::size_t before_ = 0;  ///< points of earlier epochs (the thinning compares with these)
  float now_s_ = 0.0f;      ///< this epoch's time relative to base_s_
  double base_s_ = 0.0;  ///< time origin of age_base_s_ (float offsets keep the table small)
  double newest_s_ = 0.0;
  bool have_time_ = false;
  double anchor_m_[3] = {0, 0, 0};
  bool have_anchor_ = false;
  int away_count_ = 0;
  std::uint32_t dropped_full_ = 0, thinned_full_ = 0, motion_resets_ = 0, time_resets_ = 0, stored_ = 0;
  /// Per bin: index of the lowest LOS / highest NLOS point (-1: none); valid unless dirty.
  std::int16_t low_los_[kBoundaryBins] = {};
  std::int16_t high_nlos_[kBoundaryBins] = {};
  std::size_t bins_ = 0;
  bool bounds_dirty_ = true;
  std::size_t scan_ = 0;  ///< where the search for a point that bounds nothing resumes
};

}  // namespace skyvis::skymask
