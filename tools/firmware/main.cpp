// SPDX-License-Identifier: BSD-3-Clause
/// @brief Bare-metal image: the engine fed from a UART receive buffer, as receiver firmware
///        would. It exists to measure flash and RAM (tools/footprint.py), not to run a board.
#include <cstdint>
#include <cstring>

#include "skyvis/classify/svm_model_file.hpp"
#include "skyvis/engine.hpp"

extern const char kSvmModelText[];  // svm_model.cpp, generated from the packaged model

namespace {

/// Counts fixes; the volatile store keeps the whole pipeline live for the linker.
struct FixCounter final : skyvis::EpochSink {
  volatile std::uint32_t fixes = 0;
  volatile double last_lat_deg = 0;
  void on_epoch(const skyvis::EpochResult& e) override {
    if (!e.solution.fix) return;
    fixes = fixes + 1;
    last_lat_deg = e.solution.lat_deg;
  }
};

skyvis::Engine g_engine;  // every buffer of the pipeline, in .bss
FixCounter g_sink;

/// SVM classification and WLS-NE, the most expensive configuration. The parsed file lives on the
/// start-up stack only: the engine keeps its own copy of the model.
bool configure_engine() {
  skyvis::classify::SvmModelFile file;
  skyvis::classify::SvmParseError why;
  if (skyvis::classify::parse_svm_model(kSvmModelText, std::strlen(kSvmModelText), file, why) != skyvis::Status::Ok ||
      g_engine.set_svm_model(file, why) != skyvis::Status::Ok) {
    return false;
  }
  skyvis::classify::ClassifyConfig classify = g_engine.classify_config();
  classify.method = skyvis::classify::Method::Svm;
  if (g_engine.set_classify_config(classify) != skyvis::Status::Ok) return false;
  skyvis::solve::PositionConfig position = g_engine.position_config();
  position.mode = skyvis::SolverMode::WlsNe;
  return g_engine.set_position_config(position) == skyvis::Status::Ok;
}

}  // namespace

// Filled by the UART DMA on a board; here only the symbol the firmware reads.
extern "C" {
volatile std::uint8_t g_uart_rx[1024];
volatile std::uint32_t g_uart_rx_count;
}

int main() {
  if (!configure_engine()) {
    for (;;) {  // a firmware would report the bad model; the image only needs the code path
    }
  }
  for (;;) {
    const std::uint32_t n = g_uart_rx_count;
    if (n == 0 || n > sizeof g_uart_rx) continue;
    // The DMA is idle while the count is non-zero, so the bytes are stable here.
    g_engine.feed(const_cast<const std::uint8_t*>(g_uart_rx), n, g_sink);
    g_uart_rx_count = 0;
  }
}
