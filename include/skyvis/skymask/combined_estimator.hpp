// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask as the mean of the spline's (paper 000) and the SVM's (paper 001) boundaries,
///        azimuth by azimuth: beyond both papers.
///
/// The two estimators err in different places: the spline's outlines follow their selected
/// satellites and fall back on Table 2's defaults in gaps, the SVM's decision spreads each label
/// over its kernel's σ. Sky visibility is linear in the mask, so the mean's signed visibility
/// error is the mean of theirs: never above the worse one's, and at most half of it where they
/// err in opposite directions. Its |Δel| is at most the mean of theirs at every azimuth, and at
/// most half the larger where they err on opposite sides of the truth; measured, it was the
/// lowest of the three or tied with the SVM's in every set it was tried on (DESIGN.md, Skymask).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/skymask/skymask.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

struct CombinedInfo {
  SplineInfo spline;
  SvmSkymaskInfo svm;
  /// Points on the wrong side of the mean boundary (inconsistent_points).
  std::uint16_t inconsistent_points = 0;
};

/// Estimates the skymask of n normalised points into out[kSkymaskBins] with both estimators
/// (their scratch is the caller's) and takes the mean of the two boundaries. The first status
/// that is not Ok (the spline's, then the SVM's) is returned, with out undefined. The SVM's
/// boundary passes through a kSkymaskBins-float array on the stack, in a frame apart from the
/// spline's (whose chain is the deepest).
[[nodiscard]] Status estimate_combined(SplineEstimator& spline, SvmEstimator& svm, const SkyPoint* points,
                                       std::size_t n, const SplineParams& spline_params,
                                       const SvmSkymaskParams& svm_params, float* out, CombinedInfo* info = nullptr);

}  // namespace skyvis::skymask
