// SPDX-License-Identifier: BSD-3-Clause
/// @brief Proves the per-epoch path allocates nothing after construction (Eigen test/nomalloc).
///
/// Every global operator new is counted, and (outside sanitizer builds, which own malloc)
/// malloc/calloc/realloc too, since Eigen allocates with malloc rather than operator new.
#include <doctest/doctest.h>

// The replacement operator new below allocates with malloc, so free() is the matching release.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "skyvis/engine.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"
#include "test_support.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void* operator new(std::size_t n) {
  note_allocation();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

#if !defined(__SANITIZE_ADDRESS__) && defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  note_allocation();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
}
#define SKYVIS_COUNTS_MALLOC 1
#endif

namespace {

struct NullSink final : skyvis::EpochSink {
  std::uint64_t epochs = 0;
  std::uint64_t meas = 0;
  std::uint64_t fixes = 0;
  void on_epoch(const skyvis::EpochResult& e) override {
    ++epochs;
    meas += e.meas.size();
    fixes += e.solution.fix;
  }
};

/// Keeps the last epoch's measurements, to feed them back through process_measurements().
struct CopySink final : skyvis::EpochSink {
  skyvis::EpochResult last;
  void on_epoch(const skyvis::EpochResult& e) override { last = e; }
};

}  // namespace

TEST_CASE("no_heap_allocation_after_construction") {
  std::vector<std::string> logs = {skyvis::test::bundled_log()};
  for (const std::string& name : skyvis::test::shared_ubx_logs()) {
    const std::string path = skyvis::test::shared_ubx(name.c_str());
    if (skyvis::test::exists(path)) logs.push_back(path);
  }
  if (logs.size() == 1) MESSAGE("../shared/data absent: only the bundled log is checked");
#ifndef SKYVIS_COUNTS_MALLOC
  MESSAGE("sanitizer build: malloc itself is not counted, operator new is");
#endif
  // Self-check: the counter sees an allocation.
  g_counting = true;
  auto probe = std::make_unique<int>(1);
  g_counting = false;
  REQUIRE(g_allocations.load() >= 1);
  g_allocations = 0;

  for (const std::string& path : logs) {
    skyvis::test::Bytes data;
    REQUIRE(skyvis::test::read_file(path, data));
    auto engine = std::make_unique<skyvis::Engine>();
    NullSink sink;
    g_counting = true;
    for (std::size_t off = 0; off < data.size(); off += 777) {
      engine->feed(data.data() + off, std::min<std::size_t>(777, data.size() - off), sink);
    }
    engine->flush(sink);
    g_counting = false;
    INFO(path);
    CHECK(g_allocations.load() == 0);
    CHECK(engine->stats().framer.frames > 0);
    g_allocations = 0;
  }
}

TEST_CASE("no_heap_allocation_in_positioning_and_external_epochs") {
  // The bundled log after a prescan: every epoch goes through satellite states, the solve with
  // RAIM and the satellite table; then the same epochs come back as external measurements
  // (the RINEX path) in every solver mode and weighting.
  skyvis::test::Bytes data;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), data));
  auto scan = std::make_unique<skyvis::Engine>();
  auto copy = std::make_unique<CopySink>();
  scan->feed(data.data(), data.size(), *copy);
  scan->flush(*copy);
  for (const auto mode : {skyvis::SolverMode::Ls, skyvis::SolverMode::Wls}) {
    for (const auto weighting : {skyvis::solve::Weighting::Elevation, skyvis::solve::Weighting::Cn0Elevation}) {
      skyvis::EngineConfig cfg;
      cfg.position.mode = mode;
      cfg.position.solver.weighting = weighting;
      auto engine = std::make_unique<skyvis::Engine>(cfg);
      engine->ephemerides().copy_sets_from(scan->ephemerides());
      NullSink sink;
      g_allocations = 0;
      g_counting = true;
      engine->feed(data.data(), data.size(), sink);
      engine->flush(sink);
      const skyvis::EpochResult& e = copy->last;
      for (int r = 0; r < 10; ++r) {
        engine->process_measurements(e.week, e.tow_s + r, e.meas.span(), sink);
      }
      g_counting = false;
      CHECK(g_allocations.load() == 0);
      CHECK(sink.fixes == 85);
    }
  }
  g_allocations = 0;
}

TEST_CASE("no_heap_allocation_with_the_svm_classifier_and_wls_ne") {
  // The packaged model, parsed and installed while counting (the parser is allocation-free
  // too), then the bundled log through features, SVM, WLS-NE and the satellite labels.
  skyvis::test::Bytes text;
  REQUIRE(skyvis::test::read_file(SKYVIS_SOURCE_DIR "/python/skyvis/data/los_nlos_svm.txt", text));
  skyvis::test::Bytes data;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), data));
  for (const auto method : {skyvis::classify::Method::Svm, skyvis::classify::Method::Cn0}) {
    skyvis::EngineConfig cfg;
    cfg.position.mode = skyvis::SolverMode::WlsNe;
    cfg.classify.method = method;
    auto engine = std::make_unique<skyvis::Engine>(cfg);
    auto file = std::make_unique<skyvis::classify::SvmModelFile>();
    NullSink sink;
    g_allocations = 0;
    g_counting = true;
    skyvis::classify::SvmParseError why;
    REQUIRE(skyvis::classify::parse_svm_model(reinterpret_cast<const char*>(text.data()), text.size(), *file, why) ==
            skyvis::Status::Ok);
    REQUIRE(engine->set_svm_model(*file, why) == skyvis::Status::Ok);
    engine->feed(data.data(), data.size(), sink);
    engine->flush(sink);
    g_counting = false;
    CHECK(g_allocations.load() == 0);
    CHECK(sink.epochs == 75);
  }
  g_allocations = 0;
}

TEST_CASE("no_heap_allocation_in_the_skymask_estimators") {
  // 60 satellites spread over the sky, LOS above a 30° skyline: spline, SVM and the baseline.
  std::vector<skyvis::skymask::SkyPoint> pts;
  for (int i = 0; i < 60; ++i) {
    const float az = static_cast<float>((i * 47) % 360), el = static_cast<float>((i * 13) % 85 + 2);
    pts.push_back({az, el, el > 30.0f});
  }
  auto spline = std::make_unique<skyvis::skymask::SplineEstimator>();
  auto svm = std::make_unique<skyvis::skymask::SvmEstimator>();
  float mask[skyvis::kSkymaskBins];
  g_allocations = 0;
  g_counting = true;
  const skyvis::Status a = spline->estimate(pts.data(), pts.size(), skyvis::skymask::SplineParams{}, mask);
  const skyvis::Status b = svm->estimate(pts.data(), pts.size(), skyvis::skymask::SvmSkymaskParams{}, mask);
  skyvis::skymask::naive_boundary(pts.data(), pts.size(), 15.0f, mask);
  g_counting = false;
  CHECK(a == skyvis::Status::Ok);
  CHECK(b == skyvis::Status::Ok);
  CHECK(g_allocations.load() == 0);
  g_allocations = 0;
}

TEST_CASE("no_heap_allocation_in_the_engine_skymask_stage") {
  // The bundled log through the skymask stage: per epoch (spline), accumulated (spline), and
  // accumulated by SVM and by the combined estimate with caller-owned SVM scratch. Every epoch
  // with a labelled satellite (the stream's ephemerides arrive after ~20 s) must carry a mask.
  skyvis::test::Bytes data;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), data));
  auto svm = std::make_unique<skyvis::skymask::SvmEstimator>();
  struct MaskSink final : skyvis::EpochSink {
    int epochs = 0, masks = 0, labelled = 0;  // labelled: epochs with a LOS/NLOS satellite direction
    void on_epoch(const skyvis::EpochResult& e) override {
      ++epochs;
      masks += e.skymask.valid ? 1 : 0;
      for (const auto& s : e.sats) {
        if (s.label >= 0 && s.elevation_deg >= 0.0f) {
          ++labelled;
          break;
        }
      }
    }
  };
  const struct {
    skyvis::skymask::Method method;
    float window_s;
  } runs[] = {{skyvis::skymask::Method::Spline, 0.0f},
              {skyvis::skymask::Method::Spline, 900.0f},
              {skyvis::skymask::Method::Svm, 900.0f},
              {skyvis::skymask::Method::Combined, 900.0f}};
  for (const auto& run : runs) {
    skyvis::EngineConfig cfg;
    cfg.skymask.method = run.method;
    cfg.skymask.accumulate.window_s = run.window_s;
    auto engine = std::make_unique<skyvis::Engine>(cfg);
    engine->set_skymask_svm_estimator(svm.get());
    MaskSink sink;
    g_allocations = 0;
    g_counting = true;
    engine->feed(data.data(), data.size(), sink);
    engine->flush(sink);
    g_counting = false;
    CHECK(g_allocations.load() == 0);
    CHECK(sink.epochs == 75);
    CHECK(sink.labelled > 50);
    CHECK(sink.masks == sink.labelled);
  }
  g_allocations = 0;
}
