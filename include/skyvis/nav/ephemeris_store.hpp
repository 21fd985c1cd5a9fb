// SPDX-License-Identifier: BSD-3-Clause
/// @brief Fixed table of broadcast ephemerides for every satellite of every system, with
///        issue-of-data bookkeeping, the latest ionosphere/UTC parameters and decoder counters.
///
/// One row per satellite (capacities in config.hpp), each holding kEphSetsPerSat sets: the
/// current one (the default, 1) and as many predecessors. Nothing allocates; the whole store is
/// a plain member array.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/nav/ephemeris.hpp"
#include "skyvis/status.hpp"

namespace skyvis::nav {

/// Systems with their own decoder and counters.
enum class NavSystem : std::uint8_t { Gps = 0, Qzss, Galileo, BeiDou, Glonass };
constexpr std::size_t kNumNavSystems = 5;

/// Highest u-blox svId of each NavSystem (GPS 32, QZSS 10, Galileo 36, BeiDou 63, GLONASS 32 slots).
constexpr std::uint8_t kSystemSvIds[kNumNavSystems] = {32, 10, 36, 63, 32};

/// Counts a subframe's satellite number: true when it has a table row; otherwise it is counted
/// malformed (a number the system lacks) or over_capacity (beyond the compiled table).
struct NavSystemCounters;
bool count_sv_number(std::uint8_t sv_id, std::size_t capacity, std::uint8_t system_max, NavSystemCounters& cnt);

/// NavSystem of a u-blox gnssId, or false for systems without navigation decoding (SBAS, NavIC).
bool nav_system_of(std::uint8_t gnss_id, NavSystem& out);

/// Counters of one system's navigation-message decoding.
struct NavSystemCounters {
  std::uint32_t subframes = 0;     ///< SFRBX subframes / page pairs / strings received
  std::uint32_t unsupported = 0;   ///< signals or message types not decoded (CNAV, F/NAV, alert pages)
  std::uint32_t parity_failures = 0;  ///< rejected by GPS parity, BDS BCH, Galileo CRC, GLONASS Hamming
  std::uint32_t malformed = 0;     ///< wrong length, preamble, even/odd or string number, svId the system lacks
  /// A satellite number the system has (kSystemSvIds) beyond this build's table
  /// (SKYVIS_MAX_*_SATS): data dropped by capacity, not damaged.
  std::uint32_t over_capacity = 0;
  std::uint32_t ephemerides_decoded = 0;  ///< complete, self-consistent sets assembled (repeats included)
  std::uint32_t ephemerides_stored = 0;   ///< of those, new issues of data (or newer toe) stored
};

struct NavStats {
  NavSystemCounters system[kNumNavSystems];
  const NavSystemCounters& operator[](NavSystem s) const { return system[static_cast<std::size_t>(s)]; }
  NavSystemCounters& operator[](NavSystem s) { return system[static_cast<std::size_t>(s)]; }
};

/// Outcome of offering a decoded set to the store.
enum class StoreResult : std::uint8_t {
  Stored,     ///< new issue of data or newer toe: now the current set
  Duplicate,  ///< same issue of data and toe as the current set (health refreshed)
  Older,      ///< toe older than the current set's: ignored (a broadcast set replaces one a day ahead)
  Rejected,   ///< satellite number outside the table, or an invalid set
};

/// How far from toe a set may be used, |t - toe| [s]. Defaults follow RTKLIB's ephemeris
/// selection (ephemeris.c MAXDTOE*), which the satellite-state code (sat_state.hpp) also uses:
///   GPS:     half the broadcast fit interval, at least 2 h (IS-GPS-200 §20.3.4.4: a 4 h fit
///            interval is centred on toe); QZSS: the same rule with its 2 h fit interval.
///   Galileo: 4 h (sets are refreshed every 10 min-3 h; OS SDD quotes 4 h validity).
///   BeiDou:  6 h (RTKLIB MAXDTOE_CMP; sets are refreshed hourly, so a healthy stream never
///            gets near it — set 3600 for the strict "one upload period" rule).
///   GLONASS: 30 min (tb is refreshed every 30 min and the ICD integration is accurate ±15 min).
/// The limits can be narrowed, not widened: the satellite-state code keeps these bounds too,
/// so a wider limit would pass selection and then fail there (set_limits refuses it).
struct EphemerisLimits {
  double gps_min_half_fit_s = 7200.0;
  double qzss_min_half_fit_s = 3600.0;
  double galileo_max_age_s = 14400.0;
  double beidou_max_age_s = 21600.0;
  double glonass_max_age_s = 1800.0;
};

class EphemerisStore {
 public:
  EphemerisStore() = default;

  /// Forgets every ephemeris and parameter set; counters are kept.
  void clear();
  /// Takes every ephemeris and parameter set of `other` (e.g. from a first pass over a file,
  /// so early epochs of a replay can use sets broadcast later); counters and limits are kept.
  void copy_sets_from(const EphemerisStore& other);
  /// Takes the sets and parameters of `other` only for satellites (and parameter kinds) this
  /// store has none of: fed after each part of a first pass, it keeps each satellite's first
  /// set, the one nearest the start, where copy_sets_from would give the last.
  void copy_missing_sets_from(const EphemerisStore& other);

  /// Where an offered set comes from. A set just broadcast is current: a stored one more than a
  /// day ahead of it was mis-dated (a wrong week, a damaged but CRC-valid frame) and would lock
  /// the satellite out, so it gives way. A file's sets are offered in file order, so there only
  /// newer sets replace (several files then leave the newest, whatever their order).
  enum class Origin : std::uint8_t { File, Broadcast };

  /// Offers a decoded Keplerian set (gnss_id 0, 2, 3 or 5). It replaces the current set only
  /// when its issue of data (GPS IODE/IODC, Galileo IODnav, BDS AODE/AODC) or its toe differs
  /// and its toe is not older (see Origin); the replaced set is kept as the predecessor.
  [[nodiscard]] StoreResult update(const KeplerEphemeris& eph, Origin origin = Origin::File);
  /// Offers a decoded GLONASS set (sv_id = slot); replaced when tb (iode) or toe differ and toe
  /// is not older (see Origin).
  [[nodiscard]] StoreResult update(const GlonassEphemeris& eph, Origin origin = Origin::File);

  /// Current set of a satellite, or nullptr.
  const KeplerEphemeris* latest(std::uint8_t gnss_id, std::uint8_t sv_id) const;
  const GlonassEphemeris* latest_glonass(std::uint8_t sv_id) const;

  /// The set whose toe is nearest to GPS time (week, tow_s) among those kept for the satellite.
  /// @param week,tow_s  request time in GPS time [week, s]; converted to GST/BDT internally.
  /// @return Ok (out valid); EphemerisStale when the nearest set is outside EphemerisLimits
  ///         (out still points at it, for callers that accept old orbits); NoEphemeris when
  ///         nothing is stored (out = nullptr); InvalidArgument for gnss_id 6 (use the
  ///         GlonassEphemeris overload), an unknown system or an sv_id outside the table.
  ///         Health is not judged here: check out->health.
  [[nodiscard]] Status select(std::uint8_t gnss_id, std::uint8_t sv_id, std::int32_t week, double tow_s,
                              const KeplerEphemeris*& out) const;
  /// GLONASS (gnss_id must be 6): same contract, toe in GPS time.
  [[nodiscard]] Status select(std::uint8_t gnss_id, std::uint8_t sv_id, std::int32_t week, double tow_s,
                              const GlonassEphemeris*& out) const;

  // Latest broadcast ionosphere and time parameters (valid == false until received).
  void set_klobuchar_gps(const KlobucharParams& p) { klob_gps_ = p; }
  void set_klobuchar_bds(const KlobucharParams& p) { klob_bds_ = p; }
  void set_nequick(const NequickParams& p) { nequick_ = p; }
  void set_utc_gps(const UtcParams& p) { utc_gps_ = p; }
  void set_utc_galileo(const UtcParams& p) { utc_gal_ = p; }
  const KlobucharParams& klobuchar_gps() const { return klob_gps_; }  ///< IS-GPS-200 §20.3.3.5.1.7
  const KlobucharParams& klobuchar_bds() const { return klob_bds_; }  ///< BDS-SIS-ICD-B1I §5.2.4.7
  const NequickParams& nequick() const { return nequick_; }          ///< Galileo OS SIS ICD §5.1.6
  const UtcParams& utc_gps() const { return utc_gps_; }              ///< IS-GPS-200 §20.3.3.5.1.6
  /// GST-UTC (Galileo OS SIS ICD §5.1.7): WNt/WNLSF are full GST weeks.
  const UtcParams& utc_galileo() const { return utc_gal_; }

  const EphemerisLimits& limits() const { return limits_; }
  /// InvalidArgument (nothing changed) for a limit that is negative, not finite, or wider than
  /// the defaults (see EphemerisLimits).
  [[nodiscard]] Status set_limits(const EphemerisLimits& limits);

  NavStats& stats() { return stats_; }
  const NavStats& stats() const { return stats_; }

 private:
  KeplerEphemeris* row(std::uint8_t gnss_id, std::uint8_t sv_id);
  const KeplerEphemeris* row(std::uint8_t gnss_id, std::uint8_t sv_id) const;
  double max_age_s(const KeplerEphemeris& eph) const;

  // Row = kEphSetsPerSat consecutive sets, index 0 the current one.
  KeplerEphemeris gps_[kMaxGpsSats * kEphSetsPerSat];
  KeplerEphemeris qzss_[kMaxQzssSats * kEphSetsPerSat];
  KeplerEphemeris gal_[kMaxGalileoSats * kEphSetsPerSat];
  KeplerEphemeris bds_[kMaxBeidouSats * kEphSetsPerSat];
  GlonassEphemeris glo_[kMaxGlonassSats * kEphSetsPerSat];
  KlobucharParams klob_gps_, klob_bds_;
  NequickParams nequick_;
  UtcParams utc_gps_, utc_gal_;
  EphemerisLimits limits_;
  NavStats stats_;
};

}  // namespace skyvis::nav
