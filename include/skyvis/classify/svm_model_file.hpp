// SPDX-License-Identifier: BSD-3-Clause
/// @brief The SVM model file: a small line-oriented text format that the engine reads without a
///        heap (firmware can embed it as a string) and skyvis.svm.SVC writes and reads.
///
///   # comments and blank lines are ignored
///   skyvis-svm 1
///   features cn0_dbhz elevation_deg residual_norm pr_rate_consistency_m_s
///   classes LOS NLOS            decision > 0 means the second class
///   C 1                         training parameter, kept for the record
///   gamma 0.25                  RBF width on the standardised features
///   bias -0.41
///   scale_mean 40.1 35.2 1.3 0.2
///   scale_std 6.0 20.1 1.1 0.3
///   support_vectors 2           then one line per vector: dual_coef z_1 ... z_d
///   0.73 -0.1 0.5 0.2 0.0
///   -1 1.2 -0.3 0.0 0.1
///
/// Names are tokens without spaces (feature names up to kMaxSvmNameLength − 1 characters).
#pragma once

#include <cstddef>

#include "skyvis/classify/svm.hpp"
#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::classify {

constexpr std::size_t kMaxSvmNameLength = 32;

struct SvmModelFile {
  SvmModel model;
  char feature_names[kMaxSvmFeatures][kMaxSvmNameLength] = {};
  char class_names[2][kMaxSvmNameLength] = {};
  float C = 0.0f;
};

/// Where and why parsing failed (message is a constant string, never null after an error).
struct SvmParseError {
  int line = 0;
  const char* message = "";
};

/// Parses `n` bytes of model text into `out`. Ok, InvalidArgument (malformed: `error` says
/// where and why) or CapacityExceeded (more features or support vectors than config.hpp allows).
[[nodiscard]] Status parse_svm_model(const char* text, std::size_t n, SvmModelFile& out,
                                     SvmParseError& error);

}  // namespace skyvis::classify
