// SPDX-License-Identifier: BSD-3-Clause
/// @brief Engine epoch assembly on real logs, checked against the reference frame scan.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "skyvis/engine.hpp"
#include "skyvis/ubx/byte_reader.hpp"
#include "test_support.hpp"

using skyvis::test::Bytes;

namespace {

struct Collect final : skyvis::EpochSink {
  std::vector<skyvis::EpochResult> epochs;
  void on_epoch(const skyvis::EpochResult& e) override { epochs.push_back(e); }
};

/// An engine of `cfg` that has been fed the whole bundled log (and flushed) into `sink`.
std::unique_ptr<skyvis::Engine> fed_the_bundled_log(Collect& sink, const skyvis::EngineConfig& cfg = {}) {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto engine = std::make_unique<skyvis::Engine>(cfg);
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  return engine;
}

std::vector<skyvis::EpochResult> run(const Bytes& d, std::size_t chunk, skyvis::EngineStats* stats = nullptr) {
  auto engine = std::make_unique<skyvis::Engine>();
  Collect sink;
  for (std::size_t off = 0; off < d.size(); off += chunk) engine->feed(d.data() + off, std::min(chunk, d.size() - off), sink);
  engine->flush(sink);
  if (stats != nullptr) *stats = engine->stats();
  return sink.epochs;
}

}  // namespace

TEST_CASE("bundled_log_epochs_match_rawx_frames") {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  const auto frames = skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload);
  std::vector<skyvis::test::FoundFrame> rawx;
  for (const auto& f : frames) {
    if (f.cls == 0x02 && f.id == 0x15) rawx.push_back(f);
  }
  skyvis::EngineStats stats;
  const auto epochs = run(d, 1500, &stats);
  REQUIRE(epochs.size() == rawx.size());
  CHECK(epochs.size() == 75);
  CHECK(stats.epochs == 75);
  CHECK(stats.count(0x02, 0x15) == 75);
  CHECK(stats.count(0x02, 0x13) == 1125);
  for (std::size_t i = 0; i < epochs.size(); ++i) {
    const auto& e = epochs[i];
    const std::uint8_t* p = rawx[i].payload.data();
    CHECK(e.sequence == i);
    CHECK(e.tow_s == skyvis::ubx::r8(p));
    CHECK(e.week == skyvis::ubx::u2(p + 8));
    REQUIRE(e.meas.size() == p[11]);
    for (std::size_t k = 0; k < e.meas.size(); ++k) {
      const std::uint8_t* m = p + 16 + 32 * k;
      CHECK(e.meas[k].pseudorange_m == skyvis::ubx::r8(m));
      CHECK(e.meas[k].cn0_dbhz == static_cast<float>(m[26]));
      CHECK(e.meas[k].pr_std_m == doctest::Approx(0.01 * std::pow(2.0, m[27] & 0x0F)));
      // Default classifier: the C/N0 rule of paper 000 eq. 9 at 35 dB-Hz, judged on the
      // satellite's L1 signal (GPS/GLONASS sigId 0, Galileo E1 and BeiDou B1I sigId 0/1).
      const std::uint8_t g = m[20], sig = m[22];
      const bool l1 = sig == 0 || ((g == 2 || g == 3) && sig == 1);
      if (l1 && (g == 0 || g == 2 || g == 3 || g == 6)) CHECK(e.meas[k].label == (m[26] < 35 ? 1 : 0));
    }
    CHECK(e.receiver.source == skyvis::ReceiverFix::Source::None);
  }
}

TEST_CASE("nav_sol_after_rawx_joins_its_epoch") {
  // NEO-M8T: RAWX, then NAV-SOL/TIMEGPS of the same epoch (one RAWX per second).
  const std::string path = skyvis::test::shared_ubx("neo_m8t_rawx_39s.ubx");
  if (!skyvis::test::exists(path)) {
    MESSAGE("skipped: ../shared/data absent");
    return;
  }
  Bytes d;
  REQUIRE(skyvis::test::read_file(path, d));
  const auto epochs = run(d, 256);
  REQUIRE(epochs.size() == 39);
  int with_fix = 0;
  for (const auto& e : epochs) {
    if (e.receiver.source == skyvis::ReceiverFix::Source::NavSol) {
      ++with_fix;
      CHECK(std::fabs(e.receiver.iTOW_ms * 1e-3 - e.tow_s) < 0.05);
    }
  }
  CHECK(with_fix == 39);
}

TEST_CASE("every_shared_log_replays") {
  for (const std::string& name : skyvis::test::shared_ubx_logs()) {
    const std::string path = skyvis::test::shared_ubx(name.c_str());
    if (!skyvis::test::exists(path)) {
      MESSAGE("skipped: ../shared/data absent");
      return;
    }
    Bytes d;
    REQUIRE(skyvis::test::read_file(path, d));
    const auto frames = skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload);
    std::size_t rawx = 0;
    for (const auto& f : frames) rawx += (f.cls == 0x02 && f.id == 0x15);
    skyvis::EngineStats stats;
    const auto epochs = run(d, 4096, &stats);
    INFO(name);
    CHECK(epochs.size() == rawx);
    CHECK(stats.framer.frames == frames.size());
    CHECK(stats.malformed_payloads == 0);
    CHECK(stats.dropped_measurements == 0);
  }
}

TEST_CASE("engine_decodes_ephemerides_from_its_stream") {
  // ../shared/data/README.md (and RTKLIB convbin on the same log): only 3 GPS ephemerides are
  // complete in this log; convbin also writes 4 BeiDou and 8 GLONASS sets.
  Collect sink;
  auto engine = fed_the_bundled_log(sink);
  const skyvis::nav::EphemerisStore& store = engine->ephemerides();
  auto count = [&](std::uint8_t gnss, int max_sv) {
    int n = 0;
    for (int sv = 1; sv <= max_sv; ++sv) n += store.latest(gnss, static_cast<std::uint8_t>(sv)) != nullptr;
    return n;
  };
  int glonass = 0;
  for (int sv = 1; sv <= 27; ++sv) glonass += store.latest_glonass(static_cast<std::uint8_t>(sv)) != nullptr;
  CHECK(count(0, 32) == 3);
  CHECK(count(3, 63) == 4);
  CHECK(glonass == 8);
  CHECK(count(2, 36) > 0);  // Galileo: convbin cannot decode it on this firmware; we must
}

TEST_CASE("skymask_label_margin_follows_the_classifier") {
  // The firmware image builds a default engine (C/N0 rule) and then switches to the SVM: the
  // margin of the C/N0 rule's dB must not stay on the SVM's decision values.
  auto engine = std::make_unique<skyvis::Engine>();
  CHECK(engine->skymask_config().label_margin == skyvis::skymask::kCn0LabelMarginDb);
  skyvis::classify::ClassifyConfig c = engine->classify_config();
  c.method = skyvis::classify::Method::Svm;
  REQUIRE(engine->set_classify_config(c) == skyvis::Status::Ok);
  CHECK(engine->skymask_config().label_margin == 0.0f);
  c.method = skyvis::classify::Method::Cn0;
  REQUIRE(engine->set_classify_config(c) == skyvis::Status::Ok);
  CHECK(engine->skymask_config().label_margin == skyvis::skymask::kCn0LabelMarginDb);
  // An explicit margin stays whatever the classifier.
  skyvis::skymask::SkymaskConfig s = engine->skymask_config();
  s.label_margin = 2.0f;
  REQUIRE(engine->set_skymask_config(s) == skyvis::Status::Ok);
  c.method = skyvis::classify::Method::Svm;
  REQUIRE(engine->set_classify_config(c) == skyvis::Status::Ok);
  CHECK(engine->skymask_config().label_margin == 2.0f);
  // Settings the classifier cannot use are refused, and nothing changes (found in review: a
  // NaN threshold left every label Unknown, an unknown method the same, with status Ok).
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), -1e30f, 101.0f}) {
    skyvis::classify::ClassifyConfig b = engine->classify_config();
    b.cn0_threshold_dbhz = bad;
    CHECK(engine->set_classify_config(b) == skyvis::Status::InvalidArgument);
    b = engine->classify_config();
    b.per_signal_count = 1;
    b.per_signal[0].threshold_dbhz = bad;
    CHECK(engine->set_classify_config(b) == skyvis::Status::InvalidArgument);
  }
  skyvis::classify::ClassifyConfig b = engine->classify_config();
  b.method = static_cast<skyvis::classify::Method>(7);
  CHECK(engine->set_classify_config(b) == skyvis::Status::InvalidArgument);
  CHECK(engine->classify_config().method == skyvis::classify::Method::Svm);
  skyvis::EngineConfig ec;
  ec.classify.cn0_threshold_dbhz = std::numeric_limits<float>::quiet_NaN();
  CHECK(std::make_unique<skyvis::Engine>(ec)->status() == skyvis::Status::InvalidArgument);
  s.label_margin = -1.0f;
  CHECK(engine->set_skymask_config(s) == skyvis::Status::InvalidArgument);
  CHECK(engine->skymask_config().label_margin == 2.0f);
}

TEST_CASE("an_epoch_never_carries_another_epochs_nav_sat") {
  // RAWX at 100 s, its NAV-SAT, then a NAV-SAT of 99 s arriving late (it overwrites the
  // engine's copy), then the next RAWX: the first epoch must not show the 99 s sky view.
  auto rawx = [](double tow) {
    Bytes p(16, 0);
    std::memcpy(p.data(), &tow, 8);
    const std::uint16_t week = 2300;
    std::memcpy(p.data() + 8, &week, 2);
    p[13] = 1;  // version
    return skyvis::test::make_frame(0x02, 0x15, p);
  };
  auto navsat = [](std::uint32_t itow_ms) {
    Bytes p(8, 0);
    std::memcpy(p.data(), &itow_ms, 4);
    p[4] = 1;  // version, numSvs 0
    return skyvis::test::make_frame(0x01, 0x35, p);
  };
  struct SkyViews final : skyvis::EpochSink {
    std::vector<long> itow;  // -1: none
    void on_epoch(const skyvis::EpochResult& e) override {
      itow.push_back(e.sky_view != nullptr ? static_cast<long>(e.sky_view->iTOW) : -1);
    }
  } sink;
  // A NAV-SAT whose length disagrees with its numSvs is refused before anything is written:
  // the epoch keeps its own.
  Bytes bad = navsat(102000);
  bad[2 + 2 + 2 + 5] = 3;  // numSvs 3 in an 8-byte payload
  bad = skyvis::test::make_frame(0x01, 0x35, Bytes(bad.begin() + 6, bad.end() - 2));
  Bytes d;
  for (const Bytes& f : {rawx(100.0), navsat(100000), navsat(99000), rawx(101.0), navsat(101000), bad,
                         rawx(102.0)})
    d.insert(d.end(), f.begin(), f.end());
  auto engine = std::make_unique<skyvis::Engine>();
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  REQUIRE(sink.itow.size() == 3);
  CHECK(sink.itow[0] == -1);
  CHECK(sink.itow[1] == 101000);
  CHECK(sink.itow[2] == -1);  // its own NAV-SAT never came
}

TEST_CASE("the_engine_refuses_reentry_and_says_what_it_refused") {
  // Found by a firmware integrator's review: a sink that fed the engine lost 43 epochs
  // silently, and a constructor given bad settings kept defaults without saying so.
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  struct Reenter final : skyvis::EpochSink {
    skyvis::Engine* engine = nullptr;
    int epochs = 0, refused = 0;
    void on_epoch(const skyvis::EpochResult&) override {
      ++epochs;
      const std::uint8_t byte = 0xB5;
      Reenter inner;
      refused += engine->feed(&byte, 1, inner) == skyvis::Status::InvalidArgument;
      refused += engine->flush(inner) == skyvis::Status::InvalidArgument;
      refused += engine->process_measurements(2414, 1.0, {}, inner) == skyvis::Status::InvalidArgument;
      CHECK(inner.epochs == 0);
    }
  };
  auto engine = std::make_unique<skyvis::Engine>();
  CHECK(engine->status() == skyvis::Status::Ok);
  Reenter sink;
  sink.engine = engine.get();
  CHECK(engine->feed(d.data(), d.size(), sink) == skyvis::Status::Ok);
  CHECK(engine->flush(sink) == skyvis::Status::Ok);
  CHECK(sink.epochs == 75);
  CHECK(engine->stats().epochs == 75);
  CHECK(sink.refused == 3 * 75);

  skyvis::EngineConfig bad;
  bad.skymask.accumulate.window_s = -5.0f;
  bad.position.solver.max_iterations = 0;
  auto refused = std::make_unique<skyvis::Engine>(bad);
  CHECK(refused->status() == skyvis::Status::InvalidArgument);
  skyvis::skymask::SkymaskConfig wrong;
  wrong.spline.window_deg = 0.0f;
  CHECK(refused->set_skymask_config(wrong) == skyvis::Status::InvalidArgument);
  wrong = skyvis::skymask::SkymaskConfig{};
  wrong.spline.dense_p = 2.0;  // only used from dense_directions directions on: refused all the same
  CHECK(refused->set_skymask_config(wrong) == skyvis::Status::InvalidArgument);
  wrong = skyvis::skymask::SkymaskConfig{};
  wrong.svm.C = 0.0f;
  CHECK(refused->set_skymask_config(wrong) == skyvis::Status::InvalidArgument);
  // Found in review: a NaN or negative NAV matching tolerance was taken and matched nothing.
  for (double tolerance : {std::nan(""), -5.0, 2.0}) {
    skyvis::EngineConfig c;
    c.epoch_match_tolerance_s = tolerance;
    CHECK(std::make_unique<skyvis::Engine>(c)->status() == skyvis::Status::InvalidArgument);
  }
  skyvis::EngineConfig loose;
  loose.epoch_match_tolerance_s = 0.5;
  CHECK(std::make_unique<skyvis::Engine>(loose)->status() == skyvis::Status::Ok);
}

TEST_CASE("an_epoch_without_an_estimate_has_no_skymask_values") {
  // Found in review: an epoch without labelled satellites kept the previous epoch's mask and
  // visibility; an SVM classifier without a model labelled nothing and said nothing.
  Collect sink;
  auto engine = fed_the_bundled_log(sink);
  REQUIRE(sink.epochs.back().skymask.valid);
  // A week later with no measurements: every ephemeris is out of date, nothing is labelled.
  const std::uint16_t week = static_cast<std::uint16_t>(sink.epochs.back().week + 1);
  REQUIRE(engine->process_measurements(week, sink.epochs.back().tow_s, {}, sink) == skyvis::Status::Ok);
  const skyvis::EpochResult& empty = sink.epochs.back();
  CHECK_FALSE(empty.skymask.valid);
  CHECK(std::isnan(empty.skymask.sky_visibility));
  for (float v : empty.skymask.mask_deg) CHECK(std::isnan(v));
  CHECK(empty.classify_status == skyvis::Status::Ok);

  skyvis::EngineConfig svm;
  svm.classify.method = skyvis::classify::Method::Svm;
  Collect out;
  auto no_model = fed_the_bundled_log(out, svm);
  REQUIRE(!out.epochs.empty());
  for (const auto& e : out.epochs) {
    CHECK(e.classify_status == skyvis::Status::InvalidArgument);
    CHECK_FALSE(e.skymask.valid);
  }
}

TEST_CASE("a_failed_skymask_estimate_leaves_no_mask_behind") {
  // Found in review: the combined estimate writes the spline's half before the SVM runs, so an
  // SVM that then failed left the spline's mask in an epoch marked not valid. Here the SVM's
  // 1° anchors exceed its point capacity (Python refuses that setting up front; C++ callers
  // see it per epoch); without SVM scratch the method cannot run at all.
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto svm = std::make_unique<skyvis::skymask::SvmEstimator>();
  for (const bool scratch : {true, false}) {
    skyvis::EngineConfig cfg;
    cfg.skymask.method = skyvis::skymask::Method::Combined;
    if (scratch) cfg.skymask.svm.anchor_step_deg = 1.0f;
    auto engine = std::make_unique<skyvis::Engine>(cfg);
    if (scratch) engine->set_skymask_svm_estimator(svm.get());
    Collect sink;
    engine->feed(d.data(), d.size(), sink);
    engine->flush(sink);
    int failed = 0;
    for (const auto& e : sink.epochs) {
      if (e.skymask.points == 0) continue;  // nothing labelled yet: no estimate was tried
      ++failed;
      CHECK_FALSE(e.skymask.valid);
      CHECK(e.skymask.status == (scratch ? skyvis::Status::CapacityExceeded : skyvis::Status::InvalidArgument));
      CHECK(std::isnan(e.skymask.sky_visibility));
      CHECK_FALSE(e.skymask.sky_default);
      CHECK(e.skymask.inconsistent_points == 0);
      for (float v : e.skymask.mask_deg) CHECK(std::isnan(v));
    }
    CHECK(failed > 50);
  }
}

TEST_CASE("a_stopped_stream_discards_its_half_frame_and_pending_epoch_uncounted") {
  // discard_pending() is for a stream stopped, not ended (the Python replay closed early):
  // flush() would count the cut frame as truncated and the waiting epoch as processed.
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto engine = std::make_unique<skyvis::Engine>();
  Collect first;
  engine->feed(d.data(), d.size() / 3 + 7, first);  // cut inside a frame
  const std::uint64_t epochs = engine->stats().epochs;
  REQUIRE(engine->discard_pending() == skyvis::Status::Ok);
  CHECK(engine->stats().epochs == epochs);
  Collect again;
  engine->feed(d.data(), d.size(), again);
  engine->flush(again);
  Collect fresh;
  (void)fed_the_bundled_log(fresh);
  REQUIRE(again.epochs.size() == fresh.epochs.size());
  for (std::size_t i = 0; i < fresh.epochs.size(); ++i) CHECK(again.epochs[i].tow_s == fresh.epochs[i].tow_s);
  const skyvis::ubx::FramerStats& f = engine->stats().framer;
  CHECK(f.truncated == 0);
  CHECK(f.bytes_skipped == 0);
  CHECK(f.bad_checksum == 0);
  // From inside a sink it is refused, as feed() and flush() are.
  struct Inside final : skyvis::EpochSink {
    skyvis::Engine* engine = nullptr;
    skyvis::Status st = skyvis::Status::Ok;
    void on_epoch(const skyvis::EpochResult&) override { st = engine->discard_pending(); }
  } inside;
  inside.engine = engine.get();
  engine->feed(d.data(), d.size(), inside);
  CHECK(inside.st == skyvis::Status::InvalidArgument);
}

namespace {
Bytes rawx_frame(std::uint16_t week, double tow) {  // RXM-RAWX without measurements
  Bytes p(16, 0);
  std::memcpy(p.data(), &tow, 8);
  std::memcpy(p.data() + 8, &week, 2);
  p[13] = 1;  // version
  return skyvis::test::make_frame(0x02, 0x15, p);
}
Bytes navpvt_frame(std::uint32_t itow_ms, std::int32_t lat_e7) {  // UBX-NAV-PVT, 92 bytes
  Bytes p(92, 0);
  std::memcpy(p.data(), &itow_ms, 4);
  p[20] = 3;  // fixType 3D
  p[21] = 1;  // gnssFixOK
  std::memcpy(p.data() + 28, &lat_e7, 4);
  return skyvis::test::make_frame(0x01, 0x07, p);
}
Bytes navsol_frame(std::uint32_t itow_ms) {  // UBX-NAV-SOL, 52 bytes: a point on the equator
  Bytes p(52, 0);
  std::memcpy(p.data(), &itow_ms, 4);
  p[10] = 3;
  const std::int32_t x_cm = 637813700;
  std::memcpy(p.data() + 12, &x_cm, 4);
  return skyvis::test::make_frame(0x01, 0x06, p);
}
Bytes eoe_frame(std::uint32_t itow_ms) {  // UBX-NAV-EOE
  Bytes p(4, 0);
  std::memcpy(p.data(), &itow_ms, 4);
  return skyvis::test::make_frame(0x01, 0x61, p);
}
std::vector<skyvis::EpochResult> feed_frames(std::initializer_list<Bytes> frames) {
  Bytes d;
  for (const Bytes& f : frames) d.insert(d.end(), f.begin(), f.end());
  return run(d, d.size());
}
}  // namespace

TEST_CASE("the_receivers_fix_of_an_epoch_nav_pvt_over_nav_sol_across_the_week_and_past_a_stale_eoe") {
  // Each case a mutant of engine.cpp passed every test with (a second mutation audit).
  // NAV-PVT and NAV-SOL of one epoch: NAV-PVT's fix, whichever comes last.
  auto e = feed_frames({rawx_frame(2300, 100.0), navpvt_frame(100000, 356000000), navsol_frame(100000),
                        rawx_frame(2300, 101.0)});
  REQUIRE(e.size() == 2);
  CHECK(e[0].receiver.source == skyvis::ReceiverFix::Source::NavPvt);
  CHECK(e[0].receiver.lat_deg == doctest::Approx(35.6));
  e = feed_frames({rawx_frame(2300, 100.0), navsol_frame(100000), navpvt_frame(100000, 356000000),
                   rawx_frame(2300, 101.0)});
  CHECK(e[0].receiver.source == skyvis::ReceiverFix::Source::NavPvt);
  // The week's last epoch: RAWX at 604799.999 s, its NAV-PVT stamped 0 ms of the next week.
  e = feed_frames({rawx_frame(2300, 604799.999), navpvt_frame(0, 356000000), rawx_frame(2301, 1.0)});
  REQUIRE(e.size() == 2);
  CHECK(e[0].receiver.source == skyvis::ReceiverFix::Source::NavPvt);
  CHECK(e[0].receiver.iTOW_ms == 0);
  // A NAV-EOE of the epoch before (late) does not end this one: its NAV-PVT still joins it.
  e = feed_frames({rawx_frame(2300, 101.0), eoe_frame(100000), navpvt_frame(101000, 356000000),
                   eoe_frame(101000), rawx_frame(2300, 102.0)});
  REQUIRE(e.size() == 2);
  CHECK(e[0].receiver.source == skyvis::ReceiverFix::Source::NavPvt);
  CHECK(e[0].receiver.iTOW_ms == 101000);
}
