// SPDX-License-Identifier: BSD-3-Clause
/// @brief Single-epoch code position solver: iterative LS / WLS (Gauss–Newton) with one receiver
///        clock per constellation, elevation mask, RTKLIB / Realini–Reguzzoni weights, DOP and
///        chi-square RAIM with fault exclusion (RTKLIB pntpos estpos/valsol/raim_fde chain).
///
/// A pure stage: `const&` inputs, an output struct, a Status. No heap (Eigen max-size matrices
/// only). WLS-NE and WLS-NC are the same solver fed with `include = false` or a non-zero
/// `correction_m` on the measurements the NLOS classifier flagged.
#pragma once

#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/fixed_vector.hpp"
#include "skyvis/status.hpp"

namespace skyvis::solve {

/// Unknowns: x, y, z and at most kMaxClockSystems receiver clocks.
constexpr std::size_t kMaxUnknowns = 3 + kMaxClockSystems;

/// One pseudorange, already corrected by the caller.
struct SolverMeasurement {
  double sat_pos_m[3] = {0, 0, 0};     ///< satellite ECEF in the frame of the reception time [m]
                                       ///< (Sagnac already applied: the solver uses |sat - rx|)
  double pseudorange_corrected_m = 0;  ///< P + c·dt_sv − iono − tropo − c·group delay [m]
  // The inputs below are single precision (a few significant digits each): 56 bytes a row
  // instead of 88 keeps the positioning stage 2 KB smaller.
  float elevation_deg = 0;             ///< caller's elevation [deg]; informative only — the
                                       ///< solver recomputes it from its own position estimate
  float cn0_dbhz = 0;                  ///< carrier-to-noise density [dB-Hz] (Cn0Elevation weights)
  std::uint8_t system_index = 0;       ///< receiver-clock index 0..kMaxClockSystems-1
  bool include = true;                 ///< false: excluded by the caller (WLS-NE)
  float correction_m = 0;              ///< subtracted from the pseudorange (WLS-NC NLOS delay) [m]
  /// Variance of the errors the receiver-noise models do not cover — broadcast orbit/clock
  /// (URA/SISA), ionosphere and troposphere model residuals, code biases — added to the WLS
  /// variance [m²] (RTKLIB pntpos varerr + vare + vion + vtrp).
  float model_variance_m2 = 0;
  /// Factor on the receiver-noise variance of this system (RTKLIB EFACT: 1.5 for GLONASS,
  /// whose FDMA inter-channel biases u-blox does not calibrate) [-].
  float noise_factor = 1.0f;
};

enum class Mode : std::uint8_t {
  Ls,   ///< every measurement with the same σ = SolverConfig::ls_sigma_m
  Wls,  ///< σ from SolverConfig::weighting
};

enum class Weighting : std::uint8_t {
  Elevation,     ///< RTKLIB: σ² = a² + b² / sin² el
  Cn0Elevation,  ///< Realini & Reguzzoni (2013) / goGPS C/N0–elevation model
};

struct SolverConfig {
  Mode mode = Mode::Wls;
  /// C/N0–elevation by default: on both real datasets here (the open-sky F9P log and the Hong
  /// Kong canyon) it beats the elevation model; in cities C/N0 carries what elevation misses.
  Weighting weighting = Weighting::Cn0Elevation;
  double elevation_mask_deg = 10.0;  ///< measurements below are not used [deg]

  bool raim = true;           ///< chi-square test and fault exclusion after convergence
  double raim_alpha = 1e-3;   ///< false-alarm probability: 1e-2, 1e-3 (RTKLIB's) or 1e-4
  int max_exclusions = 2;     ///< measurements RAIM may exclude in one epoch

  /// Gauss–Newton steps per solve (RTKLIB MAXITR): the unmasked first convergence from the
  /// Earth centre, the masked solve and each re-solve after a RAIM exclusion each get this many.
  int max_iterations = 10;
  double convergence_m = 1e-4;  ///< stop when |dx| (position and clocks) is below [m]

  /// Elevation model a, b [m]: RTKLIB's defaults err = [100, 0.003, 0.003] (code/phase ratio
  /// times phase σ) give a = b = 100 · 0.003 = 0.3 m.
  double elev_a_m = 0.3;
  double elev_b_m = 0.3;

  /// C/N0 model parameters (Realini & Reguzzoni 2013, goGPS defaults) [dB-Hz, -, -, dB-Hz].
  double cn0_T_dbhz = 50.0;  ///< threshold above which the C/N0 no longer matters
  double cn0_A = 30.0;       ///< variance factor at C/N0 = F
  double cn0_a = 30.0;       ///< curvature
  double cn0_F_dbhz = 10.0;  ///< C/N0 where the factor equals A
  /// σ of the C/N0 model's unit variance factor [m]. The paper defines only the relative factor;
  /// 0.3 m matches the elevation model's a, so both models give a similar scale at zenith.
  double cn0_sigma0_m = 0.3;

  /// σ for Mode::Ls [m]: a typical single-frequency user range error (receiver noise plus
  /// broadcast orbit, clock and atmosphere model errors), so that RAIM's chi-square stays
  /// meaningful with equal weights.
  double ls_sigma_m = 3.0;
};

/// Why a measurement did or did not enter the final solution.
enum class MeasurementUse : std::uint8_t {
  Used,
  NotIncluded,   ///< include == false
  BelowMask,     ///< below elevation_mask_deg at the final position
  RaimExcluded,  ///< excluded by fault detection and exclusion
  Invalid,       ///< non-finite input or system_index out of range
};

struct SolverResult {
  Status status = Status::NotEnoughSatellites;
  double ecef_m[3] = {0, 0, 0};                      ///< receiver position, ECEF [m]
  double clock_bias_m[kMaxClockSystems] = {};        ///< c·dt_rx per system [m] (0 if unused)
  std::uint8_t clock_systems_used = 0;               ///< bit i set: system i has a clock column
  int nsat_used = 0;
  int iterations = 0;                                ///< Gauss–Newton steps of all solves
  bool converged = false;
  double pdop = 0, hdop = 0, vdop = 0;               ///< from (HᵀH)⁻¹ rotated to ENU [-]
  double gdop = 0;                                   ///< sqrt(trace (HᵀH)⁻¹), all clocks [-]
  double residual_rms_m = 0;                         ///< unweighted post-fit RMS, used only [m]
  double chi2 = 0;                                   ///< Σ w v² over used measurements [-]
  int dof = 0;                                       ///< nsat_used − unknowns
  bool raim_tested = false;                          ///< chi-square test was possible (dof ≥ 1)
  bool raim_passed = false;                          ///< final chi2 below the threshold
  int excluded = 0;                                  ///< measurements excluded by RAIM
  /// Per input measurement (same index). Residual = corrected pseudorange − correction −
  /// |sat − rx| − clock at the final solution, also for unused measurements (NaN when its
  /// system has no clock in the solution or the input is invalid) [m]; weight 1/σ² [1/m²].
  /// Single precision, as the epoch's measurement table stores them (the solve runs in double).
  FixedVector<float, kMaxSolveSatellites> residual_m;
  FixedVector<float, kMaxSolveSatellites> weight;
  FixedVector<float, kMaxSolveSatellites> elevation_deg;  ///< at the final position [deg]
  FixedVector<bool, kMaxSolveSatellites> used;
  FixedVector<MeasurementUse, kMaxSolveSatellites> use;
};

/// σ² [m²] of the RTKLIB elevation model: a² + b² / sin² el (RTKLIB rtkpos.c varerr; RTKLIB's
/// pntpos.c varerr divides b² by sin el, not sin² el — a known quirk not copied here).
/// el is clamped to ≥ 1° [deg].
double variance_elevation(double elevation_deg, double a_m, double b_m);

/// σ² [m²] of the C/N0–elevation model, Realini & Reguzzoni (2013), "goGPS: open source
/// software for enhancing the accuracy of low-cost receivers by single-frequency relative
/// kinematic positioning", Meas. Sci. Technol. 24 115010; as goGPS cofactor_matrix_SA.m
/// weights == 3 (snr_1 = T, snr_0 = F, snr_A = A, snr_a = a):
///   q = 1 / sin² el · ( 10^(−(S−T)/a) · ((A / 10^(−(F−T)/a) − 1) · (S−T)/(F−T) + 1) ),  S < T
///   q = 1,                                                                            S ≥ T
/// σ² = σ0² · q. el clamped to ≥ 1° [deg], S [dB-Hz].
double variance_cn0_elevation(double elevation_deg, double cn0_dbhz, const SolverConfig& cfg);

/// Chi-square quantile [-] exceeded with probability alpha (1e-2, 1e-3 or 1e-4) for dof ≥ 1:
/// table for dof 1..60 (scipy.stats.chi2.isf), Wilson–Hilferty (1931) above.
/// @return Ok; InvalidArgument for another alpha or dof < 1.
[[nodiscard]] Status chi2_threshold(double alpha, int dof, double& threshold);

/// Whether solve_position() accepts the config: a known mode and weighting, a tabulated RAIM
/// alpha, positive noise-model constants, a finite mask, at least one iteration.
[[nodiscard]] bool config_valid(const SolverConfig& cfg);

/// Solves one epoch. `initial_ecef_m` may be the Earth centre: the mask and the elevation
/// weights are then applied only after a first convergence without them.
/// @return Ok (also when RAIM could not clear the epoch: see raim_passed);
///         InvalidArgument for a bad config or initial position, CapacityExceeded for more than
///         kMaxSolveSatellites inputs, NotEnoughSatellites when fewer usable measurements than
///         unknowns, SingularGeometry when the normal matrix is not invertible or the
///         iteration does not converge in max_iterations.
[[nodiscard]] Status solve_position(Span<const SolverMeasurement> meas, const SolverConfig& cfg,
                                    const double initial_ecef_m[3], SolverResult& out);

}  // namespace skyvis::solve
