// SPDX-License-Identifier: BSD-3-Clause
/// @brief Temporal accumulation of sky points; see skymask/accumulator.hpp.
#include "skyvis/skymask/accumulator.hpp"

#include <cmath>

namespace skyvis::skymask {

namespace {

constexpr float kDegToRad = 0.017453292519943295f;
/// Offsets beyond this are rebased, so a float offset keeps ~1 ms resolution.
constexpr double kRebaseAfterS = 4096.0;

bool finite_nonneg(float v) { return std::isfinite(v) && v >= 0.0f; }

}  // namespace

Status Accumulator::configure(const AccumulatorParams& params) {
  if (!finite_nonneg(params.window_s) || !finite_nonneg(params.min_separation_deg) ||
      !finite_nonneg(params.motion_reset_m) || params.motion_confirm < 1)
    return Status::InvalidArgument;
  params_ = params;
  return Status::Ok;
}

void Accumulator::clear() {
  n_ = 0;
  have_time_ = false;
  have_anchor_ = false;
  away_count_ = 0;
}

void Accumulator::erase(std::size_t i) {
  // Order does not matter to the estimators: the last point fills the hole.
  --n_;
  points_[i] = points_[n_];
  age_base_s_[i] = age_base_s_[n_];
}

void Accumulator::expire(double t_s) {
  if (t_s - base_s_ > kRebaseAfterS) {
    const float shift = static_cast<float>(t_s - base_s_);
    for (std::size_t i = 0; i < n_; ++i) age_base_s_[i] -= shift;
    base_s_ = t_s;
  }
  const float oldest = static_cast<float>(t_s - base_s_) - params_.window_s;
  for (std::size_t i = n_; i-- > 0;)
    if (age_base_s_[i] < oldest) erase(i);
}

bool Accumulator::begin_epoch(double t_s) {
  if (!std::isfinite(t_s)) return false;
  if (!have_time_ || t_s < newest_s_) {  // first epoch, or time went back: a new recording
    n_ = 0;
    base_s_ = t_s;
  }
  have_time_ = true;
  newest_s_ = t_s;
  // Points of earlier epochs only: this epoch's points are all kept (a window of 0 s keeps
  // exactly the newest epoch).
  expire(t_s - 1e-3);
  now_s_ = static_cast<float>(t_s - base_s_);
  before_ = n_;
  return true;
}

Status Accumulator::add_point(const SkyPoint& p) {
  if (!have_time_ || !points_normalised(&p, 1)) return Status::InvalidArgument;
  insert(p);
  return Status::Ok;
}

void Accumulator::insert(const SkyPoint& p) {
  // Nearest stored point of an earlier epoch within the separation.
  const float sep = params_.min_separation_deg;
  int nearest = -1;
  float best = sep * sep;
  const float cos_el = std::cos(p.elevation_deg * kDegToRad);
  for (std::size_t i = 0; i < before_ && sep > 0.0f; ++i) {
    const float del = points_[i].elevation_deg - p.elevation_deg;
    if (del > sep || del < -sep) continue;
    float daz = std::fabs(points_[i].azimuth_deg - p.azimuth_deg);
    if (daz > 180.0f) daz = 360.0f - daz;
    daz *= cos_el;
    const float d2 = del * del + daz * daz;
    if (d2 <= best) {
      best = d2;
      nearest = static_cast<int>(i);
    }
  }
  if (nearest >= 0) {
    if (points_[nearest].los != p.los) points_[nearest] = p;  // the newer evidence wins
    age_base_s_[nearest] = now_s_;
    return;
  }
  if (n_ == kMaxSkymaskPoints) {  // full: drop the oldest
    std::size_t oldest = 0;
    for (std::size_t i = 1; i < n_; ++i)
      if (age_base_s_[i] < age_base_s_[oldest]) oldest = i;
    if (oldest < before_) {  // keep earlier epochs' points in front: [0, before_)
      points_[oldest] = points_[before_ - 1];
      age_base_s_[oldest] = age_base_s_[before_ - 1];
      erase(--before_);
    } else {
      erase(oldest);
    }
    ++dropped_full_;
  }
  points_[n_] = p;
  age_base_s_[n_] = now_s_;
  ++n_;
}

Status Accumulator::add(double t_s, const SkyPoint* points, std::size_t n) {
  if (!std::isfinite(t_s) || !points_normalised(points, n)) return Status::InvalidArgument;
  begin_epoch(t_s);
  for (std::size_t k = 0; k < n; ++k) insert(points[k]);  // checked above
  return Status::Ok;
}

bool Accumulator::update_position(const double position_m[3]) {
  if (!std::isfinite(position_m[0]) || !std::isfinite(position_m[1]) || !std::isfinite(position_m[2])) return false;
  if (!have_anchor_) {
    for (int k = 0; k < 3; ++k) anchor_m_[k] = position_m[k];
    have_anchor_ = true;
    return false;
  }
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) d2 += (position_m[k] - anchor_m_[k]) * (position_m[k] - anchor_m_[k]);
  const double r = params_.motion_reset_m;
  if (d2 <= r * r) {
    away_count_ = 0;
    return false;
  }
  if (++away_count_ < params_.motion_confirm) return false;
  n_ = 0;
  away_count_ = 0;
  for (int k = 0; k < 3; ++k) anchor_m_[k] = position_m[k];
  ++motion_resets_;
  return true;
}

}  // namespace skyvis::skymask
