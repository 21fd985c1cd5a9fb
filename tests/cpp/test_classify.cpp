// SPDX-License-Identifier: BSD-3-Clause
/// @brief LOS/NLOS stage: model-file parser (valid, malformed, over capacity), features against
///        hand computations, the C/N0 rule with per-signal thresholds, SVM sign and feature
///        mapping, non-tracked satellites, and WLS-NE in the engine on the bundled log.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "skyvis/classify/classifier.hpp"
#include "skyvis/classify/features.hpp"
#include "skyvis/classify/svm_model_file.hpp"
#include "skyvis/engine.hpp"
#include "test_support.hpp"

using namespace skyvis;
using namespace skyvis::classify;

namespace {

const char* kModel =
    "# a comment\n"
    "skyvis-svm 1\n"
    "features cn0_dbhz elevation_deg\n"
    "classes LOS NLOS\n"
    "C 2\n"
    "gamma 0.5\n"
    "bias -0.25\n"
    "scale_mean 40 30\n"
    "scale_std 5 10\n"
    "support_vectors 2\n"
    "1.5 -1 0\n"
    "-0.5 1 0.5\n";

Status parse(const std::string& text, SvmModelFile& out, SvmParseError& why) {
  return parse_svm_model(text.data(), text.size(), out, why);
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto i = s.find(from);
  REQUIRE(i != std::string::npos);
  return s.replace(i, from.size(), to);
}

Measurement signal(std::uint8_t gnss, std::uint8_t sv, std::uint8_t sig, double pr, float doppler, float lock_s) {
  Measurement m;
  m.gnss_id = gnss;
  m.sv_id = sv;
  m.sig_id = sig;
  m.pseudorange_m = pr;
  m.doppler_hz = doppler;
  m.locktime_s = lock_s;
  m.pr_valid = 1;
  m.cn0_dbhz = 40;
  return m;
}

struct Sink final : EpochSink {
  std::vector<std::unique_ptr<EpochResult>> epochs;
  void on_epoch(const EpochResult& e) override { epochs.push_back(std::make_unique<EpochResult>(e)); }
};

}  // namespace

TEST_CASE("model_file_parses") {
  auto f = std::make_unique<SvmModelFile>();
  SvmParseError why;
  REQUIRE(parse(kModel, *f, why) == Status::Ok);
  CHECK(f->model.n_features == 2);
  CHECK(std::string(f->feature_names[1]) == "elevation_deg");
  CHECK(std::string(f->class_names[0]) == "LOS");
  CHECK(f->C == 2.0f);
  CHECK(f->model.gamma == 0.5f);
  CHECK(f->model.bias == -0.25f);
  CHECK(f->model.scale_std[1] == 10.0f);
  REQUIRE(f->model.n_sv == 2);
  CHECK(f->model.dual_coef[1] == -0.5f);
  CHECK(f->model.support_vectors[1][1] == 0.5f);
  // decision at x = (45, 30): z = (1, 0); K to sv0 = exp(-0.5·4) , to sv1 = exp(-0.5·0.25)
  const float x[2] = {45, 30};
  CHECK(decision(f->model, x) == doctest::Approx(1.5 * std::exp(-2.0) - 0.5 * std::exp(-0.125) - 0.25).epsilon(1e-6));
}

TEST_CASE("model_file_errors_name_the_line") {
  auto f = std::make_unique<SvmModelFile>();
  SvmParseError why;
  struct Case {
    std::string text;
    int line;
  };
  const std::string m = kModel;
  const Case cases[] = {
      {"", 0},
      {"{\"format\": \"json\"}\n", 1},
      {replaced(m, "skyvis-svm 1", "skyvis-svm 2"), 2},
      {replaced(m, "gamma 0.5", "gamma -1"), 6},
      {replaced(m, "gamma 0.5", "gamma nan"), 6},
      {replaced(m, "bias -0.25", "bias"), 7},
      {replaced(m, "scale_mean 40 30", "scale_mean 40"), 8},
      {replaced(m, "scale_std 5 10", "scale_std 5 0"), 9},
      {replaced(m, "support_vectors 2", "support_vectors 3"), 12},
      {replaced(m, "support_vectors 2", "support_vectors 1"), 12},
      {replaced(m, "-0.5 1 0.5", "-0.5 1"), 12},
      {replaced(m, "-0.5 1 0.5", "-0.5 1 x"), 12},
      {replaced(m, "C 2", "colour 2"), 5},
      {replaced(m, "classes LOS NLOS", "classes LOS"), 4},
      {replaced(m, "bias -0.25\n", ""), 11},
  };
  for (const Case& c : cases) {
    INFO(c.text);
    CHECK(parse(c.text, *f, why) == Status::InvalidArgument);
    CHECK(why.line == c.line);
    CHECK(std::strlen(why.message) > 5);
  }
  CHECK(parse(replaced(m, "support_vectors 2", "support_vectors 100000"), *f, why) == Status::CapacityExceeded);
  CHECK(parse(replaced(m, "features cn0_dbhz elevation_deg", "features a b c d e f g h i"), *f, why) ==
        Status::CapacityExceeded);
}

TEST_CASE("stage_checks_model_features_and_classes") {
  auto f = std::make_unique<SvmModelFile>();
  auto stage = std::make_unique<ClassifyStage>();
  SvmParseError why;
  REQUIRE(parse(replaced(kModel, "elevation_deg", "sky_colour"), *f, why) == Status::Ok);
  CHECK(stage->set_svm_model(*f, why) == Status::InvalidArgument);
  REQUIRE(parse(replaced(kModel, "classes LOS NLOS", "classes 0 1"), *f, why) == Status::Ok);
  CHECK(stage->set_svm_model(*f, why) == Status::InvalidArgument);
  CHECK_FALSE(stage->has_svm_model());

  // Same model with the classes swapped: the score (> 0 = NLOS) changes sign.
  auto epoch = std::make_unique<EpochResult>();
  Measurement m = signal(0, 5, 0, 2.0e7, 0, 10);
  m.cn0_dbhz = 45;
  m.elevation_deg = 30;
  (void)epoch->meas.push_back(m);
  SatelliteRow row;
  row.gnss_id = 0;
  row.sv_id = 5;
  row.tracked = 1;
  row.meas_index = 0;
  (void)epoch->sats.push_back(row);
  ClassifyConfig cfg;
  cfg.method = Method::Svm;
  REQUIRE(stage->configure(cfg) == Status::Ok);
  REQUIRE(parse(kModel, *f, why) == Status::Ok);
  REQUIRE(stage->set_svm_model(*f, why) == Status::Ok);
  stage->classify(*epoch);
  const float x[2] = {45, 30};
  const float d = decision(f->model, x);
  CHECK(epoch->meas[0].nlos_score == doctest::Approx(d));
  REQUIRE(parse(replaced(kModel, "classes LOS NLOS", "classes NLOS LOS"), *f, why) == Status::Ok);
  REQUIRE(stage->set_svm_model(*f, why) == Status::Ok);
  stage->classify(*epoch);
  CHECK(epoch->meas[0].nlos_score == doctest::Approx(-d));
  CHECK(epoch->meas[0].label == static_cast<std::int8_t>(d > 0 ? Label::Los : Label::Nlos));
}

TEST_CASE("residual_norm_is_residual_over_robust_spread") {
  auto e = std::make_unique<EpochResult>();
  e->solution.fix = true;
  const float res[] = {1.0f, -2.0f, 3.0f, 0.5f, 10.0f};
  for (std::uint8_t i = 0; i < 5; ++i) {
    Measurement m = signal(0, static_cast<std::uint8_t>(i + 1), 0, 2.0e7, 0, 1);
    m.residual_m = res[i];
    (void)e->meas.push_back(m);
  }
  (void)e->meas.push_back(signal(0, 9, 3, 2.0e7, 0, 1));  // an L2 signal: no residual
  FeatureStage f;
  f.compute(*e);
  const double s = 1.4826 * 2.0;  // median of |1, 2, 3, 0.5, 10| = 2
  for (std::size_t i = 0; i < 5; ++i) CHECK(e->meas[i].residual_norm == doctest::Approx(std::fabs(res[i]) / s).epsilon(1e-5));
  CHECK(std::isnan(e->meas[5].residual_norm));
  // Tiny residuals: the 0.5 m floor.
  for (std::size_t i = 0; i < 5; ++i) e->meas[i].residual_m = 0.01f * static_cast<float>(i + 1);
  f.compute(*e);
  CHECK(e->meas[4].residual_norm == doctest::Approx(0.05 / 0.5));
  // No fix: no residual feature.
  e->solution.fix = false;
  f.compute(*e);
  CHECK(std::isnan(e->meas[0].residual_norm));
}

TEST_CASE("rate_consistency_against_hand_computation") {
  const double c = 299792458.0, f_l1 = 1575.42e6, lambda = c / f_l1;
  // Four GPS L1 signals. Range rates r_i; Doppler D = -r/λ at both epochs; pseudoranges move by
  // r·dt, except satellite 3, whose pseudorange grows by 5 m more (a lengthening reflection).
  const double rate[] = {-300.0, 120.0, 640.0, 15.0};
  const double dt = 1.0;
  auto run = [&](double clock_step_m, float lock2, double interval) {
    auto e1 = std::make_unique<EpochResult>();
    auto e2 = std::make_unique<EpochResult>();
    e1->week = e2->week = 2300;
    e1->tow_s = 1000.0;
    e2->tow_s = 1000.0 + interval;
    for (std::uint8_t i = 0; i < 4; ++i) {
      const float dop = static_cast<float>(-rate[i] / lambda);
      (void)e1->meas.push_back(signal(0, static_cast<std::uint8_t>(i + 1), 0, 2.1e7, dop, 20.0f));
      const double extra = i == 2 ? 5.0 : 0.0;
      (void)e2->meas.push_back(signal(0, static_cast<std::uint8_t>(i + 1), 0,
                                      2.1e7 + rate[i] * interval + extra + clock_step_m, dop, lock2));
    }
    FeatureStage f;
    f.compute(*e1);
    CHECK(std::isnan(e1->meas[0].pr_rate_consistency_m_s));  // no previous epoch
    f.compute(*e2);
    std::vector<float> out;
    for (const Measurement& m : e2->meas) out.push_back(m.pr_rate_consistency_m_s);
    return out;
  };
  // d = (5 / dt) for satellite 3, ~0 for the others; the median (2.5 / 4 → between 0 and 0) is 0.
  auto v = run(0.0, 21.0f, dt);
  CHECK(v[2] == doctest::Approx(5.0).epsilon(1e-3));
  for (int i : {0, 1, 3}) CHECK(std::fabs(v[static_cast<std::size_t>(i)]) < 1e-3);
  // A receiver clock step of 300 km shifts every pseudorange: removed as the common part.
  v = run(3.0e5, 21.0f, dt);
  CHECK(v[2] == doctest::Approx(5.0).epsilon(1e-3));
  CHECK(std::fabs(v[0]) < 1e-2);
  // Lock time restarted within the interval: no feature.
  v = run(0.0, 0.5f, dt);
  for (float x : v) CHECK(std::isnan(x));
  // Interval over kMaxRateInterval_s: no feature.
  v = run(0.0, 100.0f, 5.0);
  for (float x : v) CHECK(std::isnan(x));
}

TEST_CASE("cn0_rule_with_per_signal_thresholds_and_non_tracked") {
  auto e = std::make_unique<EpochResult>();
  Measurement l1 = signal(0, 3, 0, 2e7, 0, 1);
  l1.cn0_dbhz = 34;  // below 35: NLOS
  Measurement l2 = signal(0, 3, 3, 2e7, 0, 1);
  l2.cn0_dbhz = 45;  // the satellite's label comes from its L1 signal
  Measurement e5 = signal(2, 7, 5, 2e7, 0, 1);  // a satellite tracked on E5b only
  e5.cn0_dbhz = 32;
  (void)e->meas.push_back(l1);
  (void)e->meas.push_back(l2);
  (void)e->meas.push_back(e5);
  SatelliteRow a;
  a.gnss_id = 0, a.sv_id = 3, a.tracked = 1, a.meas_index = 0;
  SatelliteRow b;
  b.gnss_id = 2, b.sv_id = 7, b.tracked = 1, b.meas_index = 2;
  SatelliteRow up;  // known from ephemeris, not tracked, above kUntrackedNlosMinElevationDeg
  up.gnss_id = 3, up.sv_id = 20, up.tracked = 0, up.has_ephemeris = 1, up.elevation_deg = 40;
  SatelliteRow low = up;
  low.sv_id = 21, low.elevation_deg = 5;
  for (const SatelliteRow& r : {a, b, up, low}) (void)e->sats.push_back(r);
  ClassifyConfig cfg;
  cfg.per_signal[0] = Cn0Threshold{2, 5, 30.0f};  // Galileo E5bQ: 30 dB-Hz
  cfg.per_signal_count = 1;
  auto stage = std::make_unique<ClassifyStage>();
  REQUIRE(stage->configure(cfg) == Status::Ok);
  stage->classify(*e);
  stage->label_satellites(*e);
  CHECK(e->meas[0].label == 1);
  CHECK(e->meas[0].nlos_score == doctest::Approx(1.0));
  CHECK(e->meas[1].label == 1);
  CHECK(e->meas[2].label == 0);
  CHECK(e->meas[2].nlos_score == doctest::Approx(-2.0));
  CHECK(e->sats[0].label == 1);
  CHECK(e->sats[1].label == 0);
  CHECK(e->sats[2].label == 1);   // paper 000 Table 1: not tracked (from 10° up) = NLOS
  CHECK(e->sats[3].label == -1);  // below 10°: no claim
  cfg.method = Method::None;
  REQUIRE(stage->configure(cfg) == Status::Ok);
  stage->classify(*e);
  stage->label_satellites(*e);
  for (const Measurement& m : e->meas) CHECK(m.label == -1);
  for (const SatelliteRow& s : e->sats) CHECK(s.label == -1);
}

TEST_CASE("wls_ne_excludes_the_nlos_satellites_or_keeps_them_and_says_so") {
  test::Bytes data;
  REQUIRE(test::read_file(test::bundled_log(), data));
  auto run = [&](float threshold) {
    EngineConfig cfg;
    cfg.position.mode = SolverMode::WlsNe;
    cfg.classify.cn0_threshold_dbhz = threshold;
    auto engine = std::make_unique<Engine>(cfg);
    auto scan = std::make_unique<Engine>();
    Sink ignore;
    scan->feed(data.data(), data.size(), ignore);
    scan->flush(ignore);
    engine->ephemerides().copy_sets_from(scan->ephemerides());
    auto sink = std::make_unique<Sink>();
    engine->feed(data.data(), data.size(), *sink);
    engine->flush(*sink);
    return sink;
  };
  // 30 dB-Hz: the log has weaker satellites in every epoch and enough LOS ones left for a
  // checked fix (a redundant measurement, PDOP ≤ wls_ne_max_pdop).
  auto s = run(30.0f);
  REQUIRE(s->epochs.size() == 75);
  int excluded_epochs = 0;
  for (const auto& e : s->epochs) {
    REQUIRE(e->solution.fix);
    CHECK(e->solution.mode == SolverMode::WlsNe);
    CHECK_FALSE(e->solution.nlos_kept);
    excluded_epochs += e->solution.nlos_excluded > 0;
    CHECK(e->solution.dof >= 1);
    CHECK(e->solution.pdop <= 10.0f);
    for (const Measurement& m : e->meas) {
      if (m.used) CHECK(m.label == static_cast<std::int8_t>(Label::Los));  // no NLOS in the fix
    }
  }
  CHECK(excluded_epochs > 60);
  // 35 dB-Hz: the LOS satellites left cannot be checked or spread too little (the first epoch:
  // 7 for the 7 unknowns of four systems, PDOP 179; found in review: 57 m mean error, 426 m at
  // worst), so every fix keeps the NLOS ones.
  s = run(35.0f);
  for (const auto& e : s->epochs) {
    CHECK(e->solution.fix);
    CHECK(e->solution.nlos_kept);
    CHECK(e->solution.nlos_excluded == 0);
  }
  // Every satellite NLOS (threshold 99 dB-Hz): nothing left to solve with, so the fix keeps them.
  s = run(99.0f);
  for (const auto& e : s->epochs) {
    CHECK(e->solution.fix);
    CHECK(e->solution.nlos_kept);
    CHECK(e->solution.nlos_excluded == 0);
    CHECK(e->solution.nsat_used >= 5);
  }
}
