// SPDX-License-Identifier: BSD-3-Clause
/// @brief Stage 5 of the engine: the skymask and sky visibility of every epoch from the labelled
///        satellite table (LOS, NLOS, non-tracked = NLOS), optionally accumulated over a window
///        and joined by extra sky points of a side input (LEO satellites from TLEs, …).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/skymask/accumulator.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/skymask/skymask_output.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"
#include "skyvis/status.hpp"

namespace skyvis {
struct EpochResult;
}

namespace skyvis::skymask {

struct SkymaskConfig {
  Method method = Method::Spline;
  SplineParams spline;
  SvmSkymaskParams svm;
  /// window_s = 0: every epoch on its own points (the papers); > 0 accumulates.
  AccumulatorParams accumulate{0.0f, 1.0f, 30.0f, 3};
};

/// Extra sky points per epoch, pulled by the stage (a side input with its own clock: it is asked
/// for the epoch's time). rx_ecef_m is the engine's position this epoch (fix or approximate),
/// nullptr when there is none.
class SkyPointSource {
 public:
  virtual void add_points(std::uint16_t week, double tow_s, const double* rx_ecef_m, Accumulator& into) = 0;

 protected:
  ~SkyPointSource() = default;  // not deleted through this interface
};

class SkymaskStage {
 public:
  /// InvalidArgument for bad accumulator parameters (nothing changed).
  [[nodiscard]] Status configure(const SkymaskConfig& config);
  const SkymaskConfig& config() const { return config_; }
  /// Scratch of Method::Svm (~60 KB), owned by the caller so an image that estimates by spline
  /// does not carry it; without one the SVM method reports InvalidArgument per epoch.
  void set_svm_estimator(SvmEstimator* estimator) { svm_ = estimator; }
  void set_source(SkyPointSource* source) { source_ = source; }
  /// Forgets the accumulated window (clock reset, new recording).
  void reset() { acc_.clear(); }
  const Accumulator& accumulator() const { return acc_; }

  /// Runs after the satellite labels; writes epoch.skymask.
  void process(EpochResult& epoch);

 private:
  SkymaskConfig config_;
  Accumulator acc_;
  SplineEstimator spline_;
  SvmEstimator* svm_ = nullptr;
  SkyPointSource* source_ = nullptr;
};

}  // namespace skyvis::skymask
