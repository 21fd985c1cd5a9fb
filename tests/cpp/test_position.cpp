// SPDX-License-Identifier: BSD-3-Clause
/// @brief The positioning stage on real logs: fixes against RTKLIB's single point solution of
///        the same log, satellite az/el against the receiver's own NAV-SAT, and the reasons
///        given when there is no fix.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "skyvis/engine.hpp"
#include "skyvis/geodesy.hpp"
#include "skyvis/nav/iono.hpp"
#include "skyvis/nav/satellite_prediction.hpp"
#include "skyvis/ubx/signals.hpp"
#include "skyvis/ubx/byte_reader.hpp"
#include "skyvis/ubx/decode.hpp"
#include "test_support.hpp"

using skyvis::test::Bytes;

namespace {

struct Collect final : skyvis::EpochSink {
  std::vector<skyvis::EpochResult> epochs;
  void on_epoch(const skyvis::EpochResult& e) override { epochs.push_back(e); }
};

/// Replays a log; with `prescan` the ephemerides of the whole log are loaded first (as RTKLIB
/// converts the whole log to RINEX navigation before it solves).
std::vector<skyvis::EpochResult> replay(const Bytes& d, bool prescan,
                                        const skyvis::EngineConfig& cfg = skyvis::EngineConfig{}) {
  auto engine = std::make_unique<skyvis::Engine>(cfg);
  Collect sink;
  if (prescan) {
    auto scan = std::make_unique<skyvis::Engine>();
    Collect ignore;
    scan->feed(d.data(), d.size(), ignore);
    scan->flush(ignore);
    engine->ephemerides().copy_sets_from(scan->ephemerides());
  }
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  return sink.epochs;
}

/// North/east offset [m] of (lat, lon) from a reference point, small-angle on the ellipsoid.
void north_east(double lat_deg, double lon_deg, double ref_lat_deg, double ref_lon_deg, double& n,
                double& e) {
  const double lat = ref_lat_deg * skyvis::kDegToRad;
  const double s = std::sin(lat);
  const double w = std::sqrt(1.0 - skyvis::kWgs84E2 * s * s);
  const double m_radius = skyvis::kWgs84A_m * (1.0 - skyvis::kWgs84E2) / (w * w * w);
  const double n_radius = skyvis::kWgs84A_m / w;
  n = (lat_deg - ref_lat_deg) * skyvis::kDegToRad * m_radius;
  e = (lon_deg - ref_lon_deg) * skyvis::kDegToRad * n_radius * std::cos(lat);
}

// RTKLIB 2.4.3 (Debian) on the bundled log: convbin -od -os -oi -ot -ol, then rnx2rtkp
// pos1-posmode=single, ionoopt=brdc, tropopt=saas, elmask=10, GPS+GLO+GAL+BDS
// (tools/rtklib_spp.py): 75/75 epochs, mean position and horizontal RMS about it.
constexpr double kRtklibMeanLat = 53.4506143, kRtklibMeanLon = -2.2403801;
constexpr double kRtklibSpread_m = 3.6;

}  // namespace

TEST_CASE("bundled F9P log: a fix every epoch, mean and spread as RTKLIB's") {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  for (const auto mode : {skyvis::SolverMode::Wls}) {
    skyvis::EngineConfig cfg;
    cfg.position.mode = mode;
    const auto epochs = replay(d, true, cfg);
    REQUIRE(epochs.size() == 75);
    double sn = 0, se = 0;
    std::vector<double> ns, es;
    for (const auto& e : epochs) {
      CHECK(e.solution.fix);
      if (!e.solution.fix) continue;
      double n = 0, east = 0;
      north_east(e.solution.lat_deg, e.solution.lon_deg, kRtklibMeanLat, kRtklibMeanLon, n, east);
      ns.push_back(n);
      es.push_back(east);
      sn += n;
      se += east;
      CHECK(e.solution.nsat_used >= 8);
      CHECK(e.solution.pdop > 0.5f);
      CHECK(e.solution.pdop < 10.0f);
      CHECK(std::fabs(e.solution.height_m - 103.2) < 30.0);  // RTKLIB mean height 103.2 m
    }
    const double n_fix = static_cast<double>(ns.size());
    const double mn = sn / n_fix, me = se / n_fix;
    double ss = 0;
    for (std::size_t i = 0; i < ns.size(); ++i) ss += (ns[i] - mn) * (ns[i] - mn) + (es[i] - me) * (es[i] - me);
    const double spread = std::sqrt(ss / n_fix);
    MESSAGE("mean offset from RTKLIB's mean " << std::hypot(mn, me) << " m, spread " << spread << " m");
    CHECK(std::hypot(mn, me) < 3.0);
    CHECK(spread <= kRtklibSpread_m);
  }
}

TEST_CASE("streaming without prescan: no ephemeris yet, then fixes; residuals and tables filled") {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  const auto epochs = replay(d, false);
  REQUIRE(epochs.size() == 75);
  CHECK(epochs.front().solution.status == skyvis::FixStatus::NoEphemeris);
  CHECK(std::string(skyvis::fix_status_text(epochs.front().solution.status)) == "no ephemeris yet");
  const auto& last = epochs.back();
  REQUIRE(last.solution.fix);
  // Every tracked satellite has one row; used measurements carry residual, weight and az/el.
  int used = 0;
  for (const auto& m : last.meas) {
    if (!m.used) continue;
    ++used;
    CHECK(std::isfinite(m.residual_m));
    CHECK(m.weight > 0.0f);
    CHECK(m.elevation_deg >= 10.0f);  // the default mask
    CHECK(std::fabs(m.residual_m) < 30.0f);
  }
  CHECK(used == last.solution.nsat_used);
  int tracked_rows = 0;
  for (const auto& s : last.sats) tracked_rows += s.tracked;
  std::vector<int> distinct;
  for (const auto& m : last.meas) {
    const int key = m.gnss_id * 256 + m.sv_id;
    bool seen = false;
    for (int k : distinct) seen = seen || k == key;
    if (!seen) distinct.push_back(key);
  }
  CHECK(tracked_rows == static_cast<int>(distinct.size()));
}

TEST_CASE("logs without ephemeris report it per epoch; positioning can be switched off") {
  const std::string path = skyvis::test::shared_ubx("f9_rawx_14s.ubx");
  if (!skyvis::test::exists(path)) {
    MESSAGE("skipped: ../shared/data absent");
    return;
  }
  Bytes d;
  REQUIRE(skyvis::test::read_file(path, d));
  const auto epochs = replay(d, true);
  REQUIRE(!epochs.empty());
  for (const auto& e : epochs) {
    CHECK_FALSE(e.solution.fix);
    CHECK((e.solution.status == skyvis::FixStatus::NoEphemeris ||
           e.solution.status == skyvis::FixStatus::NoTime));
    for (const auto& m : e.meas) CHECK(std::isnan(m.elevation_deg));
  }
  skyvis::EngineConfig off;
  off.position.enabled = false;
  for (const auto& e : replay(d, true, off)) CHECK(e.solution.status == skyvis::FixStatus::Disabled);
}

/// Every NAV-SAT of a log with the receiver's NAV-PVT of the same epoch: our az/el from the
/// log's own broadcast ephemerides against the receiver's, which are whole degrees.
void check_against_navsat(const char* name, int min_compared) {
  const std::string path = skyvis::test::shared_ubx(name);
  if (!skyvis::test::exists(path)) {
    MESSAGE("skipped: ../shared/data absent");
    return;
  }
  Bytes d;
  REQUIRE(skyvis::test::read_file(path, d));
  auto engine = std::make_unique<skyvis::Engine>();
  Collect ignore;
  engine->feed(d.data(), d.size(), ignore);
  engine->flush(ignore);
  const skyvis::nav::EphemerisStore& store = engine->ephemerides();

  auto pvt = std::make_unique<skyvis::ubx::NavPvt>();
  auto sat = std::make_unique<skyvis::ubx::NavSat>();
  auto timegps = std::make_unique<skyvis::ubx::NavTimeGps>();
  bool have_pvt = false, have_week = false;
  int compared = 0;
  double worst_el = 0, worst_dir = 0;
  for (const auto& f : skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload)) {
    const auto n = static_cast<std::uint16_t>(f.payload.size());
    if (f.cls == 0x01 && f.id == 0x07) {
      have_pvt = skyvis::ubx::decode_nav_pvt(f.payload.data(), n, *pvt) == skyvis::Status::Ok;
    } else if (f.cls == 0x01 && f.id == 0x20) {
      have_week = skyvis::ubx::decode_nav_timegps(f.payload.data(), n, *timegps) == skyvis::Status::Ok &&
                  (timegps->valid & 0x02) != 0;
    } else if (f.cls == 0x01 && f.id == 0x35 && have_pvt && have_week) {
      if (skyvis::ubx::decode_nav_sat(f.payload.data(), n, *sat) != skyvis::Status::Ok) continue;
      if (sat->iTOW != pvt->iTOW || (pvt->flags & 0x01) == 0) continue;
      skyvis::Geodetic g{pvt->lat * 1e-7 * skyvis::kDegToRad, pvt->lon * 1e-7 * skyvis::kDegToRad,
                         pvt->height * 1e-3};
      double rx[3];
      skyvis::geodetic_to_ecef(g, rx);
      const skyvis::nav::GpsTime t{timegps->week, sat->iTOW * 1e-3};
      for (const auto& sv : sat->svs) {
        if (sv.elev < 5 || sv.elev > 90) continue;  // NAV-SAT: -91..90, outside = unknown
        double az = 0, el = 0;
        if (!skyvis::solve::satellite_az_el(store, sv.gnssId, sv.svId, t, rx, az, el)) continue;
        ++compared;
        const double del = el - sv.elev;
        // Direction difference on the sky (az differences shrink with cos el).
        double daz = std::fmod(az - sv.azim + 540.0, 360.0) - 180.0;
        const double dir = std::hypot(del, daz * std::cos(el * skyvis::kDegToRad));
        worst_el = std::max(worst_el, std::fabs(del));
        worst_dir = std::max(worst_dir, dir);
        CHECK(std::fabs(del) < 1.0);
        if (el < 85.0) CHECK(std::fabs(daz) * std::cos(el * skyvis::kDegToRad) < 1.0);
        // The simulator's forward model sees the same sky (full light-time iteration).
        skyvis::nav::SatellitePrediction p;
        REQUIRE(skyvis::nav::predict_satellite(store, sv.gnssId, sv.svId, t, rx, p));
        CHECK(std::fabs(p.elevation_deg - el) < 0.01);
      }
    }
  }
  MESSAGE(std::string(name) << ": " << compared << " satellite directions, worst |Δel| " << worst_el
               << "°, worst direction " << worst_dir << "°");
  CHECK(compared >= min_compared);
}

TEST_CASE("az/el of every satellite with ephemeris agree with the receiver's NAV-SAT") {
  check_against_navsat("spg510_glonass_navsat_300s.ubx", 60);  // 64 GLONASS directions
  check_against_navsat("zed_f9p_sfrbx_navpvt_19s.ubx", 2);
}

TEST_CASE("GLONASS integration continued from the last epoch agrees with the direct one") {
  // The direct integration from tb is the one checked against RTKLIB geph2pos (test_satstate).
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto engine = std::make_unique<skyvis::Engine>();
  Collect ignore;
  engine->feed(d.data(), d.size(), ignore);
  int slots = 0;
  double worst_m = 0;
  for (std::uint8_t sv = 1; sv <= skyvis::kMaxGlonassSats; ++sv) {
    const skyvis::nav::GlonassEphemeris* eph = engine->ephemerides().latest_glonass(sv);
    if (eph == nullptr) continue;
    ++slots;
    skyvis::nav::GlonassArc arc;
    // A replay at 1 Hz across the whole validity, then jumps back and forth.
    std::vector<double> ages;
    for (double a = -1790.0; a <= 1790.0; a += 1.0) ages.push_back(a);
    for (double a : {500.0, -300.0, 1200.5, 1199.25, 0.0, -1700.0}) ages.push_back(a);
    for (const double age : ages) {
      const skyvis::nav::GpsTime t = skyvis::nav::add_seconds({eph->week, eph->toe_s}, age);
      skyvis::nav::SatState direct, continued;
      REQUIRE(skyvis::nav::compute_sat_state(*eph, t, direct) == skyvis::Status::Ok);
      REQUIRE(skyvis::nav::compute_sat_state(*eph, t, continued, arc) == skyvis::Status::Ok);
      const double dx = direct.pos_m[0] - continued.pos_m[0], dy = direct.pos_m[1] - continued.pos_m[1],
                   dz = direct.pos_m[2] - continued.pos_m[2];
      worst_m = std::max(worst_m, std::sqrt(dx * dx + dy * dy + dz * dz));
      CHECK(continued.clock_bias_s == direct.clock_bias_s);
    }
  }
  MESSAGE(slots << " GLONASS slots, worst position difference " << worst_m << " m");
  CHECK(slots >= 5);
  CHECK(worst_m < 0.01);  // the 1 cm of the satellite-position acceptance
}

TEST_CASE("forward model and the positioning stage are inverses: model-exact ranges give the point") {
  // Pseudoranges built by predict_satellite (range, satellite clock and group delay, Klobuchar,
  // Saastamoinen, a receiver clock) for the bundled log's ephemerides; the stage must return
  // the point and the clock — the noise-free limit of every simulated scenario.
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto engine = std::make_unique<skyvis::Engine>();
  Collect sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  REQUIRE(!sink.epochs.empty());
  const auto& last = sink.epochs.back();
  for (const auto& site : {std::array<double, 3>{53.4506, -2.2404, 100.0}, std::array<double, 3>{48.14, 11.58, 520.0}}) {
    skyvis::Geodetic g{site[0] * skyvis::kDegToRad, site[1] * skyvis::kDegToRad, site[2]};
    double rx[3];
    skyvis::geodetic_to_ecef(g, rx);
    constexpr double kClock_s = 2.5e-4;
    const skyvis::nav::GpsTime t{last.week, std::floor(last.tow_s)};
    std::vector<skyvis::Measurement> meas;
    for (const std::uint8_t gnss : {std::uint8_t{0}, std::uint8_t{2}, std::uint8_t{3}, std::uint8_t{6}}) {
      for (std::uint8_t sv = 1; sv < 64; ++sv) {
        skyvis::nav::SatellitePrediction p;
        if (!skyvis::nav::predict_satellite(engine->ephemerides(), gnss, sv, t, rx, p) || p.elevation_deg < 12.0) continue;
        skyvis::Measurement m;
        m.gnss_id = gnss;
        m.sv_id = sv;
        m.sig_id = static_cast<std::uint8_t>(gnss == 3 && skyvis::nav::is_bds_geo(sv) ? 1 : 0);
        m.freq_id = static_cast<std::uint8_t>(p.glonass_channel + 7);
        double gd = 0;
        if (gnss == 6) {
          const skyvis::nav::GlonassEphemeris* e = nullptr;
          REQUIRE(engine->ephemerides().select(6, sv, t.week, t.tow_s, e) == skyvis::Status::Ok);
          REQUIRE(skyvis::nav::group_delay(*e, m.sig_id, gd) == skyvis::Status::Ok);
        } else {
          const skyvis::nav::KeplerEphemeris* e = nullptr;
          REQUIRE(engine->ephemerides().select(gnss, sv, t.week, t.tow_s, e) == skyvis::Status::Ok);
          REQUIRE(skyvis::nav::group_delay(*e, m.sig_id, gd) == skyvis::Status::Ok);
        }
        const double f = skyvis::ubx::carrier_frequency_hz(gnss, m.sig_id, m.freq_id);
        m.pseudorange_m = p.range_m + skyvis::nav::kSpeedOfLight_m_s * (kClock_s - (p.clock_bias_s - gd)) +
                          p.iono_m * skyvis::nav::iono_frequency_scale(f, p.iono_ref_freq_hz) + p.tropo_m;
        m.cn0_dbhz = 45.0f;
        m.pr_valid = 1;
        meas.push_back(m);
      }
    }
    REQUIRE(meas.size() >= 6);
    const skyvis::nav::GpsTime tag = skyvis::nav::add_seconds(t, kClock_s);
    Collect out;
    auto solver = std::make_unique<skyvis::Engine>();
    solver->ephemerides().copy_sets_from(engine->ephemerides());
    solver->process_measurements(static_cast<std::uint16_t>(tag.week), tag.tow_s,
                                 skyvis::Span<const skyvis::Measurement>(meas.data(), meas.size()), out);
    REQUIRE(out.epochs.size() == 1);
    const skyvis::Solution& sol = out.epochs[0].solution;
    REQUIRE(sol.fix);
    const double err = std::sqrt((sol.ecef_m[0] - rx[0]) * (sol.ecef_m[0] - rx[0]) + (sol.ecef_m[1] - rx[1]) * (sol.ecef_m[1] - rx[1]) +
                                 (sol.ecef_m[2] - rx[2]) * (sol.ecef_m[2] - rx[2]));
    MESSAGE(meas.size() << " model-exact pseudoranges: position error " << err << " m");
    CHECK(err < 0.01);
    CHECK(sol.clock_bias_m[0] == doctest::Approx(skyvis::nav::kSpeedOfLight_m_s * kClock_s).epsilon(1e-6));
  }
}

TEST_CASE("positioning settings the solver would refuse every epoch are refused up front") {
  auto engine = std::make_unique<skyvis::Engine>();
  skyvis::solve::PositionConfig pc = engine->position_config();
  pc.solver.raim_alpha = 0.05;  // not a tabulated false-alarm probability
  CHECK(engine->set_position_config(pc) == skyvis::Status::InvalidArgument);
  CHECK(engine->position_config().solver.raim_alpha == 1e-3);  // unchanged
  pc.solver.raim_alpha = 1e-2;
  pc.solver.max_iterations = 0;
  CHECK(engine->set_position_config(pc) == skyvis::Status::InvalidArgument);
  pc.solver.max_iterations = 10;
  CHECK(engine->set_position_config(pc) == skyvis::Status::Ok);
  CHECK(engine->position_config().solver.raim_alpha == 1e-2);
}

TEST_CASE("ecef_to_geodetic near and at the poles, from the closed-form ECEF of known points") {
  // Above 80.2° the height comes from z (the p / cos φ form loses digits); a mutation audit
  // found its (1 − e²) term unchecked: no test went above 80.2°.
  for (const double lat_deg : {80.0, 85.0, 89.9, 90.0, -87.5, -90.0}) {
    for (const double h : {0.0, 1234.5, -50.0}) {
      const double lat = lat_deg * skyvis::kDegToRad, lon = 33.0 * skyvis::kDegToRad;
      const double n = skyvis::kWgs84A_m / std::sqrt(1.0 - skyvis::kWgs84E2 * std::sin(lat) * std::sin(lat));
      const double ecef[3] = {(n + h) * std::cos(lat) * std::cos(lon), (n + h) * std::cos(lat) * std::sin(lon),
                              (n * (1.0 - skyvis::kWgs84E2) + h) * std::sin(lat)};
      const skyvis::Geodetic g = skyvis::ecef_to_geodetic(ecef);
      CHECK(g.lat_rad == doctest::Approx(lat).epsilon(1e-12));
      CHECK(std::fabs(g.height_m - h) < 1e-3);
    }
  }
}
