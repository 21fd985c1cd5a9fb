// SPDX-License-Identifier: BSD-3-Clause
/// @brief Ephemeris table with issue-of-data bookkeeping and time-based selection; see
///        ephemeris_store.hpp.
#include "skyvis/nav/ephemeris_store.hpp"

#include <cmath>

#include "skyvis/nav/gnss_time.hpp"

namespace skyvis::nav {

namespace {

/// A stored set this far ahead of a set just broadcast was mis-dated (EphemerisStore::Origin).
constexpr double kMisdatedAhead_s = 86400.0;

constexpr std::uint8_t kGnssGps = 0, kGnssGalileo = 2, kGnssBeidou = 3, kGnssQzss = 5, kGnssGlonass = 6;

/// Seconds between two (week, sow) instants of one time scale.
double diff_s(std::int32_t week_a, double sow_a, std::int32_t week_b, double sow_b) {
  return seconds_between(week_a, sow_a, week_b, sow_b);
}

/// Shifts the sets of a row down by one and puts `eph` first.
template <typename T>
void push_front(T* row, const T& eph) {
  for (std::size_t i = kEphSetsPerSat - 1; i > 0; --i) row[i] = row[i - 1];
  row[0] = eph;
}

template <typename T>
const T* nearest(const T* row, double t_week_s, double& dt_out) {
  const T* best = nullptr;
  double best_dt = 0;
  for (std::size_t i = 0; i < kEphSetsPerSat; ++i) {
    if (!row[i].valid) continue;
    const double dt = std::fabs(t_week_s - (static_cast<double>(row[i].week) * 604800.0 + row[i].toe_s));
    if (best == nullptr || dt < best_dt) {
      best = &row[i];
      best_dt = dt;
    }
  }
  dt_out = best_dt;
  return best;
}

}  // namespace

bool nav_system_of(std::uint8_t gnss_id, NavSystem& out) {
  switch (gnss_id) {
    case kGnssGps: out = NavSystem::Gps; return true;
    case kGnssGalileo: out = NavSystem::Galileo; return true;
    case kGnssBeidou: out = NavSystem::BeiDou; return true;
    case kGnssQzss: out = NavSystem::Qzss; return true;
    case kGnssGlonass: out = NavSystem::Glonass; return true;
    default: return false;
  }
}

bool count_sv_number(std::uint8_t sv_id, std::size_t capacity, std::uint8_t system_max, NavSystemCounters& cnt) {
  if (sv_id == 0 || sv_id > system_max) {
    ++cnt.malformed;
    return false;
  }
  if (sv_id > capacity) {
    ++cnt.over_capacity;
    return false;
  }
  return true;
}

void EphemerisStore::clear() {
  for (auto& e : gps_) e = KeplerEphemeris{};
  for (auto& e : qzss_) e = KeplerEphemeris{};
  for (auto& e : gal_) e = KeplerEphemeris{};
  for (auto& e : bds_) e = KeplerEphemeris{};
  for (auto& e : glo_) e = GlonassEphemeris{};
  klob_gps_ = klob_bds_ = KlobucharParams{};
  nequick_ = NequickParams{};
  utc_gps_ = utc_gal_ = UtcParams{};
}

void EphemerisStore::copy_sets_from(const EphemerisStore& other) {
  if (&other == this) return;
  const NavStats stats = stats_;
  const EphemerisLimits limits = limits_;
  *this = other;
  stats_ = stats;
  limits_ = limits;
}

namespace {
/// Copies each row of kEphSetsPerSat sets whose current set is invalid here and valid there;
/// returns the rows copied.
template <typename T, std::size_t N>
std::uint32_t copy_missing_rows(T (&to)[N], const T (&from)[N]) {
  std::uint32_t copied = 0;
  for (std::size_t i = 0; i < N; i += kEphSetsPerSat)
    if (!to[i].valid && from[i].valid) {
      for (std::size_t k = 0; k < kEphSetsPerSat; ++k) to[i + k] = from[i + k];
      ++copied;
    }
  return copied;
}
template <typename T>
void copy_if_missing(T& to, const T& from) {
  if (!to.valid && from.valid) to = from;
}
}  // namespace

void EphemerisStore::copy_missing_sets_from(const EphemerisStore& other) {
  if (&other == this) return;
  // Counted as stored: the summary's "ephemerides stored" then includes a first pass's sets.
  stats_[NavSystem::Gps].ephemerides_stored += copy_missing_rows(gps_, other.gps_);
  stats_[NavSystem::Qzss].ephemerides_stored += copy_missing_rows(qzss_, other.qzss_);
  stats_[NavSystem::Galileo].ephemerides_stored += copy_missing_rows(gal_, other.gal_);
  stats_[NavSystem::BeiDou].ephemerides_stored += copy_missing_rows(bds_, other.bds_);
  stats_[NavSystem::Glonass].ephemerides_stored += copy_missing_rows(glo_, other.glo_);
  copy_if_missing(klob_gps_, other.klob_gps_);
  copy_if_missing(klob_bds_, other.klob_bds_);
  copy_if_missing(nequick_, other.nequick_);
  copy_if_missing(utc_gps_, other.utc_gps_);
  copy_if_missing(utc_gal_, other.utc_gal_);
}

KeplerEphemeris* EphemerisStore::row(std::uint8_t gnss_id, std::uint8_t sv_id) {
  return const_cast<KeplerEphemeris*>(static_cast<const EphemerisStore*>(this)->row(gnss_id, sv_id));
}

const KeplerEphemeris* EphemerisStore::row(std::uint8_t gnss_id, std::uint8_t sv_id) const {
  if (sv_id == 0) return nullptr;
  const std::size_t i = sv_id - 1u;
  switch (gnss_id) {
    case kGnssGps: return i < kMaxGpsSats ? &gps_[i * kEphSetsPerSat] : nullptr;
    case kGnssQzss: return i < kMaxQzssSats ? &qzss_[i * kEphSetsPerSat] : nullptr;
    case kGnssGalileo: return i < kMaxGalileoSats ? &gal_[i * kEphSetsPerSat] : nullptr;
    case kGnssBeidou: return i < kMaxBeidouSats ? &bds_[i * kEphSetsPerSat] : nullptr;
    default: return nullptr;
  }
}

Status EphemerisStore::set_limits(const EphemerisLimits& limits) {
  const EphemerisLimits widest;
  const auto ok = [](double v, double max) { return v >= 0.0 && v <= max; };  // false for NaN
  if (!ok(limits.gps_min_half_fit_s, widest.gps_min_half_fit_s) ||
      !ok(limits.qzss_min_half_fit_s, widest.qzss_min_half_fit_s) ||
      !ok(limits.galileo_max_age_s, widest.galileo_max_age_s) ||
      !ok(limits.beidou_max_age_s, widest.beidou_max_age_s) ||
      !ok(limits.glonass_max_age_s, widest.glonass_max_age_s)) {
    return Status::InvalidArgument;
  }
  limits_ = limits;
  return Status::Ok;
}

StoreResult EphemerisStore::update(const KeplerEphemeris& eph, Origin origin) {
  KeplerEphemeris* r = row(eph.gnss_id, eph.sv_id);
  if (r == nullptr || !eph.valid) return StoreResult::Rejected;
  KeplerEphemeris& cur = r[0];
  if (cur.valid) {
    const double dt = diff_s(eph.week, eph.toe_s, cur.week, cur.toe_s);
    const bool same_issue = eph.iode == cur.iode && eph.iodc == cur.iodc;
    if (same_issue && dt == 0.0 && eph.toc_s == cur.toc_s) {
      cur.health = eph.health;  // health and source may change within one issue of data
      cur.data_source = static_cast<std::uint8_t>(cur.data_source | eph.data_source);
      return StoreResult::Duplicate;
    }
    if (dt < 0.0 && !(origin == Origin::Broadcast && dt < -kMisdatedAhead_s)) return StoreResult::Older;
  }
  push_front(r, eph);
  NavSystem sys;
  if (nav_system_of(eph.gnss_id, sys)) ++stats_[sys].ephemerides_stored;
  return StoreResult::Stored;
}

StoreResult EphemerisStore::update(const GlonassEphemeris& eph, Origin origin) {
  if (eph.sv_id == 0 || eph.sv_id > kMaxGlonassSats || !eph.valid) return StoreResult::Rejected;
  GlonassEphemeris* r = &glo_[(eph.sv_id - 1u) * kEphSetsPerSat];
  GlonassEphemeris& cur = r[0];
  if (cur.valid) {
    const double dt = diff_s(eph.week, eph.toe_s, cur.week, cur.toe_s);
    if (eph.iode == cur.iode && dt == 0.0) {
      cur.health = eph.health;
      cur.Bn = eph.Bn;
      cur.ln = eph.ln;
      return StoreResult::Duplicate;
    }
    if (dt < 0.0 && !(origin == Origin::Broadcast && dt < -kMisdatedAhead_s)) return StoreResult::Older;
  }
  push_front(r, eph);
  ++stats_[NavSystem::Glonass].ephemerides_stored;
  return StoreResult::Stored;
}

const KeplerEphemeris* EphemerisStore::latest(std::uint8_t gnss_id, std::uint8_t sv_id) const {
  const KeplerEphemeris* r = row(gnss_id, sv_id);
  return (r != nullptr && r[0].valid) ? r : nullptr;
}

const GlonassEphemeris* EphemerisStore::latest_glonass(std::uint8_t sv_id) const {
  if (sv_id == 0 || sv_id > kMaxGlonassSats) return nullptr;
  const GlonassEphemeris* r = &glo_[(sv_id - 1u) * kEphSetsPerSat];
  return r[0].valid ? r : nullptr;
}

double EphemerisStore::max_age_s(const KeplerEphemeris& eph) const {
  const double half_fit_s = eph.fit_interval_h * 1800.0;
  switch (eph.gnss_id) {
    case kGnssGps: return std::fmax(limits_.gps_min_half_fit_s, half_fit_s);
    case kGnssQzss: return std::fmax(limits_.qzss_min_half_fit_s, half_fit_s);
    case kGnssGalileo: return limits_.galileo_max_age_s;
    default: return limits_.beidou_max_age_s;
  }
}

Status EphemerisStore::select(std::uint8_t gnss_id, std::uint8_t sv_id, std::int32_t week, double tow_s,
                              const KeplerEphemeris*& out) const {
  out = nullptr;
  const KeplerEphemeris* r = row(gnss_id, sv_id);
  if (r == nullptr || !std::isfinite(tow_s)) return Status::InvalidArgument;
  const WeekTime t = to_system_time(GpsTime{week, tow_s}, gnss_id);
  double dt = 0;
  out = nearest(r, static_cast<double>(t.week) * 604800.0 + t.sow_s, dt);
  if (out == nullptr) return Status::NoEphemeris;
  return dt <= max_age_s(*out) ? Status::Ok : Status::EphemerisStale;
}

Status EphemerisStore::select(std::uint8_t gnss_id, std::uint8_t sv_id, std::int32_t week, double tow_s,
                              const GlonassEphemeris*& out) const {
  out = nullptr;
  if (gnss_id != kGnssGlonass || sv_id == 0 || sv_id > kMaxGlonassSats || !std::isfinite(tow_s)) {
    return Status::InvalidArgument;
  }
  double dt = 0;
  out = nearest(&glo_[(sv_id - 1u) * kEphSetsPerSat], static_cast<double>(week) * 604800.0 + tow_s, dt);
  if (out == nullptr) return Status::NoEphemeris;
  return dt <= limits_.glonass_max_age_s ? Status::Ok : Status::EphemerisStale;
}

}  // namespace skyvis::nav
