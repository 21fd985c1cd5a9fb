// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask helpers; see skymask/skymask.hpp.
#include "skyvis/skymask/skymask.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace skyvis::skymask {

float azimuth_distance_deg(float a, float b) {
  float d = std::fmod(std::fabs(a - b), 360.0f);
  return d > 180.0f ? 360.0f - d : d;
}

Status normalise_points(const SkyPoint* in, std::size_t n, SkyPoint* out, std::size_t capacity) {
  if (n > 0 && (in == nullptr || out == nullptr)) return Status::InvalidArgument;
  if (n > capacity) return Status::CapacityExceeded;
  for (std::size_t i = 0; i < n; ++i) {
    const float az = in[i].azimuth_deg, el = in[i].elevation_deg;
    if (!std::isfinite(az) || !std::isfinite(el) || el > 90.0f || el < -90.0f) return Status::InvalidArgument;
    float a = std::fmod(az, 360.0f);
    if (a < 0.0f) a += 360.0f;
    if (a >= 360.0f) a = 0.0f;
    out[i].azimuth_deg = a;
    out[i].elevation_deg = el < 0.0f ? 0.0f : el;
    out[i].los = in[i].los;
  }
  return Status::Ok;
}

bool points_normalised(const SkyPoint* points, std::size_t n) {
  if (n > 0 && points == nullptr) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const float az = points[i].azimuth_deg, el = points[i].elevation_deg;
    if (!(az >= 0.0f && az < 360.0f && el >= 0.0f && el <= 90.0f)) return false;  // also NaN
  }
  return true;
}

float sky_visibility(const float* mask) {
  double sum = 0.0;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) sum += 90.0 - static_cast<double>(mask[i]);
  return static_cast<float>(sum / (90.0 * static_cast<double>(kSkymaskBins)));
}

std::size_t distinct_directions(const SkyPoint* points, std::size_t n) {
  constexpr std::size_t kAz = static_cast<std::size_t>(360.0f / kDirectionCellDeg);
  constexpr std::size_t kEl = static_cast<std::size_t>(90.0f / kDirectionCellDeg);
  std::uint32_t seen[(kAz * kEl + 31) / 32] = {};  // one bit a cell: 162 bytes of stack
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // Normalised points: az in [0, 360), el in [0, 90]; 90° joins the top row.
    const std::size_t a = std::min(kAz - 1, static_cast<std::size_t>(points[i].azimuth_deg / kDirectionCellDeg));
    const std::size_t e = std::min(kEl - 1, static_cast<std::size_t>(points[i].elevation_deg / kDirectionCellDeg));
    const std::size_t cell = a * kEl + e;
    const std::uint32_t bit = std::uint32_t{1} << (cell % 32);
    distinct += (seen[cell / 32] & bit) == 0;
    seen[cell / 32] |= bit;
  }
  return distinct;
}

void naive_boundary(const SkyPoint* points, std::size_t n, float window_deg, float* out) {
  for (std::size_t i = 0; i < kSkymaskBins; ++i) {
    const float az = static_cast<float>(i + 1);
    float hi_nlos = 0.0f, lo_los = 90.0f;
    for (std::size_t k = 0; k < n; ++k) {
      if (azimuth_distance_deg(points[k].azimuth_deg, az) > window_deg) continue;
      const float el = points[k].elevation_deg;
      if (points[k].los) {
        if (el < lo_los) lo_los = el;
      } else if (el > hi_nlos) {
        hi_nlos = el;
      }
    }
    out[i] = 0.5f * (hi_nlos + lo_los);
  }
}

std::size_t inconsistent_points(const SkyPoint* points, std::size_t n, const float* mask) {
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i) wrong += on_wrong_side(points[i], mask_at(mask, points[i].azimuth_deg));
  return wrong;
}

}  // namespace skyvis::skymask
