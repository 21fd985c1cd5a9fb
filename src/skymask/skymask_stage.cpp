// SPDX-License-Identifier: BSD-3-Clause
/// @brief Stage 5: skymask per epoch; see skymask/skymask_stage.hpp.
#include "skyvis/skymask/skymask_stage.hpp"

#include <cmath>
#include <limits>

#include "skyvis/epoch_result.hpp"
#include "skyvis/skymask/combined_estimator.hpp"

namespace skyvis::skymask {

const char* method_name(Method m) {
  switch (m) {
    case Method::Off: return "off";
    case Method::Spline: return "spline";
    case Method::Svm: return "svm";
    case Method::Combined: return "combined";
  }
  return "?";
}

Status SkymaskStage::configure(const SkymaskConfig& config) {
  // Everything is checked before anything changes; Accumulator::configure checks first.
  if (config.label_margin < 0.0f) return Status::InvalidArgument;  // NaN passes: no margin
  if (config.method != Method::Off && config.method != Method::Spline && config.method != Method::Svm &&
      config.method != Method::Combined)
    return Status::InvalidArgument;
  if (!SplineEstimator::valid(config.spline) || !SvmEstimator::params_valid(config.svm)) return Status::InvalidArgument;
  if (acc_.configure(config.accumulate) != Status::Ok) return Status::InvalidArgument;
  const bool window_changed = config.accumulate.window_s != config_.accumulate.window_s;
  config_ = config;
  if (window_changed) acc_.clear();
  return Status::Ok;
}

namespace {

/// No estimate in out: NaN mask and visibility (never the previous epoch's sky), nothing it
/// rests on reported.
void clear_estimate(SkymaskOutput& out) {
  out.valid = false;
  out.sky_visibility = std::numeric_limits<float>::quiet_NaN();
  for (float& v : out.mask_deg) v = std::numeric_limits<float>::quiet_NaN();
  out.sky_default = false;
  out.inconsistent_points = 0;
}

}  // namespace

void SkymaskStage::process(EpochResult& epoch) {
  SkymaskOutput& out = epoch.skymask;
  clear_estimate(out);
  out.method = config_.method;
  out.status = Status::Ok;
  out.points = out.los_points = out.epoch_points = out.side_points = out.uncertain_labels = out.dropped_points = 0;
  out.window_reset = false;
  for (SatelliteRow& s : epoch.sats) s.in_skymask = 0;
  if (config_.method == Method::Off) return;
  const double t = static_cast<double>(epoch.week) * 604800.0 + epoch.tow_s;
  const std::uint32_t moved0 = acc_.motion_resets(), back0 = acc_.time_resets(), dropped0 = acc_.dropped_full();
  const bool clock = epoch.clock_reset && acc_.size() > 0;
  if (clock) acc_.clear();
  if (epoch.solution.fix) {  // horizontal motion: the local vertical is the geocentric radius
    const double* x = epoch.solution.ecef_m;
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const double up[3] = {x[0] / r, x[1] / r, x[2] / r};
    (void)acc_.update_position(x, r > 0.0 ? up : nullptr);
  }
  if (!acc_.begin_epoch(t)) {
    out.status = Status::InvalidArgument;
    return;
  }
  // Without a window every epoch starts afresh anyway: only a window's restart is news.
  if (config_.accumulate.window_s > 0.0f) {
    const bool moved = acc_.motion_resets() != moved0, back = acc_.time_resets() != back0;
    motion_resets_ += moved;
    clock_resets_ += clock;
    time_resets_ += back;
    out.window_reset = moved || clock || back;
  }
  for (SatelliteRow& s : epoch.sats) {
    if (s.label != static_cast<std::int8_t>(Label::Los) && s.label != static_cast<std::int8_t>(Label::Nlos)) continue;
    if (!std::isfinite(s.azimuth_deg) || !std::isfinite(s.elevation_deg) || s.elevation_deg < 0.0f) continue;
    if (std::isfinite(s.nlos_score) && std::fabs(s.nlos_score) < config_.label_margin) {  // NaN margin: none
      ++out.uncertain_labels;
      continue;
    }
    SkyPoint p{s.azimuth_deg, s.elevation_deg, s.label == static_cast<std::int8_t>(Label::Los)};
    const std::uint32_t stored = acc_.stored();
    bool kept = false;
    if (normalise_points(&p, 1, &p, 1) != Status::Ok || acc_.add_point(p, &kept) != Status::Ok) continue;
    s.in_skymask = kept;
    out.epoch_points = static_cast<std::uint16_t>(out.epoch_points + (acc_.stored() - stored));
  }
  if (source_ != nullptr) {
    const Solution& sol = epoch.solution;
    const std::uint32_t stored = acc_.stored();
    source_->add_points(epoch.week, epoch.tow_s, sol.geometry_valid ? sol.geometry_ecef_m : nullptr, acc_);
    // New points stored (those that only refresh a stored point or bound nothing do not count).
    out.side_points = static_cast<std::uint16_t>(acc_.stored() - stored);
  }
  out.dropped_points = static_cast<std::uint16_t>(acc_.dropped_full() - dropped0);
  out.points = static_cast<std::uint16_t>(acc_.size());
  for (std::size_t i = 0; i < acc_.size(); ++i) out.los_points = static_cast<std::uint16_t>(out.los_points + acc_.points()[i].los);
  if (acc_.size() == 0) return;  // no labelled satellite in the window: no estimate
  Status st = Status::InvalidArgument;
  if (config_.method == Method::Spline) {
    SplineInfo info;
    st = spline_.estimate(acc_.points(), acc_.size(), config_.spline, out.mask_deg, &info);
    out.sky_default = info.sky_default;
    out.inconsistent_points = info.inconsistent_after;
  } else if (config_.method == Method::Svm && svm_ != nullptr) {
    SvmSkymaskInfo info;
    st = svm_->estimate(acc_.points(), acc_.size(), config_.svm, out.mask_deg, &info);
    out.inconsistent_points = info.inconsistent_points;
  } else if (config_.method == Method::Combined && svm_ != nullptr) {
    CombinedInfo info;
    st = estimate_combined(spline_, *svm_, acc_.points(), acc_.size(), config_.spline, config_.svm, out.mask_deg, &info);
    out.sky_default = info.spline.sky_default;
    out.inconsistent_points = info.inconsistent_points;
  }
  out.status = st;
  if (st != Status::Ok) {  // a failed estimate may have written part of the mask: none is shown
    clear_estimate(out);
    return;
  }
  out.valid = true;
  out.sky_visibility = sky_visibility(out.mask_deg);
}

}  // namespace skyvis::skymask
