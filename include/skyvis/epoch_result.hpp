// SPDX-License-Identifier: BSD-3-Clause
/// @brief Everything the engine knows about one measurement epoch (DESIGN.md "Shape").
///
/// Every stage writes its output here so tests and Python can inspect it. Fields that a stage
/// has not filled (yet) are NaN (floats) or -1 (labels).
#pragma once

#include <cstdint>
#include <limits>

#include "skyvis/config.hpp"
#include "skyvis/fixed_vector.hpp"
#include "skyvis/skymask/skymask_output.hpp"
#include "skyvis/solution.hpp"
#include "skyvis/status.hpp"
#include "skyvis/ubx/messages.hpp"

namespace skyvis {

/// Value of a float field that no stage has filled.
constexpr float kUnset = std::numeric_limits<float>::quiet_NaN();

/// LOS/NLOS label of a satellite signal.
enum class Label : std::int8_t { Unknown = -1, Los = 0, Nlos = 1 };

/// One row of the per-epoch measurement table: a tracked signal from RXM-RAWX plus the
/// per-stage results. Plain data, so Python views the table as a numpy structured array.
struct Measurement {
  double pseudorange_m = 0;      ///< RAWX prMes
  double carrier_phase_cyc = 0;  ///< RAWX cpMes
  float doppler_hz = 0;          ///< RAWX doMes
  float cn0_dbhz = 0;            ///< RAWX cno
  float locktime_s = 0;          ///< RAWX locktime
  float pr_std_m = 0;            ///< 0.01 * 2^prStdev
  float cp_std_cyc = 0;          ///< 0.004 * cpStdev
  float do_std_hz = 0;           ///< 0.002 * 2^doStdev
  float azimuth_deg = kUnset;    ///< from the satellite-state stage
  float elevation_deg = kUnset;
  float residual_m = kUnset;     ///< pseudorange residual of the solution
  float weight = kUnset;         ///< weight in the solution, 1/σ² [1/m²] (solve/wls.hpp)
  float residual_norm = kUnset;  ///< LOS/NLOS feature (classify/features.hpp)
  float pr_rate_consistency_m_s = kUnset;  ///< LOS/NLOS feature (classify/features.hpp)
  /// Classifier score of the satellite, > 0 means NLOS: the C/N0 rule's threshold − C/N0 [dB],
  /// or the SVM's decision value.
  float nlos_score = kUnset;
  std::uint8_t gnss_id = 0;      ///< ubx::GnssId
  std::uint8_t sv_id = 0;
  std::uint8_t sig_id = 0;
  std::uint8_t freq_id = 0;
  std::uint8_t pr_valid = 0;     ///< trkStat bit 0
  std::uint8_t cp_valid = 0;     ///< trkStat bit 1
  std::uint8_t half_cyc = 0;     ///< trkStat bit 2
  std::uint8_t sub_half_cyc = 0;  ///< trkStat bit 3
  std::int8_t label = static_cast<std::int8_t>(Label::Unknown);
  std::uint8_t used = 0;         ///< 1 if the final solution used it
  std::uint8_t tracked = 1;      ///< 0 for a satellite known from ephemeris but not tracked
};

/// One row of the per-epoch satellite table: a satellite that is tracked (any signal) or that
/// has a valid, healthy broadcast ephemeris and is above the horizon (non-tracked satellites are
/// evidence of blockage, paper 000 Table 1).
struct SatelliteRow {
  float azimuth_deg = kUnset;    ///< at the solution (else the last known position)
  float elevation_deg = kUnset;
  float cn0_dbhz = kUnset;       ///< of the primary signal; NaN when not tracked
  float residual_m = kUnset;     ///< of the primary signal in the solution
  float weight = kUnset;         ///< of the primary signal, 1/σ² [1/m²]
  float nlos_score = kUnset;     ///< as Measurement::nlos_score (NaN when not classified)
  std::int16_t meas_index = -1;  ///< row of the primary signal in EpochResult::meas, or -1
  std::uint8_t gnss_id = 0;
  std::uint8_t sv_id = 0;
  std::int8_t label = static_cast<std::int8_t>(Label::Unknown);
  std::uint8_t tracked = 0;
  std::uint8_t used = 0;
  std::uint8_t has_ephemeris = 0;  ///< a usable ephemeris was found
  std::uint8_t in_skymask = 0;     ///< its direction and label went into this epoch's skymask points
};

/// The receiver's own solution (NAV-PVT preferred, else NAV-SOL) for the epoch.
struct ReceiverFix {
  enum class Source : std::uint8_t { None = 0, NavPvt = 1, NavSol = 2 };
  Source source = Source::None;
  std::uint8_t fix_type = 0;  ///< 0 none, 2 2D, 3 3D, ... (NAV-PVT fixType / NAV-SOL gpsFix)
  bool fix_ok = false;        ///< gnssFixOK / gpsFixOK
  std::uint8_t num_sv = 0;
  std::uint32_t iTOW_ms = 0;
  double lat_deg = 0, lon_deg = 0, height_m = 0;  ///< ellipsoidal (NAV-SOL: from ECEF)
  double ecef_m[3] = {0, 0, 0};
  float h_acc_m = 0, v_acc_m = 0;  ///< NAV-PVT only (NAV-SOL: pAcc in both)
  float pdop = 0;
};

/// The receiver's clock solution (NAV-CLOCK) for the epoch.
struct ReceiverClock {
  bool valid = false;
  double bias_ns = 0;
  double drift_ns_s = 0;
};

struct EpochResult {
  std::uint64_t sequence = 0;   ///< 0-based epoch counter since construction
  std::uint16_t week = 0;       ///< GPS week (RAWX)
  double tow_s = 0;             ///< receiver time of week [s] (RAWX rcvTow)
  std::int8_t leap_s = 0;       ///< GPS-UTC [s]
  bool leap_s_valid = false;    ///< RAWX recStat.leapSec
  bool clock_reset = false;     ///< RAWX recStat.clkReset
  std::uint8_t rawx_version = 0;
  FixedVector<Measurement, kMaxMeasurements> meas;
  std::uint16_t dropped_measurements = 0;  ///< RAWX measurements over capacity this epoch
  ReceiverFix receiver;
  ReceiverClock receiver_clock;
  Solution solution;          ///< skyvis' own fix (positioning stage)
  FixedVector<SatelliteRow, kMaxSkySatellites> sats;
  std::uint16_t dropped_sky_satellites = 0;  ///< satellites over kMaxSkySatellites this epoch
  /// Stage 3: InvalidArgument when the classifier cannot label (Method::Svm with no model
  /// installed: every label Unknown), else Ok.
  Status classify_status = Status::Ok;
  skymask::SkymaskOutput skymask;  ///< stage 5 (skymask/skymask_stage.hpp)
  /// NAV-SAT of this epoch (the engine's own message, valid during on_epoch: copy it to keep
  /// it), or nullptr. A pointer, not a copy, saves the image 2 KB.
  const ubx::NavSat* sky_view = nullptr;
};

}  // namespace skyvis
