// SPDX-License-Identifier: BSD-3-Clause
/// @brief RBF-kernel support vector machine (two classes) for LOS/NLOS classification: a fixed-size
///        model, its decision function, and an SMO trainer with fixed, caller-owned scratch.
///
/// Model (C-SVC dual, Cortes & Vapnik 1995; sign convention of LIBSVM/scikit-learn):
///   decision(x) = sum_i coef_i K(s_i, z) + bias,  coef_i = alpha_i y_i,  K(a, b) = exp(-gamma |a-b|^2),
///   z = (x - scale_mean) / scale_std  (standardised features; mean 0, std 1 when not standardised).
/// predict(x) = +1 if decision(x) > 0 else -1.
///
/// Training: Platt's SMO (1998) with the maximal-violating-pair working set (Keerthi et al. 2001;
/// WSS1 of Fan, Chen & Lin 2005), the two-variable update and bias (rho) of LIBSVM's Solver,
/// stopping when m(alpha) - M(alpha) < tolerance (1e-3, LIBSVM/scikit-learn default). No shrinking
/// and no kernel cache: the two kernel rows each iteration needs are computed on the fly.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::classify {

/// A trained two-class RBF SVM with room for MaxSv support vectors. Plain data: fill it from a
/// file or a trainer.
template <std::size_t MaxSv>
struct BasicSvmModel {
  static constexpr std::size_t kCapacity = MaxSv;
  int n_features = 0;
  float scale_mean[kMaxSvmFeatures] = {};  ///< per-feature mean subtracted before the kernel
  float scale_std[kMaxSvmFeatures] = {};   ///< per-feature divisor (1 for constant features)
  float gamma = 0.0f;                       ///< RBF width [1 / standardised-feature^2]
  float bias = 0.0f;                        ///< b = -rho (scikit-learn intercept_)
  int n_sv = 0;
  float support_vectors[MaxSv][kMaxSvmFeatures] = {};  ///< standardised features
  float dual_coef[MaxSv] = {};                         ///< alpha_i y_i
};

/// The model the engine holds (sizeof 4.6 KiB at 128 support vectors x 8 features).
using SvmModel = BasicSvmModel<kMaxSupportVectors>;
/// What SmoTrainer can produce: every training point may become a support vector (Python and
/// tools train into this; the engine takes models of at most kMaxSupportVectors).
using SvmTrainedModel = BasicSvmModel<kMaxSvmPoints>;

/// Decision function on plain arrays; see decision().
float decision_of(int n_features, const float* scale_mean, const float* scale_std, float gamma, float bias,
                  int n_sv, const float (*support_vectors)[kMaxSvmFeatures], const float* dual_coef,
                  const float* x);

/// Decision value of `x` (n_features raw, unstandardised values). Positive means class +1.
template <std::size_t N>
float decision(const BasicSvmModel<N>& m, const float* x) {
  return decision_of(m.n_features, m.scale_mean, m.scale_std, m.gamma, m.bias, m.n_sv, m.support_vectors,
                     m.dual_coef, x);
}
/// +1 or -1.
template <std::size_t N>
int predict(const BasicSvmModel<N>& m, const float* x) {
  return decision(m, x) > 0.0f ? 1 : -1;
}

/// SMO solver. Holds all training scratch inline (sizeof 155 KiB at 512 points, 8 features, of
/// which 128 KiB are the kernel-row cache);
/// keep it as the caller's object (stack of a tool, static of a training task), not in the Engine.
class SmoTrainer {
 public:
  /// Trains on `n` rows of `d` features (X row-major n x d, y in {+1, -1}).
  /// Ok, or InvalidArgument (n < 2, d out of [1, kMaxSvmFeatures], C <= 0, gamma <= 0, a label
  /// not +-1, only one class, non-finite X), or CapacityExceeded (n > kMaxSvmPoints, or more
  /// support vectors than `out` holds: `out` then holds nothing usable).
  /// If the iteration limit is reached first the model is still written; see converged().
  template <std::size_t N>
  [[nodiscard]] Status train(const float* X, const std::int8_t* y, int n, int d, float C, float gamma,
                             BasicSvmModel<N>& out, bool standardize = true) {
    ModelRef ref{&out.n_features, out.scale_mean, out.scale_std, &out.gamma, &out.bias, &out.n_sv,
                 out.support_vectors, out.dual_coef, static_cast<int>(N)};
    return train_into(X, y, n, d, C, gamma, ref, standardize);
  }

  int iterations() const { return iterations_; }
  bool converged() const { return converged_; }
  /// m(alpha) - M(alpha) at exit (< tolerance when converged).
  double final_gap() const { return gap_; }
  /// Dual variable of training row i after train() (0 <= alpha <= C).
  double alpha(int i) const { return alpha_[i]; }
  /// Training row of support vector s of the last model (0 <= s < model.n_sv).
  int support_index(int s) const { return support_index_[s]; }

  double tolerance = 1e-3;       ///< stopping gap, as LIBSVM/scikit-learn `tol`
  int max_iterations = 1000000;  ///< safety stop (LIBSVM uses max(1e7, 100 n))

 private:
  /// The fields of a BasicSvmModel of any capacity.
  struct ModelRef {
    int* n_features;
    float* scale_mean;
    float* scale_std;
    float* gamma;
    float* bias;
    int* n_sv;
    float (*support_vectors)[kMaxSvmFeatures];
    float* dual_coef;
    int capacity;
  };
  [[nodiscard]] Status train_into(const float* X, const std::int8_t* y, int n, int d, float C, float gamma,
                                  ModelRef& out, bool standardize);
  /// Row i of the kernel matrix (float, computed once and kept in the row cache; the row stays
  /// valid until two more rows are requested).
  const float* kernel_row(int i);

  /// Rows kept: SMO revisits the same few violators (LIBSVM caches rows for the same reason).
  static constexpr int kCacheRows = 64;

  int n_ = 0;
  int d_ = 0;
  double gamma_ = 0.0;
  int iterations_ = 0;
  bool converged_ = false;
  double gap_ = 0.0;
  float x_[kMaxSvmPoints][kMaxSvmFeatures] = {};  ///< standardised training rows
  std::int8_t y_[kMaxSvmPoints] = {};
  double alpha_[kMaxSvmPoints] = {};
  double grad_[kMaxSvmPoints] = {};  ///< G = Q alpha - 1, Q_ij = y_i y_j K_ij
  float cache_[kCacheRows][kMaxSvmPoints] = {};  ///< kernel rows (least recently used goes first)
  int cache_row_[kCacheRows] = {};                ///< training row held by each slot (−1: empty)
  std::uint32_t cache_used_[kCacheRows] = {};     ///< last use (a counter)
  std::uint32_t cache_clock_ = 0;
  std::int32_t support_index_[kMaxSvmPoints] = {};  ///< training row of each support vector
};

}  // namespace skyvis::classify
