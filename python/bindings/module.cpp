// SPDX-License-Identifier: BSD-3-Clause
/// @brief skyvis._core: the C++ core for Python. Public API lives in python/skyvis/.
#include <pybind11/pybind11.h>

#include "dtypes.hpp"

namespace skyvis::bindings {
void bind_engine(pybind11::module_& m);
void bind_ubx(pybind11::module_& m);
void bind_svm(pybind11::module_& m);
void bind_skymask(pybind11::module_& m);
}  // namespace skyvis::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "skyvis C++ core (UBX framing/decoding, per-epoch engine)";
  skyvis::bindings::register_dtypes();
  skyvis::bindings::bind_engine(m);
  skyvis::bindings::bind_ubx(m);
  skyvis::bindings::bind_svm(m);
  skyvis::bindings::bind_skymask(m);
  m.attr("MAX_UBX_PAYLOAD") = skyvis::kMaxUbxPayload;
  m.attr("MAX_MEASUREMENTS") = skyvis::kMaxMeasurements;
  m.attr("MAX_NAVSAT_SVS") = skyvis::kMaxNavSatSvs;
}
