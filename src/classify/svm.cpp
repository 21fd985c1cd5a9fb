// SPDX-License-Identifier: BSD-3-Clause
#include "skyvis/classify/svm.hpp"

#include <cmath>
#include <limits>

namespace skyvis::classify {

float decision_of(int d, const float* scale_mean, const float* scale_std, float gamma, float bias, int n_sv,
                  const float (*support_vectors)[kMaxSvmFeatures], const float* dual_coef, const float* x) {
  // Single precision: the model is float and a receiver FPU is single precision.
  float z[kMaxSvmFeatures];
  for (int k = 0; k < d; ++k) z[k] = (x[k] - scale_mean[k]) / scale_std[k];
  float f = bias;
  for (int i = 0; i < n_sv; ++i) {
    const float* s = support_vectors[i];
    float d2 = 0.0f;
    for (int k = 0; k < d; ++k) {
      const float t = s[k] - z[k];
      d2 += t * t;
    }
    f += dual_coef[i] * std::exp(-gamma * d2);
  }
  return f;
}

const float* SmoTrainer::kernel_row(int i) {
  int slot = 0;
  for (int k = 0; k < kCacheRows; ++k) {
    if (cache_row_[k] == i) {
      cache_used_[k] = ++cache_clock_;
      return cache_[k];
    }
    if (cache_used_[k] < cache_used_[slot]) slot = k;
  }
  // Single precision with the float exponential: 2–3× faster than double, and the kernel's
  // relative error (~1e-7) is far below the solver's tolerance.
  float* row = cache_[slot];
  const float g = static_cast<float>(gamma_);
  const float* xi = x_[i];
  for (int t = 0; t < n_; ++t) {
    float s = 0.0f;
    for (int k = 0; k < d_; ++k) {
      const float v = xi[k] - x_[t][k];
      s += v * v;
    }
    row[t] = std::exp(-g * s);
  }
  cache_row_[slot] = i;
  cache_used_[slot] = ++cache_clock_;
  return row;
}

// Fan, Chen & Lin 2005 (JMLR 6) Sec. 2 / LIBSVM Solver::Solve with WSS1:
//   I_up  = {t | y_t = +1, a_t < C} u {t | y_t = -1, a_t > 0},  i = argmax_{I_up}  -y_t G_t
//   I_low = {t | y_t = +1, a_t > 0} u {t | y_t = -1, a_t < C},  j = argmin_{I_low} -y_t G_t
//   stop when (-y_i G_i) - (-y_j G_j) < tolerance.
Status SmoTrainer::train_into(const float* X, const std::int8_t* y, int n, int d, float C, float gamma,
                              ModelRef& out, bool standardize) {
  iterations_ = 0;
  converged_ = false;
  gap_ = 0.0;
  *out.n_sv = 0;
  if (X == nullptr || y == nullptr || n < 2 || d < 1 || d > static_cast<int>(kMaxSvmFeatures))
    return Status::InvalidArgument;
  if (!(C > 0.0f) || !(gamma > 0.0f) || !std::isfinite(C) || !std::isfinite(gamma))
    return Status::InvalidArgument;
  if (n > static_cast<int>(kMaxSvmPoints)) return Status::CapacityExceeded;
  int n_pos = 0;
  for (int t = 0; t < n; ++t) {
    if (y[t] != 1 && y[t] != -1) return Status::InvalidArgument;
    n_pos += y[t] == 1;
    for (int k = 0; k < d; ++k)
      if (!std::isfinite(X[t * d + k])) return Status::InvalidArgument;
  }
  if (n_pos == 0 || n_pos == n) return Status::InvalidArgument;

  n_ = n;
  d_ = d;
  gamma_ = gamma;
  *out.n_features = d;
  *out.gamma = gamma;
  // Standardisation: population mean and standard deviation (ddof = 0, as sklearn StandardScaler).
  for (int k = 0; k < d; ++k) {
    double mean = 0.0, var = 0.0;
    if (standardize) {
      for (int t = 0; t < n; ++t) mean += X[t * d + k];
      mean /= n;
      for (int t = 0; t < n; ++t) var += (X[t * d + k] - mean) * (X[t * d + k] - mean);
      var /= n;
    }
    const double sd = standardize && var > 0.0 ? std::sqrt(var) : 1.0;
    out.scale_mean[k] = static_cast<float>(mean);
    out.scale_std[k] = static_cast<float>(sd);
    for (int t = 0; t < n; ++t) x_[t][k] = (X[t * d + k] - out.scale_mean[k]) / out.scale_std[k];
  }
  for (int t = 0; t < n; ++t) {
    y_[t] = y[t];
    alpha_[t] = 0.0;
    grad_[t] = -1.0;
  }
  for (int k = 0; k < kCacheRows; ++k) {  // new training rows: forget the old kernel rows
    cache_row_[k] = -1;
    cache_used_[k] = 0;
  }
  cache_clock_ = 0;

  const double c = C;
  constexpr double kTau = 1e-12;  // LIBSVM TAU: floor of a non-positive curvature
  const auto in_up = [&](int t) { return y_[t] == 1 ? alpha_[t] < c : alpha_[t] > 0.0; };
  const auto in_low = [&](int t) { return y_[t] == 1 ? alpha_[t] > 0.0 : alpha_[t] < c; };

  while (true) {
    int i = -1, j = -1;
    double g_max = -std::numeric_limits<double>::infinity();
    double g_min = std::numeric_limits<double>::infinity();
    for (int t = 0; t < n; ++t) {
      const double v = -y_[t] * grad_[t];
      if (in_up(t) && v > g_max) { g_max = v; i = t; }
      if (in_low(t) && v < g_min) { g_min = v; j = t; }
    }
    gap_ = g_max - g_min;
    if (i < 0 || j < 0 || gap_ < tolerance) {
      converged_ = true;
      break;
    }
    if (iterations_ >= max_iterations) break;
    ++iterations_;

    const float* ki = kernel_row(i);
    const float* kj = kernel_row(j);  // the least recently used slot is never i's, just used
    const double old_ai = alpha_[i], old_aj = alpha_[j];
    // Two-variable subproblem, LIBSVM Solver::Solve (equal C for both classes).
    if (y_[i] != y_[j]) {
      double quad = ki[i] + kj[j] - 2.0 * ki[j];
      if (quad <= 0.0) quad = kTau;
      const double delta = (-grad_[i] - grad_[j]) / quad;
      const double diff = alpha_[i] - alpha_[j];
      alpha_[i] += delta;
      alpha_[j] += delta;
      if (diff > 0.0) {
        if (alpha_[j] < 0.0) { alpha_[j] = 0.0; alpha_[i] = diff; }
      } else if (alpha_[i] < 0.0) {
        alpha_[i] = 0.0; alpha_[j] = -diff;
      }
      if (diff > 0.0) {
        if (alpha_[i] > c) { alpha_[i] = c; alpha_[j] = c - diff; }
      } else if (alpha_[j] > c) {
        alpha_[j] = c; alpha_[i] = c + diff;
      }
    } else {
      double quad = ki[i] + kj[j] - 2.0 * ki[j];
      if (quad <= 0.0) quad = kTau;
      const double delta = (grad_[i] - grad_[j]) / quad;
      const double sum = alpha_[i] + alpha_[j];
      alpha_[i] -= delta;
      alpha_[j] += delta;
      if (sum > c) {
        if (alpha_[i] > c) { alpha_[i] = c; alpha_[j] = sum - c; }
      } else if (alpha_[j] < 0.0) {
        alpha_[j] = 0.0; alpha_[i] = sum;
      }
      if (sum > c) {
        if (alpha_[j] > c) { alpha_[j] = c; alpha_[i] = sum - c; }
      } else if (alpha_[i] < 0.0) {
        alpha_[i] = 0.0; alpha_[j] = sum;
      }
    }
    const double dai = alpha_[i] - old_ai, daj = alpha_[j] - old_aj;
    for (int t = 0; t < n; ++t)
      grad_[t] += y_[t] * (y_[i] * ki[t] * dai + y_[j] * kj[t] * daj);
  }

  // rho (LIBSVM Solver::calculate_rho): mean of y G over free alphas, else the bound midpoint.
  double ub = std::numeric_limits<double>::infinity(), lb = -ub, sum_free = 0.0;
  int n_free = 0;
  for (int t = 0; t < n; ++t) {
    const double yg = y_[t] * grad_[t];
    if (alpha_[t] >= c) {
      if (y_[t] == -1) ub = yg < ub ? yg : ub; else lb = yg > lb ? yg : lb;
    } else if (alpha_[t] <= 0.0) {
      if (y_[t] == 1) ub = yg < ub ? yg : ub; else lb = yg > lb ? yg : lb;
    } else {
      ++n_free;
      sum_free += yg;
    }
  }
  const double rho = n_free > 0 ? sum_free / n_free : 0.5 * (ub + lb);
  *out.bias = static_cast<float>(-rho);

  int n_sv = 0;
  for (int t = 0; t < n; ++t) {
    if (alpha_[t] <= 0.0) continue;
    if (n_sv == out.capacity) {
      *out.n_sv = 0;
      return Status::CapacityExceeded;
    }
    for (int k = 0; k < d; ++k) out.support_vectors[n_sv][k] = x_[t][k];
    out.dual_coef[n_sv] = static_cast<float>(alpha_[t] * y_[t]);
    support_index_[n_sv] = t;
    ++n_sv;
  }
  *out.n_sv = n_sv;
  return Status::Ok;
}

}  // namespace skyvis::classify
