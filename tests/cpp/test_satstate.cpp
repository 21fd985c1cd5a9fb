// SPDX-License-Identifier: BSD-3-Clause
/// @brief Satellite state, az/el, Klobuchar and Saastamoinen against RTKLIB 2.4.3 reference
///        values (tests/data/satpos_rtklib.csv, atmosphere_rtklib.csv; see
///        tools/make_satpos_golden.py) plus hand-derivable geometry and model properties.
#include <doctest/doctest.h>

#include <Eigen/LU>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "skyvis/geodesy.hpp"
#include "skyvis/nav/gnss_constants.hpp"
#include "skyvis/nav/geometry.hpp"
#include "skyvis/nav/iono.hpp"
#include "skyvis/nav/sat_state.hpp"
#include "skyvis/nav/tropo.hpp"

using namespace skyvis;
using namespace skyvis::nav;

namespace {

using Row = std::vector<std::string>;

std::vector<Row> read_csv(const std::string& path) {
  std::vector<Row> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    Row r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(cell);
    rows.push_back(r);
  }
  return rows;
}

double num(const Row& r, std::size_t i) { return std::strtod(r.at(i).c_str(), nullptr); }
int inum(const Row& r, std::size_t i) { return std::atoi(r.at(i).c_str()); }

struct Golden {
  std::map<std::string, KeplerEphemeris> kepler;
  std::map<std::string, GlonassEphemeris> glonass;
  std::map<std::string, std::string> source;
  std::vector<Row> pos;
};

/// Folder of the golden CSVs: tests/data, or $SKYVIS_SATPOS_GOLDEN_DIR for a local cross-check
/// against other nav data (tools/make_satpos_golden.py --nav FILE --out DIR).
std::string golden_dir() {
  const char* env = std::getenv("SKYVIS_SATPOS_GOLDEN_DIR");
  return env != nullptr && env[0] != '\0' ? std::string(env) : std::string(SKYVIS_TEST_DATA_DIR);
}

const Golden& golden() {
  static Golden g = [] {
    Golden out;
    for (const Row& r : read_csv(golden_dir() + "/satpos_rtklib.csv")) {
      if (r[0] == "KEPH") {
        KeplerEphemeris e;
        e.gnss_id = static_cast<std::uint8_t>(inum(r, 3));
        e.sv_id = static_cast<std::uint8_t>(inum(r, 4));
        e.week = static_cast<std::uint16_t>(inum(r, 5));
        e.toe_s = num(r, 6);
        e.toc_week = static_cast<std::uint16_t>(inum(r, 7));
        e.toc_s = num(r, 8);
        // Columns 9…28 in this order; the store keeps the ≤ 24-bit terms as float (ephemeris.hpp).
        double* wide[] = {&e.sqrtA, &e.e, &e.i0, &e.OMEGA0, &e.omega, &e.M0, &e.deltaN, &e.IDOT, &e.OMEGADOT};
        float* narrow[] = {&e.Cuc, &e.Cus, &e.Crc, &e.Crs, &e.Cic, &e.Cis};
        for (std::size_t i = 0; i < 9; ++i) *wide[i] = num(r, 9 + i);
        for (std::size_t i = 0; i < 6; ++i) *narrow[i] = static_cast<float>(num(r, 18 + i));
        e.af0 = num(r, 24);
        e.af1 = static_cast<float>(num(r, 25));
        e.af2 = static_cast<float>(num(r, 26));
        e.tgd_s[0] = num(r, 27);
        e.tgd_s[1] = num(r, 28);
        e.data_source = static_cast<std::uint8_t>(inum(r, 29));
        e.fit_interval_h = static_cast<float>(num(r, 30));
        e.valid = true;
        out.kepler[r[1]] = e;
        out.source[r[1]] = r[2];
      } else if (r[0] == "GEPH") {
        GlonassEphemeris e;
        e.sv_id = static_cast<std::uint8_t>(inum(r, 3));
        e.freq_num = static_cast<std::int8_t>(inum(r, 4));
        e.week = static_cast<std::uint16_t>(inum(r, 5));
        e.toe_s = num(r, 6);
        for (std::size_t i = 0; i < 3; ++i) {
          e.pos_m[i] = num(r, 7 + i);
          e.vel_m_s[i] = num(r, 10 + i);
          e.acc_m_s2[i] = num(r, 13 + i);
        }
        e.tau_n_s = num(r, 16);
        e.gamma_n = num(r, 17);
        e.delta_tau_n_s = num(r, 18);
        e.valid = true;
        out.glonass[r[1]] = e;
        out.source[r[1]] = r[2];
      } else if (r[0] == "POS") {
        out.pos.push_back(r);
      }
    }
    return out;
  }();
  return g;
}

double dist3(const double a[3], const double b[3]) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

struct MaxErr {
  double pos_m = 0, vel_m_s = 0, clk_s = 0, drift_s_s = 0;
  int n = 0;
};

void compare(const Row& r, const SatState& s, MaxErr& m) {
  const double ref_pos[3] = {num(r, 4), num(r, 5), num(r, 6)};
  const double ref_vel[3] = {num(r, 7), num(r, 8), num(r, 9)};
  const double dp = dist3(s.pos_m, ref_pos);
  const double dv = dist3(s.vel_m_s, ref_vel);
  const double dc = std::fabs(s.clock_bias_s - num(r, 10));
  const double dd = std::fabs(s.clock_drift_s_s - num(r, 11));
  CHECK_MESSAGE(dp < 0.01, r[1] << " @ " << r[3] << ": position differs by " << dp << " m");
  CHECK_MESSAGE(dv < 1e-5, r[1] << " @ " << r[3] << ": velocity differs by " << dv << " m/s");
  CHECK_MESSAGE(dc < 1e-12, r[1] << " @ " << r[3] << ": clock differs by " << dc << " s");
  CHECK_MESSAGE(dd < 1e-14, r[1] << " @ " << r[3] << ": drift differs by " << dd << " s/s");
  m.pos_m = std::fmax(m.pos_m, dp);
  m.vel_m_s = std::fmax(m.vel_m_s, dv);
  m.clk_s = std::fmax(m.clk_s, dc);
  m.drift_s_s = std::fmax(m.drift_s_s, dd);
  ++m.n;
}

const char* system_name(std::uint8_t gnss_id, std::uint8_t sv_id) {
  switch (gnss_id) {
    case 0: return "GPS";
    case 2: return "Galileo";
    case 3: return is_bds_geo(sv_id) ? "BDS GEO" : "BDS";
    case 5: return "QZSS";
    default: return "?";
  }
}

GpsTime row_time(const Row& r) { return GpsTime{inum(r, 2), num(r, 3)}; }

/// toe of a Kepler ephemeris as GPS time (GST = GPST seconds, BDT = GPST - 14 s).
GpsTime toe_gps(const KeplerEphemeris& e) {
  if (e.gnss_id == 2) return GpsTime{e.week + kGstWeekOffset, e.toe_s};
  if (e.gnss_id == 3) return add_seconds(GpsTime{e.week + kBdtWeekOffset, e.toe_s}, 14.0);
  return GpsTime{e.week, e.toe_s};
}

}  // namespace

TEST_CASE("golden file is present and covers every system") {
  const Golden& g = golden();
  REQUIRE_MESSAGE(!g.pos.empty(), "satpos_rtklib.csv missing or empty in " << golden_dir());
  if (golden_dir() != SKYVIS_TEST_DATA_DIR) return;  // a local cross-check file covers less
  int gps = 0, bds = 0, bds_geo = 0, bds_igso = 0, gal = 0;
  for (const auto& kv : g.kepler) {
    const KeplerEphemeris& e = kv.second;
    gps += e.gnss_id == 0;
    gal += e.gnss_id == 2;
    bds += e.gnss_id == 3;
    bds_geo += e.gnss_id == 3 && is_bds_geo(e.sv_id);
    bds_igso += e.gnss_id == 3 && e.sv_id == 8;
  }
  CHECK(gps >= 10);
  CHECK(bds >= 10);
  CHECK(bds_geo >= 1);
  CHECK(bds_igso >= 1);
  CHECK(gal >= 1);
  CHECK(g.glonass.size() >= 5);
}

TEST_CASE("Kepler satellite states match RTKLIB eph2pos") {
  const Golden& g = golden();
  std::map<std::string, MaxErr> per_system;
  for (const Row& r : g.pos) {
    const auto it = g.kepler.find(r[1]);
    if (it == g.kepler.end()) continue;
    SatState s;
    REQUIRE(compute_sat_state(it->second, row_time(r), s) == Status::Ok);
    compare(r, s, per_system[system_name(it->second.gnss_id, it->second.sv_id)]);
  }
  for (const auto& kv : per_system) {
    MESSAGE(kv.first << ": " << kv.second.n << " states, max |dpos| " << kv.second.pos_m
                     << " m, |dvel| " << kv.second.vel_m_s << " m/s, |dclk| " << kv.second.clk_s
                     << " s, |ddrift| " << kv.second.drift_s_s << " s/s");
  }
  if (golden_dir() == SKYVIS_TEST_DATA_DIR) {
    CHECK(per_system.count("GPS") == 1);
    CHECK(per_system.count("BDS") == 1);
    CHECK(per_system.count("BDS GEO") == 1);
    CHECK(per_system.count("Galileo") == 1);
  }
}

TEST_CASE("GLONASS RK4 states match RTKLIB geph2pos") {
  const Golden& g = golden();
  MaxErr m;
  for (const Row& r : g.pos) {
    const auto it = g.glonass.find(r[1]);
    if (it == g.glonass.end()) continue;
    SatState s;
    REQUIRE(compute_sat_state(it->second, row_time(r), s) == Status::Ok);
    compare(r, s, m);
  }
  MESSAGE("GLONASS: " << m.n << " states, max |dpos| " << m.pos_m << " m, |dvel| " << m.vel_m_s
                      << " m/s, |dclk| " << m.clk_s << " s, |ddrift| " << m.drift_s_s << " s/s");
  if (golden_dir() == SKYVIS_TEST_DATA_DIR) CHECK(m.n >= 40);
}

TEST_CASE("GPS week crossover: toe in the next week, week number of the transmission week") {
  // The 3 h log has ephemerides with toe = 0 s of week 2415 broadcast during week 2414; LNAV
  // gives the transmission week, so a decoder may label them week 2414 with toe 0.
  const Golden& g = golden();
  int checked = 0;
  for (const Row& r : g.pos) {
    const auto it = g.kepler.find(r[1]);
    if (it == g.kepler.end() || it->second.gnss_id != 0 || it->second.toe_s != 0.0) continue;
    KeplerEphemeris e = it->second;
    e.week = static_cast<std::uint16_t>(e.week - 1);
    e.toc_week = static_cast<std::uint16_t>(e.toc_week - 1);
    SatState exact, wrapped;
    REQUIRE(compute_sat_state(it->second, row_time(r), exact) == Status::Ok);
    REQUIRE(compute_sat_state(e, row_time(r), wrapped) == Status::Ok);
    CHECK(dist3(exact.pos_m, wrapped.pos_m) < 1e-6);
    CHECK(exact.clock_bias_s == doctest::Approx(wrapped.clock_bias_s).epsilon(1e-12));
    CHECK(std::fabs(exact.age_s) <= 7200.0);
    ++checked;
  }
  CHECK(checked >= 5);
}

TEST_CASE("stale, invalid and unknown ephemerides are reported") {
  const Golden& g = golden();
  for (const auto& kv : g.kepler) {
    const KeplerEphemeris& e = kv.second;
    const double bound = e.gnss_id == 2   ? kGalMaxAge_s
                         : e.gnss_id == 3 ? kBdsMaxAge_s
                                          : kGpsMaxAge_s;
    const GpsTime t = toe_gps(e);
    SatState s;
    CHECK(compute_sat_state(e, add_seconds(t, bound - 1.0), s) == Status::Ok);
    CHECK(compute_sat_state(e, add_seconds(t, bound + 1.0), s) == Status::EphemerisStale);
    CHECK(compute_sat_state(e, add_seconds(t, -bound - 1.0), s) == Status::EphemerisStale);
    CHECK(compute_sat_state(e, add_seconds(t, 2.0 * kSecondsPerWeek_s), s) ==
          Status::EphemerisStale);
  }
  SatState s;
  if (!g.glonass.empty()) {
    const GlonassEphemeris& glo = g.glonass.begin()->second;
    const GpsTime tb{glo.week, glo.toe_s};
    CHECK(compute_sat_state(glo, add_seconds(tb, kGloMaxAge_s + 1.0), s) == Status::EphemerisStale);
    GlonassEphemeris bad_glo = glo;
    bad_glo.valid = false;
    CHECK(compute_sat_state(bad_glo, tb, s) == Status::InvalidArgument);
    bad_glo = glo;
    bad_glo.pos_m[0] = bad_glo.pos_m[1] = bad_glo.pos_m[2] = 0.0;
    CHECK(compute_sat_state(bad_glo, tb, s) == Status::InvalidArgument);
  }

  KeplerEphemeris e = g.kepler.begin()->second;
  const GpsTime t = toe_gps(e);
  KeplerEphemeris bad = e;
  bad.valid = false;
  CHECK(compute_sat_state(bad, t, s) == Status::InvalidArgument);
  bad = e;
  bad.gnss_id = 1;  // SBAS: no Keplerian ephemeris
  CHECK(compute_sat_state(bad, t, s) == Status::InvalidArgument);
  bad = e;
  bad.sqrtA = 0.0;
  CHECK(compute_sat_state(bad, t, s) == Status::InvalidArgument);
  bad = e;
  bad.e = 1.0;
  CHECK(compute_sat_state(bad, t, s) == Status::InvalidArgument);
}

TEST_CASE("BDS GEO rotation applies to C01-C05 and C59-C63 only") {
  CHECK(is_bds_geo(1));
  CHECK(is_bds_geo(5));
  CHECK_FALSE(is_bds_geo(6));
  CHECK_FALSE(is_bds_geo(58));
  CHECK(is_bds_geo(59));
  CHECK(is_bds_geo(63));
  // The synthetic GEO elements computed as a MEO/IGSO (non-GEO) formula land far away.
  const Golden& g = golden();
  for (const auto& kv : g.kepler) {
    if (kv.second.gnss_id != 3 || !is_bds_geo(kv.second.sv_id)) continue;
    KeplerEphemeris as_igso = kv.second;
    as_igso.sv_id = 6;
    const GpsTime t = add_seconds(toe_gps(kv.second), 600.0);
    SatState geo, igso;
    REQUIRE(compute_sat_state(kv.second, t, geo) == Status::Ok);
    REQUIRE(compute_sat_state(as_igso, t, igso) == Status::Ok);
    CHECK(dist3(geo.pos_m, igso.pos_m) > 1e5);
  }
}

TEST_CASE("group delays per signal") {
  KeplerEphemeris gps;
  gps.gnss_id = 0;
  gps.tgd_s[0] = -1.1641532182693481e-08;
  double gd = 0;
  REQUIRE(group_delay(gps, 0, gd) == Status::Ok);
  CHECK(gd == gps.tgd_s[0]);
  REQUIRE(group_delay(gps, 4, gd) == Status::Ok);  // L2CM: gamma = (77/60)^2
  CHECK(gd == doctest::Approx(77.0 * 77.0 / (60.0 * 60.0) * gps.tgd_s[0]).epsilon(1e-14));
  REQUIRE(group_delay(gps, 7, gd) == Status::Ok);  // L5Q: (154/115)^2
  CHECK(gd == doctest::Approx(154.0 * 154.0 / (115.0 * 115.0) * gps.tgd_s[0]).epsilon(1e-14));
  CHECK(group_delay(gps, 2, gd) == Status::InvalidArgument);

  KeplerEphemeris qzss = gps;
  qzss.gnss_id = 5;
  REQUIRE(group_delay(qzss, 1, gd) == Status::Ok);  // L1S
  CHECK(gd == qzss.tgd_s[0]);
  REQUIRE(group_delay(qzss, 8, gd) == Status::Ok);  // L5I
  CHECK(gd == doctest::Approx(154.0 * 154.0 / (115.0 * 115.0) * gps.tgd_s[0]).epsilon(1e-14));

  KeplerEphemeris gal;
  gal.gnss_id = 2;
  gal.tgd_s[0] = 2.0e-9;   // BGD(E1,E5a)
  gal.tgd_s[1] = -2.3e-9;  // BGD(E1,E5b)
  gal.data_source = 0x1 | 0x4;  // I/NAV
  REQUIRE(group_delay(gal, 1, gd) == Status::Ok);
  CHECK(gd == gal.tgd_s[1]);
  gal.data_source = 0x2;  // F/NAV only
  REQUIRE(group_delay(gal, 0, gd) == Status::Ok);
  CHECK(gd == gal.tgd_s[0]);
  REQUIRE(group_delay(gal, 3, gd) == Status::Ok);  // E5aI: (1575.42/1176.45)^2 BGD(E1,E5a)
  CHECK(gd == doctest::Approx(154.0 * 154.0 / (115.0 * 115.0) * gal.tgd_s[0]).epsilon(1e-14));
  REQUIRE(group_delay(gal, 6, gd) == Status::Ok);  // E5bQ: (154/118)^2 BGD(E1,E5b)
  CHECK(gd == doctest::Approx(154.0 * 154.0 / (118.0 * 118.0) * gal.tgd_s[1]).epsilon(1e-14));

  KeplerEphemeris bds;
  bds.gnss_id = 3;
  bds.tgd_s[0] = 5.3e-9;
  bds.tgd_s[1] = -2.1e-9;
  REQUIRE(group_delay(bds, 1, gd) == Status::Ok);  // B1I D2
  CHECK(gd == bds.tgd_s[0]);
  REQUIRE(group_delay(bds, 2, gd) == Status::Ok);  // B2I D1
  CHECK(gd == bds.tgd_s[1]);
  CHECK(group_delay(bds, 5, gd) == Status::InvalidArgument);  // B1C needs CNAV ISCs

  GlonassEphemeris glo;
  glo.delta_tau_n_s = -2.8e-9;
  REQUIRE(group_delay(glo, 0, gd) == Status::Ok);
  CHECK(gd == 0.0);
  REQUIRE(group_delay(glo, 2, gd) == Status::Ok);
  CHECK(gd == glo.delta_tau_n_s);
  CHECK(group_delay(glo, 1, gd) == Status::InvalidArgument);
}

TEST_CASE("transmit time recovers the emission instant from a synthetic pseudorange") {
  const Golden& g = golden();
  double rx_ecef[3];
  geodetic_to_ecef(Geodetic{53.4506 * kDegToRad, -2.2404 * kDegToRad, 103.2}, rx_ecef);
  const double rx_clock_s = 3.2e-4;  // receiver clock error: cancels
  int n = 0;
  for (const auto& kv : g.kepler) {
    const KeplerEphemeris& e = kv.second;
    const GpsTime t_tx = add_seconds(toe_gps(e), 123.456);
    SatState s;
    REQUIRE(compute_sat_state(e, t_tx, s) == Status::Ok);
    double gd = 0;
    REQUIRE(group_delay(e, 0, gd) == Status::Ok);
    double tau = 0;
    REQUIRE(geometric_travel_time(s.pos_m, rx_ecef, tau) == Status::Ok);
    CHECK(tau > 0.06);
    CHECK(tau < 0.17);  // GEO through the Earth: 48 000 km
    const GpsTime t_rx_tag = add_seconds(t_tx, tau + rx_clock_s);
    // pseudorange = c (receiver time tag - satellite time tag of the signal)
    const double P = kSpeedOfLight_m_s * (tau + rx_clock_s - (s.clock_bias_s - gd));
    GpsTime got;
    REQUIRE(transmit_time(e, t_rx_tag, P, gd, got) == Status::Ok);
    CHECK(std::fabs(seconds_between(got.week, got.tow_s, t_tx.week, t_tx.tow_s)) < 1e-11);
    ++n;
  }
  CHECK(n >= 10);
  GpsTime got;
  CHECK(transmit_time(g.kepler.begin()->second, GpsTime{2414, 0.0}, -5.0, 0.0, got) ==
        Status::InvalidArgument);
}

TEST_CASE("Sagnac rotation agrees with RTKLIB geodist's Earth-rotation term") {
  int n = 0;
  double max_diff = 0;
  for (const Row& r : read_csv(golden_dir() + "/atmosphere_rtklib.csv")) {
    if (r[0] != "GEODIST") continue;
    const double rx[3] = {num(r, 1), num(r, 2), num(r, 3)};
    SatState s;
    for (std::size_t i = 0; i < 3; ++i) s.pos_m[i] = num(r, 4 + i);
    double tau = 0;
    REQUIRE(geometric_travel_time(s.pos_m, rx, tau) == Status::Ok);
    SatState rotated;
    sagnac_rotate(s, tau, rotated);
    const double range = dist3(rotated.pos_m, rx);
    CHECK(range == doctest::Approx(kSpeedOfLight_m_s * tau).epsilon(1e-14));
    // RTKLIB's first-order term differs from the exact rotation by (ω τ)^2 |r_s|^2 / ρ ~ 1 mm.
    const double diff = std::fabs(range - num(r, 7));
    CHECK(diff < 5e-3);
    max_diff = std::fmax(max_diff, diff);
    ++n;
  }
  MESSAGE("Sagnac vs RTKLIB geodist: " << n << " cases, max " << max_diff << " m");
  CHECK(n >= 10);
}

TEST_CASE("light-time iteration closes the range equation") {
  const Golden& g = golden();
  double rx[3];
  geodetic_to_ecef(Geodetic{22.3046 * kDegToRad, 114.1795 * kDegToRad, 20.0}, rx);
  SatState s, at_tx;
  GpsTime t_tx;
  double tau = 0;
  if (!g.glonass.empty()) {
    const GlonassEphemeris& glo = g.glonass.begin()->second;
    const GpsTime t_rx = add_seconds(GpsTime{glo.week, glo.toe_s}, 100.0);
    REQUIRE(light_time_sat_state(glo, t_rx, rx, s, t_tx, tau) == Status::Ok);
    CHECK(std::fabs(dist3(s.pos_m, rx) - kSpeedOfLight_m_s * tau) < 1e-5);
    CHECK(std::fabs(seconds_between(t_rx.week, t_rx.tow_s, t_tx.week, t_tx.tow_s) - tau) < 1e-9);
    // The returned state is the transmit-time state rotated by ω_e τ.
    REQUIRE(compute_sat_state(glo, t_tx, at_tx) == Status::Ok);
    const double rho_rx = std::hypot(s.pos_m[0], s.pos_m[1]);
    CHECK(std::fabs(rho_rx - std::hypot(at_tx.pos_m[0], at_tx.pos_m[1])) < 1e-6);
    CHECK(std::fabs(s.pos_m[2] - at_tx.pos_m[2]) < 1e-9);
    const double angle =
        std::atan2(at_tx.pos_m[1], at_tx.pos_m[0]) - std::atan2(s.pos_m[1], s.pos_m[0]);
    CHECK(angle == doctest::Approx(kGpsOmegaE_rad_s * tau).epsilon(1e-6));
  }

  const KeplerEphemeris& e = g.kepler.begin()->second;
  REQUIRE(light_time_sat_state(e, toe_gps(e), rx, s, t_tx, tau) == Status::Ok);
  CHECK(std::fabs(dist3(s.pos_m, rx) - kSpeedOfLight_m_s * tau) < 1e-5);
}

TEST_CASE("azimuth/elevation: hand-derivable geometry") {
  const Geodetic site{35.6581 * kDegToRad, 139.7017 * kDegToRad, 40.0};
  double rx[3];
  geodetic_to_ecef(site, rx);
  Eigen::Matrix3d R;
  enu_rotation(site.lat_rad, site.lon_rad, R);
  CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  CHECK(R.determinant() == doctest::Approx(1.0));
  const Eigen::Vector3d east = R.row(0), north = R.row(1), up = R.row(2);
  auto sat_at = [&](const Eigen::Vector3d& dir, double range_m, double out[3]) {
    for (int i = 0; i < 3; ++i) out[i] = rx[i] + range_m * dir[i];
  };
  double sat[3], az = 0, el = 0;
  sat_at(up, 2.0e7, sat);
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(el == doctest::Approx(90.0).epsilon(1e-12));
  sat_at(north, 1.0e6, sat);
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(az == doctest::Approx(0.0));
  CHECK(std::fabs(el) < 1e-9);
  sat_at(east, 1.0e6, sat);
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(az == doctest::Approx(90.0).epsilon(1e-12));
  sat_at(-north, 1.0e6, sat);
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(az == doctest::Approx(180.0).epsilon(1e-12));
  sat_at((-east + up).normalized(), 2.0e7, sat);  // west, 45° up
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(az == doctest::Approx(270.0).epsilon(1e-12));
  CHECK(el == doctest::Approx(45.0).epsilon(1e-12));
  sat_at((north - east).normalized(), 1.0e6, sat);  // north-west: 315°, not -45°
  REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
  CHECK(az == doctest::Approx(315.0).epsilon(1e-12));
  double enu[3];
  ecef_to_enu(site, rx, sat, enu);
  CHECK(enu[0] == doctest::Approx(-1.0e6 / std::sqrt(2.0)));
  CHECK(enu[1] == doctest::Approx(1.0e6 / std::sqrt(2.0)));
  CHECK(std::fabs(enu[2]) < 1e-6);

  CHECK(azimuth_elevation(rx, rx, az, el) == Status::InvalidArgument);
  const double centre[3] = {0, 0, 0};
  CHECK(azimuth_elevation(centre, sat, az, el) == Status::InvalidArgument);
}

TEST_CASE("azimuth/elevation match RTKLIB satazel") {
  int n = 0;
  for (const Row& r : read_csv(golden_dir() + "/atmosphere_rtklib.csv")) {
    if (r[0] != "AZEL") continue;
    double rx[3];
    geodetic_to_ecef(Geodetic{num(r, 1) * kDegToRad, num(r, 2) * kDegToRad, num(r, 3)}, rx);
    const double sat[3] = {num(r, 4), num(r, 5), num(r, 6)};
    double az = 0, el = 0;
    REQUIRE(azimuth_elevation(rx, sat, az, el) == Status::Ok);
    double daz = std::fabs(az - num(r, 7));
    daz = std::fmin(daz, 360.0 - daz);
    CHECK(daz < 1e-7);
    CHECK(std::fabs(el - num(r, 8)) < 1e-7);
    CHECK(az >= 0.0);
    CHECK(az < 360.0);
    ++n;
  }
  CHECK(n >= 20);
}

TEST_CASE("Klobuchar matches RTKLIB ionmodel, incl. the fallback coefficients") {
  int n = 0;
  double max_diff_m = 0;
  for (const Row& r : read_csv(golden_dir() + "/atmosphere_rtklib.csv")) {
    if (r[0] != "ION") continue;
    KlobucharParams p;
    for (std::size_t i = 0; i < 4; ++i) {
      p.alpha[i] = num(r, 2 + i);
      p.beta[i] = num(r, 6 + i);
    }
    p.valid = r[1] == "brdc";  // 'none': nothing broadcast → RTKLIB's ion_default
    const GpsTime t{inum(r, 10), num(r, 11)};
    const Geodetic rx{num(r, 12) * kDegToRad, num(r, 13) * kDegToRad, num(r, 14)};
    double d = 0;
    REQUIRE(klobuchar_delay(p, rx, num(r, 15), num(r, 16), t, d) == Status::Ok);
    const double diff = std::fabs(d * kSpeedOfLight_m_s - num(r, 17));
    CHECK_MESSAGE(diff < 1e-6, "ION row " << n << ": " << d * kSpeedOfLight_m_s << " vs "
                                          << num(r, 17));
    max_diff_m = std::fmax(max_diff_m, diff);
    ++n;
  }
  MESSAGE("Klobuchar vs RTKLIB: " << n << " cases, max " << max_diff_m << " m");
  CHECK(n >= 40);
}

TEST_CASE("Klobuchar properties: night floor, zenith, frequency scaling, horizon") {
  KlobucharParams p;
  p.alpha[0] = 1.583e-08;
  p.alpha[1] = 1.490e-08;
  p.alpha[2] = -1.192e-07;
  p.alpha[3] = -1.192e-07;
  p.beta[0] = 1.065e+05;
  p.beta[1] = 6.554e+04;
  p.beta[2] = -1.966e+05;
  p.beta[3] = -1.966e+05;
  p.valid = true;
  const Geodetic rx{0.0, 0.0, 0.0};
  double d = 0;
  // Local time 02:00 at the pierce point (lon 0): night → F · 5 ns, F(E = 0.5 sc) = 1.000432.
  REQUIRE(klobuchar_delay(p, rx, 0.0, 90.0, GpsTime{2414, 7200.0}, d) == Status::Ok);
  CHECK(d == doctest::Approx(5e-9 * (1.0 + 16.0 * 0.03 * 0.03 * 0.03)).epsilon(1e-12));
  // Local 14:00: maximum, above the floor.
  double day = 0;
  REQUIRE(klobuchar_delay(p, rx, 0.0, 90.0, GpsTime{2414, 50400.0}, day) == Status::Ok);
  CHECK(day > 10e-9);
  // Low elevation: slant factor ~ 3 at 5°.
  double low = 0;
  REQUIRE(klobuchar_delay(p, rx, 0.0, 5.0, GpsTime{2414, 7200.0}, low) == Status::Ok);
  CHECK(low / d > 2.5);
  CHECK(low / d < 3.5);
  REQUIRE(klobuchar_delay(p, rx, 0.0, -1.0, GpsTime{2414, 7200.0}, d) == Status::Ok);
  CHECK(d == 0.0);
  CHECK(klobuchar_delay(p, rx, 0.0, std::nan(""), GpsTime{2414, 0.0}, d) ==
        Status::InvalidArgument);
  CHECK(iono_frequency_scale(kFreqL2_Hz) == doctest::Approx(77.0 * 77.0 / 3600.0).epsilon(1e-15));
  CHECK(iono_frequency_scale(kFreqL1_Hz) == 1.0);
  CHECK(iono_frequency_scale(kFreqE5b_Hz, kFreqB1I_Hz) ==
        doctest::Approx((1561.098 / 1207.14) * (1561.098 / 1207.14)).epsilon(1e-15));
}

TEST_CASE("BDS Klobuchar: hand-evaluated zenith case, BDT, obliquity, fallback") {
  KlobucharParams p;  // BDS D1 coefficients of f9p_sfrbx_only_3h.ubx (RINEX BDSA/BDSB)
  p.alpha[0] = 2.421e-08;
  p.alpha[1] = 1.863e-07;
  p.alpha[2] = -1.431e-06;
  p.alpha[3] = 2.146e-06;
  p.beta[0] = 1.475e+05;
  p.beta[1] = -9.011e+05;
  p.beta[2] = 5.177e+06;
  p.beta[3] = -3.801e+06;
  p.valid = true;
  // Zenith: ψ = 0, so the pierce point is the receiver (φ 30° = 1/6 sc, λ 0); BDT = GPST - 14 s.
  const Geodetic rx{30.0 * kDegToRad, 0.0, 0.0};
  const double gps_tow = 3 * 86400.0 + 46800.0;  // 13:00 GPST → local 12:59:46 BDT
  const double x = 1.0 / 6.0;
  const double A2 = p.alpha[0] + x * (p.alpha[1] + x * (p.alpha[2] + x * p.alpha[3]));
  double A4 = p.beta[0] + x * (p.beta[1] + x * (p.beta[2] + x * p.beta[3]));
  A4 = std::fmin(std::fmax(A4, 72000.0), 172800.0);
  const double t_local = 46800.0 - 14.0;
  const double expected = 5e-9 + A2 * std::cos(2.0 * kPi * (t_local - 50400.0) / A4);
  double d = 0;
  REQUIRE(bds_klobuchar_delay(p, rx, 123.0, 90.0, GpsTime{2414, gps_tow}, d) == Status::Ok);
  CHECK(d == doctest::Approx(expected).epsilon(1e-13));
  CHECK(d > 5e-9);
  // South of the equator the ICD's A2 and A4 take |φM| (BDS-SIS-ICD-B1I §5.2.4.7): Sydney's
  // zenith at 14:00 local time, where the cosine is 1 (a mutation audit found a signed φM
  // passing every test, the only case being north).
  const Geodetic sydney{-33.87 * kDegToRad, 151.2 * kDegToRad, 0.0};
  const double xs = 33.87 / 180.0;
  const double A2s = p.alpha[0] + xs * (p.alpha[1] + xs * (p.alpha[2] + xs * p.alpha[3]));
  const double bdt_sow = 2 * 86400.0 + 50400.0 - 151.2 / 180.0 * 43200.0;  // local 14:00
  REQUIRE(bds_klobuchar_delay(p, sydney, 10.0, 90.0, GpsTime{2414, bdt_sow + 14.0}, d) == Status::Ok);
  CHECK(d == doctest::Approx(5e-9 + A2s).epsilon(1e-12));
  // Night at the horizon: 5 ns × 1/sqrt(1 - (6378/6753)^2) ≈ 15.2 ns. With these coefficients
  // A4 is clamped to 172800 s, so the cosine never ends ("day" all day); A4 = 72000 s limits the
  // day to 50400 ± 18000 s and local midnight (BDT) is night.
  KlobucharParams short_day = p;
  short_day.beta[0] = 72000.0;
  short_day.beta[1] = short_day.beta[2] = short_day.beta[3] = 0.0;
  double night = 0;
  REQUIRE(bds_klobuchar_delay(short_day, rx, 0.0, 1e-9, GpsTime{2414, 14.0}, night) ==
          Status::Ok);
  const double rc = 6378.0 / 6753.0;
  CHECK(night == doctest::Approx(5e-9 / std::sqrt(1.0 - rc * rc)).epsilon(1e-9));
  // No parameters broadcast: the fallback set is used, a finite daytime delay results.
  KlobucharParams none;
  double fb = 0;
  REQUIRE(bds_klobuchar_delay(none, rx, 0.0, 45.0, GpsTime{2414, gps_tow}, fb) == Status::Ok);
  CHECK(fb > 5e-9);
  CHECK(fb < 100e-9);
  REQUIRE(bds_klobuchar_delay(p, rx, 0.0, 0.0, GpsTime{2414, 0.0}, d) == Status::Ok);
  CHECK(d == 0.0);
}

TEST_CASE("Saastamoinen matches RTKLIB tropmodel; zenith ~2.3 m at sea level") {
  int n = 0;
  for (const Row& r : read_csv(golden_dir() + "/atmosphere_rtklib.csv")) {
    if (r[0] != "TROP") continue;
    const Geodetic rx{num(r, 1) * kDegToRad, num(r, 2) * kDegToRad, num(r, 3)};
    double d = 0;
    REQUIRE(saastamoinen_delay(rx, num(r, 4), num(r, 5), d) == Status::Ok);
    CHECK(std::fabs(d - num(r, 6)) < 1e-9);
    ++n;
  }
  CHECK(n >= 30);
  double zhd = 0, zwd = 0;
  REQUIRE(saastamoinen_zenith(Geodetic{45.0 * kDegToRad, 0.0, 0.0}, kDefaultRelativeHumidity, zhd,
                              zwd) == Status::Ok);
  CHECK(zhd == doctest::Approx(2.3).epsilon(0.01));
  CHECK(zwd > 0.05);
  CHECK(zwd < 0.3);
  double d90 = 0, d30 = 0;
  REQUIRE(saastamoinen_delay(Geodetic{45.0 * kDegToRad, 0.0, 0.0}, 90.0, 0.7, d90) == Status::Ok);
  CHECK(d90 == doctest::Approx(zhd + zwd));
  REQUIRE(saastamoinen_delay(Geodetic{45.0 * kDegToRad, 0.0, 0.0}, 30.0, 0.7, d30) == Status::Ok);
  CHECK(d30 == doctest::Approx(2.0 * d90));
  CHECK(saastamoinen_zenith(Geodetic{0.0, 0.0, 2.0e4}, 0.7, zhd, zwd) == Status::InvalidArgument);
  CHECK(saastamoinen_zenith(Geodetic{0.0, 0.0, 0.0}, 1.5, zhd, zwd) == Status::InvalidArgument);
  REQUIRE(saastamoinen_delay(Geodetic{0.0, 0.0, 0.0}, -2.0, 0.7, d90) == Status::Ok);
  CHECK(d90 == 0.0);
}
