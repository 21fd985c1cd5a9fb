// SPDX-License-Identifier: BSD-3-Clause
/// @brief skyvis_replay: feed a UBX log through the C++ engine, print counters and throughput.
///
/// Usage: skyvis_replay FILE [--repeat N] [--chunk BYTES] [--solutions 0|1] [--svm-model MODEL]
///                     [--wls-ne 0|1]
/// --svm-model classifies with the SVM of a skyvis-svm file (default: the C/N0 rule); --wls-ne 1
/// solves without the satellites classified NLOS. Prints one "key value" line per counter, so scripts (benchmarks, CI) can read it; with
/// --solutions 1 also one "sol week tow fix lat lon height nsat pdop reason" line per epoch.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "skyvis/engine.hpp"
#include "read_file.hpp"
#include "skyvis/ubx/signals.hpp"

namespace {

struct CountingSink final : skyvis::EpochSink {
  std::uint64_t epochs = 0;
  std::uint64_t measurements = 0;
  std::uint64_t fixes = 0;
  bool print_solutions = false;
  void on_epoch(const skyvis::EpochResult& e) override {
    ++epochs;
    measurements += e.meas.size();
    fixes += e.solution.fix;
    if (!print_solutions) return;
    const skyvis::Solution& s = e.solution;
    std::printf("sol %u %.3f %d %.9f %.9f %.3f %u %.2f %s\n", e.week, e.tow_s, s.fix ? 1 : 0,
                s.lat_deg, s.lon_deg, s.height_m, s.nsat_used, s.pdop,
                skyvis::fix_status_text(s.status));
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: skyvis_replay FILE [--repeat N] [--chunk BYTES] [--solutions 0|1] "
                         "[--svm-model MODEL] [--wls-ne 0|1]\n");
    return 2;
  }
  long repeat = 1;
  std::size_t chunk = 4096;
  bool solutions = false, wls_ne = false;
  const char* svm_model = nullptr;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atol(argv[i + 1]);
    if (std::strcmp(argv[i], "--chunk") == 0) chunk = static_cast<std::size_t>(std::atol(argv[i + 1]));
    if (std::strcmp(argv[i], "--solutions") == 0) solutions = std::atol(argv[i + 1]) != 0;
    if (std::strcmp(argv[i], "--svm-model") == 0) svm_model = argv[i + 1];
    if (std::strcmp(argv[i], "--wls-ne") == 0) wls_ne = std::atol(argv[i + 1]) != 0;
  }
  if (repeat < 1 || chunk < 1) {
    std::fprintf(stderr, "skyvis_replay: --repeat and --chunk must be positive\n");
    return 2;
  }
  std::vector<std::uint8_t> data;
  if (!skyvis::tools::read_file(argv[1], data)) {
    std::fprintf(stderr, "skyvis_replay: cannot read %s\n", argv[1]);
    return 2;
  }

  CountingSink sink;
  sink.print_solutions = solutions;
  skyvis::EngineConfig config;
  if (wls_ne) config.position.mode = skyvis::SolverMode::WlsNe;
  if (svm_model != nullptr) config.classify.method = skyvis::classify::Method::Svm;
  auto engine = std::make_unique<skyvis::Engine>(config);
  if (svm_model != nullptr) {
    std::vector<std::uint8_t> text;
    auto file = std::make_unique<skyvis::classify::SvmModelFile>();
    skyvis::classify::SvmParseError why;
    if (!skyvis::tools::read_file(svm_model, text)) {
      std::fprintf(stderr, "skyvis_replay: cannot read %s\n", svm_model);
      return 2;
    }
    if (skyvis::classify::parse_svm_model(reinterpret_cast<const char*>(text.data()), text.size(), *file, why) !=
            skyvis::Status::Ok ||
        engine->set_svm_model(*file, why) != skyvis::Status::Ok) {
      std::fprintf(stderr, "skyvis_replay: %s line %d: %s\n", svm_model, why.line, why.message);
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  for (long r = 0; r < repeat; ++r) {
    // A fresh engine per pass would measure construction too; reuse and flush instead.
    for (std::size_t off = 0; off < data.size(); off += chunk) {
      const std::size_t n = std::min(chunk, data.size() - off);
      engine->feed(data.data() + off, n, sink);
    }
    engine->flush(sink);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const skyvis::EngineStats& s = engine->stats();
  std::printf("bytes %zu\n", data.size());
  std::printf("repeat %ld\n", repeat);
  std::printf("seconds %.6f\n", seconds);
  std::printf("mb_per_s %.3f\n", static_cast<double>(data.size()) * static_cast<double>(repeat) / seconds / 1e6);
  std::printf("sizeof_engine %zu\n", sizeof(skyvis::Engine));
  // The largest parts, for the README's footprint section.
  std::printf("sizeof_ephemeris_store %zu\n", sizeof(skyvis::nav::EphemerisStore));
  std::printf("sizeof_nav_decoder %zu\n", sizeof(skyvis::nav::NavDecoder));
  std::printf("sizeof_position_stage %zu\n", sizeof(skyvis::solve::PositionStage));
  std::printf("sizeof_epoch_result %zu\n", sizeof(skyvis::EpochResult));
  std::printf("sizeof_framer %zu\n", sizeof(skyvis::ubx::Framer));
  std::printf("epochs %llu\n", static_cast<unsigned long long>(sink.epochs / static_cast<unsigned long>(repeat)));
  std::printf("epochs_with_fix %llu\n", static_cast<unsigned long long>(sink.fixes / static_cast<unsigned long>(repeat)));
  std::printf("frames %llu\n", static_cast<unsigned long long>(s.framer.frames / static_cast<unsigned long>(repeat)));
  std::printf("bad_checksum %llu\n", static_cast<unsigned long long>(s.framer.bad_checksum));
  std::printf("oversize %llu\n", static_cast<unsigned long long>(s.framer.oversize));
  std::printf("bytes_skipped %llu\n", static_cast<unsigned long long>(s.framer.bytes_skipped));
  std::printf("malformed_payloads %llu\n", static_cast<unsigned long long>(s.malformed_payloads));
  std::printf("dropped_measurements %llu\n", static_cast<unsigned long long>(s.dropped_measurements));
  for (const skyvis::MessageCount& m : s.messages) {
    const char* name = skyvis::ubx::message_name(m.msg_class, m.msg_id);
    if (name != nullptr) {
      std::printf("msg %s %llu\n", name, static_cast<unsigned long long>(m.count / static_cast<unsigned long>(repeat)));
    } else {
      std::printf("msg 0x%02X-0x%02X %llu\n", m.msg_class, m.msg_id,
                  static_cast<unsigned long long>(m.count / static_cast<unsigned long>(repeat)));
    }
  }
  return 0;
}
