// SPDX-License-Identifier: BSD-3-Clause
/// @brief Bindings of the skymask estimators (spline, SVM, their mean, naive baseline) and the periodic
///        spline. Arguments are checked in python/skyvis/skymask.py; a non-Ok status here is a
///        ValueError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "dtypes.hpp"
#include "skymask_params.hpp"
#include "skyvis/skymask/accumulator.hpp"
#include "skyvis/skymask/combined_estimator.hpp"
#include "skyvis/skymask/periodic_spline.hpp"
#include "skyvis/skymask/skymask.hpp"
#include "skyvis/skymask/spline_estimator.hpp"
#include "skyvis/skymask/svm_estimator.hpp"

namespace skyvis::bindings {

namespace {

using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;
using Bools = py::array_t<bool, py::array::c_style | py::array::forcecast>;

void check(Status st, const char* what);

/// The points as the estimators take them: normalised (azimuth wrapped, elevation clamped at 0)
/// and at most SKYVIS_MAX_SKYMASK_POINTS, the engine's capacity; `capped` false for the
/// accumulator, whose full store keeps each azimuth bin's bounds of any number (and counts).
std::vector<skymask::SkyPoint> to_points(const Floats& az, const Floats& el, const Bools& los, bool capped = true) {
  if (az.ndim() != 1 || el.ndim() != 1 || los.ndim() != 1 || az.size() != el.size() || az.size() != los.size())
    throw py::value_error("az_deg, el_deg and los must be 1-D arrays of the same length");
  if (capped && static_cast<std::size_t>(az.size()) > kMaxSkymaskPoints)
    throw py::value_error("skymask points: " + std::to_string(az.size()) + ", over the core's fixed capacity of " +
                          std::to_string(kMaxSkymaskPoints) +
                          " (SKYVIS_MAX_SKYMASK_POINTS); an Accumulator takes more, keeping each azimuth bin's bounds");
  std::vector<skymask::SkyPoint> pts(static_cast<std::size_t>(az.size()));
  for (py::ssize_t i = 0; i < az.size(); ++i) {
    pts[static_cast<std::size_t>(i)] = skymask::SkyPoint{az.data()[i], el.data()[i], los.data()[i]};
  }
  check(skymask::normalise_points(pts.data(), pts.size(), pts.data(), pts.size()), "skymask points");
  return pts;
}

void check(Status st, const char* what) {
  if (st == Status::Ok) return;
  if (st == Status::CapacityExceeded)
    throw py::value_error(std::string(what) +
                          ": over the core's fixed capacity (SKYVIS_MAX_SKYMASK_POINTS points; the SVM's points "
                          "and anchors together SKYVIS_MAX_SVM_POINTS)");
  if (st == Status::InvalidArgument)
    throw py::value_error(std::string(what) + ": invalid input (non-finite or out-of-range azimuth/elevation, or a bad parameter)");
  throw py::value_error(std::string(what) + ": " + status_name(st));
}

py::dict spline_info(const skymask::SplineInfo& info) {
  py::dict d;
  d["los"] = info.los;
  d["nlos"] = info.nlos;
  d["sky_selected"] = info.sky_selected;
  d["building_selected"] = info.building_selected;
  d["sky_virtual"] = info.sky_virtual;
  d["building_virtual"] = info.building_virtual;
  d["sky_satisfied"] = info.sky_satisfied;
  d["building_satisfied"] = info.building_satisfied;
  d["sky_default"] = info.sky_default;
  d["building_default"] = info.building_default;
  d["scene_weight"] = info.scene_weight;
  d["rectify_passes"] = info.rectify_passes;
  d["inconsistent_after"] = info.inconsistent_after;
  d["dense"] = info.dense;
  d["window_coverage"] = info.window_coverage;
  d["directions"] = info.directions;
  d["middle_gap_deg"] = info.middle_gap_deg;
  d["large_gap_deg"] = info.large_gap_deg;
  return d;
}

py::dict svm_info(const skymask::SvmSkymaskInfo& info) {
  py::dict d;
  d["los"] = info.los;
  d["nlos"] = info.nlos;
  d["anchors"] = info.anchors;
  d["sigma_deg"] = info.sigma_deg;
  d["directions"] = info.directions;
  d["support_vectors"] = info.support_vectors;
  d["iterations"] = info.iterations;
  d["converged"] = info.converged;
  d["inconsistent_points"] = info.inconsistent_points;
  return d;
}

py::array_t<float> new_mask() { return py::array_t<float>(static_cast<py::ssize_t>(kSkymaskBins)); }

}  // namespace

void bind_skymask(py::module_& m) {
  m.def(
      "skymask_spline",
      [](const Floats& az, const Floats& el, const Bools& los, const py::dict& params) {
        const auto pts = to_points(az, el, los);
        const skymask::SplineParams prm = spline_params(params);
        auto est = std::make_unique<skymask::SplineEstimator>();
        skymask::SplineInfo info;
        auto out = new_mask();
        check(est->estimate(pts.data(), pts.size(), prm, out.mutable_data(), &info), "skymask spline");
        return py::make_tuple(out, spline_info(info));
      },
      py::arg("az"), py::arg("el"), py::arg("los"), py::arg("params"));
  m.def(
      "skymask_svm",
      [](const Floats& az, const Floats& el, const Bools& los, const py::dict& params) {
        const auto pts = to_points(az, el, los);
        const skymask::SvmSkymaskParams prm = svm_params(params);
        auto est = std::make_unique<skymask::SvmEstimator>();
        skymask::SvmSkymaskInfo info;
        auto out = new_mask();
        float* dst = out.mutable_data();
        Status st;
        {
          py::gil_scoped_release release;
          st = est->estimate(pts.data(), pts.size(), prm, dst, &info);
        }
        check(st, "skymask svm");
        return py::make_tuple(out, svm_info(info));
      },
      py::arg("az"), py::arg("el"), py::arg("los"), py::arg("params"));
  m.def(
      "skymask_combined",
      [](const Floats& az, const Floats& el, const Bools& los, const py::dict& spline, const py::dict& svm) {
        const auto pts = to_points(az, el, los);
        const skymask::SplineParams sp = spline_params(spline);
        const skymask::SvmSkymaskParams vp = svm_params(svm);
        auto spline_est = std::make_unique<skymask::SplineEstimator>();
        auto svm_est = std::make_unique<skymask::SvmEstimator>();
        skymask::CombinedInfo info;
        auto out = new_mask();
        float* dst = out.mutable_data();
        Status st;
        {
          py::gil_scoped_release release;
          st = skymask::estimate_combined(*spline_est, *svm_est, pts.data(), pts.size(), sp, vp, dst, &info);
        }
        check(st, "skymask combined");
        py::dict d;
        d["spline"] = spline_info(info.spline);
        d["svm"] = svm_info(info.svm);
        d["inconsistent_points"] = info.inconsistent_points;
        return py::make_tuple(out, d);
      },
      py::arg("az"), py::arg("el"), py::arg("los"), py::arg("spline"), py::arg("svm"));
  m.def(
      "skymask_naive",
      [](const Floats& az, const Floats& el, const Bools& los, float window_deg) {
        const auto pts = to_points(az, el, los);
        auto out = new_mask();
        skymask::naive_boundary(pts.data(), pts.size(), window_deg, out.mutable_data());
        return out;
      },
      py::arg("az"), py::arg("el"), py::arg("los"), py::arg("window_deg"));
  m.def(
      "periodic_spline",
      [](const Floats& az, const Floats& value, const Floats& weight, double p) {
        if (az.size() != value.size() || az.size() != weight.size()) throw py::value_error("lengths differ");
        auto sp = std::make_unique<skymask::PeriodicSpline>();
        auto out = new_mask();
        check(sp->fit(az.data(), value.data(), weight.data(), static_cast<std::size_t>(az.size()), p, out.mutable_data()),
              "periodic spline");
        return out;
      },
      py::arg("az"), py::arg("value"), py::arg("weight"), py::arg("p"));
  m.def("sky_visibility", [](const Floats& mask) {
    if (mask.ndim() != 1 || mask.size() != static_cast<py::ssize_t>(kSkymaskBins))
      throw py::value_error("a skymask has 360 elements");
    return skymask::sky_visibility(mask.data());
  }, py::arg("mask"));
  py::class_<skymask::Accumulator>(m, "SkymaskAccumulator")
      .def(py::init([](const py::dict& params) {
             auto acc = std::make_unique<skymask::Accumulator>();
             check(acc->configure(accumulator_params(params)), "skymask accumulator");
             return acc;
           }),
           py::arg("params"))
      .def(
          "add",
          [](skymask::Accumulator& acc, double t_s, const Floats& az, const Floats& el, const Bools& los) {
            const auto pts = to_points(az, el, los, /*capped=*/false);
            check(acc.add(t_s, pts.data(), pts.size()), "skymask accumulator");
          },
          py::arg("t_s"), py::arg("az"), py::arg("el"), py::arg("los"))
      .def("update_position",
           [](skymask::Accumulator& acc, double x, double y, double z, py::object up) {
             const double pos[3] = {x, y, z};
             if (up.is_none()) return acc.update_position(pos);
             const auto seq = up.cast<py::sequence>();
             if (seq.size() != 3) throw py::value_error("up has 3 components");
             const double u[3] = {seq[0].cast<double>(), seq[1].cast<double>(), seq[2].cast<double>()};
             return acc.update_position(pos, u);
           },
           py::arg("x"), py::arg("y"), py::arg("z"), py::arg("up") = py::none())
      .def("clear", &skymask::Accumulator::clear)
      .def("points",
           [](const skymask::Accumulator& acc) {
             const auto n = static_cast<py::ssize_t>(acc.size());
             py::array_t<float> az(n), el(n);
             py::array_t<bool> los(n);
             for (py::ssize_t i = 0; i < n; ++i) {
               const auto& p = acc.points()[i];
               az.mutable_data()[i] = p.azimuth_deg;
               el.mutable_data()[i] = p.elevation_deg;
               los.mutable_data()[i] = p.los;
             }
             return py::make_tuple(az, el, los);
           })
      .def_property_readonly("size", &skymask::Accumulator::size)
      .def_property_readonly("dropped_full", &skymask::Accumulator::dropped_full)
      .def_property_readonly("thinned_full", &skymask::Accumulator::thinned_full)
      .def_property_readonly("motion_resets", &skymask::Accumulator::motion_resets)
      .def_property_readonly("time_resets", &skymask::Accumulator::time_resets);
  m.attr("MAX_SKYMASK_POINTS") = kMaxSkymaskPoints;
  m.attr("BOUNDARY_BINS") = skymask::kBoundaryBins;
  m.attr("SKYMASK_BINS") = kSkymaskBins;
}

}  // namespace skyvis::bindings
