// SPDX-License-Identifier: BSD-3-Clause
/// @brief LS / WLS position solver with RAIM; see wls.hpp.
#include "skyvis/solve/wls.hpp"

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "skyvis/geodesy.hpp"
#include "skyvis/nav/geometry.hpp"
#include "skyvis/solve/small_cholesky.hpp"

namespace skyvis::solve {
namespace {


constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Below this |rx| [m] "up" is meaningless (geometry.hpp): no elevation, no mask.
constexpr double kMinRadiusForElevation_m = 1.0e6;
/// Reciprocal condition number under which the normal matrix counts as singular. A sound
/// constellation has rcond ~1e-3..1e-1 (unit-vector and clock columns are of equal scale); an
/// exactly degenerate one ~1e-16.
constexpr double kMinRcond = 1e-12;
/// Elevations are clamped to this in the weight models so 1/sin² el stays finite [deg].
constexpr double kMinWeightElevation_deg = 1.0;

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/// One linearisation of the observation equations at (x, clocks).
struct Linearization {
  double normal[kMaxUnknowns][kMaxUnknowns] = {};  ///< HᵀWH (leading nx×nx block)
  double rhs[kMaxUnknowns] = {};                    ///< HᵀW(y − f(x))
  int nx = 0;         ///< unknowns
  int nused = 0;
  int col_of_sys[kMaxClockSystems] = {};  ///< column of each system's clock, −1 when absent
  std::uint8_t sys_mask = 0;
  double los[kMaxSolveSatellites][3] = {};   ///< unit vector rx → satellite (ECEF)
  double omc_m[kMaxSolveSatellites] = {};    ///< y − |sat − rx| (clock not removed) [m]
  double el_deg[kMaxSolveSatellites] = {};
  double w[kMaxSolveSatellites] = {};
  bool used[kMaxSolveSatellites] = {};
  bool below_mask[kMaxSolveSatellites] = {};
  bool geometry_ok[kMaxSolveSatellites] = {};
};

double measurement_weight(const SolverConfig& cfg, const SolverMeasurement& m, double el_deg) {
  if (cfg.mode == Mode::Ls) return 1.0 / (cfg.ls_sigma_m * cfg.ls_sigma_m);
  const double noise = cfg.weighting == Weighting::Elevation
                           ? variance_elevation(el_deg, cfg.elev_a_m, cfg.elev_b_m)
                           : variance_cn0_elevation(el_deg, m.cn0_dbhz, cfg);
  return 1.0 / (m.noise_factor * noise + m.model_variance_m2);
}

/// candidate[i]: valid, included and not RAIM-excluded. apply_mask: use the elevation mask when
/// an elevation can be computed (|rx| ≥ kMinRadiusForElevation_m).
void linearize(Span<const SolverMeasurement> meas, const SolverConfig& cfg,
               const bool* candidate, bool apply_mask, const double x[3],
               const double clk[kMaxClockSystems], Linearization& lin) {
  nav::LocalFrame frame;
  const bool have_up = norm3(x) >= kMinRadiusForElevation_m && nav::make_local_frame(x, frame) == Status::Ok;
  lin.sys_mask = 0;
  lin.nused = 0;
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const SolverMeasurement& m = meas[i];
    lin.used[i] = false;
    lin.below_mask[i] = false;
    lin.geometry_ok[i] = false;
    lin.el_deg[i] = kNaN;
    const double d[3] = {m.sat_pos_m[0] - x[0], m.sat_pos_m[1] - x[1], m.sat_pos_m[2] - x[2]};
    const double r = norm3(d);
    if (!(r > 1.0)) continue;  // satellite at the receiver: no line of sight direction
    lin.geometry_ok[i] = true;
    for (int k = 0; k < 3; ++k) lin.los[i][k] = d[k] / r;
    lin.omc_m[i] = m.pseudorange_corrected_m - m.correction_m - r;
    double el_for_weight = 90.0;  // unknown elevation (near the Earth centre): zenith weight
    if (have_up) {
      // Elevation only (no azimuth needed here): asin of the line of sight's "up" component,
      // the same angle azimuth_elevation() returns, at a fraction of its cost.
      const double up = frame.enu_R_ecef(2, 0) * lin.los[i][0] + frame.enu_R_ecef(2, 1) * lin.los[i][1] +
                        frame.enu_R_ecef(2, 2) * lin.los[i][2];
      const double el = std::asin(up < -1.0 ? -1.0 : (up > 1.0 ? 1.0 : up)) * kRadToDeg;
      lin.el_deg[i] = el;
      el_for_weight = el;
      if (apply_mask && el < cfg.elevation_mask_deg) lin.below_mask[i] = true;
    }
    lin.w[i] = measurement_weight(cfg, m, el_for_weight);
    if (!candidate[i] || lin.below_mask[i]) continue;
    lin.used[i] = true;
    ++lin.nused;
    lin.sys_mask = static_cast<std::uint8_t>(lin.sys_mask | (1u << m.system_index));
  }
  int col = 3;
  for (std::size_t s = 0; s < kMaxClockSystems; ++s) {
    lin.col_of_sys[s] = (lin.sys_mask & (1u << s)) ? col++ : -1;
  }
  lin.nx = col;
  for (int a = 0; a < col; ++a) {
    lin.rhs[a] = 0;
    for (int b = 0; b < col; ++b) lin.normal[a][b] = 0;
  }
  for (std::size_t i = 0; i < meas.size(); ++i) {
    if (!lin.used[i]) continue;
    const int c = lin.col_of_sys[meas[i].system_index];
    // Row h = [−los, 1 in the clock column]; accumulate w h hᵀ without forming H.
    const double h[4] = {-lin.los[i][0], -lin.los[i][1], -lin.los[i][2], 1.0};
    const int idx[4] = {0, 1, 2, c};
    const double v = lin.omc_m[i] - clk[meas[i].system_index];
    for (int a = 0; a < 4; ++a) {
      lin.rhs[idx[a]] += lin.w[i] * h[a] * v;
      for (int b = 0; b < 4; ++b) lin.normal[idx[a]][idx[b]] += lin.w[i] * h[a] * h[b];
    }
  }
}

/// Factorises the normal matrix; false when it is not safely invertible (the pivot ratio of
/// the Cholesky factor stands in for the reciprocal condition number).
bool factorize(const double normal[kMaxUnknowns][kMaxUnknowns], int n, SmallCholesky& chol) {
  return chol.factorize(normal, n, kMinRcond);
}

/// Gauss–Newton until |dx| < convergence_m; x and clk are updated in place.
Status gauss_newton(Span<const SolverMeasurement> meas, const SolverConfig& cfg,
                    const bool* candidate, bool apply_mask, double x[3],
                    double clk[kMaxClockSystems], Linearization& lin, int& iterations) {
  SmallCholesky chol;
  for (int it = 0; it < cfg.max_iterations; ++it) {
    linearize(meas, cfg, candidate, apply_mask, x, clk, lin);
    if (lin.nused < lin.nx) return Status::NotEnoughSatellites;
    if (!factorize(lin.normal, lin.nx, chol)) return Status::SingularGeometry;
    double dx[kMaxUnknowns];
    chol.solve(lin.rhs, dx);
    double norm2 = 0;
    for (int k = 0; k < lin.nx; ++k) norm2 += dx[k] * dx[k];
    if (!std::isfinite(norm2)) return Status::SingularGeometry;
    ++iterations;
    for (int k = 0; k < 3; ++k) x[k] += dx[k];
    for (std::size_t s = 0; s < kMaxClockSystems; ++s) {
      if (lin.col_of_sys[s] >= 0) clk[s] += dx[lin.col_of_sys[s]];
    }
    if (std::sqrt(norm2) < cfg.convergence_m) return Status::Ok;
  }
  return Status::SingularGeometry;  // not converged: an ill-conditioned problem
}

bool measurement_valid(const SolverMeasurement& m) {
  return std::isfinite(m.sat_pos_m[0]) && std::isfinite(m.sat_pos_m[1]) &&
         std::isfinite(m.sat_pos_m[2]) && std::isfinite(m.pseudorange_corrected_m) &&
         std::isfinite(m.correction_m) && std::isfinite(m.cn0_dbhz) &&
         std::isfinite(m.model_variance_m2) && m.model_variance_m2 >= 0.0 &&
         std::isfinite(m.noise_factor) && m.noise_factor > 0.0 &&
         m.system_index < kMaxClockSystems;
}

/// DOPs from the unweighted (HᵀH)⁻¹ of the used measurements, position block rotated to ENU.
bool compute_dops(Span<const SolverMeasurement> meas, const Linearization& lin,
                  const double x[3], SolverResult& out) {
  double g[kMaxUnknowns][kMaxUnknowns] = {};
  for (std::size_t i = 0; i < meas.size(); ++i) {
    if (!lin.used[i]) continue;
    const double h[4] = {-lin.los[i][0], -lin.los[i][1], -lin.los[i][2], 1.0};
    const int idx[4] = {0, 1, 2, lin.col_of_sys[meas[i].system_index]};
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) g[idx[a]][idx[b]] += h[a] * h[b];
  }
  SmallCholesky chol;
  if (!factorize(g, lin.nx, chol)) return false;
  // Columns of Q = (HᵀH)⁻¹: the position block and the diagonal are all the DOPs need.
  double q[kMaxUnknowns][kMaxUnknowns];
  for (int j = 0; j < lin.nx; ++j) {
    double e[kMaxUnknowns] = {};
    e[j] = 1.0;
    double col[kMaxUnknowns];
    chol.solve(e, col);
    for (int i = 0; i < lin.nx; ++i) q[i][j] = col[i];
  }
  const Geodetic geo = ecef_to_geodetic(x);
  Eigen::Matrix3d enu_R_ecef;
  nav::enu_rotation(geo.lat_rad, geo.lon_rad, enu_R_ecef);
  Eigen::Matrix3d q_pos;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q_pos(i, j) = q[i][j];
  const Eigen::Matrix3d q_enu = enu_R_ecef * q_pos * enu_R_ecef.transpose();
  double trace = 0;
  for (int i = 0; i < lin.nx; ++i) trace += q[i][i];
  out.hdop = std::sqrt(q_enu(0, 0) + q_enu(1, 1));
  out.vdop = std::sqrt(q_enu(2, 2));
  out.pdop = std::sqrt(q_enu.trace());
  out.gdop = std::sqrt(trace);
  return true;
}

}  // namespace

bool config_valid(const SolverConfig& cfg) {
  const bool mode_ok = cfg.mode == Mode::Ls || cfg.mode == Mode::Wls;
  const bool weighting_ok =
      cfg.weighting == Weighting::Elevation || cfg.weighting == Weighting::Cn0Elevation;
  double thr = 0;
  const bool alpha_ok = !cfg.raim || chi2_threshold(cfg.raim_alpha, 1, thr) == Status::Ok;
  return mode_ok && weighting_ok && alpha_ok && std::isfinite(cfg.elevation_mask_deg) &&
         cfg.max_exclusions >= 0 && cfg.max_iterations >= 1 && cfg.convergence_m > 0.0 &&
         cfg.elev_a_m >= 0.0 && cfg.elev_b_m >= 0.0 && cfg.elev_a_m + cfg.elev_b_m > 0.0 &&
         cfg.cn0_sigma0_m > 0.0 && cfg.cn0_a > 0.0 && cfg.cn0_A > 0.0 &&
         cfg.cn0_F_dbhz < cfg.cn0_T_dbhz && cfg.ls_sigma_m > 0.0;
}

// RTKLIB rtkpos.c varerr (code term): σ² = a² + (b / sin el)².
double variance_elevation(double elevation_deg, double a_m, double b_m) {
  const double el = elevation_deg < kMinWeightElevation_deg ? kMinWeightElevation_deg
                                                             : elevation_deg;
  const double s = std::sin(el * kDegToRad);
  return a_m * a_m + b_m * b_m / (s * s);
}

// Realini & Reguzzoni (2013), goGPS cofactor_matrix_SA.m weights == 3; see wls.hpp.
double variance_cn0_elevation(double elevation_deg, double cn0_dbhz, const SolverConfig& cfg) {
  const double sigma0_sq = cfg.cn0_sigma0_m * cfg.cn0_sigma0_m;
  const double t = cfg.cn0_T_dbhz;
  if (cn0_dbhz >= t) return sigma0_sq;
  const double el = elevation_deg < kMinWeightElevation_deg ? kMinWeightElevation_deg
                                                             : elevation_deg;
  const double s = std::sin(el * kDegToRad);
  const double f = cfg.cn0_F_dbhz;
  const double a = cfg.cn0_a;
  const double q = 1.0 / (s * s) *
                   (std::pow(10.0, -(cn0_dbhz - t) / a) *
                    ((cfg.cn0_A / std::pow(10.0, -(f - t) / a) - 1.0) * (cn0_dbhz - t) / (f - t) +
                     1.0));
  return sigma0_sq * q;
}

// Quantiles from scipy.stats.chi2.isf(alpha, dof); above dof 60 the Wilson & Hilferty (1931)
// cube-root normal approximation k·(1 − 2/(9k) + z·sqrt(2/(9k)))³, error < 0.3 % there.
Status chi2_threshold(double alpha, int dof, double& threshold) {
  static constexpr double kTable[3][60] = {
      // alpha = 1e-2
      {6.6349,  9.2103,  11.3449, 13.2767, 15.0863, 16.8119, 18.4753, 20.0902, 21.6660, 23.2093,
       24.7250, 26.2170, 27.6882, 29.1412, 30.5779, 31.9999, 33.4087, 34.8053, 36.1909, 37.5662,
       38.9322, 40.2894, 41.6384, 42.9798, 44.3141, 45.6417, 46.9629, 48.2782, 49.5879, 50.8922,
       52.1914, 53.4858, 54.7755, 56.0609, 57.3421, 58.6192, 59.8925, 61.1621, 62.4281, 63.6907,
       64.9501, 66.2062, 67.4593, 68.7095, 69.9568, 71.2014, 72.4433, 73.6826, 74.9195, 76.1539,
       77.3860, 78.6158, 79.8433, 81.0688, 82.2921, 83.5134, 84.7328, 85.9502, 87.1657, 88.3794},
      // alpha = 1e-3 (RTKLIB pntpos chisqr[], there rounded to 0.1)
      {10.8276, 13.8155, 16.2662, 18.4668, 20.5150, 22.4577, 24.3219, 26.1245, 27.8772, 29.5883,
       31.2641, 32.9095, 34.5282, 36.1233, 37.6973, 39.2524, 40.7902, 42.3124, 43.8202, 45.3147,
       46.7970, 48.2679, 49.7282, 51.1786, 52.6197, 54.0520, 55.4760, 56.8923, 58.3012, 59.7031,
       61.0983, 62.4872, 63.8701, 65.2472, 66.6188, 67.9852, 69.3465, 70.7029, 72.0547, 73.4020,
       74.7449, 76.0838, 77.4186, 78.7495, 80.0767, 81.4003, 82.7204, 84.0371, 85.3506, 86.6608,
       87.9680, 89.2722, 90.5734, 91.8718, 93.1675, 94.4605, 95.7510, 97.0388, 98.3242, 99.6072},
      // alpha = 1e-4
      {15.1367, 18.4207, 21.1075, 23.5127, 25.7448, 27.8563, 29.8775, 31.8276, 33.7199, 35.5640,
       37.3670, 39.1344, 40.8707, 42.5793, 44.2632, 45.9249, 47.5664, 49.1894, 50.7955, 52.3860,
       53.9620, 55.5246, 57.0746, 58.6130, 60.1403, 61.6573, 63.1645, 64.6624, 66.1517, 67.6326,
       69.1057, 70.5712, 72.0296, 73.4812, 74.9262, 76.3650, 77.7977, 79.2247, 80.6462, 82.0623,
       83.4733, 84.8793, 86.2806, 87.6773, 89.0695, 90.4574, 91.8412, 93.2209, 94.5967, 95.9687,
       97.3371, 98.7019, 100.0632, 101.4211, 102.7758, 104.1273, 105.4756, 106.8210, 108.1634,
       109.5029}};
  // Standard-normal upper quantiles z(alpha) for the approximation above dof 60.
  static constexpr double kZ[3] = {2.3263478740, 3.0902323062, 3.7190164855};
  static constexpr double kAlpha[3] = {1e-2, 1e-3, 1e-4};
  if (dof < 1) return Status::InvalidArgument;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(alpha - kAlpha[a]) > 1e-6 * kAlpha[a]) continue;
    if (dof <= 60) {
      threshold = kTable[a][dof - 1];
    } else {
      const double k = dof;
      const double c = 2.0 / (9.0 * k);
      const double base = 1.0 - c + kZ[a] * std::sqrt(c);
      threshold = k * base * base * base;
    }
    return Status::Ok;
  }
  return Status::InvalidArgument;
}

Status solve_position(Span<const SolverMeasurement> meas, const SolverConfig& cfg,
                      const double initial_ecef_m[3], SolverResult& out) {
  out = SolverResult{};
  if (!config_valid(cfg) || !std::isfinite(initial_ecef_m[0]) ||
      !std::isfinite(initial_ecef_m[1]) || !std::isfinite(initial_ecef_m[2])) {
    return out.status = Status::InvalidArgument;
  }
  if (meas.size() > kMaxSolveSatellites) return out.status = Status::CapacityExceeded;

  bool candidate[kMaxSolveSatellites] = {};
  bool valid[kMaxSolveSatellites] = {};
  bool raim_excluded[kMaxSolveSatellites] = {};
  for (std::size_t i = 0; i < meas.size(); ++i) {
    valid[i] = measurement_valid(meas[i]);
    candidate[i] = valid[i] && meas[i].include;
  }

  double x[3] = {initial_ecef_m[0], initial_ecef_m[1], initial_ecef_m[2]};
  double clk[kMaxClockSystems] = {};
  Linearization lin;
  Status st = Status::Ok;
  // From the Earth centre neither elevations nor the mask mean anything: converge without them.
  if (norm3(x) < kMinRadiusForElevation_m) {
    st = gauss_newton(meas, cfg, candidate, false, x, clk, lin, out.iterations);
  }
  double chi2_limit = 0;
  while (st == Status::Ok) {
    st = gauss_newton(meas, cfg, candidate, true, x, clk, lin, out.iterations);
    if (st != Status::Ok) break;
    // Outputs at the converged point.
    linearize(meas, cfg, candidate, true, x, clk, lin);
    if (lin.nused < lin.nx) {
      st = Status::NotEnoughSatellites;
      break;
    }
    SmallCholesky chol;
    if (!factorize(lin.normal, lin.nx, chol)) {
      st = Status::SingularGeometry;
      break;
    }
    out.converged = true;
    out.dof = lin.nused - lin.nx;
    out.chi2 = 0;
    for (std::size_t i = 0; i < meas.size(); ++i) {
      if (!lin.used[i]) continue;
      const double v = lin.omc_m[i] - clk[meas[i].system_index];
      out.chi2 += lin.w[i] * v * v;
    }
    out.raim_tested = cfg.raim && out.dof >= 1;
    if (!out.raim_tested) break;
    if (chi2_threshold(cfg.raim_alpha, out.dof, chi2_limit) != Status::Ok) break;
    out.raim_passed = out.chi2 <= chi2_limit;
    if (out.raim_passed || out.excluded >= cfg.max_exclusions) break;

    // Largest normalised residual |v| / sqrt(q_vv), q_vv = 1/w − hᵀ(HᵀWH)⁻¹h (Baarda).
    int worst = -1;
    double worst_t = 0;
    for (std::size_t i = 0; i < meas.size(); ++i) {
      if (!lin.used[i]) continue;
      double h[kMaxUnknowns] = {};
      h[0] = -lin.los[i][0];
      h[1] = -lin.los[i][1];
      h[2] = -lin.los[i][2];
      h[lin.col_of_sys[meas[i].system_index]] = 1.0;
      double nh[kMaxUnknowns];
      chol.solve(h, nh);
      double hnh = 0;
      for (int k = 0; k < lin.nx; ++k) hnh += h[k] * nh[k];
      const double qvv = 1.0 / lin.w[i] - hnh;
      if (!(qvv > 1e-9 / lin.w[i])) continue;  // no redundancy: residual is always ~0
      const double t = std::fabs(lin.omc_m[i] - clk[meas[i].system_index]) / std::sqrt(qvv);
      if (t > worst_t) {
        worst_t = t;
        worst = static_cast<int>(i);
      }
    }
    if (worst < 0) break;
    // Keep at least one degree of freedom so the reduced set can itself be tested.
    const std::size_t ws = meas[static_cast<std::size_t>(worst)].system_index;
    int others_of_system = 0;
    for (std::size_t i = 0; i < meas.size(); ++i) {
      if (lin.used[i] && meas[i].system_index == ws && static_cast<int>(i) != worst) {
        ++others_of_system;
      }
    }
    const int nx_after = lin.nx - (others_of_system == 0 ? 1 : 0);
    if (lin.nused - 1 - nx_after < 1) break;
    candidate[worst] = false;
    raim_excluded[worst] = true;
    ++out.excluded;
  }
  out.status = st;

  out.ecef_m[0] = x[0];
  out.ecef_m[1] = x[1];
  out.ecef_m[2] = x[2];
  if (st != Status::Ok) out.converged = false;
  if (out.converged) {
    out.clock_systems_used = lin.sys_mask;
    for (std::size_t s = 0; s < kMaxClockSystems; ++s) {
      out.clock_bias_m[s] = lin.col_of_sys[s] >= 0 ? clk[s] : 0.0;
    }
    out.nsat_used = lin.nused;
    if (!compute_dops(meas, lin, x, out)) {
      out.converged = false;
      return out.status = Status::SingularGeometry;
    }
  }
  double sum_sq = 0;
  for (std::size_t i = 0; i < meas.size(); ++i) {
    const std::uint8_t sys = meas[i].system_index;
    const bool have_clock = out.converged && valid[i] && lin.geometry_ok[i] &&
                            lin.col_of_sys[sys] >= 0;
    const double v = have_clock ? lin.omc_m[i] - clk[sys] : kNaN;
    const bool used = out.converged && lin.used[i];
    if (used) sum_sq += v * v;
    MeasurementUse use = MeasurementUse::Used;
    if (!valid[i]) {
      use = MeasurementUse::Invalid;
    } else if (!meas[i].include) {
      use = MeasurementUse::NotIncluded;
    } else if (raim_excluded[i]) {
      use = MeasurementUse::RaimExcluded;
    } else if (lin.below_mask[i]) {
      use = MeasurementUse::BelowMask;
    } else if (!used) {
      use = MeasurementUse::Invalid;
    }
    // Capacity was checked above, so these cannot fail.
    (void)out.residual_m.push_back(static_cast<float>(v));
    (void)out.weight.push_back(static_cast<float>(valid[i] && lin.geometry_ok[i] ? lin.w[i] : 0.0));
    (void)out.elevation_deg.push_back(static_cast<float>(valid[i] ? lin.el_deg[i] : kNaN));
    (void)out.used.push_back(used);
    (void)out.use.push_back(use);
  }
  if (out.converged && out.nsat_used > 0) out.residual_rms_m = std::sqrt(sum_sq / out.nsat_used);
  return out.status;
}

}  // namespace skyvis::solve
