// SPDX-License-Identifier: BSD-3-Clause
/// @brief Cyclic weighted smoothing spline; see skymask/periodic_spline.hpp.
#include "skyvis/skymask/periodic_spline.hpp"

#include <cmath>

namespace skyvis::skymask {

namespace {

constexpr std::size_t kCornerNodes[4] = {0, 1, kSkymaskBins - 2, kSkymaskBins - 1};

/// Index of node a in kCornerNodes, or -1.
int corner_index(std::size_t a) {
  for (int k = 0; k < 4; ++k)
    if (kCornerNodes[k] == a) return k;
  return -1;
}

/// Solves the 4×4 system M t = r in place (Gaussian elimination, partial pivoting).
bool solve4(double M[4][4], double r[4]) {
  for (int c = 0; c < 4; ++c) {
    int piv = c;
    for (int i = c + 1; i < 4; ++i)
      if (std::fabs(M[i][c]) > std::fabs(M[piv][c])) piv = i;
    if (!(std::fabs(M[piv][c]) > 0.0)) return false;
    if (piv != c) {
      for (int k = 0; k < 4; ++k) {
        const double t = M[c][k];
        M[c][k] = M[piv][k];
        M[piv][k] = t;
      }
      const double t = r[c];
      r[c] = r[piv];
      r[piv] = t;
    }
    for (int i = c + 1; i < 4; ++i) {
      const double f = M[i][c] / M[c][c];
      for (int k = c; k < 4; ++k) M[i][k] -= f * M[c][k];
      r[i] -= f * r[c];
    }
  }
  for (int c = 3; c >= 0; --c) {
    for (int k = c + 1; k < 4; ++k) r[c] -= M[c][k] * r[k];
    r[c] /= M[c][c];
  }
  return true;
}

}  // namespace

void PeriodicSpline::add_coupling(std::size_t a, std::size_t b, double v) {
  // Symmetric entry (a, b) += v, a ≠ b: in the band if |a − b| ≤ 2 without wrapping.
  const std::size_t hi = a > b ? a : b, lo = a > b ? b : a;
  if (hi - lo <= 2) {
    band_[hi][hi - lo] += v;
    return;
  }
  const int ca = corner_index(a), cb = corner_index(b);
  corner_[ca][cb] += v;
  corner_[cb][ca] += v;
}

bool PeriodicSpline::factorise() {
  for (std::size_t j = 0; j < kN; ++j) {
    double l2 = 0.0, l1 = 0.0;
    if (j >= 2) l2 = band_[j][2] / band_[j - 2][0];
    if (j >= 1) l1 = (band_[j][1] - (j >= 2 ? l2 * band_[j - 1][1] : 0.0)) / band_[j - 1][0];
    const double d = band_[j][0] - l2 * l2 - l1 * l1;
    if (!(d > 0.0)) return false;
    band_[j][2] = l2;
    band_[j][1] = l1;
    band_[j][0] = std::sqrt(d);
    inv_diag_[j] = 1.0 / band_[j][0];  // the solves multiply: a division costs ~20 cycles
  }
  return true;
}

void PeriodicSpline::solve(double* x) const {
  for (std::size_t j = 0; j < kN; ++j) {
    double v = x[j];
    if (j >= 1) v -= band_[j][1] * x[j - 1];
    if (j >= 2) v -= band_[j][2] * x[j - 2];
    x[j] = v * inv_diag_[j];
  }
  for (std::size_t j = kN; j-- > 0;) {
    double v = x[j];
    if (j + 1 < kN) v -= band_[j + 1][1] * x[j + 1];
    if (j + 2 < kN) v -= band_[j + 2][2] * x[j + 2];
    x[j] = v * inv_diag_[j];
  }
}

Status PeriodicSpline::fit(const float* az_deg, const float* value, const float* weight, std::size_t n, double p,
                           float* out) {
  if (!(p > 0.0 && p <= 1.0) || out == nullptr || (n > 0 && (az_deg == nullptr || value == nullptr || weight == nullptr)))
    return Status::InvalidArgument;
  for (auto& row : band_)
    row[0] = row[1] = row[2] = 0.0;
  for (auto& row : corner_)
    for (double& v : row) v = 0.0;
  for (double& v : rhs_) v = 0.0;
  // Scaled by 1/p: W + λ T with λ = (1 − p) / p.
  const double lambda = (1.0 - p) / p;
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(az_deg[i]) || !std::isfinite(value[i]) || !std::isfinite(weight[i]) || weight[i] < 0.0f)
      return Status::InvalidArgument;
    if (weight[i] == 0.0f) continue;
    any = true;
    // Node j holds azimuth j+1°: position u = az − 1 on the node circle.
    double u = std::fmod(static_cast<double>(az_deg[i]) - 1.0, 360.0);
    if (u < 0.0) u += 360.0;
    std::size_t j0 = static_cast<std::size_t>(u);
    if (j0 >= kN) j0 = kN - 1;
    const std::size_t j1 = (j0 + 1) % kN;
    const double t = u - static_cast<double>(j0), w = weight[i], e = value[i];
    band_[j0][0] += w * (1.0 - t) * (1.0 - t);
    band_[j1][0] += w * t * t;
    add_coupling(j0, j1, w * t * (1.0 - t));
    rhs_[j0] += w * (1.0 - t) * e;
    rhs_[j1] += w * t * e;
  }
  if (!any) return Status::InvalidArgument;
  // λ Σ_j (s_{j−1} − 2 s_j + s_{j+1})²: every node gets 6λ on the diagonal, −4λ to its
  // neighbours and λ to the second neighbours, cyclically (each pair once).
  for (std::size_t j = 0; j < kN; ++j) {
    band_[j][0] += 6.0 * lambda;
    add_coupling(j, (j + 1) % kN, -4.0 * lambda);
    add_coupling(j, (j + 2) % kN, lambda);
  }
  if (!factorise()) return Status::SingularGeometry;
  // Woodbury: A = B + P Ê Pᵀ (P the unit columns of the corner nodes).
  //   y = B⁻¹ b;  G = Pᵀ B⁻¹ P;  t = (I + Ê G)⁻¹ Ê Pᵀ y;  s = B⁻¹ (b − P t).
  for (std::size_t j = 0; j < kN; ++j) work_[j] = rhs_[j];
  solve(work_);
  double G[4][4];
  for (int k = 0; k < 4; ++k) {
    for (double& v : column_) v = 0.0;
    column_[kCornerNodes[k]] = 1.0;
    solve(column_);
    for (int r = 0; r < 4; ++r) G[r][k] = column_[kCornerNodes[r]];
  }
  double M[4][4], r[4];
  for (int a = 0; a < 4; ++a) {
    r[a] = 0.0;
    for (int b = 0; b < 4; ++b) {
      r[a] += corner_[a][b] * work_[kCornerNodes[b]];
      double eg = 0.0;
      for (int c = 0; c < 4; ++c) eg += corner_[a][c] * G[c][b];
      M[a][b] = (a == b ? 1.0 : 0.0) + eg;
    }
  }
  if (!solve4(M, r)) return Status::SingularGeometry;
  for (std::size_t j = 0; j < kN; ++j) work_[j] = rhs_[j];
  for (int k = 0; k < 4; ++k) work_[kCornerNodes[k]] -= r[k];
  solve(work_);
  for (std::size_t j = 0; j < kN; ++j) out[j] = static_cast<float>(work_[j]);
  return Status::Ok;
}

}  // namespace skyvis::skymask
