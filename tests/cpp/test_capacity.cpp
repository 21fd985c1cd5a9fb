// SPDX-License-Identifier: BSD-3-Clause
/// @brief With tiny capacities (see CMakeLists), overflow is counted, never silent.
#include <doctest/doctest.h>

#include <functional>
#include <memory>

#include "skyvis/engine.hpp"
#include "skyvis/nav/rinex_nav.hpp"
#include "skyvis/skymask/skymask_stage.hpp"
#include "skyvis/ubx/decode.hpp"
#include "test_support.hpp"

static_assert(skyvis::kMaxMeasurements == 8, "built with SKYVIS_MAX_MEASUREMENTS=8");

namespace {
struct Collect final : skyvis::EpochSink {
  std::vector<std::size_t> sizes;
  std::vector<std::uint16_t> dropped;
  void on_epoch(const skyvis::EpochResult& e) override {
    sizes.push_back(e.meas.size());
    dropped.push_back(e.dropped_measurements);
  }
};
}  // namespace

TEST_CASE("rawx_over_capacity_is_counted") {
  skyvis::test::Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  const auto frames = skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload);
  std::uint64_t expected_dropped = 0;
  std::vector<std::uint16_t> expected;
  for (const auto& f : frames) {
    if (f.cls == 0x02 && f.id == 0x15) {
      const std::uint8_t n = f.payload[11];
      expected.push_back(static_cast<std::uint16_t>(n > 8 ? n - 8 : 0));
      expected_dropped += expected.back();
    }
  }
  REQUIRE(expected_dropped > 0);
  auto engine = std::make_unique<skyvis::Engine>();
  Collect sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  CHECK(sink.dropped == expected);
  for (std::size_t s : sink.sizes) CHECK(s <= 8);
  CHECK(engine->stats().dropped_measurements == expected_dropped);
  // Only three message types fit the table; the rest are counted together.
  CHECK(engine->stats().messages.size() == 2);  // RAWX and SFRBX in this log
}

TEST_CASE("navigation_data_beyond_the_satellite_tables_is_over_capacity_not_malformed") {
  // Found in review: a build with SKYVIS_MAX_GLONASS_SATS=1 counted the other slots' strings as
  // malformed, as if the stream were damaged. Expected from the frames themselves: GLONASS
  // (gnssId 6) SFRBX of 4 words from slots 2-32.
  skyvis::test::Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  std::uint32_t expected = 0;
  for (const auto& f : skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload)) {
    if (f.cls == 0x02 && f.id == 0x13 && f.payload[0] == 6 && f.payload[4] == 4 && f.payload[1] >= 2 &&
        f.payload[1] <= 32)
      ++expected;
  }
  REQUIRE(expected > 0);
  auto engine = std::make_unique<skyvis::Engine>();
  Collect sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  const auto& glo = engine->ephemerides().stats()[skyvis::nav::NavSystem::Glonass];
  CHECK(glo.over_capacity == expected);
  CHECK(glo.malformed == 0);
}

TEST_CASE("skymask_points_pushed_out_are_said_in_the_epoch") {
  // Found in review: the per-epoch skymask output did not say when the full store dropped
  // points, only the engine's total did.
  struct Drops final : skyvis::EpochSink {
    std::uint64_t sum = 0;
    std::size_t epochs_with = 0;
    void on_epoch(const skyvis::EpochResult& e) override {
      sum += e.skymask.dropped_points;
      epochs_with += e.skymask.dropped_points > 0;
      if (e.skymask.dropped_points > 0) CHECK(e.skymask.points == skyvis::kMaxSkymaskPoints);
    }
  };
  skyvis::test::Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  // A side input of 20 new directions an epoch (as LEO satellites), so the 16-point store fills.
  struct Many final : skyvis::skymask::SkyPointSource {
    int calls = 0;
    void add_points(std::uint16_t, double, const double*, skyvis::skymask::Accumulator& into) override {
      for (int k = 0; k < 20; ++k) {
        const skyvis::skymask::SkyPoint p{static_cast<float>((calls * 7 + k * 18) % 360), 20.0f + k, k % 2 == 0};
        (void)into.add_point(p);
      }
      ++calls;
    }
  };
  skyvis::EngineConfig cfg;
  cfg.skymask.accumulate.window_s = 900.0f;
  cfg.skymask.accumulate.boundary_bin_deg = 0.0f;  // full: the oldest goes
  auto engine = std::make_unique<skyvis::Engine>(cfg);
  Many source;
  engine->set_sky_point_source(&source);
  Drops sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  CHECK(engine->stats().dropped_skymask_points > 0);
  CHECK(sink.sum == engine->stats().dropped_skymask_points);
  CHECK(sink.epochs_with > 0);
}

TEST_CASE("message_type_table_overflow_is_counted") {
  skyvis::test::Bytes d;
  for (std::uint8_t id = 0x40; id < 0x46; ++id) {
    const auto f = skyvis::test::make_frame(0x0F, id, {1, 2, 3});
    d.insert(d.end(), f.begin(), f.end());
  }
  auto engine = std::make_unique<skyvis::Engine>();
  Collect sink;
  engine->feed(d.data(), d.size(), sink);
  CHECK(engine->stats().messages.size() == 3);
  CHECK(engine->stats().other_message_types == 3);
  CHECK(engine->stats().undecoded_frames == 6);
}

TEST_CASE("navsat_and_monver_over_capacity") {
  skyvis::test::Bytes sat = {0, 0, 0, 0, 1, 10, 0, 0};
  for (int i = 0; i < 10; ++i) {
    const skyvis::test::Bytes sv = {0, static_cast<std::uint8_t>(i + 1), 40, 30, 90, 0, 0, 0, 0, 0, 0, 0};
    sat.insert(sat.end(), sv.begin(), sv.end());
  }
  skyvis::ubx::NavSat s;
  CHECK(skyvis::ubx::decode_nav_sat(sat.data(), static_cast<std::uint16_t>(sat.size()), s) == skyvis::Status::CapacityExceeded);
  CHECK(s.svs.size() == 8);
  CHECK(s.dropped == 2);

  skyvis::test::Bytes ver(40 + 3 * 30, 'a');
  skyvis::ubx::MonVer v;
  CHECK(skyvis::ubx::decode_mon_ver(ver.data(), static_cast<std::uint16_t>(ver.size()), v) == skyvis::Status::CapacityExceeded);
  CHECK(v.extension.size() == 2);
  CHECK(v.dropped == 1);

  skyvis::test::Bytes sf = {0, 1, 0, 0, 11, 0, 2, 0};
  sf.resize(8 + 44, 0);
  skyvis::ubx::RxmSfrbx f;
  CHECK(skyvis::ubx::decode_rxm_sfrbx(sf.data(), static_cast<std::uint16_t>(sf.size()), f) == skyvis::Status::CapacityExceeded);
}

TEST_CASE("satellites_of_a_system_beyond_the_clock_slots_are_counted") {
  // Found in review: with SKYVIS_MAX_CLOCK_SYSTEMS below 6 the solver left out Galileo and
  // BeiDou (slots 2, 3) without a word. This build has 2 slots: GPS/QZSS and GLONASS.
  static_assert(skyvis::kMaxClockSystems == 2, "built with SKYVIS_MAX_CLOCK_SYSTEMS=2");
  struct Check final : skyvis::EpochSink {
    std::uint64_t dropped = 0, beyond = 0, used_beyond = 0;
    void on_epoch(const skyvis::EpochResult& e) override {
      dropped += e.solution.dropped_satellites;
      for (const auto& s : e.sats) {
        const bool other_clock = s.gnss_id == 2 || s.gnss_id == 3;  // Galileo, BeiDou
        beyond += other_clock && s.tracked && s.has_ephemeris;
        used_beyond += other_clock && s.used;
      }
    }
  };
  skyvis::test::Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  auto engine = std::make_unique<skyvis::Engine>();
  Check sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  CHECK(sink.used_beyond == 0);
  REQUIRE(sink.beyond > 0);
  // Every Galileo / BeiDou candidate is among the dropped (with the satellites over the 4
  // candidate places, which the sky table shows without has_ephemeris).
  CHECK(sink.dropped >= sink.beyond);
  CHECK(engine->stats().dropped_solve_satellites == sink.dropped);
}

TEST_CASE("the_candidate_places_go_to_the_solvable_systems_first") {
  // Found in review: satellites beyond the clock slots took candidate places before solvable
  // ones. The bundled log twice, each RAWX cut to its L1-band signals, three of Galileo and
  // BeiDou first and then to the 8 this build holds, so in RAWX order they would take three of
  // the 4 candidate places
  // (SKYVIS_MAX_SOLVE_SATELLITES=4); and the same log without them. Adding them must displace
  // no solvable satellite: the candidates of the solvable systems (tracked rows with
  // has_ephemeris) and the fix are the same in both.
  static_assert(skyvis::kMaxSolveSatellites == 4, "built with SKYVIS_MAX_SOLVE_SATELLITES=4");
  skyvis::test::Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  const std::string nav = skyvis::test::bundled_log().substr(0, skyvis::test::bundled_log().size() - 3) + "nav";
  const auto other_clock = [](std::uint8_t g) { return g == 2 || g == 3; };  // Galileo, BeiDou
  const auto rewrite = [&](bool keep_other) {
    skyvis::test::Bytes log;
    for (const auto& f : skyvis::test::reference_scan(d, 8192)) {
      skyvis::test::Bytes p = f.payload;
      if (f.cls == 0x02 && f.id == 0x15 && p.size() >= 16) {  // RXM-RAWX: 16-byte head, 32 per signal
        std::vector<skyvis::test::Bytes> first, then;
        for (std::size_t k = 16; k + 32 <= p.size(); k += 32) {
          const std::uint8_t g = p[k + 20], sig = p[k + 22];
          const bool l1 = sig == 0 || (other_clock(g) && sig == 1);  // L1C/A, L1OF, E1C/B, B1I D1/D2
          if (l1 && g != 1) (other_clock(g) ? first : then).emplace_back(p.begin() + k, p.begin() + k + 32);
        }
        if (first.size() > 3) first.resize(3);  // room left for solvable ones
        first.insert(first.end(), then.begin(), then.end());
        if (first.size() > skyvis::kMaxMeasurements) first.resize(skyvis::kMaxMeasurements);
        p.resize(16);
        std::uint8_t n = 0;
        for (const auto& m : first) {
          if (!keep_other && other_clock(m[20])) continue;
          p.insert(p.end(), m.begin(), m.end());
          ++n;
        }
        p[11] = n;  // numMeas
      }
      const skyvis::test::Bytes frame = skyvis::test::make_frame(f.cls, f.id, p);
      log.insert(log.end(), frame.begin(), frame.end());
    }
    return log;
  };
  struct Epoch {
    std::vector<int> solvable;  // gnssId * 256 + svId of the solvable systems' candidates
    bool fix = false;
    double ecef[3] = {};
    std::size_t other = 0;
  };
  struct Collect final : skyvis::EpochSink {
    std::function<bool(std::uint8_t)> other_clock;
    std::vector<Epoch> epochs;
    void on_epoch(const skyvis::EpochResult& e) override {
      Epoch x;
      for (const auto& s : e.sats) {
        if (!s.tracked || !s.has_ephemeris) continue;
        if (other_clock(s.gnss_id)) ++x.other;
        else x.solvable.push_back(s.gnss_id * 256 + s.sv_id);
      }
      x.fix = e.solution.fix;
      for (int k = 0; k < 3; ++k) x.ecef[k] = e.solution.ecef_m[k];
      epochs.push_back(x);
    }
  };
  Collect with, without;
  with.other_clock = without.other_clock = other_clock;
  for (auto* c : {&with, &without}) {
    const skyvis::test::Bytes log = rewrite(c == &with);
    auto engine = std::make_unique<skyvis::Engine>();
    // Every GPS set from the first epoch on (the log's own arrive over 30 s, a few at a time).
    skyvis::nav::RinexNavStats st;
    REQUIRE(skyvis::nav::load_rinex_nav_file(nav.c_str(), engine->ephemerides(), &st) == skyvis::Status::Ok);
    engine->feed(log.data(), log.size(), *c);
    engine->flush(*c);
  }
  REQUIRE(with.epochs.size() == without.epochs.size());
  std::size_t full = 0;
  for (std::size_t k = 0; k < with.epochs.size(); ++k) {
    const Epoch &a = with.epochs[k], &b = without.epochs[k];
    CHECK(a.solvable == b.solvable);
    CHECK(a.fix == b.fix);
    for (int i = 0; i < 3; ++i) CHECK(a.ecef[i] == b.ecef[i]);
    full += a.solvable.size() + a.other == skyvis::kMaxSolveSatellites && !a.solvable.empty();
  }
  // The order mattered: the 4 places were all taken, with Galileo / BeiDou left over.
  REQUIRE(full > 10);
}
