// SPDX-License-Identifier: BSD-3-Clause
/// @brief Bindings of the RBF SVM: train with SmoTrainer, evaluate classify::decision row by row.
///        Arguments are checked in python/skyvis/svm.py; a non-Ok status here is a ValueError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "dtypes.hpp"
#include "skyvis/classify/features.hpp"
#include "skyvis/classify/svm.hpp"
#include "skyvis/classify/svm_model_file.hpp"

namespace skyvis::bindings {

namespace {

using FloatRows = py::array_t<float, py::array::c_style | py::array::forcecast>;

py::dict svm_fit(const FloatRows& X, const py::array_t<std::int8_t, py::array::c_style | py::array::forcecast>& y,
                 float C, float gamma, bool standardize, double tol, int max_iter) {
  if (X.ndim() != 2 || y.ndim() != 1 || y.shape(0) != X.shape(0))
    throw py::value_error("svm_fit: X must be (n, d) and y (n,)");
  const int n = static_cast<int>(X.shape(0)), d = static_cast<int>(X.shape(1));
  auto trainer = std::make_unique<classify::SmoTrainer>();  // 33 KB: heap at the boundary only
  auto model = std::make_unique<classify::SvmTrainedModel>();
  trainer->tolerance = tol;
  trainer->max_iterations = max_iter;
  Status st = Status::Ok;
  {
    py::gil_scoped_release release;
    st = trainer->train(X.data(), y.data(), n, d, C, gamma, *model, standardize);
  }
  if (st != Status::Ok) throw py::value_error(std::string("svm_fit: ") + status_name(st));
  const auto n_sv = static_cast<py::ssize_t>(model->n_sv);
  py::array_t<float> sv({n_sv, static_cast<py::ssize_t>(d)});
  py::array_t<float> coef(n_sv);
  py::array_t<std::int32_t> index(n_sv);
  auto sv_w = sv.mutable_unchecked<2>();
  for (py::ssize_t s = 0; s < n_sv; ++s) {
    for (int k = 0; k < d; ++k) sv_w(s, k) = model->support_vectors[s][k];
    coef.mutable_data()[s] = model->dual_coef[s];
    index.mutable_data()[s] = trainer->support_index(static_cast<int>(s));
  }
  py::array_t<float> mean(d), sd(d);
  for (int k = 0; k < d; ++k) {
    mean.mutable_data()[k] = model->scale_mean[k];
    sd.mutable_data()[k] = model->scale_std[k];
  }
  py::dict out;
  out["scale_mean"] = mean;
  out["scale_std"] = sd;
  out["gamma"] = model->gamma;
  out["bias"] = model->bias;
  out["support_vectors"] = sv;
  out["dual_coef"] = coef;
  out["support"] = index;
  out["iterations"] = trainer->iterations();
  out["converged"] = trainer->converged();
  out["gap"] = trainer->final_gap();
  return out;
}

py::array_t<float> svm_decision(const FloatRows& scale_mean, const FloatRows& scale_std, float gamma,
                                float bias, const FloatRows& support_vectors, const FloatRows& dual_coef,
                                const FloatRows& X) {
  if (X.ndim() != 2 || support_vectors.ndim() != 2 || dual_coef.ndim() != 1)
    throw py::value_error("svm_decision: X and support_vectors must be 2-D, dual_coef 1-D");
  const auto d = X.shape(1);
  const auto n_sv = support_vectors.shape(0);
  if (d < 1 || d > static_cast<py::ssize_t>(kMaxSvmFeatures) || support_vectors.shape(1) != d ||
      scale_mean.size() != d || scale_std.size() != d || dual_coef.shape(0) != n_sv)
    throw py::value_error("svm_decision: inconsistent model / feature dimensions");
  if (n_sv > static_cast<py::ssize_t>(kMaxSvmPoints))
    throw py::value_error("svm_decision: more support vectors than SKYVIS_MAX_SVM_POINTS");
  auto model = std::make_unique<classify::SvmTrainedModel>();
  model->n_features = static_cast<int>(d);
  model->gamma = gamma;
  model->bias = bias;
  model->n_sv = static_cast<int>(n_sv);
  auto sv = support_vectors.unchecked<2>();
  for (py::ssize_t k = 0; k < d; ++k) {
    model->scale_mean[k] = scale_mean.data()[k];
    model->scale_std[k] = scale_std.data()[k];
  }
  for (py::ssize_t s = 0; s < n_sv; ++s) {
    for (py::ssize_t k = 0; k < d; ++k) model->support_vectors[s][k] = sv(s, k);
    model->dual_coef[s] = dual_coef.data()[s];
  }
  const auto n = X.shape(0);
  py::array_t<float> out(n);
  for (py::ssize_t t = 0; t < n; ++t) out.mutable_data()[t] = classify::decision(*model, X.data() + t * d);
  return out;
}

/// Parses a model file's text with the engine's own parser (one format, one reader).
py::dict svm_parse(const std::string& text) {
  auto file = std::make_unique<classify::SvmModelFile>();
  classify::SvmParseError why;
  const Status st = classify::parse_svm_model(text.data(), text.size(), *file, why);
  if (st != Status::Ok) {
    const std::string where = why.line > 0 ? "line " + std::to_string(why.line) + ": " : "";
    throw py::value_error(where + why.message);
  }
  const classify::SvmModel& m = file->model;
  const int d = m.n_features;
  const auto n_sv = static_cast<py::ssize_t>(m.n_sv);
  py::list names;
  for (int k = 0; k < d; ++k) names.append(py::str(file->feature_names[k]));
  py::array_t<float> sv({n_sv, static_cast<py::ssize_t>(d)});
  py::array_t<float> coef(n_sv);
  auto sv_w = sv.mutable_unchecked<2>();
  for (py::ssize_t s = 0; s < n_sv; ++s) {
    for (int k = 0; k < d; ++k) sv_w(s, k) = m.support_vectors[s][k];
    coef.mutable_data()[s] = m.dual_coef[s];
  }
  py::array_t<float> mean(d), sd(d);
  for (int k = 0; k < d; ++k) {
    mean.mutable_data()[k] = m.scale_mean[k];
    sd.mutable_data()[k] = m.scale_std[k];
  }
  py::dict out;
  out["features"] = names;
  out["classes"] = py::make_tuple(py::str(file->class_names[0]), py::str(file->class_names[1]));
  out["C"] = file->C;
  out["gamma"] = m.gamma;
  out["bias"] = m.bias;
  out["scale_mean"] = mean;
  out["scale_std"] = sd;
  out["support_vectors"] = sv;
  out["dual_coef"] = coef;
  return out;
}

}  // namespace

void bind_svm(py::module_& m) {
  m.def("svm_fit", &svm_fit, py::arg("X"), py::arg("y"), py::arg("C"), py::arg("gamma"),
        py::arg("standardize") = true, py::arg("tol") = 1e-3, py::arg("max_iter") = 1000000,
        "Train an RBF SVM with the core's SMO solver; returns the model fields as a dict.");
  m.def("svm_decision", &svm_decision, py::arg("scale_mean"), py::arg("scale_std"), py::arg("gamma"),
        py::arg("bias"), py::arg("support_vectors"), py::arg("dual_coef"), py::arg("X"),
        "Decision values of the rows of X (raw features) under the given model.");
  m.def("svm_parse", &svm_parse, py::arg("text"),
        "Parse the text of a skyvis-svm model file (ValueError with the line on a malformed file).");
  py::list features;
  for (std::size_t i = 0; i < classify::kNumFeatures; ++i)
    features.append(py::str(classify::feature_name(static_cast<classify::Feature>(i))));
  m.attr("CLASSIFIER_FEATURES") = features;
  m.attr("MAX_SVM_POINTS") = kMaxSvmPoints;
  m.attr("MAX_SVM_FEATURES") = kMaxSvmFeatures;
  m.attr("MAX_SUPPORT_VECTORS") = kMaxSupportVectors;
}

}  // namespace skyvis::bindings
