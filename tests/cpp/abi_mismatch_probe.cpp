// SPDX-License-Identifier: BSD-3-Clause
/// @brief Compiled with one capacity other than the library's (tests/cpp/CMakeLists.txt):
///        test_capacity_mismatch_fails_to_link expects this not to link (config.hpp, Capacities).
#include "skyvis/engine.hpp"

int main() {
  static skyvis::Engine engine;  // another layout of the same class than the library's
  return engine.status() == skyvis::Status::Ok ? 0 : 1;
}
