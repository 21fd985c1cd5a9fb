// SPDX-License-Identifier: BSD-3-Clause
/// @brief The skymask stage's per-epoch result (EpochResult::skymask) and its method names.
#pragma once

#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

/// Combined: the mean of the Spline's and the Svm's boundaries (combined_estimator.hpp).
enum class Method : std::uint8_t { Off = 0, Spline = 1, Svm = 2, Combined = 3 };
const char* method_name(Method m);

/// The stage's result in the epoch (EpochResult::skymask).
struct SkymaskOutput {
  bool valid = false;            ///< estimated this epoch
  Method method = Method::Off;
  Status status = Status::Ok;    ///< why not valid (Ok when off or without a labelled satellite with an az/el)
  /// Boundary elevation, element i at azimuth i+1° [deg]; NaN when not valid.
  float mask_deg[kSkymaskBins] = {};
  /// Σ (90° − b) / (90°·360°) in [0, 1] (DESIGN.md: paper 000 eq. 8 corrected): the mean share
  /// of each azimuth's elevation range above the boundary, not a solid angle; NaN when not valid.
  float sky_visibility = 0.0f;
  std::uint16_t points = 0;      ///< points the estimate used (accumulated window incl. side input)
  std::uint16_t los_points = 0;  ///< … of them LOS (0: no evidence of sky at all)
  /// This epoch's satellites newly stored. In a window a satellite that stays put only refreshes
  /// its stored point and is not counted here; SatelliteRow::in_skymask marks every one taken.
  std::uint16_t epoch_points = 0;
  std::uint16_t side_points = 0;   ///< … and this epoch's side-input points newly stored
  /// Spline and Combined: fewer than min_selected LOS satellites were selected, so the spline's
  /// sky outline is its no-information default (paper 000: the skyline cannot be estimated, 90°)
  /// and its boundary rests on the building outline and that default alone (Combined: half of
  /// the boundary, the SVM's the other half).
  bool sky_default = false;
  /// The accumulation window started anew this epoch (the receiver moved, the receiver clock
  /// was reset, or time went back); never set without a window.
  bool window_reset = false;
  /// This epoch's tracked satellites left out because their label lies within the label margin
  /// (SkymaskConfig::label_margin).
  std::uint16_t uncertain_labels = 0;
  /// Stored points this epoch pushed out of the full store (kMaxSkymaskPoints; the oldest go
  /// once every stored point is a bound): the estimate lacks them. Summed in
  /// EngineStats::dropped_skymask_points.
  std::uint16_t dropped_points = 0;
  /// Of the points, those on the wrong side of the estimated boundary (the function
  /// inconsistent_points: LOS below it, NLOS above; on it is either side): what the estimate
  /// contradicts of its own evidence. 0 without an estimate.
  std::uint16_t inconsistent_points = 0;
};

}  // namespace skyvis::skymask
