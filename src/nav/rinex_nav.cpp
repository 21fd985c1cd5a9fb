// SPDX-License-Identifier: BSD-3-Clause
/// @brief RINEX 3 navigation reader (RINEX 3.05 §5.4, Tables A5-A14); see rinex_nav.hpp.
#include "skyvis/nav/rinex_nav.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "skyvis/nav/nav_bits.hpp"
#include "skyvis/nav/sat_state.hpp"

namespace skyvis::nav {

namespace {

constexpr std::uint8_t kGnssGps = 0, kGnssGalileo = 2, kGnssBeidou = 3, kGnssQzss = 5;
constexpr double kWeek_s = 604800.0;
constexpr double kDay_s = 86400.0;
constexpr long kDaysUnixToGpsEpoch = 3657;   ///< 1970-01-01 → 1980-01-06
constexpr long kDaysGpsEpochTo1996 = 5839;   ///< → 1996-01-01, start of GLONASS interval N4 = 1
constexpr double kMoscowOffset_s = 10800.0;  ///< UTC(SU) + 3 h (GLONASS ICD 5.1 §3.3.3)
constexpr int kBdtMinusUtcToGps_s = 14;      ///< GPS-UTC = BDT-UTC + 14 s (BDS-SIS-ICD §4.2)

/// Days from 1970-01-01 of a Gregorian date (H. Hinnant, "chrono-Compatible Low-Level Date
/// Algorithms", days_from_civil).
long days_from_civil(long y, long m, long d) {
  y -= m <= 2 ? 1 : 0;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

/// Columns [col, col + width) of a line, blanks trimmed (empty past the end of the line).
struct Field {
  const char* p;
  std::size_t n;
};

Field field_at(const char* line, std::size_t len, std::size_t col, std::size_t width) {
  if (col >= len) return {line, 0};
  std::size_t end = col + width < len ? col + width : len;
  while (col < end && line[col] == ' ') ++col;
  while (end > col && line[end - 1] == ' ') --end;
  return {line + col, end - col};
}

bool field_is(Field f, const char* s) { return f.n == std::strlen(s) && std::memcmp(f.p, s, f.n) == 0; }

/// Fortran real with a D or E exponent. Blank is 0: RINEX 3.05 §5.4 writes unknown or spare
/// parameters as blank or zero.
bool parse_real(Field f, double& out) {
  out = 0.0;
  if (f.n == 0) return true;
  char buf[32];
  if (f.n >= sizeof buf) return false;
  for (std::size_t i = 0; i < f.n; ++i) {
    char c = f.p[i];
    if (c == 'D' || c == 'd') c = 'E';
    const bool ok = (c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.' || c == 'E' || c == 'e';
    if (!ok) return false;  // also keeps strtod away from "inf", "nan" and hex floats
    buf[i] = c;
  }
  buf[f.n] = '\0';
  char* end = nullptr;
  out = std::strtod(buf, &end);
  // Beyond ±1e30 no broadcast parameter lies; it would also overflow the float fields.
  return end == buf + f.n && std::isfinite(out) && std::fabs(out) < 1e30;
}

/// Integer field; `present` is false for a blank one.
bool parse_int(Field f, long& out, bool& present) {
  out = 0;
  present = f.n > 0;
  std::size_t i = 0;
  const bool neg = f.n > 0 && f.p[0] == '-';
  if (f.n > 0 && (f.p[0] == '-' || f.p[0] == '+')) i = 1;
  if (present && i == f.n) return false;
  for (; i < f.n; ++i) {
    if (f.p[i] < '0' || f.p[i] > '9' || out > 100000000) return false;
    out = out * 10 + (f.p[i] - '0');
  }
  if (neg) out = -out;
  return true;
}

bool required_int(Field f, long lo, long hi, long& out) {
  bool present = false;
  return parse_int(f, out, present) && present && out >= lo && out <= hi;
}

/// A count or flag written as a real ("1.100000000000D+02"): integral and within [lo, hi].
bool as_int(double v, long lo, long hi, long& out) {
  if (!(v == std::floor(v)) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) return false;
  out = static_cast<long>(v);
  return true;
}

bool system_of_letter(char c, NavSystem& out) {
  switch (c) {
    case 'G': out = NavSystem::Gps; return true;
    case 'J': out = NavSystem::Qzss; return true;
    case 'E': out = NavSystem::Galileo; return true;
    case 'C': out = NavSystem::BeiDou; return true;
    case 'R': out = NavSystem::Glonass; return true;
    default: return false;
  }
}

/// SV number and epoch of a record's first line: A1,I2.2,1X,I4,5(1X,I2.2) (RINEX 3.05 Table A6).
struct SvEpoch {
  long prn = 0;
  long y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  /// Seconds since 1980-01-06 00:00 of this calendar epoch, in whatever scale it is written.
  double seconds_on_gps_grid() const {
    return static_cast<double>(days_from_civil(y, mo, d) - kDaysUnixToGpsEpoch) * kDay_s +
           static_cast<double>(h * 3600 + mi * 60 + s);
  }
};

bool parse_sv_epoch(const char* l, std::size_t len, SvEpoch& e) {
  return required_int(field_at(l, len, 1, 2), 1, 99, e.prn) &&
         required_int(field_at(l, len, 4, 4), 1980, 2200, e.y) &&
         required_int(field_at(l, len, 9, 2), 1, 12, e.mo) &&
         required_int(field_at(l, len, 12, 2), 1, 31, e.d) &&
         required_int(field_at(l, len, 15, 2), 0, 23, e.h) &&
         required_int(field_at(l, len, 18, 2), 0, 59, e.mi) &&
         required_int(field_at(l, len, 21, 2), 0, 59, e.s);
}

/// RINEX "SV accuracy" [m] → URA index: the upper bounds of IS-GPS-200 §20.3.3.3.1.3 (BDS URAI,
/// BDS-SIS-ICD §5.2.4.5, uses the same table). Writers print the nominal value (RTKLIB 2.0 m
/// for index 0) or the bound (2.4 m); both land in the right bin.
std::uint16_t ura_index(double m) {
  static constexpr double kUpper_m[15] = {2.4, 3.4, 4.85, 6.85, 9.65, 13.65, 24.0, 48.0,
                                          96.0, 192.0, 384.0, 768.0, 1536.0, 3072.0, 6144.0};
  if (m < 0.0) return 15;  // negative: no accuracy prediction
  for (std::uint16_t i = 0; i < 15; ++i) {
    if (m <= kUpper_m[i]) return i;
  }
  return 15;
}

/// RINEX SISA [m] → SISA index (Galileo OS SIS ICD §5.1.12, Table 89); 255 = NAPA (RINEX -1).
std::uint16_t sisa_index(double m) {
  if (m < 0.0 || m > 6.0) return 255;
  if (m < 0.5) return static_cast<std::uint16_t>(std::lround(m / 0.01));
  if (m < 1.0) return static_cast<std::uint16_t>(50 + std::lround((m - 0.5) / 0.02));
  if (m < 2.0) return static_cast<std::uint16_t>(75 + std::lround((m - 1.0) / 0.04));
  return static_cast<std::uint16_t>(100 + std::lround((m - 2.0) / 0.16));
}

/// Fit interval [h] in the decoders' convention (gps_lnav.cpp): RINEX GPS gives hours, QZSS the
/// fit flag (RINEX 3.05 Table A8); some GPS writers also give the flag. 0 = flag 0 (4 h GPS,
/// 2 h QZSS, IS-QZSS-PNT §5.2.2.2.4); 1 = flag 1, hours from IODC (IS-GPS-200 Table 20-XII).
double fit_interval_h(bool qzss, double v, unsigned iodc) {
  if (v == 0.0) return qzss ? 2.0 : 4.0;
  if (v != 1.0) return v;
  if (iodc >= 240 && iodc <= 247) return 8.0;
  if ((iodc >= 248 && iodc <= 255) || iodc == 496) return 14.0;
  if ((iodc >= 497 && iodc <= 503) || (iodc >= 1021 && iodc <= 1023)) return 26.0;
  return 6.0;
}

/// RINEX transmission times may be negative or beyond the week (relative to the week field).
std::uint32_t seconds_of_week(double t_s) {
  const double sow = t_s - std::floor(t_s / kWeek_s) * kWeek_s;
  return static_cast<std::uint32_t>(sow);
}

/// Week fields are checked modulo 1024: writers give the week of toe or of transmission
/// (±1 at a crossover), and for Galileo GPS-aligned or GST weeks (1024 apart).
bool week_field_ok(double field, std::int32_t week) {
  long w = 0;
  if (!as_int(field, 0, 100000, w)) return false;
  const long d = ((w - week) % 1024 + 1024) % 1024;
  return d == 0 || d == 1 || d == 1023;
}

}  // namespace

Status RinexNavReader::error(Status s, std::uint32_t line_no) {
  if (stats_.first_error == Status::Ok) {
    stats_.first_error = s;
    stats_.first_error_line = line_no;
  }
  return s;
}

Status RinexNavReader::malformed(NavSystem sys, std::uint32_t line_no, Status s) {
  ++stats_[sys].malformed;
  ++stats_.malformed;
  return error(s, line_no);
}

bool RinexNavReader::in_window(double toe_gps_s, NavSystem sys) {
  if (options_.centre.week != 0) {
    const double c = static_cast<double>(options_.centre.week) * kWeek_s + options_.centre.tow_s;
    const double off = std::fabs(toe_gps_s - c);
    if (off < stats_.nearest_toe_s) stats_.nearest_toe_s = off;
    if (off > options_.half_width_s[static_cast<std::size_t>(sys)]) return false;
  }
  if (options_.window_end.week == 0) return true;
  const double start = static_cast<double>(options_.window_start.week) * kWeek_s + options_.window_start.tow_s;
  const double end = static_cast<double>(options_.window_end.week) * kWeek_s + options_.window_end.tow_s;
  return toe_gps_s >= start && toe_gps_s <= end;
}

void RinexNavReader::count_result(NavSystem sys, StoreResult r) {
  RinexNavSystemStats& c = stats_[sys];
  switch (r) {
    case StoreResult::Stored: ++c.stored; break;
    case StoreResult::Duplicate: ++c.duplicates; break;
    case StoreResult::Older: ++c.older; break;
    case StoreResult::Rejected: ++c.rejected; break;
  }
}

Status RinexNavReader::feed_line(const char* line, std::size_t len, EphemerisStore& store) {
  const std::uint32_t no = ++stats_.lines;
  if (line == nullptr) len = 0;
  while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r')) --len;
  if (unsupported_) return Status::UnsupportedVersion;
  if (!stats_.header_complete) return header_line(line, len, no, store);

  while (len > 0 && line[len - 1] == ' ') --len;
  if (len == 0) return Status::Ok;  // blank lines carry nothing (some writers end with one)
  const bool too_long = len > kRinexLineChars;

  if (line[0] != ' ') {  // a new record: the open one ends here, complete or not
    const Status closed = n_lines_ > 0 ? close_record(store) : Status::Ok;
    skipping_ = false;
    const Status begun = begin_record(line, len, no, too_long);
    return begun != Status::Ok ? begun : closed;
  }
  if (skipping_) return Status::Ok;  // the rest of a skipped or already counted record
  if (n_lines_ == 0) {
    ++stats_.stray_lines;
    ++stats_.malformed;
    return error(Status::InvalidArgument, no);
  }
  NavSystem sys = NavSystem::Gps;
  (void)system_of_letter(sys_, sys);
  if (too_long) {
    n_lines_ = 0;
    skipping_ = true;
    return malformed(sys, no, Status::BadLength);
  }
  std::memcpy(lines_[n_lines_], line, len);
  lines_[n_lines_][len] = '\0';
  line_no_[n_lines_] = no;
  if (++n_lines_ == expected_) return close_record(store);
  return Status::Ok;
}

Status RinexNavReader::begin_record(const char* line, std::size_t len, std::uint32_t no, bool too_long) {
  sys_ = line[0];
  NavSystem sys;
  if (sys_ == 'S' || sys_ == 'I') {
    ++(sys_ == 'S' ? stats_.skipped_sbas : stats_.skipped_navic);
    skipping_ = true;
    return Status::Ok;
  }
  if (!system_of_letter(sys_, sys)) {
    ++stats_.unknown_system;
    ++stats_.malformed;
    skipping_ = true;
    return error(Status::InvalidArgument, no);
  }
  ++stats_[sys].records;
  if (too_long) {
    skipping_ = true;
    return malformed(sys, no, Status::BadLength);
  }
  // RINEX 3.05 added a fifth GLONASS line (Table A11: status, Δτn, F_T, health flags).
  expected_ = sys == NavSystem::Glonass ? (stats_.version >= 3.045 ? 5 : 4) : kRinexMaxRecordLines;
  std::memcpy(lines_[0], line, len);
  lines_[0][len] = '\0';
  line_no_[0] = no;
  n_lines_ = 1;
  return Status::Ok;
}

Status RinexNavReader::finish(EphemerisStore& store) {
  if (unsupported_) return Status::UnsupportedVersion;
  if (!stats_.header_complete) return Status::NeedMoreData;
  if (n_lines_ > 0) (void)close_record(store);
  skipping_ = false;
  apply_header(store);
  return Status::Ok;
}

Status RinexNavReader::close_record(EphemerisStore& store) {
  const std::size_t n = n_lines_;
  n_lines_ = 0;
  NavSystem sys = NavSystem::Gps;
  (void)system_of_letter(sys_, sys);
  if (n < expected_) return malformed(sys, line_no_[0], Status::InvalidArgument);  // truncated
  return sys == NavSystem::Glonass ? convert_glonass(store) : convert_kepler(store);
}

bool RinexNavReader::parse_orbit(double* v, std::uint32_t& bad_line) const {
  // First line: 3 × D19.12 from column 23; broadcast-orbit lines: 4X, 4 × D19.12.
  std::size_t k = 0;
  for (std::size_t i = 0; i < expected_; ++i) {
    const std::size_t len = std::strlen(lines_[i]);
    const std::size_t first_col = i == 0 ? 23 : 4;
    for (std::size_t j = 0; j < (i == 0 ? 3u : 4u); ++j, ++k) {
      if (!parse_real(field_at(lines_[i], len, first_col + 19 * j, 19), v[k])) {
        bad_line = line_no_[i];
        return false;
      }
    }
  }
  return true;
}

// RINEX 3.05 Tables A6 (GPS), A8 (QZSS), A10 (Galileo), A12 (BeiDou): value k below is the
// k-th number of the record (0-2 on the epoch line, then four per broadcast-orbit line).
Status RinexNavReader::convert_kepler(EphemerisStore& store) {
  NavSystem sys = NavSystem::Gps;
  (void)system_of_letter(sys_, sys);
  double v[3 + 4 * (kRinexMaxRecordLines - 1)];
  std::uint32_t bad_line = 0;
  if (!parse_orbit(v, bad_line)) return malformed(sys, bad_line, Status::InvalidArgument);
  // Line of value k, for messages about a value out of range.
  auto bad = [&](std::size_t k) {
    return malformed(sys, line_no_[k < 3 ? 0 : 1 + (k - 3) / 4], Status::InvalidArgument);
  };
  SvEpoch ep;
  if (!parse_sv_epoch(lines_[0], std::strlen(lines_[0]), ep)) return bad(0);

  const bool gal = sys == NavSystem::Galileo, bds = sys == NavSystem::BeiDou;
  const bool qzss = sys == NavSystem::Qzss;
  bool other_message = false;  // a Galileo record of the message not loaded
  KeplerEphemeris e;
  e.gnss_id = gal ? kGnssGalileo : bds ? kGnssBeidou : qzss ? kGnssQzss : kGnssGps;
  e.sv_id = static_cast<std::uint8_t>(ep.prn);  // QZSS Jnn = PRN 192 + nn = u-blox svId nn

  // The epoch is toc in the system's own scale (GPST, GST or BDT), written as a calendar date;
  // GST and BDT weeks start on GPS week boundaries, 1024 and 1356 weeks after GPS week 0.
  const double toc_grid_s = ep.seconds_on_gps_grid();
  const double grid_week = std::floor(toc_grid_s / kWeek_s);
  const std::int32_t week_offset = gal ? kGstWeekOffset : bds ? kBdtWeekOffset : 0;
  const std::int32_t toc_week = static_cast<std::int32_t>(grid_week) - week_offset;
  if (toc_week <= 0) return bad(0);
  e.toc_week = static_cast<std::uint16_t>(toc_week);
  e.toc_s = toc_grid_s - grid_week * kWeek_s;
  e.af0 = v[0];
  e.af1 = static_cast<float>(v[1]);
  e.af2 = static_cast<float>(v[2]);

  long iode = 0;
  if (!as_int(v[3], 0, gal ? 1023 : bds ? 31 : 255, iode)) return bad(3);
  e.iode = static_cast<std::uint16_t>(iode);
  e.Crs = static_cast<float>(v[4]);
  e.deltaN = v[5];
  e.M0 = v[6];
  e.Cuc = static_cast<float>(v[7]);
  e.e = v[8];
  e.Cus = static_cast<float>(v[9]);
  e.sqrtA = v[10];
  e.toe_s = v[11];
  e.Cic = static_cast<float>(v[12]);
  e.OMEGA0 = v[13];
  e.Cis = static_cast<float>(v[14]);
  e.i0 = v[15];
  e.Crc = static_cast<float>(v[16]);
  e.omega = v[17];
  e.OMEGADOT = v[18];
  e.IDOT = v[19];
  if (!(e.e >= 0.0 && e.e < 1.0)) return bad(8);
  if (!(e.sqrtA > 0.0 && e.sqrtA < 10000.0)) return bad(10);  // < 1e8 m: no GNSS orbit is larger
  if (!(e.toe_s >= 0.0 && e.toe_s < kWeek_s)) return bad(11);
  // toe and toc are hours apart at most, so toc's week dates toe (the ICDs' crossover rule).
  e.week = static_cast<std::uint16_t>(week_near(toc_week, e.toc_s, e.toe_s));
  if (!week_field_ok(v[21], e.week)) return bad(21);

  e.accuracy_index = gal ? sisa_index(v[23]) : ura_index(v[23]);
  long health = 0;
  if (!as_int(v[24], 0, gal ? 511 : bds ? 1 : 63, health)) return bad(24);  // 9 bits, SatH1, 6 bits
  e.health = static_cast<std::uint16_t>(health);
  e.tgd_s[0] = v[25];  // GPS/QZSS TGD, Galileo BGD(E1,E5a), BDS TGD1
  e.tow_received_s = seconds_of_week(v[27]);

  if (gal) {
    long ds = 0;
    if (!as_int(v[20], 0, 1023, ds)) return bad(20);
    // Data sources: bit 0 I/NAV E1-B, 1 F/NAV E5a-I, 2 I/NAV E5b-I; bits 8/9 clock for
    // E5a,E1 / E5b,E1. Writers that leave bits 0-2 empty still set 8 or 9.
    const bool fnav = (ds & 0x7) != 0 ? ((ds & 0x2) != 0 && (ds & 0x5) == 0) : (ds & 0x100) != 0;
    const long inav_bits = ds & 0x5;
    e.data_source = static_cast<std::uint8_t>(fnav ? 0x2 : (inav_bits != 0 ? inav_bits : 0x1));
    e.tgd_s[1] = v[26];  // BGD(E1,E5b)
    e.iodc = e.iode;
    e.fit_interval_h = 4.0;
    other_message = fnav != (options_.galileo == GalileoNavMessage::Fnav);  // skipped below
  } else if (bds) {
    long aodc = 0;
    if (!as_int(v[28], 0, 31, aodc)) return bad(28);
    e.iodc = static_cast<std::uint16_t>(aodc);
    e.tgd_s[1] = v[26];  // TGD2 (B2I)
    e.fit_interval_h = 1.0;
    e.data_source = is_bds_geo(e.sv_id) ? 2 : 1;  // GEOs broadcast D2 (BDS-SIS-ICD §3.1)
  } else {
    long iodc = 0;
    if (!as_int(v[26], 0, 1023, iodc)) return bad(26);
    e.iodc = static_cast<std::uint16_t>(iodc);
    e.fit_interval_h = static_cast<float>(fit_interval_h(qzss, v[28], e.iodc));
    if (!(e.fit_interval_h > 0.0)) return bad(28);
  }
  e.valid = true;

  double toe_gps_s = static_cast<double>(e.week + week_offset) * kWeek_s + e.toe_s;
  if (bds) toe_gps_s -= kBdtMinusGpst_s;
  // in_window first: the other Galileo message still dates the file (nearest_toe_s).
  if (!in_window(toe_gps_s, sys) || other_message) {
    ++stats_[sys].skipped;
    return Status::Ok;
  }
  count_result(sys, store.update(e));
  return Status::Ok;
}

// RINEX 3.05 Table A11 (3.04 Table A10): -TauN, +GammaN, frame time; X, Xdot, Xacc, health;
// Y, Ydot, Yacc, frequency number; Z, Zdot, Zacc, age; (3.05) status, Δτn, F_T, health flags.
// Positions in km. The epoch is toe = tb in UTC (GLONASS ICD 5.1 §3.3.3: UTC(SU) + 3 h).
Status RinexNavReader::convert_glonass(EphemerisStore& store) {
  const NavSystem sys = NavSystem::Glonass;
  double v[3 + 4 * 4] = {};
  std::uint32_t bad_line = 0;
  if (!parse_orbit(v, bad_line)) return malformed(sys, bad_line, Status::InvalidArgument);
  auto bad = [&](std::size_t k) {
    return malformed(sys, line_no_[k < 3 ? 0 : 1 + (k - 3) / 4], Status::InvalidArgument);
  };
  SvEpoch ep;
  if (!parse_sv_epoch(lines_[0], std::strlen(lines_[0]), ep)) return bad(0);

  GlonassEphemeris e;
  e.sv_id = static_cast<std::uint8_t>(ep.prn);
  // tb lies on the 15 min grid; RTKLIB rounds the epoch to it the same way.
  const double toe_utc_s = std::floor(ep.seconds_on_gps_grid() / 900.0 + 0.5) * 900.0;
  const double leap_s = static_cast<double>(glo_leap_s_);
  const double toe_gps_s = toe_utc_s + leap_s;
  const double week = std::floor(toe_gps_s / kWeek_s);
  if (!(week >= 0.0 && week < 65536.0)) return bad(0);  // before 1980 or beyond the week field
  e.week = static_cast<std::uint16_t>(week);
  e.toe_s = toe_gps_s - week * kWeek_s;
  e.tb = static_cast<std::uint16_t>(std::fmod(toe_utc_s + kMoscowOffset_s, kDay_s) / 900.0);
  e.iode = e.tb;  // as glo_strings.cpp and RTKLIB

  // Frame time: seconds of the UTC week (version 2 writers gave the time of day). Taken as a
  // time of day within half a day of toe, as RTKLIB does, so either form dates the same frame.
  const double tod_s = v[2] - std::floor(v[2] / kDay_s) * kDay_s;
  double tof_utc_s = std::floor(toe_utc_s / kDay_s) * kDay_s + tod_s;
  if (tof_utc_s > toe_utc_s + kDay_s / 2) tof_utc_s -= kDay_s;
  if (tof_utc_s < toe_utc_s - kDay_s / 2) tof_utc_s += kDay_s;
  e.tof_s = tof_utc_s + leap_s - week * kWeek_s;  // may be < 0 or >= 604800, as glo_strings.cpp

  e.tau_n_s = -v[0];  // RINEX gives the clock bias -TauN
  e.gamma_n = v[1];
  for (std::size_t i = 0; i < 3; ++i) {
    e.pos_m[i] = v[3 + 4 * i] * 1e3;
    e.vel_m_s[i] = v[4 + 4 * i] * 1e3;
    e.acc_m_s2[i] = v[5 + 4 * i] * 1e3;
  }
  const double r_m = std::sqrt(e.pos_m[0] * e.pos_m[0] + e.pos_m[1] * e.pos_m[1] + e.pos_m[2] * e.pos_m[2]);
  if (!(r_m > 1.0e7 && r_m < 1.0e8)) return bad(3);  // GLONASS orbits are ~2.55e7 m (km/m mix-ups)

  long health = 0, freq = 0, age = 0;
  if (!as_int(v[6], 0, 255, health)) return bad(6);
  if (!as_int(v[10], -7, 255, freq)) return bad(10);
  if (freq > 128) freq -= 256;  // some receivers write the channel as an unsigned byte (RTKLIB)
  if (freq > 6) return bad(10);
  if (!as_int(v[14], 0, 31, age)) return bad(14);
  e.freq_num = static_cast<std::int8_t>(freq);
  e.age_days = static_cast<std::uint8_t>(age);
  // RINEX 3.05: health = MSB of Bn (0/1); the other Bn bits are not in the file.
  e.Bn = static_cast<std::uint8_t>(health != 0 ? 4 : 0);
  if (expected_ >= 5) {
    // Δτn = .999999999999E+09 when unknown; health flags bit 0 = l_n of string 3 (as RTKLIB
    // demo5 reads them). Status flags are not kept.
    if (std::fabs(v[16]) < 1.0) e.delta_tau_n_s = v[16];
    long ft = 0, flags = 0;
    if (as_int(v[17], 0, 15, ft)) e.FT = static_cast<std::uint8_t>(ft);
    if (!as_int(v[18], 0, 15, flags)) return bad(18);
    e.ln = static_cast<std::uint8_t>(flags & 1);
  }
  e.health = static_cast<std::uint8_t>(((e.Bn >> 2) & 1u) | (e.ln << 1));

  // NT / N4 of the frame's Moscow date (ICD 5.1 §4.4), the inverse of glo_strings.cpp.
  const long mt_day = static_cast<long>(std::floor((tof_utc_s + kMoscowOffset_s) / kDay_s)) - kDaysGpsEpochTo1996;
  if (mt_day < 0) return bad(0);
  e.N4 = static_cast<std::uint8_t>(mt_day / 1461 + 1);
  e.NT = static_cast<std::uint16_t>(mt_day % 1461 + 1);
  e.valid = true;

  if (!in_window(week * kWeek_s + e.toe_s, sys)) {
    ++stats_[sys].skipped;
    return Status::Ok;
  }
  count_result(sys, store.update(e));
  return Status::Ok;
}

// Header labels of RINEX 3.05 Table A5 (columns 61-80); unknown labels are ignored.
Status RinexNavReader::header_line(const char* line, std::size_t len, std::uint32_t no,
                                   EphemerisStore& store) {
  const Field label = field_at(line, len, 60, 20);
  if (field_is(label, "RINEX VERSION / TYPE")) {
    double version = 0;
    const bool ok = parse_real(field_at(line, len, 0, 9), version) && version >= 3.0 && version < 4.0 &&
                    len > 20 && line[20] == 'N';
    stats_.version = version;
    file_system_ = len > 40 ? line[40] : ' ';
    if (!ok) {
      unsupported_ = true;  // RINEX 2 and 4 records are laid out differently
      return error(Status::UnsupportedVersion, no);
    }
    return Status::Ok;
  }
  if (stats_.version == 0.0) {  // the version line must come first (RINEX 3.05 §5.1)
    unsupported_ = true;
    return error(Status::UnsupportedVersion, no);
  }
  auto header_error = [&]() {
    ++stats_.header_errors;
    return error(Status::InvalidArgument, no);
  };
  if (field_is(label, "END OF HEADER")) {
    end_of_header(store);
    return Status::Ok;
  }
  if (field_is(label, "IONOSPHERIC CORR")) {
    // A4,1X,4D12.4 (then a time mark and SV id, not used).
    double c[4];
    for (std::size_t i = 0; i < 4; ++i) {
      if (!parse_real(field_at(line, len, 5 + 12 * i, 12), c[i])) return header_error();
    }
    const Field id = field_at(line, len, 0, 4);
    KlobucharHalf* half = field_is(id, "GPSA")   ? &gps_a_
                          : field_is(id, "GPSB") ? &gps_b_
                          : field_is(id, "BDSA") ? &bds_a_
                          : field_is(id, "BDSB") ? &bds_b_
                                                 : nullptr;
    if (half != nullptr) {
      for (std::size_t i = 0; i < 4; ++i) half->v[i] = c[i];
      half->seen = true;
    } else if (field_is(id, "GAL")) {
      for (std::size_t i = 0; i < 3; ++i) nequick_.ai[i] = c[i];
      nequick_.valid = true;  // RINEX has no storm flags: 0
    }
    return Status::Ok;
  }
  if (field_is(label, "TIME SYSTEM CORR")) {
    // A4,1X,D17.10,D16.9,I7,I5: a0 [s], a1 [s/s], reference time T [s], week W.
    const Field id = field_at(line, len, 0, 4);
    TimeCorr* tc = field_is(id, "GPUT") ? &gput_ : field_is(id, "GAUT") ? &gaut_ : nullptr;
    if (tc == nullptr) return Status::Ok;  // GLUT, BDUT, GPGA, ...: no place in the store
    long tot = 0, week = 0;
    if (!parse_real(field_at(line, len, 5, 17), tc->A0) || !parse_real(field_at(line, len, 22, 16), tc->A1) ||
        !required_int(field_at(line, len, 38, 7), 0, 604799, tot) ||
        !required_int(field_at(line, len, 45, 5), 0, 65535, week)) {
      tc->seen = false;
      return header_error();
    }
    tc->tot = static_cast<std::uint32_t>(tot);
    tc->week = static_cast<std::uint16_t>(week);
    tc->seen = true;
    return Status::Ok;
  }
  if (field_is(label, "LEAP SECONDS")) {
    // 4I6,A3: current, future/past ΔtLSF, WN_LSF, DN (the last three may be blank), system.
    long cur = 0, future = 0, week = 0, day = 0;
    bool have_cur = false, have_future = false, have_week = false, have_day = false;
    if (!parse_int(field_at(line, len, 0, 6), cur, have_cur) || !have_cur || cur < -100 || cur > 100 ||
        !parse_int(field_at(line, len, 6, 6), future, have_future) || future < -100 || future > 100 ||
        !parse_int(field_at(line, len, 12, 6), week, have_week) || week < 0 || week > 65535 ||
        !parse_int(field_at(line, len, 18, 6), day, have_day) || day < 0 || day > 7) {
      return header_error();
    }
    leap_s_ = static_cast<int>(cur);
    leap_future_s_ = static_cast<int>(have_future ? future : cur);
    leap_week_ = static_cast<int>(week);
    leap_day_ = static_cast<int>(day);
    // RINEX 3.04 marks BDT-UTC with "BDS"; 3.02 BeiDou-only writers (e.g. LgsRinex) give it
    // unmarked.
    leap_is_bdt_ = field_is(field_at(line, len, 24, 3), "BDS") || file_system_ == 'C';
    have_leap_ = true;
    return Status::Ok;
  }
  return Status::Ok;
}

void RinexNavReader::end_of_header(EphemerisStore&) {
  stats_.header_complete = true;
  const int to_gps = leap_is_bdt_ ? kBdtMinusUtcToGps_s : 0;
  glo_leap_s_ = have_leap_ ? leap_s_ + to_gps : options_.default_leap_s;
}

bool RinexNavReader::covers_the_window() const {
  if (options_.centre.week != 0) return stats_.nearest_toe_s <= kSameDay_s;
  if (options_.window_end.week == 0) return true;  // no window: every set
  for (const RinexNavSystemStats& s : stats_.system)
    if (s.records > s.skipped + s.malformed + s.rejected) return true;  // a record of this time
  return false;
}

void RinexNavReader::apply_header(EphemerisStore& store) {
  // The header's ionosphere and UTC parameters are the file's day: a file that holds no
  // record of the time loaded (another day's) must not replace the current ones.
  if (!covers_the_window()) return;
  const int to_gps = leap_is_bdt_ ? kBdtMinusUtcToGps_s : 0;
  auto set_klobuchar = [](const KlobucharHalf& a, const KlobucharHalf& b, KlobucharParams& k) {
    for (std::size_t i = 0; i < 4; ++i) {
      k.alpha[i] = a.v[i];
      k.beta[i] = b.v[i];
    }
    k.valid = a.seen && b.seen;
    return k.valid;
  };
  KlobucharParams k;
  if (set_klobuchar(gps_a_, gps_b_, k)) store.set_klobuchar_gps(k);
  if (set_klobuchar(bds_a_, bds_b_, k)) store.set_klobuchar_bds(k);
  if (nequick_.valid) store.set_nequick(nequick_);
  // UTC parameters need the leap seconds as well; without them the set would be 18 s off.
  if (!have_leap_) return;
  // WN_LSF is a GPS week, or a BDT week when the line is BDT's; DN 0-6 (BDS) vs 1-7 (GPS).
  const int wnlsf_gps = leap_week_ != 0 ? leap_week_ + (leap_is_bdt_ ? kBdtWeekOffset : 0) : 0;
  const int dn = leap_day_ + (leap_is_bdt_ && leap_week_ != 0 ? 1 : 0);
  auto utc_from = [&](const TimeCorr& tc, int week_offset) {
    UtcParams u;
    u.A0 = tc.A0;
    u.A1 = tc.A1;
    u.tot = tc.tot;
    u.WNt = static_cast<std::uint16_t>(tc.week >= week_offset ? tc.week - week_offset : tc.week);
    u.dtLS = static_cast<std::int8_t>(leap_s_ + to_gps);
    u.dtLSF = static_cast<std::int8_t>(leap_future_s_ + to_gps);
    u.WNLSF = static_cast<std::uint16_t>(wnlsf_gps >= week_offset ? wnlsf_gps - week_offset : wnlsf_gps);
    u.DN = static_cast<std::uint8_t>(dn);
    u.valid = true;
    return u;
  };
  if (gput_.seen) store.set_utc_gps(utc_from(gput_, 0));
  // GAUT's W is a GPS week in RINEX 3 (continuous); a value below 1024 can only be a GST week.
  if (gaut_.seen) store.set_utc_galileo(utc_from(gaut_, kGstWeekOffset));
}

Status load_rinex_nav_file(const char* path, EphemerisStore& store, RinexNavStats* stats,
                           const RinexNavOptions& options) {
  if (stats != nullptr) *stats = RinexNavStats{};
  if (path == nullptr) return Status::InvalidArgument;
  std::FILE* f = std::fopen(path, "r");
  if (f == nullptr) return Status::InvalidArgument;
  RinexNavReader reader(options);
  char buf[128];  // longer than any RINEX line, so an over-long one is seen as such
  while (std::fgets(buf, sizeof buf, f) != nullptr) {
    const std::size_t n = std::strlen(buf);
    if (n == sizeof buf - 1 && buf[n - 1] != '\n') {
      int c;
      while ((c = std::fgetc(f)) != EOF && c != '\n') {
      }
    }
    (void)reader.feed_line(buf, n, store);
  }
  std::fclose(f);
  const Status s = reader.finish(store);
  if (stats != nullptr) *stats = reader.stats();
  return s;
}

}  // namespace skyvis::nav
