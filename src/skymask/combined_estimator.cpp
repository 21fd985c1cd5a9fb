// SPDX-License-Identifier: BSD-3-Clause
/// @brief The mean of the spline's and the SVM's skymasks; see skymask/combined_estimator.hpp.
#include "skyvis/skymask/combined_estimator.hpp"

#include <algorithm>

namespace skyvis::skymask {

namespace {

/// The SVM's boundary into a local mask, then its mean with out's. Not inlined: the local mask
/// (1.4 KiB) would otherwise sit in estimate_combined's frame beneath the spline's, the deepest
/// call chain of the firmware image (tools/footprint.py).
[[gnu::noinline]] Status average_svm_into(SvmEstimator& svm, const SkyPoint* points, std::size_t n,
                                          const SvmSkymaskParams& params, float* out, SvmSkymaskInfo* info) {
  float svm_mask[kSkymaskBins];
  const Status st = svm.estimate(points, n, params, svm_mask, info);
  if (st != Status::Ok) return st;
  for (std::size_t i = 0; i < kSkymaskBins; ++i) out[i] = 0.5f * (out[i] + svm_mask[i]);
  return Status::Ok;
}

}  // namespace

Status estimate_combined(SplineEstimator& spline, SvmEstimator& svm, const SkyPoint* points, std::size_t n,
                         const SplineParams& spline_params, const SvmSkymaskParams& svm_params, float* out,
                         CombinedInfo* info) {
  CombinedInfo local;
  CombinedInfo& in = info != nullptr ? *info : local;
  in = CombinedInfo{};
  Status st = spline.estimate(points, n, spline_params, out, &in.spline);
  if (st != Status::Ok) return st;
  st = average_svm_into(svm, points, n, svm_params, out, &in.svm);
  if (st != Status::Ok) return st;
  in.inconsistent_points = static_cast<std::uint16_t>(std::min<std::size_t>(inconsistent_points(points, n, out), 65535));
  return Status::Ok;
}

}  // namespace skyvis::skymask
