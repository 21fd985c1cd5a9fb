// SPDX-License-Identifier: BSD-3-Clause
/// @brief The mean of the spline's and the SVM's skymasks; see skymask/combined_estimator.hpp.
#include "skyvis/skymask/combined_estimator.hpp"

#include <algorithm>

namespace skyvis::skymask {

Status estimate_combined(SplineEstimator& spline, SvmEstimator& svm, const SkyPoint* points, std::size_t n,
                         const SplineParams& spline_params, const SvmSkymaskParams& svm_params, float* out,
                         CombinedInfo* info) {
  CombinedInfo local;
  CombinedInfo& in = info != nullptr ? *info : local;
  in = CombinedInfo{};
  Status st = spline.estimate(points, n, spline_params, out, &in.spline);
  if (st != Status::Ok) return st;
  float svm_mask[kSkymaskBins];
  st = svm.estimate(points, n, svm_params, svm_mask, &in.svm);
  if (st != Status::Ok) return st;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = 0.5f * (out[i] + svm_mask[i]);
  in.inconsistent_points = static_cast<std::uint16_t>(std::min<std::size_t>(inconsistent_points(points, n, out), 65535));
  return Status::Ok;
}

}  // namespace skyvis::skymask
