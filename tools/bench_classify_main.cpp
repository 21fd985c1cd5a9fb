// SPDX-License-Identifier: BSD-3-Clause
/// @brief skyvis_bench_classify: time the LOS/NLOS stage (features + classifier + satellite
///        labels) on an epoch of N tracked satellites, and the SMO trainer on P points.
///
/// Usage: skyvis_bench_classify MODEL [--satellites N] [--points P] [--repeat R]
/// MODEL: a skyvis-svm model file (the packaged python/skyvis/data/los_nlos_svm.txt).
/// The epoch's satellites spread over the sky with LOS-like and NLOS-like C/N0 for their
/// elevation (the simulator's model: 49 − 17·(1 − sin el), NLOS 8 dB lower), residuals and two
/// epochs of history, so every feature is present. The training points are drawn from the same
/// model with 1.5 dB noise. Prints "key value" lines.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "read_file.hpp"
#include "skyvis/classify/classifier.hpp"
#include "skyvis/classify/svm_model_file.hpp"

namespace {

using Clock = std::chrono::steady_clock;

float cn0_model(double el_deg, bool nlos) {
  return static_cast<float>(49.0 - 17.0 * (1.0 - std::sin(el_deg * 3.14159265358979 / 180.0)) - (nlos ? 8.0 : 0.0));
}

void fill_epoch(skyvis::EpochResult& e, int n, double tow, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  e.meas.clear();
  e.sats.clear();
  e.week = 2300;
  e.tow_s = tow;
  e.solution.fix = true;
  for (int i = 0; i < n; ++i) {
    const bool nlos = i % 3 == 0;
    const double el = 5.0 + 80.0 * i / n;
    skyvis::Measurement m;
    m.gnss_id = static_cast<std::uint8_t>(i < 32 ? 0 : 2);
    m.sv_id = static_cast<std::uint8_t>(i < 32 ? i + 1 : i - 31);
    m.sig_id = 0;
    m.pseudorange_m = 2.2e7 + 100.0 * tow + (nlos ? 30.0 : 0.0) + noise(rng);
    m.doppler_hz = static_cast<float>(-100.0 / 0.1903);
    m.locktime_s = 60.0f;
    m.pr_valid = 1;
    m.cn0_dbhz = cn0_model(el, nlos) + static_cast<float>(1.5 * noise(rng));
    m.elevation_deg = static_cast<float>(el);
    m.azimuth_deg = static_cast<float>(9.0 * i);
    m.residual_m = static_cast<float>((nlos ? 20.0 : 0.0) + noise(rng));
    (void)e.meas.push_back(m);
    skyvis::SatelliteRow s;
    s.gnss_id = m.gnss_id;
    s.sv_id = m.sv_id;
    s.tracked = 1;
    s.meas_index = static_cast<std::int16_t>(i);
    s.elevation_deg = m.elevation_deg;
    (void)e.sats.push_back(s);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: skyvis_bench_classify MODEL [--satellites N] [--points P] [--repeat R]\n");
    return 2;
  }
  int n_sat = 40, points = 300, repeat = 20000;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--satellites") == 0) n_sat = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--points") == 0) points = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atoi(argv[i + 1]);
  }
  if (n_sat < 1 || n_sat > static_cast<int>(skyvis::kMaxMeasurements) || points < 2 ||
      points > static_cast<int>(skyvis::kMaxSvmPoints) || repeat < 1) {
    std::fprintf(stderr, "skyvis_bench_classify: satellites 1..%zu, points 2..%zu, repeat >= 1\n",
                 skyvis::kMaxMeasurements, skyvis::kMaxSvmPoints);
    return 2;
  }
  std::vector<std::uint8_t> text;
  if (!skyvis::tools::read_file(argv[1], text)) {
    std::fprintf(stderr, "skyvis_bench_classify: cannot read %s\n", argv[1]);
    return 1;
  }
  auto file = std::make_unique<skyvis::classify::SvmModelFile>();
  skyvis::classify::SvmParseError why;
  auto stage = std::make_unique<skyvis::classify::ClassifyStage>();
  if (skyvis::classify::parse_svm_model(reinterpret_cast<const char*>(text.data()), text.size(), *file, why) !=
          skyvis::Status::Ok ||
      stage->set_svm_model(*file, why) != skyvis::Status::Ok) {
    std::fprintf(stderr, "skyvis_bench_classify: %s line %d: %s\n", argv[1], why.line, why.message);
    return 1;
  }
  std::printf("model_support_vectors %d\nmodel_features %d\nsatellites %d\n", file->model.n_sv,
              file->model.n_features, n_sat);

  std::mt19937 rng(7);
  auto epoch = std::make_unique<skyvis::EpochResult>();
  for (const auto method : {skyvis::classify::Method::Cn0, skyvis::classify::Method::Svm}) {
    skyvis::classify::ClassifyConfig cfg;
    cfg.method = method;
    if (stage->configure(cfg) != skyvis::Status::Ok) return 2;
    double best_us = 1e30;
    int nlos = 0;
    for (int r = 0; r < repeat; ++r) {
      fill_epoch(*epoch, n_sat, 1000.0 + r, rng);  // outside the timed region
      const auto t0 = Clock::now();
      stage->classify(*epoch);
      stage->label_satellites(*epoch);
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
      if (r > 0 && us < best_us) best_us = us;
      if (r == repeat - 1)
        for (const auto& s : epoch->sats) nlos += s.label == 1;
    }
    std::printf("%s_us_per_epoch %.2f\n%s_nlos_of_%d %d\n",
                method == skyvis::classify::Method::Svm ? "svm" : "cn0", best_us,
                method == skyvis::classify::Method::Svm ? "svm" : "cn0", n_sat, nlos);
  }

  // SMO on `points` LOS/NLOS points of the same model, the model's four features.
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> el_u(2.0, 88.0);
  std::vector<float> X;
  std::vector<std::int8_t> y;
  for (int t = 0; t < points; ++t) {
    const bool nlos = t % 3 == 0;
    const double el = el_u(rng);
    X.push_back(cn0_model(el, nlos) + static_cast<float>(1.5 * noise(rng)));
    X.push_back(static_cast<float>(el));
    X.push_back(static_cast<float>(std::fabs((nlos ? 3.0 : 0.7) + 0.5 * noise(rng))));
    X.push_back(static_cast<float>(std::fabs((nlos ? 1.0 : 0.3) * noise(rng))));
    y.push_back(nlos ? 1 : -1);
  }
  auto trainer = std::make_unique<skyvis::classify::SmoTrainer>();
  auto model = std::make_unique<skyvis::classify::SvmModel>();
  double best_ms = 1e30;
  for (int r = 0; r < 20; ++r) {
    const auto t0 = Clock::now();
    const skyvis::Status st = trainer->train(X.data(), y.data(), points, 4, 1.0f, 0.25f, *model);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (st != skyvis::Status::Ok) {
      std::fprintf(stderr, "skyvis_bench_classify: SMO failed: %s\n", skyvis::status_name(st));
      return 1;
    }
    if (ms < best_ms) best_ms = ms;
  }
  std::printf("smo_points %d\nsmo_ms %.3f\nsmo_iterations %d\nsmo_support_vectors %d\n", points, best_ms,
              trainer->iterations(), model->n_sv);
  return 0;
}
