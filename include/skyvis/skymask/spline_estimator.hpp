// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask from satellite visibility by weighted smoothing splines (paper 000 §"Sky
///        visibility estimation algorithm", eqs. 2–8, Table 2), with the errata of DESIGN.md.
///
/// 1. Sky outline from LOS satellites: in every `window_deg` azimuth window the lowest LOS
///    satellite is selected; fewer than `min_selected` selected → 90° everywhere (no sky
///    information). Azimuth gaps between consecutive selected satellites (circularly, Table 2):
///    < middle_gap_deg ignored; up to large_gap_deg two virtual satellites by linear
///    interpolation (at 1/3 and 2/3 of the gap); larger gaps virtual satellites every
///    `window_deg` at `sky_default_deg` (85°). Weights w = k·sqrt(1 − el/90) (eq. 3); fit eq. 2.
/// 2. Building outline from NLOS (and non-tracked) satellites: the highest per window, the same
///    gap rules with `building_default_deg` (5°), w = k·sqrt(el/90) (eq. 4); fewer than
///    `min_selected` → `building_default_deg` everywhere.
///    Both outlines are then refitted as envelopes (`envelope_passes`, beyond the paper): a
///    satellite is a bound of the boundary, not a sample of it, so one the fitted outline
///    already meets by more than ele_bias (LOS above the sky outline, NLOS below the building
///    outline) leaves the fit, loosest first (Table 2's gaps stay those of all selected ones).
/// 3. Boundary (eqs. 5–6, normalised): b = (sky·w + bld·w⁻¹) / (w + w⁻¹), w = (N_nlos + N_nt)/N_los
///    or the constant `scene_weight`.
/// 4. Rectification (eq. 7, DESIGN.md): while a LOS satellite lies below b or a NLOS one above
///    it (at most `rectify_iterations` times), refit eq. 2 on b sampled every degree (weight
///    k / 10) plus, for every inconsistent satellite, the point ele_bias below (LOS) or above
///    (NLOS) the satellite at weight `adjusted_weight`·k — 30× a boundary sample with the
///    defaults, where the paper says 3× (DESIGN.md).
/// The result is clamped to [0°, 90°].
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/skymask/periodic_spline.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/status.hpp"

namespace skyvis::skymask {

struct SplineParams {
  float window_deg = 10.0f;          ///< selection window (paper: 10°)
  int min_selected = 5;              ///< threshold of selected satellites (paper: 5)
  float middle_gap_deg = 60.0f;      ///< Table 2: gaps below are ignored
  float large_gap_deg = 120.0f;      ///< Table 2: gaps above get default-elevation satellites
  /// Table 2's gaps are for the paper's sky (GPS + GLONASS + BeiDou over Hong Kong). A gap is
  /// evidence in units of the satellites' spacing: 60° without a LOS satellite is common when a
  /// third of the azimuth windows hold a satellite, and a wall when all do. Where more than this
  /// share of the window_deg windows hold a point (0: never), both limits scale by
  /// gap_reference_coverage / share, at most halved (30° / 60° from a share of 0.8: a single
  /// epoch of five systems). The share, not the point count: accumulated tracks put many
  /// points in few windows. Dense point sets keep the paper's limits. Chosen on the training
  /// sites under the five-system sky (DESIGN.md).
  float gap_reference_coverage = 0.4f;
  float sky_default_deg = 85.0f;     ///< virtual LOS satellites in large gaps
  float no_sky_deg = 90.0f;          ///< sky outline when too few LOS satellites are selected
  float building_default_deg = 5.0f;  ///< virtual NLOS satellites in large gaps, and no building data
  float k = 100.0f;                  ///< weight scale (eqs. 3–4: 100)
  /// Smoothing parameter of eq. 2 on the 1° grid. The paper tunes it heuristically without a
  /// value; 1e-5 (one satellite's weight ~70 shapes the outline over ~6° of azimuth,
  /// (λ/w)^¼ nodes with λ = (1 − p)/p) was the best of 1e-4 … 1e-8 on the training sites.
  /// Accepted in [1e-12, 1): p = 1 leaves the nodes without data undetermined, and below 1e-12
  /// λ swamps the weights in double (1e-18 gave 0° everywhere).
  double p = 1e-5;
  /// Blend weight w of eqs. 5–6. 0: the paper's w = (N_nlos + N_nt)/N_los. The outlines are
  /// biased outward (sky up, building down by ~16° on the training sites) and the ratio tilts
  /// the blend to the sky side, so the default is a constant w = 1 (the midpoint), chosen on
  /// the training sites with p (DESIGN.md).
  float scene_weight = 1.0f;
  float ele_bias_deg = 3.0f;         ///< eq. 7 (paper: 3°)
  /// Rectification: adjusted points weigh adjusted_weight·k against k/10 for the boundary's
  /// samples, 30× (the paper: 3× the non-adjusted ones; 0.3 gives that, 9.13° → 9.32° on
  /// synthetic skies, DESIGN.md).
  float adjusted_weight = 3.0f;
  int rectify_iterations = 5;        ///< refits at most (0: no rectification)
  /// Outlines as envelopes of their bounds (beyond paper 000, DESIGN.md): after each fit, selected
  /// satellites more than ele_bias_deg beyond the outline on their own side (LOS above the sky
  /// outline, NLOS below the building outline) leave the fit, loosest first while more than
  /// min_selected stay; at most this many refits (0: the paper's single fit). Chosen on the
  /// training sites.
  int envelope_passes = 3;

  /// Dense point sets (GNSS + LEO): from `dense_directions` distinct directions on
  /// (distinct_directions, 5° cells; 0: never) the dense_* values replace window_deg, p,
  /// scene_weight, ele_bias_deg, adjusted_weight and rectify_iterations. LEO points are mostly
  /// low and NLOS, so the highest NLOS per window lies far below the boundary; eq. 6's ratio
  /// then favours the (nearly unbiased) sky outline, and a stiffer, longer rectification pulls
  /// the rest into place. Chosen on the training sites (DESIGN.md): GNSS+LEO 9.5 pp / 12.1° →
  /// 4.1 pp / 9.3° there. Directions, not points: 15 minutes of five-system tracks leave
  /// ~250–300 points in the accumulator but at most ~160 directions, and the LEO-side reasons
  /// do not hold for them; GNSS + 200 LEO points give ~240 directions, the accumulated LEO
  /// store ~200–280. 180 lies between.
  int dense_directions = 180;
  float dense_window_deg = 5.0f;
  double dense_p = 1e-4;
  float dense_scene_weight = 0.0f;
  float dense_ele_bias_deg = 6.0f;
  float dense_adjusted_weight = 10.0f;
  int dense_rectify_iterations = 50;
};

/// What an estimate used (for tables and debugging).
struct SplineInfo {
  std::uint16_t los = 0, nlos = 0;                    ///< input points
  std::uint16_t sky_selected = 0, building_selected = 0;
  std::uint16_t sky_virtual = 0, building_virtual = 0;
  std::uint16_t sky_satisfied = 0, building_satisfied = 0;  ///< bounds the envelope passes dropped
  bool sky_default = false, building_default = false;  ///< too few selected: the default outline
  float scene_weight = 0;                              ///< w of eq. 6 (inf when no LOS)
  std::uint8_t rectify_passes = 0;
  std::uint16_t inconsistent_after = 0;                ///< satellites still on the wrong side
  bool dense = false;                                  ///< the dense_* parameters were used
  float window_coverage = 0;                           ///< share of azimuth windows with a point
  std::uint16_t directions = 0;                        ///< distinct directions (the dense switch counts them)
  float middle_gap_deg = 0, large_gap_deg = 0;        ///< Table 2's limits used (gap_reference_coverage)
};

/// Scratch of one estimate (~1 KB; estimate() puts the 11 KB PeriodicSpline on its stack);
/// construct once, reuse.
class SplineEstimator {
 public:
  /// Estimates the skymask of n normalised points (normalise_points: azimuth in [0, 360),
  /// elevation in [0, 90]) into out[kSkymaskBins]. InvalidArgument for a point outside those
  /// ranges or bad parameters. Defined for every input: no LOS point (none at all, or all NLOS)
  /// gives no_sky_deg (90°: no evidence of sky), only LOS points give the building outline
  /// (building_default_deg where there is no NLOS: open sky). CapacityExceeded over 65535 points.
  [[nodiscard]] Status estimate(const SkyPoint* points, std::size_t n, const SplineParams& params, float* out,
                                SplineInfo* info = nullptr);

  /// The parameter ranges estimate() accepts, for any point count (its dense_* values included).
  static bool valid(const SplineParams& params);

  /// The parameters an estimate runs with: the dense_* values from dense_directions distinct
  /// directions, Table 2's limits scaled by the share of azimuth windows holding a point (coverage).
  static SplineParams effective_params(const SplineParams& params, std::size_t directions, float coverage);
  /// The share of window_deg azimuth windows holding at least one of the points.
  static float window_coverage(const SkyPoint* points, std::size_t n, float window_deg);

 private:
  /// Eq. 2 fit of the sky (LOS) or building (NLOS) outline from selected + virtual points,
  /// refitted by the envelope passes, into out, or (out = nullptr) left in the spline unless the
  /// default is used (info says which).
  [[nodiscard]] Status outline(PeriodicSpline& spline, const SkyPoint* points, std::size_t n, bool sky,
                               const SplineParams& params, float* out, SplineInfo& info);
  std::size_t select(const SkyPoint* points, std::size_t n, bool sky, const SplineParams& params);
  /// Eq. 2 on the selected satellites still in the fit (fitted_) plus Table 2's virtual points
  /// in the gaps of all selected ones; the outline stays in the spline.
  [[nodiscard]] Status fit_outline(PeriodicSpline& spline, const SkyPoint* points, bool sky, const SplineParams& params,
                                   std::size_t n_selected, SplineInfo& info);
  /// Takes the bounds the fitted outline already meets out of fitted_, loosest first; returns
  /// how many.
  std::size_t drop_loosest_bounds(const PeriodicSpline& spline, const SkyPoint* points, bool sky,
                                  const SplineParams& params, std::size_t n_selected, std::size_t n_fitted);
  std::size_t add_gap_points(PeriodicSpline& spline, const SkyPoint* points, bool sky, const SplineParams& params,
                             std::size_t n_selected);

  /// The selected satellites of one outline (indices into the points; one per window, window
  /// ≥ 1°), ascending azimuth.
  std::uint16_t selected_[kSkymaskBins] = {};
  /// Whether selected_[i] is still in the outline's fit (the envelope passes drop bounds).
  bool fitted_[kSkymaskBins] = {};
};

}  // namespace skyvis::skymask
