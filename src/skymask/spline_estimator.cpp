// SPDX-License-Identifier: BSD-3-Clause
/// @brief Paper 000 spline skymask estimator; see skymask/spline_estimator.hpp.
#include "skyvis/skymask/spline_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace skyvis::skymask {

namespace {

float clamp_el(float v) { return v < 0.0f ? 0.0f : (v > 90.0f ? 90.0f : v); }

/// Eq. 3 (sky, LOS) and eq. 4 (building, NLOS) weights.
float outline_weight(bool sky, float el, float k) {
  const float f = clamp_el(el) / 90.0f;
  return k * std::sqrt(sky ? 1.0f - f : f);
}

/// Boundary value at azimuth az [deg] from the 1° grid (element i at azimuth i+1°), linear.
float boundary_at(const float* mask, float az) {
  double u = std::fmod(static_cast<double>(az) - 1.0, 360.0);
  if (u < 0.0) u += 360.0;
  const std::size_t j0 = static_cast<std::size_t>(u) % kSkymaskBins, j1 = (j0 + 1) % kSkymaskBins;
  const float t = static_cast<float>(u - std::floor(u));
  return (1.0f - t) * mask[j0] + t * mask[j1];
}

bool params_valid(const SplineParams& p) {
  return p.window_deg > 0.0f && p.window_deg <= 180.0f && p.min_selected >= 1 && p.middle_gap_deg > 0.0f &&
         p.large_gap_deg >= p.middle_gap_deg && p.sky_default_deg >= 0.0f && p.sky_default_deg <= 90.0f &&
         p.no_sky_deg >= 0.0f && p.no_sky_deg <= 90.0f && p.building_default_deg >= 0.0f &&
         p.building_default_deg <= 90.0f && p.k > 0.0f && p.p > 0.0 && p.p <= 1.0 && p.ele_bias_deg >= 0.0f &&
         p.adjusted_weight > 0.0f && p.rectify_iterations >= 0 && p.rectify_iterations <= 100;
}

}  // namespace

std::size_t SplineEstimator::select(bool sky, const SplineParams& params) {
  // One satellite per window: the lowest LOS (sky) or the highest NLOS (building).
  const std::size_t windows = static_cast<std::size_t>(std::ceil(360.0f / params.window_deg));
  std::size_t n = 0;
  for (std::size_t w = 0; w < windows && w < kMaxFit; ++w) {
    const float lo = static_cast<float>(w) * params.window_deg, hi = lo + params.window_deg;
    int best = -1;
    for (std::size_t i = 0; i < n_points_; ++i) {
      const SkyPoint& s = points_[i];
      if (s.los != sky || s.azimuth_deg < lo || s.azimuth_deg >= hi) continue;
      if (best < 0 || (sky ? s.elevation_deg < points_[best].elevation_deg
                           : s.elevation_deg > points_[best].elevation_deg))
        best = static_cast<int>(i);
    }
    if (best < 0) continue;
    fit_az_[n] = points_[best].azimuth_deg;
    fit_el_[n] = points_[best].elevation_deg;
    fit_w_[n] = outline_weight(sky, fit_el_[n], params.k);
    ++n;
  }
  return n;  // ascending azimuth: windows are visited in order
}

std::size_t SplineEstimator::add_gap_points(bool sky, const SplineParams& params, std::size_t n_selected) {
  // Table 2 on the circle: the gap after selected point i runs to point i+1 (the last wraps
  // to the first + 360°).
  std::size_t n = n_selected;
  const float fill = sky ? params.sky_default_deg : params.building_default_deg;
  for (std::size_t i = 0; i < n_selected; ++i) {
    const float a0 = fit_az_[i], e0 = fit_el_[i];
    const bool last = i + 1 == n_selected;
    const float a1 = last ? fit_az_[0] + 360.0f : fit_az_[i + 1], e1 = last ? fit_el_[0] : fit_el_[i + 1];
    const float gap = a1 - a0 > 0.0f ? a1 - a0 : 360.0f;
    if (gap < params.middle_gap_deg) continue;
    if (gap <= params.large_gap_deg) {
      for (int m = 1; m <= 2 && n < kMaxFit; ++m, ++n) {
        const float t = static_cast<float>(m) / 3.0f;
        fit_az_[n] = a0 + t * gap;
        fit_el_[n] = e0 + t * (e1 - e0);
        fit_w_[n] = outline_weight(sky, fit_el_[n], params.k);
      }
    } else {
      const int parts = static_cast<int>(std::ceil(gap / params.window_deg));
      for (int m = 1; m < parts && n < kMaxFit; ++m, ++n) {
        fit_az_[n] = a0 + gap * static_cast<float>(m) / static_cast<float>(parts);
        fit_el_[n] = fill;
        fit_w_[n] = outline_weight(sky, fill, params.k);
      }
    }
  }
  return n;
}

Status SplineEstimator::outline(bool sky, const SplineParams& params, float* out, SplineInfo& info) {
  const std::size_t selected = select(sky, params);
  (sky ? info.sky_selected : info.building_selected) = static_cast<std::uint16_t>(selected);
  const float fallback = sky ? params.no_sky_deg : params.building_default_deg;
  bool use_default = selected < static_cast<std::size_t>(params.min_selected);
  if (!use_default) {
    const std::size_t n = add_gap_points(sky, params, selected);
    (sky ? info.sky_virtual : info.building_virtual) = static_cast<std::uint16_t>(n - selected);
    const Status st = spline_.fit(fit_az_, fit_el_, fit_w_, n, params.p, out);
    if (st == Status::InvalidArgument) {
      use_default = true;  // every selected satellite has weight 0 (LOS at the zenith, NLOS at 0°)
    } else if (st != Status::Ok) {
      return st;
    }
  }
  if (use_default) {
    for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = fallback;
  }
  (sky ? info.sky_default : info.building_default) = use_default;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = clamp_el(out[i]);
  return Status::Ok;
}

Status SplineEstimator::estimate(const SkyPoint* points, std::size_t n, const SplineParams& params, float* out,
                                 SplineInfo* info_out) {
  SplineInfo info;
  if (out == nullptr || !params_valid(params)) return Status::InvalidArgument;
  const Status st = normalise_points(points, n, points_, kMaxSkymaskPoints);
  if (st != Status::Ok) return st;
  n_points_ = n;
  for (std::size_t i = 0; i < n; ++i) (points_[i].los ? info.los : info.nlos)++;

  Status s = outline(true, params, sky_, info);
  if (s == Status::Ok) s = outline(false, params, building_, info);
  if (s != Status::Ok) return s;

  // Eqs. 5–6 with the normalisation of DESIGN.md; no LOS: the sky outline, no NLOS: the building.
  const float w = info.los > 0 ? static_cast<float>(info.nlos) / static_cast<float>(info.los)
                               : std::numeric_limits<float>::infinity();
  info.scene_weight = w;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) {
    if (info.los == 0) out[i] = sky_[i];
    else if (info.nlos == 0) out[i] = building_[i];
    else out[i] = (sky_[i] * w + building_[i] / w) / (w + 1.0f / w);
  }

  // Eq. 7: refit until the classified satellites lie on their side of the boundary.
  for (int pass = 0; pass < params.rectify_iterations; ++pass) {
    std::size_t m = 0;
    for (std::size_t i = 0; i < kSkymaskBins; ++i, ++m) {
      fit_az_[m] = static_cast<float>(i + 1);
      fit_el_[m] = out[i];
      fit_w_[m] = params.k / 10.0f;
    }
    std::size_t inconsistent = 0;
    for (std::size_t i = 0; i < n_points_ && m < kMaxFit; ++i) {
      const SkyPoint& p = points_[i];
      const float b = boundary_at(out, p.azimuth_deg);
      if (p.los ? p.elevation_deg >= b : p.elevation_deg <= b) continue;
      ++inconsistent;
      fit_az_[m] = p.azimuth_deg;
      fit_el_[m] = clamp_el(p.los ? p.elevation_deg - params.ele_bias_deg : p.elevation_deg + params.ele_bias_deg);
      fit_w_[m] = params.adjusted_weight * params.k;
      ++m;
    }
    if (inconsistent == 0) break;
    const Status fs = spline_.fit(fit_az_, fit_el_, fit_w_, m, params.p, out);
    if (fs != Status::Ok) return fs;
    for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = clamp_el(out[i]);
    info.rectify_passes = static_cast<std::uint8_t>(pass + 1);
  }
  std::size_t still = 0;
  for (std::size_t i = 0; i < n_points_; ++i) {
    const SkyPoint& p = points_[i];
    const float b = boundary_at(out, p.azimuth_deg);
    still += p.los ? p.elevation_deg < b : p.elevation_deg > b;
  }
  info.inconsistent_after = static_cast<std::uint16_t>(still);
  if (info_out != nullptr) *info_out = info;
  return Status::Ok;
}

}  // namespace skyvis::skymask
