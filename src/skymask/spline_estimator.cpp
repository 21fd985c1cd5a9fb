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

bool params_valid(const SplineParams& p) {
  return p.window_deg >= 1.0f && p.window_deg <= 180.0f && p.min_selected >= 1 && p.middle_gap_deg > 0.0f &&
         p.large_gap_deg >= p.middle_gap_deg && p.sky_default_deg >= 0.0f && p.sky_default_deg <= 90.0f &&
         p.no_sky_deg >= 0.0f && p.no_sky_deg <= 90.0f && p.building_default_deg >= 0.0f &&
         p.building_default_deg <= 90.0f && p.k > 0.0f && p.p >= 1e-12 && p.p < 1.0 && p.ele_bias_deg >= 0.0f &&
         p.adjusted_weight > 0.0f && p.scene_weight >= 0.0f && p.rectify_iterations >= 0 && p.dense_directions >= 0 &&
         p.rectify_iterations <= 100 && p.gap_reference_coverage >= 0.0f && p.gap_reference_coverage <= 1.0f &&
         p.envelope_passes >= 0 && p.envelope_passes <= 100;
}

}  // namespace

std::size_t SplineEstimator::select(const SkyPoint* points, std::size_t n_points, bool sky,
                                    const SplineParams& params) {
  // One satellite per window: the lowest LOS (sky) or the highest NLOS (building).
  const std::size_t windows = static_cast<std::size_t>(std::ceil(360.0f / params.window_deg));
  std::size_t n = 0;
  for (std::size_t w = 0; w < windows && n < kSkymaskBins; ++w) {
    const float lo = static_cast<float>(w) * params.window_deg, hi = lo + params.window_deg;
    int best = -1;
    for (std::size_t i = 0; i < n_points; ++i) {
      const SkyPoint& s = points[i];
      if (s.los != sky || s.azimuth_deg < lo || s.azimuth_deg >= hi) continue;
      if (best < 0 || (sky ? s.elevation_deg < points[best].elevation_deg
                           : s.elevation_deg > points[best].elevation_deg))
        best = static_cast<int>(i);
    }
    if (best < 0) continue;
    selected_[n++] = static_cast<std::uint16_t>(best);
  }
  return n;  // ascending azimuth: windows are visited in order
}

std::size_t SplineEstimator::add_gap_points(PeriodicSpline& spline, const SkyPoint* points, bool sky,
                                            const SplineParams& params, std::size_t n_selected) {
  // Table 2 on the circle: the gap after selected point i runs to point i+1 (the last wraps
  // to the first + 360°). Virtual points go straight into the spline.
  std::size_t added = 0;
  const float fill = sky ? params.sky_default_deg : params.building_default_deg;
  for (std::size_t i = 0; i < n_selected; ++i) {
    const SkyPoint& p0 = points[selected_[i]];
    const bool last = i + 1 == n_selected;
    const SkyPoint& p1 = points[selected_[last ? 0 : i + 1]];
    const float a0 = p0.azimuth_deg, e0 = p0.elevation_deg;
    const float a1 = last ? p1.azimuth_deg + 360.0f : p1.azimuth_deg, e1 = p1.elevation_deg;
    const float gap = a1 - a0 > 0.0f ? a1 - a0 : 360.0f;
    if (gap < params.middle_gap_deg) continue;
    if (gap <= params.large_gap_deg) {
      for (int m = 1; m <= 2; ++m, ++added) {
        const float t = static_cast<float>(m) / 3.0f, el = e0 + t * (e1 - e0);
        spline.add(a0 + t * gap, el, outline_weight(sky, el, params.k));
      }
    } else {
      const int parts = static_cast<int>(std::ceil(gap / params.window_deg));
      for (int m = 1; m < parts; ++m, ++added)
        spline.add(a0 + gap * static_cast<float>(m) / static_cast<float>(parts), fill,
                    outline_weight(sky, fill, params.k));
    }
  }
  return added;
}

Status SplineEstimator::fit_outline(PeriodicSpline& spline, const SkyPoint* points, bool sky,
                                    const SplineParams& params, std::size_t n_selected, SplineInfo& info) {
  spline.reset();
  for (std::size_t i = 0; i < n_selected; ++i) {
    if (!fitted_[i]) continue;
    const SkyPoint& p = points[selected_[i]];
    spline.add(p.azimuth_deg, p.elevation_deg, outline_weight(sky, p.elevation_deg, params.k));
  }
  // Table 2's gaps stay those of all selected satellites: a dropped one is a bound the outline
  // met, not a hole; gaps between the satellites that stay would put the no-information
  // defaults where a bound was seen (7.2° → 10.5° on one of the tests' synthetic skies).
  const std::size_t virtual_points = add_gap_points(spline, points, sky, params, n_selected);
  (sky ? info.sky_virtual : info.building_virtual) = static_cast<std::uint16_t>(virtual_points);
  return spline.solve(params.p);
}

std::size_t SplineEstimator::drop_loosest_bounds(const PeriodicSpline& spline, const SkyPoint* points, bool sky,
                                                 const SplineParams& params, std::size_t n_selected,
                                                 std::size_t n_fitted) {
  // A LOS satellite more than ele_bias above the sky outline (a NLOS one more than ele_bias
  // below the building outline) is a bound the outline already meets: it only pulls the outline
  // outward, away from its tighter neighbours. The loosest go first while more than min_selected
  // stay, and never the last one with a weight (eq. 2 needs one).
  const auto outline_value = [&spline](std::size_t j) { return spline.value(j); };
  const auto weighted = [&](std::size_t i) {
    return outline_weight(sky, points[selected_[i]].elevation_deg, params.k) > 0.0f;
  };
  std::size_t n_weighted = 0;
  for (std::size_t i = 0; i < n_selected; ++i) n_weighted += fitted_[i] && weighted(i);
  std::size_t dropped = 0;
  while (n_fitted - dropped > static_cast<std::size_t>(params.min_selected)) {
    std::size_t loosest = n_selected;
    float most = params.ele_bias_deg;
    for (std::size_t i = 0; i < n_selected; ++i) {
      if (!fitted_[i] || (n_weighted == 1 && weighted(i))) continue;
      const SkyPoint& p = points[selected_[i]];
      const float v = interpolate_bins(outline_value, p.azimuth_deg);
      const float excess = sky ? p.elevation_deg - v : v - p.elevation_deg;
      if (excess > most) {
        most = excess;
        loosest = i;
      }
    }
    if (loosest == n_selected) break;
    n_weighted -= weighted(loosest);
    fitted_[loosest] = false;
    ++dropped;
  }
  return dropped;
}

Status SplineEstimator::outline(PeriodicSpline& spline, const SkyPoint* points, std::size_t n_points, bool sky,
                                const SplineParams& params, float* out, SplineInfo& info) {
  const std::size_t selected = select(points, n_points, sky, params);
  (sky ? info.sky_selected : info.building_selected) = static_cast<std::uint16_t>(selected);
  const float fallback = sky ? params.no_sky_deg : params.building_default_deg;
  bool use_default = selected < static_cast<std::size_t>(params.min_selected);
  if (!use_default) {
    for (std::size_t i = 0; i < selected; ++i) fitted_[i] = true;
    std::size_t fitted = selected;
    for (int pass = 0;; ++pass) {
      const Status st = fit_outline(spline, points, sky, params, selected, info);
      if (st == Status::InvalidArgument) {
        use_default = true;  // every selected satellite has weight 0 (LOS at the zenith, NLOS at 0°)
        break;
      }
      if (st != Status::Ok) return st;
      if (pass >= params.envelope_passes) break;
      const std::size_t dropped = drop_loosest_bounds(spline, points, sky, params, selected, fitted);
      if (dropped == 0) break;
      (sky ? info.sky_satisfied : info.building_satisfied) += static_cast<std::uint16_t>(dropped);
      fitted -= dropped;
    }
    if (!use_default && out != nullptr)
      for (std::size_t j = 0; j < kSkymaskBins; ++j) out[j] = spline.value(j);
  }
  (sky ? info.sky_default : info.building_default) = use_default;
  if (out == nullptr) return Status::Ok;  // the outline stays in the spline (PeriodicSpline::value)
  for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = use_default ? fallback : clamp_el(out[i]);
  return Status::Ok;
}

float SplineEstimator::window_coverage(const SkyPoint* points, std::size_t n, float window_deg) {
  const std::size_t windows = static_cast<std::size_t>(std::ceil(360.0f / window_deg));  // ≤ 360: window ≥ 1°
  bool seen[360] = {};
  std::size_t covered = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t w = std::min(windows - 1, static_cast<std::size_t>(points[i].azimuth_deg / window_deg));
    covered += !seen[w];
    seen[w] = true;
  }
  return static_cast<float>(covered) / static_cast<float>(windows);
}

SplineParams SplineEstimator::effective_params(const SplineParams& params, std::size_t directions, float coverage) {
  SplineParams p = params;
  const bool dense = params.dense_directions > 0 && directions >= static_cast<std::size_t>(params.dense_directions);
  if (!dense && params.gap_reference_coverage > 0.0f && coverage > params.gap_reference_coverage) {
    const float scale = std::max(0.5f, params.gap_reference_coverage / coverage);
    p.middle_gap_deg = params.middle_gap_deg * scale;
    p.large_gap_deg = params.large_gap_deg * scale;
  }
  if (dense) {
    p.window_deg = params.dense_window_deg;
    p.p = params.dense_p;
    p.scene_weight = params.dense_scene_weight;
    p.ele_bias_deg = params.dense_ele_bias_deg;
    p.adjusted_weight = params.dense_adjusted_weight;
    p.rectify_iterations = params.dense_rectify_iterations;
  }
  return p;
}

bool SplineEstimator::valid(const SplineParams& params) {
  // The parameters as given and as dense point sets and full coverage turn them.
  const std::size_t dense = params.dense_directions > 0 ? static_cast<std::size_t>(params.dense_directions) : 0;
  return params_valid(params) && params_valid(effective_params(params, 0, 1.0f)) &&
         (dense == 0 || params_valid(effective_params(params, dense, 1.0f)));
}

Status SplineEstimator::estimate(const SkyPoint* points, std::size_t n, const SplineParams& given, float* out,
                                 SplineInfo* info_out) {
  SplineInfo info;
  if (out == nullptr || !params_valid(given) || !points_normalised(points, n)) return Status::InvalidArgument;
  info.window_coverage = window_coverage(points, n, given.window_deg);
  const std::size_t directions = distinct_directions(points, n);
  const SplineParams params = effective_params(given, directions, info.window_coverage);
  if (!params_valid(params)) return Status::InvalidArgument;
  info.directions = static_cast<std::uint16_t>(std::min<std::size_t>(directions, 65535));
  info.dense = given.dense_directions > 0 && directions >= static_cast<std::size_t>(given.dense_directions);
  info.middle_gap_deg = params.middle_gap_deg;
  info.large_gap_deg = params.large_gap_deg;
  if (n > 65535) return Status::CapacityExceeded;  // selected_ holds 16-bit indices
  for (std::size_t i = 0; i < n; ++i) (points[i].los ? info.los : info.nlos)++;

  // The spline's 11 KB are transient: on the stack of this call, not in the estimator (an
  // image budgets its stack for the deepest chain anyway; DESIGN.md, firmware footprint).
  PeriodicSpline spline;
  // The sky outline goes to out; the building outline stays in the spline.
  Status s = outline(spline, points, n, true, params, out, info);
  if (s == Status::Ok) s = outline(spline, points, n, false, params, nullptr, info);
  if (s != Status::Ok) return s;
  const auto building = [&](std::size_t i) {
    return info.building_default ? params.building_default_deg : clamp_el(spline.value(i));
  };

  // Eqs. 5–6 with the normalisation of DESIGN.md; no LOS: the sky outline, no NLOS: the building.
  const float w = info.los == 0            ? std::numeric_limits<float>::infinity()
                  : params.scene_weight > 0 ? params.scene_weight
                                            : static_cast<float>(info.nlos) / static_cast<float>(info.los);
  info.scene_weight = w;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) {
    if (info.los == 0) continue;  // out holds the sky outline
    if (info.nlos == 0) out[i] = building(i);
    else out[i] = (out[i] * w + building(i) / w) / (w + 1.0f / w);
  }

  // Eq. 7: refit until the classified satellites lie on their side of the boundary: the
  // boundary sampled every degree (weight k/10) plus every inconsistent satellite moved
  // ele_bias to its side at adjusted_weight·k.
  for (int pass = 0; pass < params.rectify_iterations; ++pass) {
    spline.reset();
    for (std::size_t i = 0; i < kSkymaskBins; ++i) spline.add_node(i, out[i], params.k / 10.0f);
    std::size_t inconsistent = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const SkyPoint& p = points[i];
      if (!on_wrong_side(p, mask_at(out, p.azimuth_deg))) continue;
      ++inconsistent;
      spline.add(p.azimuth_deg,
                  clamp_el(p.los ? p.elevation_deg - params.ele_bias_deg : p.elevation_deg + params.ele_bias_deg),
                  params.adjusted_weight * params.k);
    }
    if (inconsistent == 0) break;
    const Status fs = spline.solve(params.p, out);
    if (fs != Status::Ok) return fs;
    for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = clamp_el(out[i]);
    info.rectify_passes = static_cast<std::uint8_t>(pass + 1);
  }
  info.inconsistent_after = static_cast<std::uint16_t>(inconsistent_points(points, n, out));
  if (info_out != nullptr) *info_out = info;
  return Status::Ok;
}

}  // namespace skyvis::skymask
