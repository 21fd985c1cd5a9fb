// SPDX-License-Identifier: BSD-3-Clause
/// @brief skyvis_bench_skymask: time the skymask estimators on synthetic skies.
///
/// Usage: skyvis_bench_skymask [--gnss N] [--leo M] [--repeat R] [--envelope-passes P]
/// Points spread uniformly over the hemisphere, LOS above a two-building skyline
/// (30° + 25°·sin 2az). Spline on the N GNSS points; SVM and the combined estimate (both and
/// their mean) on N GNSS + M LEO points (the 60 + 200). Prints "key value" lines (best of
/// R runs, µs).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "skyvis/skymask/combined_estimator.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"

namespace {

std::vector<skyvis::skymask::SkyPoint> sky(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<skyvis::skymask::SkyPoint> pts;
  for (int i = 0; i < n; ++i) {
    const float az = 360.0f * u(rng), el = std::asin(u(rng)) * 57.29578f;
    const float skyline = 30.0f + 25.0f * std::sin(2.0f * az / 57.29578f);
    pts.push_back({az, el, el > skyline});
  }
  return pts;
}

template <typename F>
double best_us(int repeat, F&& f) {
  double best = 1e30;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (us < best) best = us;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  int gnss = 60, leo = 200, repeat = 20;
  skyvis::skymask::SplineParams spline_params;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--gnss") == 0) gnss = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--leo") == 0) leo = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--envelope-passes") == 0) spline_params.envelope_passes = std::atoi(argv[i + 1]);
  }
  if (gnss < 0 || leo < 0 || repeat < 1 || gnss + leo > static_cast<int>(skyvis::kMaxSkymaskPoints)) {
    std::fprintf(stderr, "skyvis_bench_skymask: 0 <= gnss + leo <= %zu, repeat >= 1\n", skyvis::kMaxSkymaskPoints);
    return 2;
  }
  auto spline = std::make_unique<skyvis::skymask::SplineEstimator>();
  auto svm = std::make_unique<skyvis::skymask::SvmEstimator>();
  float mask[skyvis::kSkymaskBins];
  const auto g = sky(gnss, 1);
  auto all = sky(gnss + leo, 2);
  skyvis::skymask::SvmSkymaskInfo info;
  skyvis::Status st = skyvis::Status::Ok;
  const double t_spline = best_us(repeat, [&] {
    st = spline->estimate(g.data(), g.size(), spline_params, mask);
  });
  if (st != skyvis::Status::Ok) return 1;
  const double t_svm = best_us(repeat, [&] {
    st = svm->estimate(all.data(), all.size(), skyvis::skymask::SvmSkymaskParams{}, mask, &info);
  });
  if (st != skyvis::Status::Ok) return 1;
  const double t_combined = best_us(repeat, [&] {
    st = skyvis::skymask::estimate_combined(*spline, *svm, all.data(), all.size(), spline_params,
                                            skyvis::skymask::SvmSkymaskParams{}, mask);
  });
  if (st != skyvis::Status::Ok) return 1;
  const double t_naive = best_us(repeat, [&] { skyvis::skymask::naive_boundary(g.data(), g.size(), 15.0f, mask); });
  std::printf("gnss_points %d\nleo_points %d\nspline_us %.1f\nsvm_us %.1f\nsvm_support_vectors %d\nsvm_iterations %d\n"
              "combined_us %.1f\nnaive_us %.1f\nsizeof_spline_estimator %zu\nsizeof_svm_estimator %zu\n",
              gnss, leo, t_spline, t_svm, info.support_vectors, info.iterations, t_combined, t_naive,
              sizeof(skyvis::skymask::SplineEstimator), sizeof(skyvis::skymask::SvmEstimator));
  return 0;
}
