// SPDX-License-Identifier: BSD-3-Clause
/// @brief Temporal accumulation of sky points; see skymask/accumulator.hpp.
#include "skyvis/skymask/accumulator.hpp"

#include <cmath>

namespace skyvis::skymask {

namespace {

constexpr float kDegToRad = 0.017453292519943295f;
/// Offsets beyond this are rebased, so a float offset keeps ~1 ms resolution.
constexpr double kRebaseAfterS = 4096.0;
static_assert(kMaxSkymaskPoints <= 32767, "bound indices are int16");

bool finite_nonneg(float v) { return std::isfinite(v) && v >= 0.0f; }

}  // namespace

Status Accumulator::configure(const AccumulatorParams& params) {
  if (!finite_nonneg(params.window_s) || !finite_nonneg(params.min_separation_deg) ||
      !finite_nonneg(params.motion_reset_m) || params.motion_confirm < 1 ||
      !finite_nonneg(params.boundary_bin_deg) ||
      (params.boundary_bin_deg > 0.0f && params.boundary_bin_deg * kBoundaryBins < 360.0f))
    return Status::InvalidArgument;
  params_ = params;
  bins_ = params.boundary_bin_deg > 0.0f
              ? static_cast<std::size_t>(std::ceil(360.0f / params.boundary_bin_deg - 1e-4f))
              : 0;
  if (bins_ > kBoundaryBins) bins_ = kBoundaryBins;
  bounds_dirty_ = true;
  return Status::Ok;
}

void Accumulator::clear() {
  n_ = before_ = 0;
  bounds_dirty_ = true;
  have_time_ = false;
  have_anchor_ = false;
  away_count_ = 0;
}

void Accumulator::erase(std::size_t i) {
  // Order does not matter to the estimators: the last point fills the hole.
  if (!bounds_dirty_ && bins_ > 0 && is_bound(i)) bounds_dirty_ = true;
  --n_;
  points_[i] = points_[n_];
  age_base_s_[i] = age_base_s_[n_];
  if (!bounds_dirty_ && bins_ > 0 && i < n_) moved(n_, i);
}

void Accumulator::remove(std::size_t i) {
  if (i < before_) {  // keep earlier epochs' points in front: [0, before_)
    if (!bounds_dirty_ && bins_ > 0 && is_bound(i)) bounds_dirty_ = true;
    points_[i] = points_[before_ - 1];
    age_base_s_[i] = age_base_s_[before_ - 1];
    if (!bounds_dirty_ && bins_ > 0 && i != before_ - 1) moved(before_ - 1, i);
    erase(--before_);  // its copy now lives at i: not a bound any more
  } else {
    erase(i);
  }
}

void Accumulator::drop_oldest() {
  std::size_t oldest = 0;
  for (std::size_t i = 1; i < n_; ++i)
    if (age_base_s_[i] < age_base_s_[oldest]) oldest = i;
  remove(oldest);
  ++dropped_full_;
}

std::size_t Accumulator::bin_of(const SkyPoint& p) const {
  const auto k = static_cast<std::size_t>(p.azimuth_deg / params_.boundary_bin_deg);  // azimuth in [0, 360)
  return k < bins_ ? k : bins_ - 1;
}

bool Accumulator::is_bound(std::size_t i) const {
  const std::size_t k = bin_of(points_[i]);
  const auto j = static_cast<std::int16_t>(i);
  return low_los_[k] == j || high_nlos_[k] == j;
}

void Accumulator::moved(std::size_t from, std::size_t to) {
  const std::size_t k = bin_of(points_[to]);
  if (low_los_[k] == static_cast<std::int16_t>(from)) low_los_[k] = static_cast<std::int16_t>(to);
  if (high_nlos_[k] == static_cast<std::int16_t>(from)) high_nlos_[k] = static_cast<std::int16_t>(to);
}

void Accumulator::rebuild_bounds() {
  for (std::size_t k = 0; k < bins_; ++k) low_los_[k] = high_nlos_[k] = -1;
  for (std::size_t i = 0; i < n_; ++i) {
    const SkyPoint& p = points_[i];
    std::int16_t& b = bound_of(p);
    if (tighter(p, b)) b = static_cast<std::int16_t>(i);
  }
  bounds_dirty_ = false;
}

bool Accumulator::insert_bounded(const SkyPoint& p) {
  if (bounds_dirty_) rebuild_bounds();
  std::int16_t* bound = &bound_of(p);
  if (*bound >= 0) {
    ++thinned_full_;  // p, or the bound it replaces
    if (!tighter(p, *bound)) return false;
    std::size_t j = static_cast<std::size_t>(*bound);
    if (j < before_) {  // p belongs to this epoch: move the slot out of the earlier points
      const std::size_t last = before_ - 1;
      if (j != last) {
        const SkyPoint q = points_[last];
        const float age = age_base_s_[last];
        points_[last] = points_[j];
        age_base_s_[last] = age_base_s_[j];
        points_[j] = q;
        age_base_s_[j] = age;
        moved(last, j);  // the other point's bound index, if any; *bound (== j) is set below
      }
      --before_;
      j = last;
    }
    points_[j] = p;
    age_base_s_[j] = now_s_;
    *bound = static_cast<std::int16_t>(j);
    ++stored_;
    return true;
  }
  // A bin without this label: the place of a point that bounds nothing, else of the oldest.
  std::size_t victim = n_;
  for (std::size_t step = 0; step < n_; ++step) {
    const std::size_t i = (scan_ + step) % n_;
    if (!is_bound(i)) {
      victim = i;
      break;
    }
  }
  if (victim < n_) {
    scan_ = victim;
    remove(victim);
    ++thinned_full_;
  } else {
    drop_oldest();
    if (bounds_dirty_) rebuild_bounds();
    bound = &bound_of(p);
  }
  points_[n_] = p;
  age_base_s_[n_] = now_s_;
  *bound = static_cast<std::int16_t>(n_);
  ++n_;
  ++stored_;
  return true;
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
    if (have_time_ && n_ > 0) ++time_resets_;
    n_ = before_ = 0;
    base_s_ = t_s;
    bounds_dirty_ = true;
    // Nor is the old recording's place this one's: its next fix is the anchor (kept, the old
    // anchor counted the new place as motion and cleared the new recording a second time).
    if (have_time_) {
      have_anchor_ = false;
      away_count_ = 0;
    }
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

Status Accumulator::add_point(const SkyPoint& p, bool* kept) {
  if (!have_time_ || !points_normalised(&p, 1)) return Status::InvalidArgument;
  const bool k = insert(p);
  if (kept != nullptr) *kept = k;
  return Status::Ok;
}

bool Accumulator::insert(const SkyPoint& p) {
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
    if (points_[nearest].los != p.los) {  // the newer evidence wins
      points_[nearest] = p;
      bounds_dirty_ = true;
    }
    age_base_s_[nearest] = now_s_;
    return true;
  }
  if (n_ == kMaxSkymaskPoints) {
    if (bins_ > 0) return insert_bounded(p);
    drop_oldest();
  }
  if (!bounds_dirty_ && bins_ > 0) {  // keep the bounds current for the moment the store is full
    std::int16_t& b = bound_of(p);
    if (tighter(p, b)) b = static_cast<std::int16_t>(n_);
  }
  points_[n_] = p;
  age_base_s_[n_] = now_s_;
  ++n_;
  ++stored_;
  return true;
}

Status Accumulator::add(double t_s, const SkyPoint* points, std::size_t n) {
  if (!std::isfinite(t_s) || !points_normalised(points, n)) return Status::InvalidArgument;
  begin_epoch(t_s);
  for (std::size_t k = 0; k < n; ++k) (void)insert(points[k]);  // checked above
  return Status::Ok;
}

bool Accumulator::update_position(const double position_m[3], const double* up) {
  if (!std::isfinite(position_m[0]) || !std::isfinite(position_m[1]) || !std::isfinite(position_m[2])) return false;
  if (!have_anchor_) {
    for (int k = 0; k < 3; ++k) anchor_m_[k] = position_m[k];
    have_anchor_ = true;
    return false;
  }
  double d[3], along = 0.0;
  for (int k = 0; k < 3; ++k) d[k] = position_m[k] - anchor_m_[k];
  if (up != nullptr)
    for (int k = 0; k < 3; ++k) along += d[k] * up[k];
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double h = d[k] - (up != nullptr ? along * up[k] : 0.0);  // horizontal part with `up`
    d2 += h * h;
  }
  const double r = params_.motion_reset_m;
  if (d2 <= r * r) {
    away_count_ = 0;
    return false;
  }
  if (++away_count_ < params_.motion_confirm) return false;
  const bool cleared = n_ > 0;  // the anchor moves either way; a reset is of stored points
  n_ = before_ = 0;
  bounds_dirty_ = true;
  away_count_ = 0;
  for (int k = 0; k < 3; ++k) anchor_m_[k] = position_m[k];
  motion_resets_ += cleared;
  return cleared;
}

}  // namespace skyvis::skymask
