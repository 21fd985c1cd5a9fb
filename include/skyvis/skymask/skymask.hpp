// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask: the elevation of the building boundary at every degree of azimuth (element i
///        for azimuth i+1°), the points estimators take, sky visibility, the naive baseline
///        every estimator is compared with, and reading a mask: its boundary between the 1° bins
///        and the points it contradicts.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

/// One satellite direction with its visibility (paper 000 Table 1 / 001 Table 1): LOS, or NLOS
/// (tracked and classified NLOS, or not tracked).
struct SkyPoint {
  float azimuth_deg = 0;    ///< any value; wrapped to [0, 360)
  float elevation_deg = 0;  ///< [0, 90] for the estimators; normalise_points takes [−90, 90], 0 below
  bool los = false;
};

/// Checks and normalises points: azimuth wrapped to [0, 360), elevation finite and within
/// [−90, 90] (below 0 is clamped to 0, as the boundary lives in [0, 90]). InvalidArgument for a
/// non-finite or out-of-range value, CapacityExceeded over `capacity`.
[[nodiscard]] Status normalise_points(const SkyPoint* in, std::size_t n, SkyPoint* out, std::size_t capacity);

/// True when every point is as normalise_points leaves it (the estimators' precondition).
bool points_normalised(const SkyPoint* points, std::size_t n);

/// Sky visibility of a skymask (DESIGN.md, paper 000 eq. 8 corrected): Σ (90° − b) / (90°·360°).
float sky_visibility(const float* mask);

/// Naive baseline (issue "skymask"): at every azimuth the midpoint between the highest NLOS
/// and the lowest LOS elevation within ±window_deg (no NLOS: 0°; no LOS: 90°).
void naive_boundary(const SkyPoint* points, std::size_t n, float window_deg, float* out);

/// Side [deg] of the sky cells distinct_directions counts.
constexpr float kDirectionCellDeg = 5.0f;

/// Distinct sky directions among normalised points: the occupied cells of a kDirectionCellDeg
/// azimuth × elevation grid. The estimators' point-count rules (the spline's dense switch, the
/// SVM's σ and anchor step) count these, not points: 15 minutes of accumulated tracks repeat
/// each satellite's direction (~290 points in ~130 cells of five systems), while GNSS + 200 LEO
/// points spread over ~240 (DESIGN.md, Skymask). A single epoch has about one cell per point.
std::size_t distinct_directions(const SkyPoint* points, std::size_t n);

/// Linear interpolation at azimuth az_deg (any value, wrapped) of values on the skymask's 1°
/// grid, value(j) at azimuth j+1° (a mask, or a spline's nodes without copying them out).
template <class Value>
float interpolate_bins(const Value& value, float az_deg) {
  double u = std::fmod(static_cast<double>(az_deg) - 1.0, 360.0);
  if (u < 0.0) u += 360.0;
  const std::size_t j0 = static_cast<std::size_t>(u) % kSkymaskBins, j1 = (j0 + 1) % kSkymaskBins;
  const float t = static_cast<float>(u - std::floor(u));
  return (1.0f - t) * value(j0) + t * value(j1);
}

/// The boundary of mask[kSkymaskBins] at azimuth az_deg, interpolated linearly between bins.
inline float mask_at(const float* mask, float az_deg) {
  return interpolate_bins([mask](std::size_t j) { return mask[j]; }, az_deg);
}

/// Whether a point lies on the wrong side of a boundary elevation b (paper 000 eq. 7's
/// inconsistent satellites): LOS below it, NLOS above it; on it is either side.
inline bool on_wrong_side(const SkyPoint& p, float b) { return p.los ? p.elevation_deg < b : p.elevation_deg > b; }

/// The points on the wrong side of mask (on_wrong_side at mask_at): how far an estimate
/// contradicts the labels it was made from. The spline's and the SVM's info and the engine's
/// epochs report it.
std::size_t inconsistent_points(const SkyPoint* points, std::size_t n, const float* mask);

/// Circular distance between two azimuths [deg], in [0, 180].
float azimuth_distance_deg(float a, float b);

}  // namespace skyvis::skymask
