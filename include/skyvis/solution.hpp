// SPDX-License-Identifier: BSD-3-Clause
/// @brief skyvis' own position solution of one epoch, and why there is none when there is none.
#pragma once

#include <cstdint>

#include "skyvis/config.hpp"

namespace skyvis {

/// Outcome of the positioning stage. Everything but Ok means `Solution::fix == false`.
enum class FixStatus : std::uint8_t {
  Ok = 0,
  Disabled,             ///< positioning switched off (PositionConfig::enabled)
  NoTime,               ///< the receiver has no GPS week yet (cold start)
  NoMeasurements,       ///< no pseudorange of an enabled system in the epoch
  NoEphemeris,          ///< no tracked satellite has a usable broadcast ephemeris yet
  NotEnoughSatellites,  ///< fewer usable measurements than unknowns (3 + one clock per system)
  SingularGeometry,     ///< normal matrix not invertible, or the iteration did not converge
};

/// One-line text for a FixStatus ("no ephemeris yet", ...), as written in the outputs.
const char* fix_status_text(FixStatus s);

/// Receiver-clock slots of the solver (solve::SolverMeasurement::system_index). QZSS keeps GPS
/// time, so it shares GPS' clock (as in RTKLIB); SBAS ranges are not used.
enum class ClockSystem : std::uint8_t { Gps = 0, Glonass, Galileo, BeiDou, NavIC, Other };

/// Name of a clock slot ("GPS", "GLONASS", ...).
const char* clock_system_name(std::uint8_t index);

enum class SolverMode : std::uint8_t {
  Ls = 0,   ///< equal weights
  Wls = 1,  ///< elevation or C/N0-elevation weights
  WlsNe = 2,  ///< WLS without the measurements classified NLOS (paper 003 "WLS-NE")
};

struct Solution {
  FixStatus status = FixStatus::Disabled;
  bool fix = false;
  SolverMode mode = SolverMode::Wls;
  double ecef_m[3] = {0, 0, 0};
  double lat_deg = 0, lon_deg = 0, height_m = 0;  ///< WGS-84, ellipsoidal height
  double clock_bias_m[kMaxClockSystems] = {};     ///< c·dt_rx per clock slot [m]
  std::uint8_t clock_systems_used = 0;            ///< bit i: slot i was estimated
  std::uint16_t nsat_used = 0;
  std::uint16_t candidates = 0;       ///< measurements offered to the solver (ephemeris found; a system
                                      ///< beyond kMaxClockSystems is among them and dropped_satellites)
  std::uint16_t no_ephemeris = 0;     ///< primary-signal measurements without a usable ephemeris
  /// Usable satellites not solved with: over kMaxSolveSatellites, or of a system beyond
  /// kMaxClockSystems (config.hpp).
  std::uint16_t dropped_satellites = 0;
  float pdop = 0, hdop = 0, vdop = 0, gdop = 0;
  float residual_rms_m = 0;  ///< post-fit RMS of the used measurements [m]
  float chi2 = 0;            ///< Σ w v² of the used measurements
  std::int16_t dof = 0;      ///< used − unknowns
  bool raim_tested = false;  ///< a chi-square test was possible
  bool raim_passed = false;  ///< the final set passed it
  std::uint8_t raim_excluded = 0;
  std::uint8_t iterations = 0;  ///< Gauss–Newton steps of all passes
  /// WLS-NE: satellites classified NLOS and left out of the final solve.
  std::uint16_t nlos_excluded = 0;
  /// WLS-NE: the LOS satellites alone gave no fix that can be checked (too few for a redundant
  /// measurement, singular geometry, or a PDOP above PositionConfig::wls_ne_max_pdop), so this
  /// solution keeps the NLOS ones; nlos_excluded is then 0.
  bool nlos_kept = false;
  /// No fix, but the satellites' az/el come from a single-clock position of four or more
  /// satellites without mask or RAIM (geometry for the classifier and skymask only).
  bool approximate_position = false;
  /// The az/el come from another position than this epoch's fix or approximate position: the
  /// solve's starting point (a recent fix, the receiver's own) or the last fix or approximate
  /// position (PositionConfig::max_geometry_age_s), e.g. when the epoch has neither or its fix
  /// lies far from the Earth's surface. False when no satellite has an az/el (no ephemeris).
  bool held_position = false;
  /// The az/el of the satellite table were computed from geometry_ecef_m.
  bool geometry_valid = false;
  double geometry_ecef_m[3] = {0, 0, 0};
};

}  // namespace skyvis
