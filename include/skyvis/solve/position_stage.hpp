// SPDX-License-Identifier: BSD-3-Clause
/// @brief Engine stages 1, 2 and 7 for code positioning (DESIGN.md "Shape"): satellite states of
///        the tracked signals, corrected pseudoranges, the LS/WLS solve with RAIM, and the
///        per-satellite table (tracked and non-tracked satellites with az/el).
///
/// Single-frequency code positioning on each satellite's primary signal (GPS/QZSS L1C/A,
/// Galileo E1, BeiDou B1I, GLONASS L1OF), as RTKLIB's single mode: the dual-frequency F9
/// measurements keep their az/el, and a later ionosphere-free mode can use them.
///
/// Pseudorange model (IS-GPS-200 §20.3.3.3.3, RTKLIB pntpos rescode):
///   P = |R_z(ω_e τ)·r_sat(t_tx) − r_rx| + c·dt_rx − c·(dt_sv − T_gd) + I + T + ε
/// with t_tx from the pseudorange (the receiver clock cancels), the Sagnac rotation over the
/// geometric travel time τ, Klobuchar I scaled to the signal's frequency, Saastamoinen T.
/// I, T and the rotation need the receiver position, so a pass from the Earth centre without
/// them is followed by passes at the previous solution until it moves less than 10 m.
#pragma once

#include <cstdint>

#include "skyvis/epoch_result.hpp"
#include "skyvis/nav/ephemeris_store.hpp"
#include "skyvis/nav/geometry.hpp"
#include "skyvis/nav/sat_state.hpp"
#include "skyvis/solve/wls.hpp"

namespace skyvis::solve {

/// Bit of a u-blox gnssId in PositionConfig::systems.
constexpr std::uint8_t system_bit(std::uint8_t gnss_id) {
  return static_cast<std::uint8_t>(1u << gnss_id);
}
/// GPS, Galileo, BeiDou, QZSS, GLONASS (SBAS and NavIC ranges are not modelled).
constexpr std::uint8_t kAllSystems = system_bit(0) | system_bit(2) | system_bit(3) |
                                     system_bit(5) | system_bit(6);

struct PositionConfig {
  bool enabled = true;
  SolverMode mode = SolverMode::Wls;
  SolverConfig solver;                  ///< its `mode` is set from `mode` above
  std::uint8_t systems = kAllSystems;   ///< bit per u-blox gnssId
  bool ionosphere = true;               ///< Klobuchar (broadcast, else RTKLIB's defaults)
  bool troposphere = true;              ///< Saastamoinen, standard atmosphere
  /// A previous fix older than this is not used as the starting point [s].
  double max_prior_age_s = 30.0;
  /// An epoch without a position of its own takes its satellites' az/el from the last fix or
  /// approximate position up to this age [s]. Seen from a position d metres off, a satellite
  /// moves by < d / 6371 km (the local vertical tilts; the range is ≥ 19,000 km): a vehicle at
  /// 30 m/s for 600 s is < 0.2° off, a static receiver not at all.
  double max_geometry_age_s = 600.0;
  /// Non-tracked satellites are listed from this elevation up [deg].
  double sky_min_elevation_deg = 0.0;
  /// WLS-NE keeps the NLOS satellites (solution.nlos_kept) unless the LOS ones alone leave at
  /// least one redundant measurement (RAIM can test it) and a PDOP of at most this: leaving
  /// blocked satellites out must not buy a fix from geometry that cannot be checked.
  double wls_ne_max_pdop = 10.0;
};

/// Azimuth/elevation [deg] of a satellite seen from `rx_ecef_m` at true GPS time `t_rx`, from
/// its usable (in limits, healthy) ephemeris in the store; the state is evaluated once at a
/// nominal travel time and rotated by the exact one (< 0.001° from the full light-time
/// iteration). Used for satellites that are not tracked.
/// @return false when the store has no usable set or the geometry fails.
bool satellite_az_el(const nav::EphemerisStore& store, std::uint8_t gnss_id, std::uint8_t sv_id,
                     const nav::GpsTime& t_rx, const double rx_ecef_m[3], double& az_deg,
                     double& el_deg);
/// The same in a precomputed local frame (many satellites from one position); GLONASS
/// integrations continue from `glonass_arcs` (kMaxGlonassSats entries, by slot) when given.
bool satellite_az_el(const nav::EphemerisStore& store, std::uint8_t gnss_id, std::uint8_t sv_id,
                     const nav::GpsTime& t_rx, const nav::LocalFrame& frame, double& az_deg,
                     double& el_deg, nav::GlonassArc* glonass_arcs = nullptr);

/// Broadcast orbit and clock error variance [m²] from a set's accuracy index: GPS/QZSS URA and
/// BDS URAI (IS-GPS-200 §20.3.3.3.1.3 table), Galileo SISA (OS SIS ICD §5.1.12; "no accuracy
/// prediction" as 500 m, RTKLIB's STD_GAL_NAPA).
double ephemeris_variance_m2(const nav::KeplerEphemeris& eph);
/// GLONASS broadcasts no usable URA in the L1OF ephemeris: RTKLIB's ERREPH_GLO, 5 m.
constexpr double kGlonassEphemerisSigma_m = 5.0;

/// Per-epoch scratch and the previous fix; construct once (no heap).
class PositionStage {
 public:
  /// An invalid config keeps the defaults (bindings and tools validate first).
  explicit PositionStage(const PositionConfig& config = PositionConfig{}) { (void)configure(config); }
  /// InvalidArgument (nothing changed) for a config solve_position() would refuse every epoch.
  [[nodiscard]] Status configure(const PositionConfig& config);
  const PositionConfig& config() const { return config_; }

  /// Fills epoch.solution, the az/el/residual/weight/used columns of epoch.meas and the
  /// epoch.sats table. `include` / `correction_m` (indexed like epoch.meas; nullptr for none)
  /// are the hooks for NLOS exclusion (WLS-NE) and correction (WLS-NC).
  void process(const nav::EphemerisStore& ephemerides, EpochResult& epoch,
               const bool* include = nullptr, const float* correction_m = nullptr);

  /// Forgets the previous fix and held position (for a caller that knows the receiver moved or
  /// the stream jumped; the engine does not call it on a receiver clock reset, which does not
  /// move the receiver).
  void reset() { have_prior_ = have_geometry_ = false; }

 private:
  /// A tracked signal offered to the solver and the state of its satellite.
  struct Candidate {
    std::uint16_t meas_index = 0;
    nav::SatState state;             ///< ECEF frame of the transmit time
    double clock_for_signal_s = 0;   ///< dt_sv − group delay [s]
    double freq_hz = 0;
    double eph_variance_m2 = 0;      ///< broadcast orbit + clock error variance (URA/SISA) [m²]
  };

  /// Fills candidates_; returns the satellites with a primary-signal pseudorange.
  std::size_t prepare_candidates(const nav::EphemerisStore& eph, const EpochResult& epoch);
  void build_measurements(const nav::EphemerisStore& eph, const EpochResult& epoch,
                          const double* rx_ecef, const bool* include,
                          const float* correction_m);
  void write_measurements(EpochResult& epoch, const double* rx_ecef) const;
  double seconds_between_epochs(const EpochResult& epoch) const;
  /// Single-clock, unmasked position from the candidates when the fix failed: the inter-system
  /// biases (metres) and a NLOS error (tens of metres) move satellites by < 0.01° seen from it;
  /// four satellites in poor geometry can put it tens of km off (0.4° at Shibuya A01).
  bool approximate_position(const nav::EphemerisStore& eph, const EpochResult& epoch, double out_ecef[3]);
  void list_sky(const nav::EphemerisStore& eph, EpochResult& epoch, const double rx_ecef[3],
                double clock_bias_s);

  PositionConfig config_;
  FixedVector<Candidate, kMaxSolveSatellites> candidates_;
  FixedVector<SolverMeasurement, kMaxSolveSatellites> solver_in_;
  std::uint16_t dropped_candidates_ = 0;  ///< satellites over kMaxSolveSatellites or kMaxClockSystems this epoch
  SolverResult solver_out_;
  /// Last GLONASS integration per slot: the next epoch continues from it (one RK4 step a
  /// second instead of up to 15 from tb).
  nav::GlonassArc glonass_arcs_[kMaxGlonassSats];
  bool have_prior_ = false;
  double prior_ecef_m_[3] = {0, 0, 0};
  std::int32_t prior_week_ = 0;
  double prior_tow_s_ = 0;
  /// Last fix or approximate position, for the az/el of epochs without one.
  bool have_geometry_ = false;
  double geometry_ecef_m_[3] = {0, 0, 0};
  std::int32_t geometry_week_ = 0;
  double geometry_tow_s_ = 0;
};

}  // namespace skyvis::solve
