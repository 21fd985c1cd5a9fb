// SPDX-License-Identifier: BSD-3-Clause
/// @brief LOS/NLOS features of every tracked measurement (paper 000 §"two different LOS/NLOS
///        classification approaches", after Hsu 2017): C/N0, elevation, normalised pseudorange
///        residual, pseudorange-rate consistency, and the receiver's pseudorange σ.
///
/// Definitions (written into Measurement by FeatureStage::compute, NaN when not available):
/// * residual_norm = |v_i| / s, v_i the pseudorange residual of the satellite's primary signal in
///   the epoch's first (all-measurement) WLS fix and s = max(1.4826·median_j |v_j|, 0.5 m) the
///   robust spread of that fix's residuals (median absolute deviation about zero; Hsu 2017
///   normalises by the epoch's residual statistics — the median keeps one NLOS satellite from
///   inflating the scale that judges it). Only primary signals have a residual.
/// * pr_rate_consistency_m_s = |d_i − median_j d_j| with
///   d_i = (P_k − P_{k−1}) / Δt + λ·(D_k + D_{k−1}) / 2,
///   the code-derived range rate against the Doppler-derived one (−λ·D, trapezoid over the
///   interval) of the same signal in consecutive epochs. Both carry the same receiver-clock
///   drift, which cancels; the median over the epoch's signals removes what is still common to
///   all of them (receiver clock steps). Reflected paths whose length changes, and code
///   multipath, make it grow (Hsu 2017, "pseudorange rate consistency"). Needs continuous
///   tracking: both epochs have a valid pseudorange, 0 < Δt ≤ kMaxRateInterval_s, the lock time
///   has not restarted (locktime_k ≥ Δt) and the receiver clock was not reset.
/// C/N0 (cn0_dbhz), elevation (elevation_deg) and the receiver's pseudorange σ (pr_std_m) are
/// the measurement's own columns.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/epoch_result.hpp"

namespace skyvis::classify {

/// The features a classifier model may name, in the order of kFeatureNames.
enum class Feature : std::uint8_t {
  Cn0 = 0,            ///< cn0_dbhz [dB-Hz]
  Elevation,          ///< elevation_deg [deg]
  ResidualNorm,       ///< residual_norm [-]
  PrRateConsistency,  ///< pr_rate_consistency_m_s [m/s]
  PrStd,              ///< pr_std_m [m]
  Count
};
constexpr std::size_t kNumFeatures = static_cast<std::size_t>(Feature::Count);

/// Name of each feature as written in model files ("cn0_dbhz", ...).
const char* feature_name(Feature f);
/// Feature of a name; false when the name is not one of kNumFeatures.
bool feature_from_name(const char* name, std::size_t len, Feature& out);
/// Value of feature `f` of a measurement (NaN when not available).
float feature_value(const Measurement& m, Feature f);

/// Longest interval between epochs over which the code and Doppler rates are compared [s]: a
/// missed epoch or two at 1 Hz still counts, a long outage does not (the Doppler trapezoid
/// is no longer a good average).
constexpr double kMaxRateInterval_s = 3.0;
/// Floor of the residual scale s [m]: below it residuals are receiver noise.
constexpr float kMinResidualScale_m = 0.5f;

/// Computes the per-measurement features; keeps the previous epoch's pseudoranges and Dopplers
/// (fixed table, no heap). Call once per epoch after the first fix.
class FeatureStage {
 public:
  void compute(EpochResult& epoch);
  /// Forgets the previous epoch (rate consistency restarts).
  void reset() { prev_.clear(); }

 private:
  struct PrevSignal {
    double pseudorange_m = 0;
    float doppler_hz = 0;
    std::uint8_t gnss_id = 0, sv_id = 0, sig_id = 0;
  };
  void residual_norms(EpochResult& epoch) const;
  void rate_consistency(EpochResult& epoch);
  void remember(const EpochResult& epoch);

  FixedVector<PrevSignal, kMaxMeasurements> prev_;
  std::uint16_t prev_week_ = 0;
  double prev_tow_s_ = 0;
  float scratch_[kMaxMeasurements] = {};
};

}  // namespace skyvis::classify
