// SPDX-License-Identifier: BSD-3-Clause
/// @brief RINEX 3.00-3.05 navigation files (RINEX 3.05 §5.4, Tables A5-A14) → EphemerisStore:
///        GPS, QZSS, Galileo, BeiDou and GLONASS records, header ionosphere, GPS/GST-UTC and
///        leap seconds. Sets are filled in exactly the conventions of the SFRBX decoders.
///
/// Line-oriented, with fixed buffers (the number conversion is the C library's strtod, which
/// some embedded libcs allocate in; it runs at load time, never per epoch): feed the file one line at a time; the lines of a record
/// (at most 8 × 80 columns) are kept in a fixed buffer and converted once complete. Records of
/// SBAS and NavIC are counted and skipped; damaged records are counted and skipped, never
/// trusted in part. RINEX 2 and 4 files are refused (UnsupportedVersion).
///
/// Conventions (see ephemeris.hpp): Galileo weeks become GST weeks (RINEX writes GPS weeks),
/// BeiDou times stay BDT, QZSS Jnn is u-blox svId nn (PRN 192 + nn), GLONASS epochs (UTC) become
/// GPS time with the header's leap seconds, tau_n = -(RINEX "-TauN"), SV accuracy in metres
/// becomes the URA / SISA index. Week numbers come from the epoch (toc), which is a calendar date
/// and unambiguous; the week field is only checked against it (modulo 1024).
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/nav/ephemeris_store.hpp"
#include "skyvis/nav/gnss_time.hpp"
#include "skyvis/status.hpp"

namespace skyvis::nav {

/// RINEX 3 lines are at most 80 columns (RINEX 3.05 §5.1, A-tables: 4X + 4 × D19.12).
constexpr std::size_t kRinexLineChars = 80;
/// Lines of the longest record: epoch line + 7 broadcast-orbit lines (GPS, Galileo, BeiDou,
/// QZSS, NavIC). GLONASS has 4 lines (5 from RINEX 3.05), SBAS 4.
constexpr std::size_t kRinexMaxRecordLines = 8;
/// A navigation file whose nearest record is farther than this from the time loaded [s] is
/// another day's (a daily file spans 24 h; its header parameters are that day's).
constexpr double kSameDay_s = 86400.0;

/// Which Galileo sets to load. A file may hold I/NAV (data sources bit 0/2, clock for E5b/E1)
/// and F/NAV (bit 1, clock for E5a/E1) records with the same IODnav; the store keeps one set per
/// issue of data, so only one kind is loaded and the two clocks are never mixed. I/NAV is what
/// the SFRBX decoder provides.
enum class GalileoNavMessage : std::uint8_t { Inav, Fnav };

struct RinexNavOptions {
  GalileoNavMessage galileo = GalileoNavMessage::Inav;
  /// GPS-UTC [s] for GLONASS epochs when the header has no LEAP SECONDS line.
  int default_leap_s = 18;
  /// Load only records whose toe, in GPS time, lies in [window_start, window_end]; no window
  /// when window_end.week == 0. The store keeps kEphSetsPerSat sets per satellite, so without a
  /// window a day-long file leaves only its last sets.
  GpsTime window_start{};
  GpsTime window_end{};
  /// When centre.week != 0: load only records whose toe lies within half_width_s of `centre`
  /// for their system (GPS, QZSS, Galileo, BeiDou, GLONASS, the NavSystem order) — half of
  /// kEphSetsPerSat broadcast intervals (GPS 2 h, QZSS 1 h, BeiDou 1 h, GLONASS 30 min;
  /// Galileo refreshes every 10 min but is valid 4 h), so the sets kept are the ones nearest
  /// `centre` and younger than the age limits. A replay of a long observation file reloads
  /// with a moving centre.
  GpsTime centre{};
  double half_width_s[kNumNavSystems] = {3600.0 * kEphSetsPerSat, 1800.0 * kEphSetsPerSat, 3600.0,
                                         1800.0 * kEphSetsPerSat, 900.0 * kEphSetsPerSat};
};

/// Records of one system.
struct RinexNavSystemStats {
  std::uint32_t records = 0;     ///< records seen, whatever became of them
  std::uint32_t stored = 0;      ///< accepted by the store as new sets
  std::uint32_t duplicates = 0;  ///< same issue of data and toe as the store's current set
  std::uint32_t older = 0;       ///< toe older than the store's current set (store ignores it)
  std::uint32_t rejected = 0;    ///< satellite number outside the store's table
  std::uint32_t skipped = 0;     ///< outside the time window, or the other Galileo message
  std::uint32_t malformed = 0;   ///< truncated, unparsable or out-of-range values
};

struct RinexNavStats {
  RinexNavSystemStats system[kNumNavSystems];
  const RinexNavSystemStats& operator[](NavSystem s) const { return system[static_cast<std::size_t>(s)]; }
  RinexNavSystemStats& operator[](NavSystem s) { return system[static_cast<std::size_t>(s)]; }

  std::uint32_t lines = 0;            ///< lines fed, header included
  std::uint32_t skipped_sbas = 0;     ///< S records: SBAS orbits are not used
  std::uint32_t skipped_navic = 0;    ///< I records: NavIC has no decoder or store rows
  std::uint32_t unknown_system = 0;   ///< records starting with no RINEX 3 system letter
  std::uint32_t stray_lines = 0;      ///< continuation lines outside any record
  std::uint32_t header_errors = 0;    ///< header lines with unparsable numbers (line ignored)
  std::uint32_t malformed = 0;        ///< every malformed record: per-system + unknown + stray
  std::uint32_t first_error_line = 0;  ///< 1-based line of the first error, 0 when none
  Status first_error = Status::Ok;     ///< what that error was
  double version = 0;                  ///< from RINEX VERSION / TYPE
  /// With a centre: the smallest |toe − centre| [s] of any record, in the window or not
  /// (infinity when none); a file more than a day away is another day's.
  double nearest_toe_s = 1e300;
  bool header_complete = false;        ///< END OF HEADER seen
};

class RinexNavReader {
 public:
  explicit RinexNavReader(const RinexNavOptions& options = RinexNavOptions{}) : options_(options) {}

  /// One line of the file, without or with its line terminator (\n, \r\n).
  /// @return Ok; InvalidArgument when this line made a header line or record malformed (counted,
  ///         the record is dropped); BadLength for a line over kRinexLineChars columns (its record
  ///         is dropped); UnsupportedVersion when the header is not RINEX 3 navigation data (this
  ///         and every later line are ignored).
  [[nodiscard]] Status feed_line(const char* line, std::size_t len, EphemerisStore& store);

  /// End of file: completes or counts the pending record, then gives the store the header's
  /// ionosphere (Klobuchar, NeQuick) and UTC parameters — with a centre only when a record lies
  /// within kSameDay_s of it (another day's file leaves the current ones alone), with a window
  /// only when a record lies in it.
  /// @return Ok; NeedMoreData when END OF HEADER never came; UnsupportedVersion as above.
  ///         Malformed records are reported in stats(), not here.
  [[nodiscard]] Status finish(EphemerisStore& store);

  const RinexNavStats& stats() const { return stats_; }

 private:
  struct KlobucharHalf {
    double v[4] = {0, 0, 0, 0};
    bool seen = false;
  };
  struct TimeCorr {
    double A0 = 0, A1 = 0;
    std::uint32_t tot = 0;
    std::uint16_t week = 0;
    bool seen = false;
  };

  Status header_line(const char* line, std::size_t len, std::uint32_t no, EphemerisStore& store);
  void end_of_header(EphemerisStore& store);
  bool covers_the_window() const;
  void apply_header(EphemerisStore& store);
  Status begin_record(const char* line, std::size_t len, std::uint32_t no, bool too_long);
  Status close_record(EphemerisStore& store);
  bool parse_orbit(double* v, std::uint32_t& bad_line) const;
  Status convert_kepler(EphemerisStore& store);
  Status convert_glonass(EphemerisStore& store);
  void count_result(NavSystem sys, StoreResult r);
  Status error(Status s, std::uint32_t line_no);
  Status malformed(NavSystem sys, std::uint32_t line_no, Status s);
  bool in_window(double toe_gps_s, NavSystem sys);  ///< also tracks stats_.nearest_toe_s

  RinexNavOptions options_;
  RinexNavStats stats_;

  bool unsupported_ = false;
  KlobucharHalf gps_a_, gps_b_, bds_a_, bds_b_;
  NequickParams nequick_;
  TimeCorr gput_, gaut_;
  int leap_s_ = 0, leap_future_s_ = 0, leap_week_ = 0, leap_day_ = 0;
  bool have_leap_ = false;
  int glo_leap_s_ = 18;       ///< GPS-UTC used for GLONASS epochs, fixed at END OF HEADER
  bool leap_is_bdt_ = false;  ///< LEAP SECONDS given as BDT-UTC
  char file_system_ = ' ';    ///< RINEX VERSION / TYPE satellite system (M = mixed)

  // The record being collected.
  char lines_[kRinexMaxRecordLines][kRinexLineChars + 1] = {};
  std::uint32_t line_no_[kRinexMaxRecordLines] = {};
  std::size_t n_lines_ = 0;   ///< lines held; 0 = no record open
  std::size_t expected_ = 0;  ///< lines of the open record
  char sys_ = ' ';
  bool skipping_ = false;  ///< discarding the continuation lines of a skipped or bad record
};

/// Reads a whole RINEX 3 navigation file with std::fopen/fgets (host convenience; not for the
/// per-epoch path). `stats` may be nullptr.
/// @return InvalidArgument when the file cannot be opened, else as RinexNavReader::finish().
[[nodiscard]] Status load_rinex_nav_file(const char* path, EphemerisStore& store, RinexNavStats* stats,
                                         const RinexNavOptions& options = RinexNavOptions{});

}  // namespace skyvis::nav
