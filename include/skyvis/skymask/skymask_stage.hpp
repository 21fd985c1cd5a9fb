// SPDX-License-Identifier: BSD-3-Clause
/// @brief Stage 5 of the engine: the skymask and sky visibility of every epoch from the labelled
///        satellite table (LOS, NLOS, non-tracked = NLOS), optionally accumulated over a window
///        and joined by extra sky points of a side input (LEO satellites from TLEs, …).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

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
  AccumulatorParams accumulate{0.0f, 1.0f, 30.0f, 3, 3.0f};
  /// A tracked satellite whose classifier score lies within this margin of the decision
  /// (|score| < margin) has a guessed label and is left out; satellites without a score (not
  /// tracked) always count. NaN here: none left out; the Engine replaces NaN by its
  /// classifier's margin (kCn0LabelMarginDb for the C/N0 rule, 0 for the SVM).
  float label_margin = std::numeric_limits<float>::quiet_NaN();
};

/// Label margin of the C/N0 rule [dB]: this project's choice, not the papers' (chosen on the
/// training sites): within 5 dB of the threshold the rule's labels are close to guesses, since
/// a strong reflection and a faded direct signal both land there. Leaving those satellites out
/// takes the C/N0-labelled skymask from 10.7 to 8.1 pp (spline) and 9.3 to 7.3 pp (SVM). The
/// SVM's labels are kept as they are (margin 0): at its margin of 1 the training-site errors
/// grow.
constexpr float kCn0LabelMarginDb = 5.0f;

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
  /// Scratch of Method::Svm and Method::Combined (~190 KiB, svm_estimator.hpp), owned by the caller so an
  /// image that estimates by spline does not carry it; without one those methods report InvalidArgument per
  /// epoch.
  void set_svm_estimator(SvmEstimator* estimator) { svm_ = estimator; }
  void set_source(SkyPointSource* source) { source_ = source; }
  /// Forgets the accumulated window (clock reset, new recording).
  void reset() { acc_.clear(); }
  const Accumulator& accumulator() const { return acc_; }
  /// Accumulation windows restarted (SkymaskOutput::window_reset), by cause: the receiver moved,
  /// its clock was reset (EpochResult::clock_reset), time went back. Never counted without a
  /// window.
  std::uint32_t motion_resets() const { return motion_resets_; }
  std::uint32_t clock_resets() const { return clock_resets_; }
  std::uint32_t time_resets() const { return time_resets_; }

  /// Runs after the satellite labels; writes epoch.skymask.
  void process(EpochResult& epoch);

 private:
  SkymaskConfig config_;
  Accumulator acc_;
  SplineEstimator spline_;
  SvmEstimator* svm_ = nullptr;
  SkyPointSource* source_ = nullptr;
  std::uint32_t motion_resets_ = 0, clock_resets_ = 0, time_resets_ = 0;
};

}  // namespace skyvis::skymask
