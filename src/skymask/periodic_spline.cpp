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
    if (j >= 2) l2 = band_[j][2] * band_[j - 2][0];
    if (j >= 1) l1 = (band_[j][1] - (j >= 2 ? l2 * band_[j - 1][1] : 0.0)) * band_[j - 1][0];
    const double d = band_[j][0] - l2 * l2 - l1 * l1;
    if (!(d > 0.0)) return false;
    band_[j][2] = l2;
    band_[j][1] = l1;
    band_[j][0] = 1.0 / std::sqrt(d);
  }
  return true;
}

double PeriodicSpline::forward_step(std::size_t j, double r, double x1, double x2) const {
  // Row j of L x = r with x1 = x_{j−1}, x2 = x_{j−2} (zero before the first row).
  return (r - band_[j][1] * x1 - band_[j][2] * x2) * band_[j][0];
}

void PeriodicSpline::backward_solve(double* x) const {
  for (std::size_t j = kN; j-- > 0;) {
    double v = x[j];
    if (j + 1 < kN) v -= band_[j + 1][1] * x[j + 1];
    if (j + 2 < kN) v -= band_[j + 2][2] * x[j + 2];
    x[j] = v * band_[j][0];
  }
}

void PeriodicSpline::reset() {
  for (auto& row : band_)
    row[0] = row[1] = row[2] = 0.0;
  for (auto& row : corner_)
    for (double& v : row) v = 0.0;
  for (double& v : x_) v = 0.0;
  any_weight_ = false;
}

bool PeriodicSpline::add(float az_deg, float value, float weight) {
  if (!std::isfinite(az_deg) || !std::isfinite(value) || !std::isfinite(weight) || weight < 0.0f) return false;
  if (weight == 0.0f) return true;
  any_weight_ = true;
  // Node j holds azimuth j+1°: position u = az − 1 on the node circle; the point couples the
  // two nodes around it by linear interpolation. The data term is scaled by 1/p (see solve).
  double u = std::fmod(static_cast<double>(az_deg) - 1.0, 360.0);
  if (u < 0.0) u += 360.0;
  std::size_t j0 = static_cast<std::size_t>(u);
  if (j0 >= kN) j0 = kN - 1;
  const std::size_t j1 = (j0 + 1) % kN;
  const double t = u - static_cast<double>(j0), w = weight, e = value;
  band_[j0][0] += w * (1.0 - t) * (1.0 - t);
  band_[j1][0] += w * t * t;
  add_coupling(j0, j1, w * t * (1.0 - t));
  x_[j0] += w * (1.0 - t) * e;
  x_[j1] += w * t * e;
  return true;
}

void PeriodicSpline::add_node(std::size_t j, float value, float weight) {
  if (j >= kN || !(weight > 0.0f) || !std::isfinite(value) || !std::isfinite(weight)) return;
  any_weight_ = true;
  band_[j][0] += weight;
  x_[j] += static_cast<double>(weight) * value;
}

Status PeriodicSpline::solve(double p, float* out) {
  if (out == nullptr) return Status::InvalidArgument;
  const Status st = solve(p);
  if (st != Status::Ok) return st;
  for (std::size_t j = 0; j < kN; ++j) out[j] = static_cast<float>(x_[j]);
  return Status::Ok;
}

Status PeriodicSpline::solve(double p) {
  if (!(p > 0.0 && p <= 1.0) || !any_weight_) return Status::InvalidArgument;
  // Normal equations scaled by 1/p: (W + λ T) s = W e with λ = (1 − p) / p.
  // λ Σ_j (s_{j−1} − 2 s_j + s_{j+1})²: every node gets 6λ on the diagonal, −4λ to its
  // neighbours and λ to the second neighbours, cyclically (each pair once).
  const double lambda = (1.0 - p) / p;
  for (std::size_t j = 0; j < kN; ++j) {
    band_[j][0] += 6.0 * lambda;
    if (j >= 1) band_[j][1] += -4.0 * lambda;
    if (j >= 2) band_[j][2] += lambda;
  }
  add_coupling(0, kN - 1, -4.0 * lambda);  // the wrap-around pairs (359°–360°–1°–2°)
  add_coupling(0, kN - 2, lambda);
  add_coupling(1, kN - 1, lambda);
  any_weight_ = false;  // the band is consumed: the next fit starts with reset()
  if (!factorise()) return Status::SingularGeometry;
  // Woodbury with B = L Lᵀ: A = B + P Ê Pᵀ (P the unit columns of the corner nodes),
  //   F = L⁻¹ P,  z = L⁻¹ b,  G = Pᵀ B⁻¹ P = Fᵀ F,  t = (I + Ê G)⁻¹ Ê Fᵀ z,  s = L⁻ᵀ (z − F t).
  // F's four columns follow the band recurrence, so they are carried as rolling pairs and never
  // stored: one forward pass for z, G and Fᵀz, one to subtract F t, one backward pass.
  // Columns 0, 1 of F start at rows 0, 1; columns 2, 3 (nodes 358, 359) only at rows 358, 359.
  double G[4][4] = {}, Fz[4] = {};
  double f1[4] = {}, f2[4] = {};  // F rows j−1 and j−2
  double z1 = 0.0, z2 = 0.0;
  for (std::size_t j = 0; j < kN; ++j) {
    const int columns = j < kN - 2 ? 2 : 4;
    double f[4] = {0.0, 0.0, 0.0, 0.0};
    for (int k = 0; k < columns; ++k) {
      f[k] = forward_step(j, kCornerNodes[k] == j ? 1.0 : 0.0, f1[k], f2[k]);
      f2[k] = f1[k];
      f1[k] = f[k];
    }
    const double z = forward_step(j, x_[j], z1, z2);
    z2 = z1;
    z1 = x_[j] = z;
    for (int r = 0; r < columns; ++r) {
      Fz[r] += f[r] * z;
      for (int k = r; k < columns; ++k) G[r][k] += f[r] * f[k];
    }
  }
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < r; ++k) G[r][k] = G[k][r];
  double M[4][4], t[4];
  for (int a = 0; a < 4; ++a) {
    t[a] = 0.0;
    for (int b = 0; b < 4; ++b) {
      t[a] += corner_[a][b] * Fz[b];
      double eg = 0.0;
      for (int c = 0; c < 4; ++c) eg += corner_[a][c] * G[c][b];
      M[a][b] = (a == b ? 1.0 : 0.0) + eg;
    }
  }
  if (!solve4(M, t)) return Status::SingularGeometry;
  for (int k = 0; k < 4; ++k) f1[k] = f2[k] = 0.0;
  for (std::size_t j = 0; j < kN; ++j) {
    const int columns = j < kN - 2 ? 2 : 4;
    for (int k = 0; k < columns; ++k) {
      const double f = forward_step(j, kCornerNodes[k] == j ? 1.0 : 0.0, f1[k], f2[k]);
      f2[k] = f1[k];
      f1[k] = f;
      x_[j] -= f * t[k];
    }
  }
  backward_solve(x_);
  return Status::Ok;
}

Status PeriodicSpline::fit(const float* az_deg, const float* value, const float* weight, std::size_t n, double p,
                           float* out) {
  if (n > 0 && (az_deg == nullptr || value == nullptr || weight == nullptr)) return Status::InvalidArgument;
  reset();
  for (std::size_t i = 0; i < n; ++i)
    if (!add(az_deg[i], value[i], weight[i])) return Status::InvalidArgument;
  return solve(p, out);
}

}  // namespace skyvis::skymask
