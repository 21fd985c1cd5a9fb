// SPDX-License-Identifier: BSD-3-Clause
/// @brief Paper 001 SVM skymask estimator; see skymask/svm_estimator.hpp.
#include "skyvis/skymask/svm_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace skyvis::skymask {

namespace {

constexpr float kDegToRad = 0.017453292519943295f;
constexpr int kElevations = 91;  ///< candidates el = 0, 1, …, 90° (eq. 9)
/// Vectors whose azimuth factor is below e^-10 (5e-5 of their weight, < 5e-4 of the decision
/// with C = 10) are left out of a column: the read-out needs the decision's sign.
constexpr float kMaxExponent = 10.0f;
/// SMO stopping gap: the read-out needs the sign of the decision, not 1e-3 of it; 1e-2 halves
/// the iterations and moves the training-site errors by < 0.02 pp / 0.01° (DESIGN.md).
constexpr double kSmoTolerance = 1e-2;

void embed(float az_deg, float el_deg, float* x) {
  x[0] = std::cos(az_deg * kDegToRad);
  x[1] = std::sin(az_deg * kDegToRad);
  x[2] = el_deg * kDegToRad;
}

/// Eqs. 10–11. As printed, eq. 10 gives p = 0 at the smallest |r|; its intent (DESIGN.md) is
/// the opposite — candidates on the decision boundary weigh most: p = (max − |r|)/(max − min);
/// the boundary is the p-weighted mean elevation of the candidates with p ≥ p_min.
float p_band_boundary(const float* r, float p_min) {
  float lo = std::fabs(r[0]), hi = lo;
  for (int e = 1; e < kElevations; ++e) {
    const float a = std::fabs(r[e]);
    lo = a < lo ? a : lo;
    hi = a > hi ? a : hi;
  }
  float num = 0.0f, den = 0.0f;
  for (int e = 0; e < kElevations; ++e) {
    const float p = hi > lo ? (hi - std::fabs(r[e])) / (hi - lo) : 1.0f;
    if (p < p_min) continue;
    num += static_cast<float>(e) * p;
    den += p;
  }
  return den > 0.0f ? num / den : 0.0f;
}

/// The boundary where the decision changes sign (this project's read-out; eqs. 10–11 give the
/// paper's, p_band_boundary). With several sign changes, the
/// split k (NLOS below candidate k, LOS from k up) that disagrees least with the decision,
/// weighted by |r|: cost(k) = Σ_{e<k} |r_e|·[r_e > 0] + Σ_{e≥k} |r_e|·[r_e ≤ 0], first minimum,
/// then linear interpolation of the zero between candidates k−1 and k.
float crossing_boundary(const float* r) {
  float cost = 0.0f;
  for (int e = 0; e < kElevations; ++e) cost += r[e] <= 0.0f ? -r[e] : 0.0f;
  float best = cost;
  int k_best = 0;
  for (int k = 0; k < kElevations; ++k) {
    cost += r[k];  // k moves below the split: +|r| if scored LOS, −|r| if NLOS — both are r_k
    if (cost < best) {
      best = cost;
      k_best = k + 1;
    }
  }
  if (k_best == 0) return 0.0f;
  if (k_best == kElevations) return 90.0f;
  const float a = r[k_best - 1], b = r[k_best];
  if (!(a < b)) return static_cast<float>(k_best) - 0.5f;
  return static_cast<float>(k_best - 1) + a / (a - b);
}

}  // namespace

bool SvmEstimator::params_valid(const SvmSkymaskParams& params) {
  return (params.sigma_deg == 0.0f || params.sigma_deg >= kMinSvmSigmaDeg) && params.C > 0.0f && params.anchor_step_deg >= 0.0f &&
         !(params.anchor_step_deg > 0.0f && params.anchor_step_deg < 1.0f) && params.anchor_step_deg <= 360.0f &&
         params.p_min >= 0.0f && params.p_min <= 1.0f &&
         (params.readout == SvmReadout::Crossing || params.readout == SvmReadout::PBand);  // NaN fails each
}

Status SvmEstimator::estimate(const SkyPoint* points, std::size_t n, const SvmSkymaskParams& params, float* out,
                              SvmSkymaskInfo* info_out) {
  SvmSkymaskInfo info;
  if (out == nullptr || !params_valid(params)) return Status::InvalidArgument;
  if (!points_normalised(points, n)) return Status::InvalidArgument;
  // The point-count rules count distinct directions: tracks repeat theirs (skymask.hpp).
  const std::size_t directions = distinct_directions(points, n);
  info.directions = static_cast<std::uint16_t>(std::min<std::size_t>(directions, 65535));
  const float anchor_step =
      params.anchor_step_deg > 0.0f ? params.anchor_step_deg : (directions < 150 ? 15.0f : 30.0f);
  float sigma_deg = params.sigma_deg;
  if (!(sigma_deg > 0.0f)) {
    sigma_deg = 20.0f * std::cbrt(40.0f / static_cast<float>(directions > 0 ? directions : 1));
    sigma_deg = sigma_deg < 12.0f ? 12.0f : (sigma_deg > 20.0f ? 20.0f : sigma_deg);
  }
  const std::size_t anchors = static_cast<std::size_t>(std::ceil(360.0f / anchor_step));
  if (n + 2 * anchors > kMaxSvmPoints) return Status::CapacityExceeded;
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i, ++m) {
    embed(points[i].azimuth_deg, points[i].elevation_deg, &X_[m * kFeatures]);
    y_[m] = points[i].los ? 1 : -1;
    (points[i].los ? info.los : info.nlos)++;
  }
  for (std::size_t a = 0; a < anchors; ++a) {  // eq. 10's hypothesised satellites
    const float az = static_cast<float>(a) * anchor_step;
    embed(az, 90.0f, &X_[m * kFeatures]);
    y_[m++] = 1;
    embed(az, 0.0f, &X_[m * kFeatures]);
    y_[m++] = -1;
  }
  info.anchors = static_cast<std::uint16_t>(2 * anchors);
  info.sigma_deg = sigma_deg;
  const float sigma = sigma_deg * kDegToRad;
  const float gamma = 1.0f / (2.0f * sigma * sigma);
  trainer_.tolerance = kSmoTolerance;
  const Status st = trainer_.train(X_, y_, static_cast<int>(m), static_cast<int>(kFeatures), params.C, gamma, model_,
                      /*standardize=*/false);
  if (st != Status::Ok) return st;
  info.support_vectors = static_cast<std::uint16_t>(model_.n_sv);
  info.iterations = trainer_.iterations();
  info.converged = trainer_.converged();

  // r(az, el) = b + Σ_i c_i exp(−γ(2 − 2cos Δaz)) · exp(−γ (el − el_i)²): the azimuth factor
  // once per vector and column, the elevation factor by its recurrence over the 1° steps
  // (g(e+δ) = g(e)·q(e), q(e+δ) = q(e)·exp(−2γδ²)) from a start computed once per vector.
  const float delta = kDegToRad;
  const float q_step = std::exp(-2.0f * gamma * delta * delta);
  const int n_sv = model_.n_sv;
  for (int i = 0; i < n_sv; ++i) {  // the elevation factor's start does not depend on the column
    const float d0 = -model_.support_vectors[i][2];  // el = 0 minus the vector's elevation
    g0_[i] = std::exp(-gamma * d0 * d0);
    q0_[i] = std::exp(-gamma * (2.0f * d0 * delta + delta * delta));
  }
  for (std::size_t col = 0; col < kSkymaskBins; ++col) {
    const float az = static_cast<float>(col + 1) * kDegToRad;
    const float ca = std::cos(az), sa = std::sin(az);
    int m = 0;  // the vectors this column sees, compacted
    for (int i = 0; i < n_sv; ++i) {
      const float* s = model_.support_vectors[i];
      const float ea = gamma * (2.0f - 2.0f * (ca * s[0] + sa * s[1]));  // γ (2 − 2cos Δaz)
      if (ea > kMaxExponent) continue;
      c_[m] = model_.dual_coef[i] * std::exp(-ea);
      g_[m] = g0_[i];
      q_[m] = q0_[i];
      ++m;
    }
    for (int e = 0; e < kElevations; ++e) {
      // Eight partial sums (independent chains), then the recurrences, which vectorise.
      float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      int k = 0;
      for (; k + 8 <= m; k += 8)
        for (int l = 0; l < 8; ++l) acc[l] += c_[k + l] * g_[k + l];
      for (; k < m; ++k) acc[0] += c_[k] * g_[k];
      score_[e] = model_.bias + ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
      for (int j = 0; j < m; ++j) {
        g_[j] *= q_[j];
        q_[j] *= q_step;
      }
    }
    out[col] = params.readout == SvmReadout::PBand ? p_band_boundary(score_, params.p_min) : crossing_boundary(score_);
  }
  // n ≤ kMaxSvmPoints, which no static_assert keeps below 65536: clamped as the other counts.
  info.inconsistent_points = static_cast<std::uint16_t>(std::min<std::size_t>(inconsistent_points(points, n, out), 65535));
  if (info_out != nullptr) *info_out = info;
  return Status::Ok;
}

}  // namespace skyvis::skymask
