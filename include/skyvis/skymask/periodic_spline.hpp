// SPDX-License-Identifier: BSD-3-Clause
/// @brief Weighted smoothing spline on the circle of azimuths (paper 000 eq. 2), on the 1° grid
///        of the skymask: element j is the value at azimuth j+1°.
///
///   minimise  p Σ_i w_i (e_i − s(az_i))²  +  (1 − p) Σ_j (s_{j+1} − 2 s_j + s_{j−1})²
///
/// The integral of s''² of eq. 2 becomes the sum of squared second differences over the 360
/// nodes (h = 1°), taken cyclically, so 360° and 1° are neighbours; s(az_i) interpolates linearly
/// between the two nodes around az_i. The normal equations (p W + (1 − p) T) s = p W e have a
/// cyclic pentadiagonal matrix: its band is factorised by Cholesky (the Toeplitz band of T is
/// positive definite) and the four corner couplings are added back by the Woodbury identity
/// (six banded solves, O(360)). Double precision: with p ~ 1e-6 the system spans ~10 decades.
#pragma once

#include <cstddef>

#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

/// Scratch of one fit (~20 KB); construct once, reuse every epoch.
class PeriodicSpline {
 public:
  /// Fits n points (azimuth [deg, any value: wrapped], value, weight ≥ 0) and writes the 360
  /// node values to `out`. InvalidArgument when p is not in (0, 1], a value or weight is not
  /// finite, or no weight is positive.
  [[nodiscard]] Status fit(const float* az_deg, const float* value, const float* weight, std::size_t n, double p,
                           float* out);

 private:
  void add_coupling(std::size_t a, std::size_t b, double v);
  bool factorise();
  void solve(double* x) const;  ///< x ← B⁻¹ x with the factorised band B

  static constexpr std::size_t kN = kSkymaskBins;
  double band_[kN][3] = {};  ///< B: [j][0] = (j, j), [j][1] = (j, j−1), [j][2] = (j, j−2); then its factor
  double corner_[4][4] = {};  ///< couplings among nodes 0, 1, 358, 359 outside the band
  double inv_diag_[kN] = {};  ///< 1 / the factor's diagonal
  double rhs_[kN] = {};
  double work_[kN] = {};
  double column_[kN] = {};    ///< B⁻¹ e_k of the Woodbury correction
};

}  // namespace skyvis::skymask
