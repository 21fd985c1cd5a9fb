// SPDX-License-Identifier: BSD-3-Clause
/// @brief Per-measurement LOS/NLOS features; definitions in classify/features.hpp.
#include "skyvis/classify/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "skyvis/nav/gnss_constants.hpp"
#include "skyvis/nav/gnss_time.hpp"
#include "skyvis/ubx/signals.hpp"

namespace skyvis::classify {

namespace {

constexpr const char* kFeatureNames[kNumFeatures] = {"cn0_dbhz", "elevation_deg", "residual_norm",
                                                     "pr_rate_consistency_m_s", "pr_std_m"};
/// MAD → σ for normally distributed residuals.
constexpr float kMadToSigma = 1.4826f;
/// Lock time may read a little short of Δt for a signal tracked throughout (ms rounding) [s].
constexpr double kLockTolerance_s = 0.01;

/// Median of v[0..n) (reorders v); n > 0.
float median(float* v, std::size_t n) {
  std::nth_element(v, v + n / 2, v + n);
  const float upper = v[n / 2];
  if (n % 2 == 1) return upper;
  return 0.5f * (upper + *std::max_element(v, v + n / 2));
}

}  // namespace

const char* feature_name(Feature f) {
  const auto i = static_cast<std::size_t>(f);
  return i < kNumFeatures ? kFeatureNames[i] : "?";
}

bool feature_from_name(const char* name, std::size_t len, Feature& out) {
  for (std::size_t i = 0; i < kNumFeatures; ++i) {
    if (std::strlen(kFeatureNames[i]) == len && std::strncmp(kFeatureNames[i], name, len) == 0) {
      out = static_cast<Feature>(i);
      return true;
    }
  }
  return false;
}

float feature_value(const Measurement& m, Feature f) {
  switch (f) {
    case Feature::Cn0: return m.cn0_dbhz;
    case Feature::Elevation: return m.elevation_deg;
    case Feature::ResidualNorm: return m.residual_norm;
    case Feature::PrRateConsistency: return m.pr_rate_consistency_m_s;
    case Feature::PrStd: return m.pr_std_m;
    default: return kUnset;
  }
}

void FeatureStage::compute(EpochResult& epoch) {
  for (Measurement& m : epoch.meas) m.residual_norm = m.pr_rate_consistency_m_s = kUnset;
  residual_norms(epoch);
  rate_consistency(epoch);
  remember(epoch);
}

void FeatureStage::residual_norms(EpochResult& epoch) const {
  if (!epoch.solution.fix) return;  // residuals of a failed solve say nothing
  float abs_res[kMaxMeasurements];
  std::size_t n = 0;
  for (const Measurement& m : epoch.meas) {
    if (std::isfinite(m.residual_m)) abs_res[n++] = std::fabs(m.residual_m);
  }
  if (n == 0) return;
  const float scale = std::max(kMadToSigma * median(abs_res, n), kMinResidualScale_m);
  for (Measurement& m : epoch.meas) {
    if (std::isfinite(m.residual_m)) m.residual_norm = std::fabs(m.residual_m) / scale;
  }
}

void FeatureStage::rate_consistency(EpochResult& epoch) {
  if (prev_.empty() || epoch.clock_reset) return;
  const double dt = nav::seconds_between(epoch.week, epoch.tow_s, prev_week_, prev_tow_s_);
  if (!(dt > 0.0 && dt <= kMaxRateInterval_s)) return;
  std::size_t n = 0;
  for (Measurement& m : epoch.meas) {
    if (!m.pr_valid || m.locktime_s + kLockTolerance_s < dt) continue;
    const double f = ubx::carrier_frequency_hz(m.gnss_id, m.sig_id, m.freq_id);
    if (!(f > 0.0)) continue;
    const PrevSignal* p = nullptr;
    for (const PrevSignal& q : prev_) {
      if (q.gnss_id == m.gnss_id && q.sv_id == m.sv_id && q.sig_id == m.sig_id) {
        p = &q;
        break;
      }
    }
    if (p == nullptr) continue;
    const double lambda = nav::kSpeedOfLight_m_s / f;
    const double d = (m.pseudorange_m - p->pseudorange_m) / dt +
                     lambda * 0.5 * (static_cast<double>(m.doppler_hz) + p->doppler_hz);
    if (!std::isfinite(d)) continue;  // no Doppler (RINEX without D observations)
    m.pr_rate_consistency_m_s = static_cast<float>(d);  // signed for now; centred below
    scratch_[n++] = static_cast<float>(d);
  }
  if (n == 0) return;
  // With three or more signals, remove what all of them share (a receiver clock step).
  const float common = n >= 3 ? median(scratch_, n) : 0.0f;
  for (Measurement& m : epoch.meas) {
    if (std::isfinite(m.pr_rate_consistency_m_s))
      m.pr_rate_consistency_m_s = std::fabs(m.pr_rate_consistency_m_s - common);
  }
}

void FeatureStage::remember(const EpochResult& epoch) {
  prev_.clear();
  prev_week_ = epoch.week;
  prev_tow_s_ = epoch.tow_s;
  for (const Measurement& m : epoch.meas) {
    if (!m.pr_valid) continue;
    PrevSignal p;
    p.pseudorange_m = m.pseudorange_m;
    p.doppler_hz = m.doppler_hz;
    p.gnss_id = m.gnss_id;
    p.sv_id = m.sv_id;
    p.sig_id = m.sig_id;
    (void)prev_.push_back(p);  // prev_ has the capacity of epoch.meas
  }
}

}  // namespace skyvis::classify
