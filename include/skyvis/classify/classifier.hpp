// SPDX-License-Identifier: BSD-3-Clause
/// @brief Engine stage 3 (DESIGN.md "Shape"): LOS/NLOS label and score of every satellite, by
///        the C/N0 rule (paper 000 eq. 9) or an RBF SVM on the features of classify/features.hpp
///        (paper 000 §SVM, Table 6).
///
/// One signal per tracked satellite is classified — the primary signal the fix uses (the
/// satellite table's meas_index) — and its label and score go to every signal of that satellite:
/// all of them travel the same path. Scores are signed so that > 0 means NLOS: threshold − C/N0
/// [dB] for the rule, the SVM decision value for the SVM. Non-tracked satellites with a valid
/// ephemeris at or above kUntrackedNlosMinElevationDeg are NLOS (paper 000 Table 1), score NaN.
#pragma once

#include <cstdint>

#include "skyvis/classify/features.hpp"
#include "skyvis/classify/svm.hpp"
#include "skyvis/classify/svm_model_file.hpp"
#include "skyvis/config.hpp"
#include "skyvis/epoch_result.hpp"
#include "skyvis/status.hpp"

namespace skyvis::classify {

enum class Method : std::uint8_t {
  None = 0,  ///< labels stay Unknown
  Cn0 = 1,   ///< NLOS when C/N0 < threshold of the signal (paper 000 eq. 9)
  Svm = 2,   ///< NLOS when the SVM decision is > 0 (needs a model: ClassifyStage::set_svm_model)
};

/// C/N0 threshold of one signal (u-blox gnssId, sigId).
struct Cn0Threshold {
  std::uint8_t gnss_id = 0;
  std::uint8_t sig_id = 0;
  float threshold_dbhz = 35.0f;
};

/// A satellite with an ephemeris that is not tracked counts as NLOS (paper 000 Table 1: blocked)
/// only from this elevation up: lower, a receiver often leaves a clear satellite untracked for its
/// weak signal. Fixed, not the solver's elevation mask: the skymask must not change when the
/// user changes which satellites the position uses.
constexpr float kUntrackedNlosMinElevationDeg = 10.0f;

struct ClassifyConfig {
  Method method = Method::Cn0;
  /// Threshold of every signal without its own entry [dB-Hz]: 35, paper 000 eq. 9 for a u-blox
  /// F9T on L1 (the SmartLoc u-blox labels agree: 80.3 % at 35).
  float cn0_threshold_dbhz = 35.0f;
  Cn0Threshold per_signal[kMaxCn0Thresholds] = {};
  std::uint8_t per_signal_count = 0;

  float threshold_for(std::uint8_t gnss_id, std::uint8_t sig_id) const;
};

class ClassifyStage {
 public:
  /// InvalidArgument (nothing changed) for a method outside Method, or a threshold (the
  /// default or a per-signal one) that is not a C/N0 in [0, 100] dB-Hz, or more per-signal
  /// entries than kMaxCn0Thresholds: a NaN threshold left every label Unknown without a word.
  [[nodiscard]] Status configure(const ClassifyConfig& config);
  const ClassifyConfig& config() const { return config_; }

  /// Takes a parsed model: its features must all be known (features.hpp names) and its
  /// classes LOS and NLOS (either order). InvalidArgument otherwise, with `why` set.
  [[nodiscard]] Status set_svm_model(const SvmModelFile& file, SvmParseError& why);
  bool has_svm_model() const { return model_.n_sv > 0; }
  const SvmModel& svm_model() const { return model_; }

  /// Computes the features and writes label / nlos_score of every measurement (stage 3), after
  /// the epoch's fix; without a position, the features that need one (residual, elevation)
  /// take the model's training mean and the C/N0 rule labels by C/N0 alone.
  void classify(EpochResult& epoch);
  /// Copies the labels into the satellite table (after the final fix rebuilt it) and labels
  /// non-tracked satellites at or above kUntrackedNlosMinElevationDeg NLOS.
  void label_satellites(EpochResult& epoch) const;
  /// Forgets the previous epoch (rate-consistency feature).
  void reset() { features_.reset(); }

 private:
  /// Score of one measurement, > 0 for NLOS; NaN when it cannot be classified.
  float score(const Measurement& m) const;

  ClassifyConfig config_;
  FeatureStage features_;
  SvmModel model_;
  Feature order_[kMaxSvmFeatures] = {};
  float sign_ = 1.0f;  ///< −1 when the model's positive class is LOS
};

}  // namespace skyvis::classify
