// SPDX-License-Identifier: BSD-3-Clause
/// @brief RBF SVM + SMO trainer: separable toy data (sign and margin), XOR (needs the kernel),
///        KKT conditions at the solution, argument and capacity errors, scratch sizes.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "skyvis/classify/svm.hpp"

using namespace skyvis;
using namespace skyvis::classify;

namespace {

struct Data {
  std::vector<float> X;
  std::vector<std::int8_t> y;
  int n() const { return static_cast<int>(y.size()); }
};

/// LOS/NLOS-like: LOS at high C/N0 [dBHz] and elevation [deg], NLOS lower; `gap` separates them.
Data cn0_elevation(int n, double gap, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Data d;
  for (int t = 0; t < n; ++t) {
    const bool los = t % 2 == 0;
    const double cn0_dbhz = (los ? 44.0 + gap : 32.0 - gap) + 3.0 * noise(rng);
    const double elevation_deg = (los ? 50.0 : 25.0) + 10.0 * noise(rng);
    d.X.push_back(static_cast<float>(cn0_dbhz));
    d.X.push_back(static_cast<float>(elevation_deg));
    d.y.push_back(los ? 1 : -1);
  }
  return d;
}

Data xor_data(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Data d;
  while (d.n() < n) {
    const double a = u(rng), b = u(rng);
    if (std::fabs(a) < 0.1 || std::fabs(b) < 0.1) continue;  // keep a margin around the axes
    d.X.push_back(static_cast<float>(a));
    d.X.push_back(static_cast<float>(b));
    d.y.push_back(a * b > 0 ? 1 : -1);
  }
  return d;
}

double accuracy(const SvmModel& m, const Data& d) {
  int ok = 0;
  for (int t = 0; t < d.n(); ++t) ok += predict(m, &d.X[2 * t]) == d.y[t];
  return static_cast<double>(ok) / d.n();
}

}  // namespace

TEST_CASE("svm_scratch_sizes") {
  // The documented footprints (header comments, config.hpp).
  CHECK(sizeof(SvmModel) < 5 * 1024);  // 4.6 KiB: what the engine holds
  CHECK(sizeof(SmoTrainer) < 156 * 1024);  // 155 KiB at 512 points (128 KiB kernel-row cache)
}

TEST_CASE("svm_separable_sign_and_margin") {
  const Data d = cn0_elevation(200, 4.0, 1);
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  REQUIRE(trainer->train(d.X.data(), d.y.data(), d.n(), 2, 10.0f, 0.5f, *model) == Status::Ok);
  CHECK(trainer->converged());
  CHECK(model->n_sv > 0);
  CHECK(model->n_sv < d.n() / 2);
  CHECK(accuracy(*model, d) == 1.0);
  // Strong LOS / NLOS samples sit beyond the margin.
  const float los[2] = {50.0f, 60.0f}, nlos[2] = {26.0f, 15.0f};
  CHECK(decision(*model, los) > 1.0f);
  CHECK(decision(*model, nlos) < -1.0f);
  CHECK(predict(*model, los) == 1);
  CHECK(predict(*model, nlos) == -1);
}

TEST_CASE("svm_xor_needs_the_rbf_kernel") {
  const Data d = xor_data(200, 2);
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  REQUIRE(trainer->train(d.X.data(), d.y.data(), d.n(), 2, 10.0f, 2.0f, *model) == Status::Ok);
  CHECK(accuracy(*model, d) >= 0.98);
  const Data test = xor_data(200, 3);
  CHECK(accuracy(*model, test) >= 0.95);
  const float q[4][2] = {{0.6f, 0.6f}, {-0.6f, -0.6f}, {0.6f, -0.6f}, {-0.6f, 0.6f}};
  CHECK(predict(*model, q[0]) == 1);
  CHECK(predict(*model, q[1]) == 1);
  CHECK(predict(*model, q[2]) == -1);
  CHECK(predict(*model, q[3]) == -1);
}

TEST_CASE("svm_kkt_conditions_at_solution") {
  const Data d = cn0_elevation(300, -2.0, 4);  // overlapping classes: bound alphas exist
  const float C = 1.0f;
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  REQUIRE(trainer->train(d.X.data(), d.y.data(), d.n(), 2, C, 0.5f, *model) == Status::Ok);
  REQUIRE(trainer->converged());
  CHECK(trainer->final_gap() < trainer->tolerance);
  double sum_ay = 0.0;
  int n_bound = 0, n_free = 0;
  const double tol = trainer->tolerance + 1e-4;  // gap tolerance + float decision rounding
  for (int t = 0; t < d.n(); ++t) {
    const double a = trainer->alpha(t);
    CHECK(a >= 0.0);
    CHECK(a <= C);
    sum_ay += a * d.y[t];
    const double yf = d.y[t] * decision(*model, &d.X[2 * t]);
    if (a <= 0.0) {
      CHECK(yf >= 1.0 - tol);
    } else if (a >= C) {
      ++n_bound;
      CHECK(yf <= 1.0 + tol);
    } else {
      ++n_free;
      CHECK(yf == doctest::Approx(1.0).epsilon(tol));
    }
  }
  CHECK(std::fabs(sum_ay) < 1e-9);
  CHECK(n_bound > 0);
  CHECK(n_free > 0);
  // Dual coefficients in the model are alpha * y of the support rows.
  for (int s = 0; s < model->n_sv; ++s) {
    const int t = trainer->support_index(s);
    CHECK(model->dual_coef[s] == doctest::Approx(trainer->alpha(t) * d.y[t]));
  }
}

TEST_CASE("svm_too_many_points") {
  const Data d = cn0_elevation(static_cast<int>(kMaxSvmPoints) + 1, 4.0, 5);
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  CHECK(trainer->train(d.X.data(), d.y.data(), d.n(), 2, 1.0f, 0.5f, *model) ==
        Status::CapacityExceeded);
  CHECK(model->n_sv == 0);
}

TEST_CASE("svm_too_many_support_vectors") {
  // Random labels: nearly every point becomes a support vector — more than the engine's model
  // holds (kMaxSupportVectors), never more than the trained-model type holds.
  std::mt19937 rng(6);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Data d;
  for (std::size_t t = 0; t < kMaxSvmPoints; ++t) {
    d.X.push_back(g(rng));
    d.X.push_back(g(rng));
    d.y.push_back(rng() % 2 ? 1 : -1);
  }
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  CHECK(trainer->train(d.X.data(), d.y.data(), d.n(), 2, 1.0f, 0.5f, *model) ==
        Status::CapacityExceeded);
  CHECK(model->n_sv == 0);
  auto big = std::make_unique<SvmTrainedModel>();
  REQUIRE(trainer->train(d.X.data(), d.y.data(), d.n(), 2, 1.0f, 0.5f, *big) == Status::Ok);
  CHECK(big->n_sv > static_cast<int>(kMaxSupportVectors));
}

TEST_CASE("svm_bad_arguments") {
  const Data d = cn0_elevation(20, 4.0, 7);
  auto trainer = std::make_unique<SmoTrainer>();
  auto model = std::make_unique<SvmModel>();
  std::vector<std::int8_t> one_class(20, 1);
  CHECK(trainer->train(d.X.data(), one_class.data(), 20, 2, 1.0f, 0.5f, *model) ==
        Status::InvalidArgument);
  std::vector<std::int8_t> bad_label = d.y;
  bad_label[3] = 0;
  CHECK(trainer->train(d.X.data(), bad_label.data(), 20, 2, 1.0f, 0.5f, *model) ==
        Status::InvalidArgument);
  CHECK(trainer->train(d.X.data(), d.y.data(), 20, 2, 0.0f, 0.5f, *model) == Status::InvalidArgument);
  CHECK(trainer->train(d.X.data(), d.y.data(), 20, 2, 1.0f, -1.0f, *model) == Status::InvalidArgument);
  CHECK(trainer->train(d.X.data(), d.y.data(), 1, 2, 1.0f, 0.5f, *model) == Status::InvalidArgument);
  CHECK(trainer->train(d.X.data(), d.y.data(), 10, static_cast<int>(kMaxSvmFeatures) + 1, 1.0f,
                       0.5f, *model) == Status::InvalidArgument);
  std::vector<float> nan_x = d.X;
  nan_x[5] = std::nanf("");
  CHECK(trainer->train(nan_x.data(), d.y.data(), 20, 2, 1.0f, 0.5f, *model) ==
        Status::InvalidArgument);
}
