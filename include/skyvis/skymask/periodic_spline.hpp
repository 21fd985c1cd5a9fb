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
/// positive definite) and the three wrap-around couplings among the corner nodes 0, 1, 358, 359
/// (0–359, 0–358, 1–359) are added back by the Woodbury identity
/// (three triangular passes, O(360)). Double precision: with p ~ 1e-6 the system spans ~10 decades.
#pragma once

#include <cstddef>

#include "skyvis/config.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

/// Scratch of one fit (~11 KB); construct once, reuse every epoch. Points go straight into the
/// normal equations (reset, add…, solve), so callers keep no point lists.
class PeriodicSpline {
 public:
  /// Clears the data terms for a new fit.
  void reset();
  /// Adds one point (azimuth [deg, any value: wrapped], value, weight ≥ 0); false (and nothing
  /// added) when a value is not finite or the weight negative.
  bool add(float az_deg, float value, float weight);
  /// Adds a point exactly at node j (azimuth j+1°); ignored unless finite with weight > 0.
  void add_node(std::size_t j, float value, float weight);
  /// Solves for the points added since reset() and writes the 360 node values to `out`.
  /// InvalidArgument when p is not in (0, 1] or no weight is positive.
  [[nodiscard]] Status solve(double p, float* out);
  /// The same, keeping the solution inside (value()) for a caller without a buffer of its own.
  [[nodiscard]] Status solve(double p);
  /// Node j of the last solution.
  float value(std::size_t j) const { return static_cast<float>(x_[j]); }

  /// reset, add every point, solve. InvalidArgument also for a non-finite or negative input.
  [[nodiscard]] Status fit(const float* az_deg, const float* value, const float* weight, std::size_t n, double p,
                           float* out);

 private:
  void add_coupling(std::size_t a, std::size_t b, double v);
  bool factorise();
  double forward_step(std::size_t j, double r, double x1, double x2) const;  ///< row j of L x = r
  void backward_solve(double* x) const;  ///< x ← L⁻ᵀ x

  static constexpr std::size_t kN = kSkymaskBins;
  /// B: [j][0] = (j, j), [j][1] = (j, j−1), [j][2] = (j, j−2); after factorise() the Cholesky
  /// factor with [j][0] holding 1 / its diagonal (the solves multiply: a division is ~20 cycles).
  double band_[kN][3] = {};
  double corner_[4][4] = {};  ///< couplings among nodes 0, 1, 358, 359 outside the band
  double x_[kN] = {};         ///< right-hand side p W e, then the solution
  bool any_weight_ = false;
};

}  // namespace skyvis::skymask
