// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask from satellite visibility by an RBF SVM over the sky (paper 001 §2.1, eqs. 2–12),
///        with the errata of DESIGN.md.
///
/// Points x = (az, el) with y = +1 for LOS and −1 for NLOS (eqs. 2, 4), plus hypothesised LOS
/// points at 90° and NLOS points at 0° every `anchor_step_deg` of azimuth (they bound the
/// regression). The kernel is eq. 5's RBF on a circular embedding of the sky direction,
/// x ↦ (cos az, sin az, el) in radians: |x − x'|² = 2 − 2 cos Δaz + Δel², which is Δaz² + Δel²
/// for nearby directions (the paper's Euclidean (az, el) distance) and makes 359° and 1°
/// neighbours; γ = 1 / (2σ²). The SVM is trained by the core's SMO (C-SVC; C large for eq. 6's
/// hard margin). Its decision value is the regression score r (eqs. 7–8) of every candidate
/// (az, el), az = 1…360°, el = 0…90° (eq. 9). Eq. 12 collects one boundary elevation per
/// azimuth; the paper reads it as eqs. 10–11 do (SvmReadout::PBand): the p-weighted mean
/// elevation of the candidates with p = (max|r| − |r|)/(max|r| − min|r|) ≥ p_min. By default it
/// is read where the decision changes sign instead (SvmReadout::Crossing, this project's read-out,
/// not the paper's; DESIGN.md).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/classify/svm.hpp"
#include "skyvis/config.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

/// Smallest σ [deg] an estimate takes: the scores' elevation recurrence starts at el = 0 from
/// exp(−(el − el_i)²/(2σ²)), which for a vector at 90° stays above float's range (1e-35) from
/// σ = 7°; below it the 90° anchors and high LOS satellites fall out of every score (σ = 5°:
/// a LOS satellite at 80° above NLOS at 50° gave 90° everywhere).
constexpr float kMinSvmSigmaDeg = 7.0f;

/// How the boundary is read from the candidates' decision values.
enum class SvmReadout : std::uint8_t {
  Crossing = 0,  ///< the sign change (the best single NLOS-below / LOS-above split; not in the paper)
  PBand = 1,     ///< eqs. 10–12: p-weighted mean elevation of the candidates with p ≥ p_min
};

struct SvmSkymaskParams {
  /// RBF σ of eq. 5 [deg]. The paper sets it heuristically; 0 (default) adapts it to the number
  /// N of distinct directions (distinct_directions; a single epoch's point count):
  /// σ = clamp(20°·(40/N)^⅓, 12°, 20°) — 20° for GNSS (~20–40 points; 10° is too local, the
  /// decision flattens between satellites), 12° with ~200 LEO points. Chosen on the training
  /// sites (DESIGN.md). A σ given must be at least kMinSvmSigmaDeg.
  float sigma_deg = 0.0f;
  float C = 10.0f;                ///< soft-margin C (large: close to eq. 6's hard margin)
  /// Hypothesised LOS (90°) / NLOS (0°) points every … of azimuth; 0 (default): 15° below 150
  /// distinct directions, 30° from 150 (dense LEO skies need fewer bounds; training sites).
  float anchor_step_deg = 0.0f;
  float p_min = 0.7f;             ///< eq. 11 candidate threshold (paper: 0.7), PBand read-out only
  /// Crossing by default: on the training sites the p band of eq. 10 leans to the flat LOS side
  /// of the decision (5° worse on average than its sign change).
  SvmReadout readout = SvmReadout::Crossing;
};

struct SvmSkymaskInfo {
  std::uint16_t los = 0, nlos = 0, anchors = 0;
  float sigma_deg = 0;  ///< σ used (the adapted one when the parameter is 0)
  std::uint16_t directions = 0;  ///< distinct directions (σ and the anchor step adapt to them)
  std::uint16_t support_vectors = 0;
  int iterations = 0;
  bool converged = false;
  /// Points on the wrong side of the boundary read out (the function inconsistent_points). The
  /// soft margin leaves some there; a small C or a wide σ flattens the decision until it
  /// contradicts many (`skyvis-stream --format summary` of the bundled log with C = 0.05: 41 %
  /// of the points, against 0 with the defaults).
  std::uint16_t inconsistent_points = 0;
};

/// Scratch (the SMO trainer with its kernel-row cache and the model: ~190 KiB at the default
/// capacities); construct once, reuse.
class SvmEstimator {
 public:
  /// Estimates the skymask of n normalised points (normalise_points) into out[kSkymaskBins].
  /// InvalidArgument for a point outside the ranges or bad parameters, CapacityExceeded when
  /// the points and anchors exceed kMaxSvmPoints.
  [[nodiscard]] Status estimate(const SkyPoint* points, std::size_t n, const SvmSkymaskParams& params, float* out,
                                SvmSkymaskInfo* info = nullptr);
  /// The parameter ranges estimate() accepts (the point capacity aside).
  static bool params_valid(const SvmSkymaskParams& params);

 private:
  static constexpr std::size_t kFeatures = 3;
  classify::SmoTrainer trainer_;
  classify::SvmTrainedModel model_;
  float X_[kMaxSvmPoints * kFeatures] = {};
  std::int8_t y_[kMaxSvmPoints] = {};
  float score_[91] = {};
  // Candidate scoring: per vector the elevation factor's start (g0, q0), per column the vectors
  // it sees (azimuth-weighted coefficient c, running g and q).
  float g0_[kMaxSvmPoints] = {}, q0_[kMaxSvmPoints] = {};
  float c_[kMaxSvmPoints] = {}, g_[kMaxSvmPoints] = {}, q_[kMaxSvmPoints] = {};
};

}  // namespace skyvis::skymask
