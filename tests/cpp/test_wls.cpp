// SPDX-License-Identifier: BSD-3-Clause
/// @brief LS/WLS solver and RAIM on synthetic GPS-altitude constellations (Manchester, Hong Kong):
///        exact solutions, noise against DOP·σ, outlier exclusion, degenerate geometry, DOP
///        against the closed form of a zenith + 3-at-equal-elevation constellation, and the two
///        weight models against values computed separately (Python, from the papers' formulas).
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>
#include <random>
#include <vector>

#include "skyvis/geodesy.hpp"
#include "skyvis/solve/wls.hpp"

using namespace skyvis;
using namespace skyvis::solve;

namespace {

constexpr double kOrbitRadius_m = 6378137.0 + 20200.0e3;  // GPS MEO: ~20 200 km altitude

struct Site {
  Geodetic geo;
  double ecef[3];
  Eigen::Matrix3d ecef_R_enu;  // columns: east, north, up (written here, not geometry.hpp's)
};

Site make_site(double lat_deg, double lon_deg, double h_m) {
  Site s;
  s.geo.lat_rad = lat_deg * kDegToRad;
  s.geo.lon_rad = lon_deg * kDegToRad;
  s.geo.height_m = h_m;
  geodetic_to_ecef(s.geo, s.ecef);
  const double sp = std::sin(s.geo.lat_rad), cp = std::cos(s.geo.lat_rad);
  const double sl = std::sin(s.geo.lon_rad), cl = std::cos(s.geo.lon_rad);
  s.ecef_R_enu.col(0) << -sl, cl, 0;
  s.ecef_R_enu.col(1) << -sp * cl, -sp * sl, cp;
  s.ecef_R_enu.col(2) << cp * cl, cp * sl, sp;
  return s;
}

Site manchester() { return make_site(53.45, -2.24, 100.0); }
Site hong_kong() { return make_site(22.30, 114.17, 50.0); }

/// Satellite on the 26 578 km sphere seen at (az, el) from the site.
Eigen::Vector3d sat_at(const Site& s, double az_deg, double el_deg) {
  const double az = az_deg * kDegToRad, el = el_deg * kDegToRad;
  const Eigen::Vector3d u_enu(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az),
                              std::sin(el));
  const Eigen::Vector3d u = s.ecef_R_enu * u_enu;
  const Eigen::Vector3d r0(s.ecef[0], s.ecef[1], s.ecef[2]);
  const double b = r0.dot(u);
  const double range = -b + std::sqrt(b * b - r0.squaredNorm() + kOrbitRadius_m * kOrbitRadius_m);
  return r0 + range * u;
}

struct AzEl {
  double az, el;
  std::uint8_t sys;
};

// 10 satellites, two systems (GPS-like 0, Galileo-like 1), elevations 15..85°.
const std::vector<AzEl> kSky = {{10, 75, 0},  {80, 40, 0},  {150, 25, 0}, {220, 55, 0},
                                {300, 15, 0}, {40, 20, 1},  {120, 60, 1}, {200, 30, 1},
                                {260, 85, 1}, {330, 45, 1}};
constexpr double kClock0_m = 12345.678;  // receiver clock vs system 0 [m]
constexpr double kClock1_m = -987.654;   // receiver clock vs system 1 [m]

std::vector<SolverMeasurement> make_meas(const Site& s, const std::vector<AzEl>& sky,
                                         double cn0_dbhz = 45.0) {
  std::vector<SolverMeasurement> out;
  for (const AzEl& a : sky) {
    SolverMeasurement m;
    const Eigen::Vector3d p = sat_at(s, a.az, a.el);
    for (int k = 0; k < 3; ++k) m.sat_pos_m[k] = p(k);
    const Eigen::Vector3d r0(s.ecef[0], s.ecef[1], s.ecef[2]);
    m.pseudorange_corrected_m = (p - r0).norm() + (a.sys == 0 ? kClock0_m : kClock1_m);
    m.elevation_deg = static_cast<float>(a.el);
    m.cn0_dbhz = static_cast<float>(cn0_dbhz);
    m.system_index = a.sys;
    out.push_back(m);
  }
  return out;
}

Span<const SolverMeasurement> span_of(const std::vector<SolverMeasurement>& v) {
  return {v.data(), v.size()};
}

double pos_error(const SolverResult& r, const Site& s) {
  return std::sqrt((r.ecef_m[0] - s.ecef[0]) * (r.ecef_m[0] - s.ecef[0]) +
                   (r.ecef_m[1] - s.ecef[1]) * (r.ecef_m[1] - s.ecef[1]) +
                   (r.ecef_m[2] - s.ecef[2]) * (r.ecef_m[2] - s.ecef[2]));
}

const double kZero[3] = {0, 0, 0};

}  // namespace

TEST_CASE("exact ranges, two clocks, from the Earth centre: Manchester and Hong Kong") {
  for (const Site& s : {manchester(), hong_kong()}) {
    const auto meas = make_meas(s, kSky);
    for (Mode mode : {Mode::Ls, Mode::Wls}) {
      SolverConfig cfg;
      cfg.mode = mode;
      SolverResult r;
      REQUIRE(solve_position(span_of(meas), cfg, kZero, r) == Status::Ok);
      CHECK(r.status == Status::Ok);
      CHECK(r.converged);
      CHECK(pos_error(r, s) < 1e-4);
      CHECK(std::fabs(r.clock_bias_m[0] - kClock0_m) < 1e-4);
      CHECK(std::fabs(r.clock_bias_m[1] - kClock1_m) < 1e-4);
      CHECK(r.clock_systems_used == 0x3);
      CHECK(r.nsat_used == 10);
      CHECK(r.dof == 10 - 5);
      CHECK(r.residual_rms_m < 1e-5);
      CHECK(r.chi2 < 1e-8);
      CHECK(r.raim_tested);
      CHECK(r.raim_passed);
      CHECK(r.excluded == 0);
      CHECK(r.iterations <= 2 * cfg.max_iterations);
      REQUIRE(r.used.size() == meas.size());
      for (std::size_t i = 0; i < meas.size(); ++i) {
        CHECK(r.used[i]);
        CHECK(r.use[i] == MeasurementUse::Used);
        CHECK(std::fabs(r.residual_m[i]) < 1e-5);
        CHECK(r.elevation_deg[i] == doctest::Approx(kSky[i].el).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("exact ranges from a start 50 km off converge too") {
  const Site s = hong_kong();
  const auto meas = make_meas(s, kSky);
  const double start[3] = {s.ecef[0] + 30e3, s.ecef[1] - 30e3, s.ecef[2] + 20e3};
  SolverResult r;
  REQUIRE(solve_position(span_of(meas), SolverConfig{}, start, r) == Status::Ok);
  CHECK(pos_error(r, s) < 1e-4);
  CHECK(std::fabs(r.clock_bias_m[1] - kClock1_m) < 1e-4);
}

TEST_CASE("Gaussian noise: error consistent with PDOP·σ (LS) and chi2 with dof (WLS)") {
  const Site s = manchester();
  const auto clean = make_meas(s, kSky);
  std::mt19937 rng(20260101u);
  std::normal_distribution<double> n01(0.0, 1.0);
  constexpr int kTrials = 400;

  SolverConfig ls;
  ls.mode = Mode::Ls;
  ls.ls_sigma_m = 1.0;
  double sum_err2_over_pdop2 = 0;
  int false_alarms = 0;
  for (int t = 0; t < kTrials; ++t) {
    auto meas = clean;
    for (auto& m : meas) m.pseudorange_corrected_m += ls.ls_sigma_m * n01(rng);
    SolverResult r;
    REQUIRE(solve_position(span_of(meas), ls, kZero, r) == Status::Ok);
    const double e = pos_error(r, s);
    sum_err2_over_pdop2 += e * e / (r.pdop * r.pdop * ls.ls_sigma_m * ls.ls_sigma_m);
    false_alarms += r.excluded;
  }
  // E|err|² = PDOP²σ² for equal σ; 400 trials → the mean ratio is 1 ± ~0.04 (1σ).
  CHECK(sum_err2_over_pdop2 / kTrials == doctest::Approx(1.0).epsilon(0.15));
  CHECK(false_alarms <= 4);  // alpha = 1e-3 → ~0.4 expected

  SolverConfig wls;  // elevation weights; noise drawn with the model's σ
  double sum_chi2_over_dof = 0;
  for (int t = 0; t < kTrials; ++t) {
    auto meas = clean;
    for (auto& m : meas) {
      m.pseudorange_corrected_m +=
          std::sqrt(variance_elevation(m.elevation_deg, wls.elev_a_m, wls.elev_b_m)) * n01(rng);
    }
    SolverResult r;
    REQUIRE(solve_position(span_of(meas), wls, kZero, r) == Status::Ok);
    sum_chi2_over_dof += r.chi2 / r.dof;
  }
  CHECK(sum_chi2_over_dof / kTrials == doctest::Approx(1.0).epsilon(0.15));
}

TEST_CASE("RAIM detects and excludes a 200 m outlier; the solution returns to the noise level") {
  for (const Site& s : {manchester(), hong_kong()}) {
    auto meas = make_meas(s, kSky);
    std::mt19937 rng(7u);
    std::normal_distribution<double> n01(0.0, 1.0);
    const SolverConfig cfg;
    for (auto& m : meas) {
      m.pseudorange_corrected_m +=
          std::sqrt(variance_elevation(m.elevation_deg, cfg.elev_a_m, cfg.elev_b_m)) * n01(rng);
    }
    SolverResult clean;
    REQUIRE(solve_position(span_of(meas), cfg, kZero, clean) == Status::Ok);
    REQUIRE(clean.excluded == 0);

    constexpr std::size_t kBad = 3;
    meas[kBad].pseudorange_corrected_m += 200.0;
    SolverConfig no_raim = cfg;
    no_raim.raim = false;
    SolverResult bad;
    REQUIRE(solve_position(span_of(meas), no_raim, kZero, bad) == Status::Ok);
    CHECK(pos_error(bad, s) > 20.0);

    SolverResult r;
    REQUIRE(solve_position(span_of(meas), cfg, kZero, r) == Status::Ok);
    CHECK(r.excluded == 1);
    CHECK(r.raim_passed);
    CHECK_FALSE(r.used[kBad]);
    CHECK(r.use[kBad] == MeasurementUse::RaimExcluded);
    CHECK(r.nsat_used == 9);
    CHECK(r.residual_m[kBad] == doctest::Approx(200.0).epsilon(0.05));
    // Back at the noise level: within 5·PDOP·σ_max of the truth, and close to the clean fix.
    CHECK(pos_error(r, s) < 5.0 * r.pdop * std::sqrt(variance_elevation(15.0, 0.3, 0.3)));
    CHECK(pos_error(r, s) < 3.0);
  }
}

TEST_CASE("RAIM stops at max_exclusions and keeps a degree of freedom") {
  // Two mutants passed every test (a second mutation audit): excluding one past the limit,
  // and excluding down to dof 0, where the reduced set could not be tested.
  const Site s = manchester();
  auto meas = make_meas(s, kSky);
  meas[1].pseudorange_corrected_m += 300.0;
  meas[6].pseudorange_corrected_m += 200.0;
  for (const int limit : {0, 1, 2}) {
    SolverConfig cfg;
    cfg.max_exclusions = limit;
    SolverResult r;
    REQUIRE(solve_position(span_of(meas), cfg, kZero, r) == Status::Ok);
    CHECK(r.excluded == limit);
    CHECK(r.raim_passed == (limit == 2));
  }
  // One system, five satellites: four unknowns, dof 1. An outlier is detected, but excluding
  // it would leave dof 0: it stays, and the test stays failed.
  const std::vector<AzEl> five(kSky.begin(), kSky.begin() + 5);
  auto single = make_meas(s, five);
  single[2].pseudorange_corrected_m += 300.0;
  SolverResult r;
  REQUIRE(solve_position(span_of(single), SolverConfig{}, kZero, r) == Status::Ok);
  CHECK(r.raim_tested);
  CHECK_FALSE(r.raim_passed);
  CHECK(r.excluded == 0);
  CHECK(r.nsat_used == 5);
}

TEST_CASE("fewer measurements than unknowns: NotEnoughSatellites") {
  const Site s = manchester();
  const std::vector<AzEl> three = {{0, 60, 0}, {120, 30, 0}, {240, 45, 0}};
  auto meas = make_meas(s, three);
  SolverResult r;
  CHECK(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::NotEnoughSatellites);
  CHECK(r.status == Status::NotEnoughSatellites);
  CHECK_FALSE(r.converged);

  // Four satellites but two systems: five unknowns.
  const std::vector<AzEl> four = {{0, 60, 0}, {120, 30, 0}, {240, 45, 1}, {300, 20, 0}};
  meas = make_meas(s, four);
  CHECK(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::NotEnoughSatellites);

  // Five with one switched off by the caller.
  const std::vector<AzEl> five = {{0, 60, 0}, {120, 30, 0}, {240, 45, 0}, {300, 20, 0},
                                  {60, 80, 0}};
  meas = make_meas(s, five);
  CHECK(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::Ok);
  meas[4].include = false;
  meas[2].include = false;
  CHECK(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::NotEnoughSatellites);
}

TEST_CASE("degenerate geometry: SingularGeometry") {
  const Site s = manchester();
  SolverConfig cfg;
  cfg.raim = false;
  SUBCASE("all satellites on one elevation cone (clock and up inseparable)") {
    const std::vector<AzEl> cone = {{0, 35, 0},   {60, 35, 0},  {120, 35, 0},
                                    {180, 35, 0}, {240, 35, 0}, {300, 35, 0}};
    const auto meas = make_meas(s, cone);
    SolverResult r;
    CHECK(solve_position(span_of(meas), cfg, s.ecef, r) == Status::SingularGeometry);
    CHECK_FALSE(r.converged);
  }
  SUBCASE("all satellites in one vertical plane through the receiver") {
    const std::vector<AzEl> plane = {{0, 20, 0}, {0, 50, 0}, {0, 80, 0}, {180, 30, 0},
                                     {180, 60, 0}};
    const auto meas = make_meas(s, plane);
    SolverResult r;
    CHECK(solve_position(span_of(meas), cfg, s.ecef, r) == Status::SingularGeometry);
  }
}

TEST_CASE("include=false and correction_m (WLS-NE / WLS-NC hooks), elevation mask") {
  const Site s = manchester();
  auto meas = make_meas(s, kSky);
  meas[1].pseudorange_corrected_m += 5000.0;  // excluded by the caller
  meas[1].include = false;
  meas[6].pseudorange_corrected_m += 37.5;    // NLOS delay, corrected
  meas[6].correction_m = 37.5;
  // An extra low satellite with a gross error, below the 10° mask.
  std::vector<AzEl> low = {{100, 5, 0}};
  auto extra = make_meas(s, low);
  extra[0].pseudorange_corrected_m += 800.0;
  meas.push_back(extra[0]);

  SolverConfig cfg;
  cfg.raim = false;
  SolverResult r;
  REQUIRE(solve_position(span_of(meas), cfg, kZero, r) == Status::Ok);
  CHECK(pos_error(r, s) < 1e-4);
  CHECK(r.nsat_used == 9);
  CHECK(r.use[1] == MeasurementUse::NotIncluded);
  CHECK_FALSE(r.used[1]);
  CHECK(r.residual_m[1] == doctest::Approx(5000.0).epsilon(1e-6));
  CHECK(r.use[6] == MeasurementUse::Used);
  CHECK(std::fabs(r.residual_m[6]) < 1e-5);
  CHECK(r.use[10] == MeasurementUse::BelowMask);
  CHECK(r.elevation_deg[10] == doctest::Approx(5.0).epsilon(1e-9));

  cfg.elevation_mask_deg = 0.0;  // now the low satellite is used and pulls the fix away
  REQUIRE(solve_position(span_of(meas), cfg, kZero, r) == Status::Ok);
  CHECK(r.nsat_used == 10);
  CHECK(pos_error(r, s) > 1.0);
}

TEST_CASE("DOP: zenith + three at equal elevation 120° apart, against the closed form") {
  // Rows h = [-cos e sin az, -cos e cos az, -sin e, 1] in ENU. With azimuths 0/120/240 the
  // east/north sums vanish: HᵀH = diag-blocks E,N = 1.5 cos² e; (U,clock) = [[3s²+1, -(3s+1)],
  // [-(3s+1), 4]] with det 3(1-s)². Hence HDOP² = 4/(3cos²e), VDOP² = 4/(3(1-s)²),
  // TDOP² = (3s²+1)/(3(1-s)²).
  for (const Site& s : {manchester(), hong_kong()}) {
    for (double e_deg : {15.0, 30.0, 45.0}) {
      const std::vector<AzEl> sky = {{0, 90, 0}, {0, e_deg, 0}, {120, e_deg, 0},
                                     {240, e_deg, 0}};
      const auto meas = make_meas(s, sky);
      SolverResult r;
      REQUIRE(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::Ok);
      CHECK(pos_error(r, s) < 1e-4);
      CHECK(r.dof == 0);
      CHECK_FALSE(r.raim_tested);
      const double e = e_deg * kDegToRad, sn = std::sin(e), cs = std::cos(e);
      const double hdop2 = 4.0 / (3.0 * cs * cs);
      const double vdop2 = 4.0 / (3.0 * (1 - sn) * (1 - sn));
      const double tdop2 = (3.0 * sn * sn + 1.0) / (3.0 * (1 - sn) * (1 - sn));
      CHECK(r.hdop == doctest::Approx(std::sqrt(hdop2)).epsilon(1e-9));
      CHECK(r.vdop == doctest::Approx(std::sqrt(vdop2)).epsilon(1e-9));
      CHECK(r.pdop == doctest::Approx(std::sqrt(hdop2 + vdop2)).epsilon(1e-9));
      CHECK(r.gdop == doctest::Approx(std::sqrt(hdop2 + vdop2 + tdop2)).epsilon(1e-9));

      // The same by an explicit 4×4 inverse of the ENU design matrix.
      Eigen::Matrix4d h;
      for (int i = 0; i < 4; ++i) {
        const double az = sky[static_cast<std::size_t>(i)].az * kDegToRad;
        const double el = sky[static_cast<std::size_t>(i)].el * kDegToRad;
        h.row(i) << -std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), -std::sin(el),
            1.0;
      }
      const Eigen::Matrix4d q = (h.transpose() * h).inverse();
      CHECK(r.hdop == doctest::Approx(std::sqrt(q(0, 0) + q(1, 1))).epsilon(1e-9));
      CHECK(r.vdop == doctest::Approx(std::sqrt(q(2, 2))).epsilon(1e-9));
      CHECK(r.gdop == doctest::Approx(std::sqrt(q.trace())).epsilon(1e-9));
    }
  }
}

TEST_CASE("weight models against their formulas") {
  // RTKLIB elevation model, a = b = 0.3 m: σ² = 0.09 + 0.09 / sin² el.
  CHECK(variance_elevation(90.0, 0.3, 0.3) == doctest::Approx(0.18).epsilon(1e-12));
  CHECK(variance_elevation(30.0, 0.3, 0.3) == doctest::Approx(0.45).epsilon(1e-12));
  CHECK(variance_elevation(10.0, 0.3, 0.3) == doctest::Approx(3.0747093729773725).epsilon(1e-12));
  CHECK(variance_elevation(-5.0, 0.3, 0.3) == variance_elevation(1.0, 0.3, 0.3));

  // Realini & Reguzzoni, T=50, A=30, a=30, F=10, σ0 = 0.3 m (values from an independent Python
  // transcription of goGPS weighting mode 3).
  const SolverConfig cfg;
  struct Point {
    double el_deg, cn0_dbhz, variance_m2;
  };
  const Point points[] = {{45.0, 30.0, 0.9994403613337588}, {20.0, 40.0, 1.820211876270456},
                          {90.0, 10.0, 2.7 /* = A σ0² */},  {60.0, 25.0, 1.0180939046139679},
                          {15.0, 50.0, 0.09 /* S ≥ T */},   {15.0, 55.0, 0.09}};
  for (const Point& p : points) {
    CHECK(variance_cn0_elevation(p.el_deg, p.cn0_dbhz, cfg) ==
          doctest::Approx(p.variance_m2).epsilon(1e-12));
  }

  // The solver reports 1/σ² of the chosen model at its own elevations.
  const Site s = hong_kong();
  auto meas = make_meas(s, kSky, 35.0);
  SolverConfig c = cfg;
  c.weighting = Weighting::Cn0Elevation;
  SolverResult r;
  REQUIRE(solve_position(span_of(meas), c, kZero, r) == Status::Ok);
  CHECK(pos_error(r, s) < 1e-4);
  for (std::size_t i = 0; i < meas.size(); ++i) {
    CHECK(r.weight[i] ==
          doctest::Approx(1.0 / variance_cn0_elevation(kSky[i].el, 35.0, c)).epsilon(1e-6));  // stored as float
  }
  c.mode = Mode::Ls;
  REQUIRE(solve_position(span_of(meas), c, kZero, r) == Status::Ok);
  CHECK(r.weight[0] == doctest::Approx(1.0 / (c.ls_sigma_m * c.ls_sigma_m)));
}

TEST_CASE("chi-square thresholds") {
  double t = 0;
  REQUIRE(chi2_threshold(1e-3, 1, t) == Status::Ok);
  CHECK(t == doctest::Approx(10.8276).epsilon(1e-5));  // RTKLIB chisqr[0] = 10.8
  REQUIRE(chi2_threshold(1e-3, 60, t) == Status::Ok);
  CHECK(t == doctest::Approx(99.6072).epsilon(1e-5));
  // Wilson–Hilferty above the table, against scipy.stats.chi2.isf.
  REQUIRE(chi2_threshold(1e-3, 61, t) == Status::Ok);
  CHECK(t == doctest::Approx(100.88788530685825).epsilon(3e-3));
  REQUIRE(chi2_threshold(1e-2, 100, t) == Status::Ok);
  CHECK(t == doctest::Approx(135.80672317102676).epsilon(3e-3));
  REQUIRE(chi2_threshold(1e-4, 120, t) == Status::Ok);
  CHECK(t == doctest::Approx(186.32598544582243).epsilon(3e-3));
  CHECK(chi2_threshold(0.05, 5, t) == Status::InvalidArgument);
  CHECK(chi2_threshold(1e-3, 0, t) == Status::InvalidArgument);
}

TEST_CASE("bad inputs") {
  const Site s = manchester();
  auto meas = make_meas(s, kSky);
  SolverResult r;
  SolverConfig cfg;
  cfg.raim_alpha = 0.05;
  CHECK(solve_position(span_of(meas), cfg, kZero, r) == Status::InvalidArgument);
  const double nan_start[3] = {std::nan(""), 0, 0};
  CHECK(solve_position(span_of(meas), SolverConfig{}, nan_start, r) == Status::InvalidArgument);

  // An invalid measurement is skipped, reported, and does not disturb the fix.
  meas[0].system_index = static_cast<std::uint8_t>(kMaxClockSystems);
  meas[2].pseudorange_corrected_m = std::nan("");
  REQUIRE(solve_position(span_of(meas), SolverConfig{}, kZero, r) == Status::Ok);
  CHECK(r.use[0] == MeasurementUse::Invalid);
  CHECK(r.use[2] == MeasurementUse::Invalid);
  CHECK(r.nsat_used == 8);
  CHECK(pos_error(r, s) < 1e-4);

  std::vector<SolverMeasurement> many(kMaxMeasurements + 1, meas[1]);
  CHECK(solve_position(span_of(many), SolverConfig{}, kZero, r) == Status::CapacityExceeded);
}
