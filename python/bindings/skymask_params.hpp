// SPDX-License-Identifier: BSD-3-Clause
/// @brief Skymask parameter structs from Python dicts (keys as in skyvis/skymask.py *_DEFAULTS),
///        shared by the estimator functions and the engine's skymask stage.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "skyvis/skymask/accumulator.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"

namespace skyvis::bindings {

namespace py = pybind11;

inline skymask::SplineParams spline_params(const py::dict& d) {
  skymask::SplineParams p;
  p.window_deg = d["window_deg"].cast<float>();
  p.min_selected = d["min_selected"].cast<int>();
  p.middle_gap_deg = d["middle_gap_deg"].cast<float>();
  p.large_gap_deg = d["large_gap_deg"].cast<float>();
  p.gap_reference_coverage = d["gap_reference_coverage"].cast<float>();
  p.sky_default_deg = d["sky_default_deg"].cast<float>();
  p.no_sky_deg = d["no_sky_deg"].cast<float>();
  p.building_default_deg = d["building_default_deg"].cast<float>();
  p.k = d["k"].cast<float>();
  p.p = d["p"].cast<double>();
  p.scene_weight = d["scene_weight"].cast<float>();
  p.ele_bias_deg = d["ele_bias_deg"].cast<float>();
  p.adjusted_weight = d["adjusted_weight"].cast<float>();
  p.rectify_iterations = d["rectify_iterations"].cast<int>();
  p.envelope_passes = d["envelope_passes"].cast<int>();
  p.dense_directions = d["dense_directions"].cast<int>();
  p.dense_window_deg = d["dense_window_deg"].cast<float>();
  p.dense_p = d["dense_p"].cast<double>();
  p.dense_scene_weight = d["dense_scene_weight"].cast<float>();
  p.dense_ele_bias_deg = d["dense_ele_bias_deg"].cast<float>();
  p.dense_adjusted_weight = d["dense_adjusted_weight"].cast<float>();
  p.dense_rectify_iterations = d["dense_rectify_iterations"].cast<int>();
  return p;
}

inline skymask::SvmSkymaskParams svm_params(const py::dict& d) {
  skymask::SvmSkymaskParams p;
  p.sigma_deg = d["sigma_deg"].cast<float>();
  p.C = d["C"].cast<float>();
  p.anchor_step_deg = d["anchor_step_deg"].cast<float>();
  p.p_min = d["p_min"].cast<float>();
  const std::string readout = d["readout"].cast<std::string>();
  if (readout != "crossing" && readout != "p-band") throw py::value_error("svm readout must be crossing or p-band");
  p.readout = readout == "crossing" ? skymask::SvmReadout::Crossing : skymask::SvmReadout::PBand;
  return p;
}

inline skymask::AccumulatorParams accumulator_params(const py::dict& d) {
  skymask::AccumulatorParams p;
  p.window_s = d["window_s"].cast<float>();
  p.min_separation_deg = d["min_separation_deg"].cast<float>();
  p.motion_reset_m = d["motion_reset_m"].cast<float>();
  p.motion_confirm = d["motion_confirm"].cast<int>();
  p.boundary_bin_deg = d["boundary_bin_deg"].cast<float>();
  return p;
}

}  // namespace skyvis::bindings
