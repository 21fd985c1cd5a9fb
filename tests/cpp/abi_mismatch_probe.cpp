// SPDX-License-Identifier: BSD-3-Clause
/// @brief Compiled with SKYVIS_MAX_MEASUREMENTS=32 against a library built with the default:
///        test_capacity_mismatch_fails_to_link expects this not to link (config.hpp, Capacities).
#include "skyvis/engine.hpp"

int main() {
  static skyvis::Engine engine;  // another layout of the same class than the library's
  return engine.status() == skyvis::Status::Ok ? 0 : 1;
}
