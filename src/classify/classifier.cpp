// SPDX-License-Identifier: BSD-3-Clause
/// @brief LOS/NLOS classification stage; see classify/classifier.hpp.
#include "skyvis/classify/classifier.hpp"

#include <cmath>
#include <cstring>

namespace skyvis::classify {

namespace {

constexpr std::size_t kNumGnssIds = kSatTableGnssIds;  // u-blox gnssId × svId lookup tables
constexpr std::size_t kMaxSvId = kSatTableSvIds;

std::int8_t label_of(float score) {
  if (!std::isfinite(score)) return static_cast<std::int8_t>(Label::Unknown);
  return static_cast<std::int8_t>(score > 0.0f ? Label::Nlos : Label::Los);
}

}  // namespace

float ClassifyConfig::threshold_for(std::uint8_t gnss_id, std::uint8_t sig_id) const {
  for (std::size_t i = 0; i < per_signal_count && i < kMaxCn0Thresholds; ++i) {
    if (per_signal[i].gnss_id == gnss_id && per_signal[i].sig_id == sig_id) return per_signal[i].threshold_dbhz;
  }
  return cn0_threshold_dbhz;
}

Status ClassifyStage::configure(const ClassifyConfig& config) {
  const auto cn0_ok = [](float x) { return x >= 0.0f && x <= 100.0f; };  // false for NaN
  bool ok = (config.method == Method::None || config.method == Method::Cn0 || config.method == Method::Svm) &&
            cn0_ok(config.cn0_threshold_dbhz) && config.per_signal_count <= kMaxCn0Thresholds;
  for (std::size_t i = 0; ok && i < config.per_signal_count; ++i) ok = cn0_ok(config.per_signal[i].threshold_dbhz);
  if (!ok) return Status::InvalidArgument;
  config_ = config;
  return Status::Ok;
}

Status ClassifyStage::set_svm_model(const SvmModelFile& file, SvmParseError& why) {
  why = SvmParseError{};
  const SvmModel& m = file.model;
  if (m.n_features < 1 || m.n_features > static_cast<int>(kMaxSvmFeatures) || m.n_sv < 1 ||
      m.n_sv > static_cast<int>(kMaxSupportVectors)) {
    why.message = "the model has no features or no support vectors, or more than the capacities";
    return Status::InvalidArgument;
  }
  for (int k = 0; k < m.n_features; ++k) {
    if (!(m.scale_std[k] > 0.0f) || !std::isfinite(m.scale_mean[k])) {  // a model built in code, not parsed
      why.message = "the model's scaling needs a finite mean and a positive std per feature";
      return Status::InvalidArgument;
    }
  }
  Feature order[kMaxSvmFeatures];
  for (int k = 0; k < m.n_features; ++k) {
    if (!feature_from_name(file.feature_names[k], std::strlen(file.feature_names[k]), order[k])) {
      why.message = "the model names a feature the engine does not compute";
      return Status::InvalidArgument;
    }
  }
  const bool los_first = std::strcmp(file.class_names[0], "LOS") == 0 && std::strcmp(file.class_names[1], "NLOS") == 0;
  const bool nlos_first = std::strcmp(file.class_names[0], "NLOS") == 0 && std::strcmp(file.class_names[1], "LOS") == 0;
  if (!los_first && !nlos_first) {
    why.message = "the model's classes must be LOS and NLOS";
    return Status::InvalidArgument;
  }
  model_ = m;
  for (int k = 0; k < m.n_features; ++k) order_[k] = order[k];
  sign_ = los_first ? 1.0f : -1.0f;  // decision > 0 means the second class
  return Status::Ok;
}

float ClassifyStage::score(const Measurement& m) const {
  switch (config_.method) {
    case Method::Cn0: {
      if (!std::isfinite(m.cn0_dbhz)) return kUnset;
      return config_.threshold_for(m.gnss_id, m.sig_id) - m.cn0_dbhz;  // eq. 9: NLOS if C/N0 < T
    }
    case Method::Svm: {
      if (model_.n_sv == 0) return kUnset;
      float x[kMaxSvmFeatures];
      for (int k = 0; k < model_.n_features; ++k) {
        const float v = feature_value(m, order_[k]);
        // A feature the epoch cannot give (no fix, first epoch of a signal) takes the training
        // mean: standardised 0, the least informative value.
        x[k] = std::isfinite(v) ? v : model_.scale_mean[k];
      }
      return sign_ * decision(model_, x);
    }
    default: return kUnset;
  }
}

void ClassifyStage::classify(EpochResult& epoch) {
  features_.compute(epoch);
  for (Measurement& m : epoch.meas) {
    m.label = static_cast<std::int8_t>(Label::Unknown);
    m.nlos_score = kUnset;
  }
  if (config_.method == Method::None) return;
  // Score of each tracked satellite's primary signal, then spread to its other signals.
  float sat_score[kNumGnssIds][kMaxSvId];
  for (auto& row : sat_score)
    for (float& v : row) v = kUnset;
  for (const SatelliteRow& s : epoch.sats) {
    if (!s.tracked || s.meas_index < 0 || s.gnss_id >= kNumGnssIds || s.sv_id >= kMaxSvId) continue;
    sat_score[s.gnss_id][s.sv_id] = score(epoch.meas[static_cast<std::size_t>(s.meas_index)]);
  }
  for (Measurement& m : epoch.meas) {
    const float v = (m.gnss_id < kNumGnssIds && m.sv_id < kMaxSvId) ? sat_score[m.gnss_id][m.sv_id] : score(m);
    m.nlos_score = v;
    m.label = label_of(v);
  }
}

void ClassifyStage::label_satellites(EpochResult& epoch) const {
  for (SatelliteRow& s : epoch.sats) {
    if (s.tracked && s.meas_index >= 0) {
      const Measurement& m = epoch.meas[static_cast<std::size_t>(s.meas_index)];
      s.label = m.label;
      s.nlos_score = m.nlos_score;
    } else if (!s.tracked && s.has_ephemeris && config_.method != Method::None &&
               std::isfinite(s.elevation_deg) && s.elevation_deg >= kUntrackedNlosMinElevationDeg) {
      s.label = static_cast<std::int8_t>(Label::Nlos);  // paper 000 Table 1: not tracked = blocked
      s.nlos_score = kUnset;
    } else {
      s.label = static_cast<std::int8_t>(Label::Unknown);
      s.nlos_score = kUnset;
    }
  }
}

}  // namespace skyvis::classify
