// SPDX-License-Identifier: BSD-3-Clause
/// @brief Satellite states, corrected pseudoranges, the solve and the satellite table; see
///        position_stage.hpp.
#include "skyvis/solve/position_stage.hpp"

#include <cmath>
#include <limits>

#include "skyvis/geodesy.hpp"
#include "skyvis/nav/geometry.hpp"
#include "skyvis/nav/gnss_constants.hpp"
#include "skyvis/nav/iono.hpp"
#include "skyvis/nav/tropo.hpp"
#include "skyvis/ubx/signals.hpp"

namespace skyvis::solve {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kC = nav::kSpeedOfLight_m_s;
/// Passes stop when the solution moves less than this from the point the corrections were
/// computed at [m]: over 10 m iono and Sagnac change by < 1 mm, tropo (height) by < 2 cm at 10°.
constexpr double kPassConvergence_m = 10.0;
/// Correction passes: one from the Earth centre without corrections, then at the solution.
constexpr int kMaxPasses = 4;
/// Nominal MEO travel time for the non-tracked satellites' single state evaluation [s]: an
/// error of 20 ms moves a satellite by < 80 m, < 0.001° seen from the ground.
constexpr double kNominalTravelTime_s = 0.075;
// Model-error σ of RTKLIB pntpos (ERR_BRDCI, ERR_SAAS, ERR_CBIAS) and its EFACT noise factors.
constexpr double kIonoModelFraction = 0.5;  ///< σ_iono = 0.5 · Klobuchar delay
constexpr double kTropoModelSigma_m = 0.3;  ///< σ_tropo = 0.3 m / (sin el + 0.1)
constexpr double kCodeBiasSigma_m = 0.3;    ///< uncalibrated code biases
constexpr double kGlonassNoiseFactor = 1.5;
constexpr std::size_t kNumGnssIds = kSatTableGnssIds;  // u-blox gnssId × svId lookup tables
constexpr std::size_t kMaxSvId = kSatTableSvIds;
constexpr std::uint8_t kGnssSbas = 1;  // u-blox gnssId
constexpr std::uint8_t kSbasFirstPrn = 120, kSbasLastPrn = 158;

/// Primary (single-frequency) signal of each system, u-blox sigId (ubx/signals.hpp).
bool is_primary_signal(std::uint8_t gnss_id, std::uint8_t sig_id) {
  switch (gnss_id) {
    case 0: return sig_id == 0;                 // GPS L1C/A
    case 2: return sig_id == 0 || sig_id == 1;  // Galileo E1C / E1B
    case 3: return sig_id == 0 || sig_id == 1;  // BeiDou B1I D1 / D2
    case 5: return sig_id == 0;                 // QZSS L1C/A
    case 6: return sig_id == 0;                 // GLONASS L1OF
    default: return false;
  }
}

std::uint8_t clock_slot(std::uint8_t gnss_id) {
  switch (gnss_id) {
    case 0:
    case 5: return static_cast<std::uint8_t>(ClockSystem::Gps);
    case 6: return static_cast<std::uint8_t>(ClockSystem::Glonass);
    case 2: return static_cast<std::uint8_t>(ClockSystem::Galileo);
    case 3: return static_cast<std::uint8_t>(ClockSystem::BeiDou);
    case 7: return static_cast<std::uint8_t>(ClockSystem::NavIC);
    default: return static_cast<std::uint8_t>(ClockSystem::Other);
  }
}

std::size_t max_sv(std::uint8_t gnss_id) {
  switch (gnss_id) {
    case 0: return kMaxGpsSats;
    case 2: return kMaxGalileoSats;
    case 3: return kMaxBeidouSats;
    case 5: return kMaxQzssSats;
    case 6: return kMaxGlonassSats;
    default: return 0;
  }
}

/// Usable (in limits and healthy) Keplerian or GLONASS set of a satellite, and its state at
/// `t`. sig_id selects the group delay; pseudorange_m > 0 gives the transmit time from it,
/// otherwise the state is evaluated at t − kNominalTravelTime_s.
struct EphemerisRef {
  const nav::KeplerEphemeris* kepler = nullptr;
  const nav::GlonassEphemeris* glonass = nullptr;
};

bool usable_ephemeris(const nav::EphemerisStore& store, std::uint8_t gnss_id, std::uint8_t sv_id,
                      const nav::GpsTime& t, EphemerisRef& ref) {
  if (gnss_id == 6) {
    if (store.select(gnss_id, sv_id, t.week, t.tow_s, ref.glonass) != Status::Ok) return false;
    return ref.glonass->health == 0;
  }
  if (store.select(gnss_id, sv_id, t.week, t.tow_s, ref.kepler) != Status::Ok) return false;
  return ref.kepler->health == 0;
}

/// State at `t`; a GLONASS integration continues from `arcs[slot]` when given.
Status state_at(const EphemerisRef& ref, const nav::GpsTime& t, nav::SatState& out,
                nav::GlonassArc* arcs = nullptr) {
  if (ref.kepler != nullptr) return nav::compute_sat_state(*ref.kepler, t, out);
  const std::uint8_t slot = ref.glonass->sv_id;
  if (arcs == nullptr || slot == 0 || slot > kMaxGlonassSats) return nav::compute_sat_state(*ref.glonass, t, out);
  return nav::compute_sat_state(*ref.glonass, t, out, arcs[slot - 1]);
}

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
/// A receiver position within 6000–7000 km of the Earth's centre (not a diverged solve).
bool near_earth_surface(const double v[3]) {
  const double r = norm3(v);
  return r > 6.0e6 && r < 7.0e6;
}

double distance3(const double a[3], const double b[3]) {
  const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  return norm3(d);
}

FixStatus fix_status_of(Status s) {
  switch (s) {
    case Status::Ok: return FixStatus::Ok;
    case Status::NotEnoughSatellites: return FixStatus::NotEnoughSatellites;
    default: return FixStatus::SingularGeometry;
  }
}

}  // namespace

bool satellite_az_el(const nav::EphemerisStore& store, std::uint8_t gnss_id, std::uint8_t sv_id,
                     const nav::GpsTime& t_rx, const double rx_ecef_m[3], double& az_deg,
                     double& el_deg) {
  nav::LocalFrame frame;
  return nav::make_local_frame(rx_ecef_m, frame) == Status::Ok &&
         satellite_az_el(store, gnss_id, sv_id, t_rx, frame, az_deg, el_deg);
}

bool satellite_az_el(const nav::EphemerisStore& store, std::uint8_t gnss_id, std::uint8_t sv_id,
                     const nav::GpsTime& t_rx, const nav::LocalFrame& frame, double& az_deg,
                     double& el_deg, nav::GlonassArc* glonass_arcs) {
  const double* rx_ecef_m = frame.origin_ecef_m;
  EphemerisRef ref;
  nav::SatState state;
  if (!usable_ephemeris(store, gnss_id, sv_id, t_rx, ref) ||
      state_at(ref, nav::add_seconds(t_rx, -kNominalTravelTime_s), state, glonass_arcs) != Status::Ok) {
    return false;
  }
  double tau = kNominalTravelTime_s;
  if (nav::geometric_travel_time(state.pos_m, rx_ecef_m, tau) != Status::Ok) return false;
  nav::SatState rotated;
  nav::sagnac_rotate(state, tau, rotated);
  return nav::azimuth_elevation(frame, rotated.pos_m, az_deg, el_deg) == Status::Ok;
}

double ephemeris_variance_m2(const nav::KeplerEphemeris& eph) {
  static constexpr double kUra_m[16] = {2.4,   3.4,   4.85,   6.85,   9.65,   13.65,  24.0,   48.0,
                                        96.0,  192.0, 384.0,  768.0,  1536.0, 3072.0, 6144.0, 6144.0};
  double sigma = 0;
  if (eph.gnss_id == 2) {
    const unsigned n = eph.accuracy_index;
    if (n < 50) sigma = n * 0.01;
    else if (n < 75) sigma = 0.5 + (n - 50) * 0.02;
    else if (n < 100) sigma = 1.0 + (n - 75) * 0.04;
    else if (n < 126) sigma = 2.0 + (n - 100) * 0.16;
    else sigma = 500.0;
  } else {
    sigma = kUra_m[eph.accuracy_index < 16 ? eph.accuracy_index : 15];
  }
  return sigma * sigma;
}

Status PositionStage::configure(const PositionConfig& config) {
  PositionConfig c = config;
  c.solver.mode = config.mode == SolverMode::Ls ? Mode::Ls : Mode::Wls;
  if (!solve::config_valid(c.solver) || !(c.wls_ne_max_pdop > 0.0)) return Status::InvalidArgument;
  config_ = c;
  return Status::Ok;
}

std::size_t PositionStage::prepare_candidates(const nav::EphemerisStore& eph, const EpochResult& epoch) {
  candidates_.clear();
  dropped_candidates_ = 0;
  bool seen[kNumGnssIds][kMaxSvId] = {};
  std::size_t primaries = 0;
  const nav::GpsTime t_rx{epoch.week, epoch.tow_s};
  // Two passes over the measurements: the systems this build solves first, then those beyond
  // its clock slots (they keep their place in the sky table), which so never take a solvable
  // satellite's place in the candidate list.
  const std::size_t n_meas = epoch.meas.size();
  for (std::size_t k = 0; k < 2 * n_meas; ++k) {
    const std::size_t i = k % n_meas;
    const Measurement& m = epoch.meas[i];
    if (m.gnss_id >= kNumGnssIds || m.sv_id >= kMaxSvId) continue;
    if ((clock_slot(m.gnss_id) >= kMaxClockSystems) != (k >= n_meas)) continue;
    if ((config_.systems & system_bit(m.gnss_id)) == 0) continue;
    if (!is_primary_signal(m.gnss_id, m.sig_id) || !m.pr_valid || seen[m.gnss_id][m.sv_id]) continue;
    seen[m.gnss_id][m.sv_id] = true;
    ++primaries;
    EphemerisRef ref;
    Candidate c;
    c.meas_index = static_cast<std::uint16_t>(i);
    double gd = 0;
    nav::GpsTime t_tx;
    bool ok = usable_ephemeris(eph, m.gnss_id, m.sv_id, t_rx, ref);
    if (ok && ref.glonass != nullptr) {
      ok = nav::group_delay(*ref.glonass, m.sig_id, gd) == Status::Ok &&
           nav::transmit_time(*ref.glonass, t_rx, m.pseudorange_m, gd, t_tx) == Status::Ok;
      // The ephemeris' channel number, not RAWX freqId: RINEX input may not carry one.
      c.freq_hz = nav::kFreqGloL1_Hz + ref.glonass->freq_num * nav::kFreqGloL1Step_Hz;
    } else if (ok) {
      ok = nav::group_delay(*ref.kepler, m.sig_id, gd) == Status::Ok &&
           nav::transmit_time(*ref.kepler, t_rx, m.pseudorange_m, gd, t_tx) == Status::Ok;
      c.freq_hz = ubx::carrier_frequency_hz(m.gnss_id, m.sig_id, m.freq_id);
    }
    ok = ok && state_at(ref, t_tx, c.state, glonass_arcs_) == Status::Ok;
    if (!ok) continue;
    c.clock_for_signal_s = c.state.clock_bias_s - gd;
    c.eph_variance_m2 = ref.glonass != nullptr
                            ? kGlonassEphemerisSigma_m * kGlonassEphemerisSigma_m
                            : ephemeris_variance_m2(*ref.kepler);
    if (!candidates_.push_back(c)) {
      ++dropped_candidates_;
    } else if (clock_slot(m.gnss_id) >= kMaxClockSystems) {
      // No clock unknown for its system in this build (SKYVIS_MAX_CLOCK_SYSTEMS): it keeps its
      // place in the sky (table, classifier, skymask), the solver refuses it (wls.cpp
      // measurement_valid), and it is counted here.
      ++dropped_candidates_;
    }
  }
  return primaries;
}

void PositionStage::build_measurements(const nav::EphemerisStore& eph, const EpochResult& epoch,
                                       const double* rx_ecef, const bool* include,
                                       const float* correction_m) {
  solver_in_.clear();
  Geodetic geo{};
  nav::LocalFrame frame;
  if (rx_ecef != nullptr) {
    geo = ecef_to_geodetic(rx_ecef);
    if (nav::make_local_frame(rx_ecef, frame) != Status::Ok) rx_ecef = nullptr;
  }
  const nav::GpsTime t_rx{epoch.week, epoch.tow_s};
  for (const Candidate& c : candidates_) {
    const Measurement& m = epoch.meas[c.meas_index];
    SolverMeasurement s;
    double tau = m.pseudorange_m / kC;  // before a position is known
    if (rx_ecef != nullptr && nav::geometric_travel_time(c.state.pos_m, rx_ecef, tau) != Status::Ok) {
      tau = m.pseudorange_m / kC;
    }
    nav::SatState rotated;
    nav::sagnac_rotate(c.state, tau, rotated);
    for (int k = 0; k < 3; ++k) s.sat_pos_m[k] = rotated.pos_m[k];
    double corrected = m.pseudorange_m + kC * c.clock_for_signal_s;
    double model_var = c.eph_variance_m2 + kCodeBiasSigma_m * kCodeBiasSigma_m;
    double az = 0, el = 90.0;
    if (rx_ecef != nullptr && nav::azimuth_elevation(frame, s.sat_pos_m, az, el) == Status::Ok) {
      if (config_.ionosphere && el > 0.0 && c.freq_hz > 0.0) {
        double delay_s = 0;
        const bool bds = m.gnss_id == 3 && eph.klobuchar_bds().valid;
        const Status st =
            bds ? nav::bds_klobuchar_delay(eph.klobuchar_bds(), geo, az, el, t_rx, delay_s)
                : nav::klobuchar_delay(eph.klobuchar_gps(), geo, az, el, t_rx, delay_s);
        if (st == Status::Ok) {
          const double iono_m =
              kC * delay_s * nav::iono_frequency_scale(c.freq_hz, bds ? nav::kFreqB1I_Hz : nav::kFreqL1_Hz);
          corrected -= iono_m;
          model_var += (kIonoModelFraction * iono_m) * (kIonoModelFraction * iono_m);
        }
      }
      if (config_.troposphere && el > 0.0) {
        double delay_m = 0;
        if (nav::saastamoinen_delay(geo, el, nav::kDefaultRelativeHumidity, delay_m) == Status::Ok) {
          corrected -= delay_m;
          const double sigma = kTropoModelSigma_m / (std::sin(el * kDegToRad) + 0.1);
          model_var += sigma * sigma;
        }
      }
    }
    s.pseudorange_corrected_m = corrected;
    s.elevation_deg = static_cast<float>(el);
    // RINEX files without S observations: an unknown C/N0 counts as strong (σ0 only).
    s.cn0_dbhz = std::isfinite(m.cn0_dbhz) ? m.cn0_dbhz : static_cast<float>(config_.solver.cn0_T_dbhz);
    s.model_variance_m2 = static_cast<float>(model_var);
    s.noise_factor = static_cast<float>(m.gnss_id == 6 ? kGlonassNoiseFactor : 1.0);
    s.system_index = clock_slot(m.gnss_id);
    s.include = include == nullptr || include[c.meas_index];
    s.correction_m = correction_m == nullptr ? 0.0f : correction_m[c.meas_index];
    (void)solver_in_.push_back(s);
  }
}

void PositionStage::process(const nav::EphemerisStore& ephemerides, EpochResult& epoch,
                            const bool* include, const float* correction_m) {
  Solution& sol = epoch.solution;
  sol = Solution{};
  sol.mode = config_.mode;
  epoch.sats.clear();
  epoch.dropped_sky_satellites = 0;
  for (Measurement& m : epoch.meas) {
    m.azimuth_deg = m.elevation_deg = m.residual_m = m.weight = kUnset;
    m.used = 0;
  }
  solver_out_.residual_m.clear();  // no rows of an earlier epoch may reach write_measurements()
  candidates_.clear();
  solver_in_.clear();
  dropped_candidates_ = 0;
  std::size_t primaries = 0;
  FixStatus precheck = FixStatus::Ok;
  if (!config_.enabled) {
    precheck = FixStatus::Disabled;
  } else if (epoch.week == 0) {
    precheck = FixStatus::NoTime;
  } else if ((primaries = prepare_candidates(ephemerides, epoch)) == 0) {
    precheck = FixStatus::NoMeasurements;
  } else if (candidates_.empty()) {
    precheck = FixStatus::NoEphemeris;
  }
  sol.status = precheck;
  sol.dropped_satellites = dropped_candidates_;
  sol.candidates = static_cast<std::uint16_t>(candidates_.size());
  sol.no_ephemeris = static_cast<std::uint16_t>(primaries > candidates_.size() ? primaries - candidates_.size() : 0);

  // Starting point: a recent fix of ours, else the receiver's own, else the Earth centre.
  double x[3] = {0, 0, 0};
  bool known = false;
  const double age = have_prior_ ? std::fabs(seconds_between_epochs(epoch)) : 0.0;
  if (have_prior_ && age <= config_.max_prior_age_s) {
    for (int k = 0; k < 3; ++k) x[k] = prior_ecef_m_[k];
    known = true;
  } else if (epoch.receiver.source != ReceiverFix::Source::None && epoch.receiver.fix_ok &&
             norm3(epoch.receiver.ecef_m) > 6.0e6) {
    for (int k = 0; k < 3; ++k) x[k] = epoch.receiver.ecef_m[k];
    known = true;
  }

  if (precheck == FixStatus::Ok) {
    Status st = Status::Ok;
    int iterations = 0;
    for (int pass = 0; pass < kMaxPasses; ++pass) {
      build_measurements(ephemerides, epoch, known ? x : nullptr, include, correction_m);
      const double zero[3] = {0, 0, 0};
      st = solve_position(Span<const SolverMeasurement>(solver_in_.data(), solver_in_.size()), config_.solver, known ? x : zero, solver_out_);
      iterations += solver_out_.iterations;
      if (st != Status::Ok) break;
      const double moved = known ? distance3(solver_out_.ecef_m, x) : kNaN;
      for (int k = 0; k < 3; ++k) x[k] = solver_out_.ecef_m[k];
      const bool was_known = known;
      known = true;
      if (was_known && moved < kPassConvergence_m) break;
    }
    sol.status = fix_status_of(st);
    sol.iterations = static_cast<std::uint8_t>(iterations > 255 ? 255 : iterations);
    if (st == Status::Ok) {
      const SolverResult& r = solver_out_;
      sol.fix = true;
      for (int k = 0; k < 3; ++k) sol.ecef_m[k] = r.ecef_m[k];
      const Geodetic g = ecef_to_geodetic(r.ecef_m);
      sol.lat_deg = g.lat_rad * kRadToDeg;
      sol.lon_deg = g.lon_rad * kRadToDeg;
      sol.height_m = g.height_m;
      for (std::size_t s = 0; s < kMaxClockSystems; ++s) sol.clock_bias_m[s] = r.clock_bias_m[s];
      sol.clock_systems_used = r.clock_systems_used;
      sol.nsat_used = static_cast<std::uint16_t>(r.nsat_used);
      sol.pdop = static_cast<float>(r.pdop);
      sol.hdop = static_cast<float>(r.hdop);
      sol.vdop = static_cast<float>(r.vdop);
      sol.gdop = static_cast<float>(r.gdop);
      sol.residual_rms_m = static_cast<float>(r.residual_rms_m);
      sol.chi2 = static_cast<float>(r.chi2);
      sol.dof = static_cast<std::int16_t>(r.dof);
      sol.raim_tested = r.raim_tested;
      sol.raim_passed = r.raim_passed;
      sol.raim_excluded = static_cast<std::uint8_t>(r.excluded);
      have_prior_ = true;
      for (int k = 0; k < 3; ++k) prior_ecef_m_[k] = r.ecef_m[k];
      prior_week_ = epoch.week;
      prior_tow_s_ = epoch.tow_s;
    }
  }

  // No fix but four satellites or more: a single-clock position without mask or RAIM, only to
  // give the satellite table and the classifier its geometry (not reported as a fix).
  if (precheck == FixStatus::Ok && !sol.fix && candidates_.size() >= 4 && !known &&
      approximate_position(ephemerides, epoch, x)) {
    known = true;
    sol.approximate_position = true;
  }

  // Az/el at the solution or approximate position (which become the held position), else at
  // the recent fix the solve started from, else at the held position.
  const double* rx = sol.fix ? sol.ecef_m : (known ? x : nullptr);
  const bool near_earth = rx != nullptr && near_earth_surface(rx);
  if (near_earth && (sol.fix || sol.approximate_position)) {
    have_geometry_ = true;
    for (int k = 0; k < 3; ++k) geometry_ecef_m_[k] = rx[k];
    geometry_week_ = epoch.week;
    geometry_tow_s_ = epoch.tow_s;
  } else if (near_earth) {
    sol.held_position = true;  // the solve's starting point (a recent fix, the receiver's)
  } else if (have_geometry_ && epoch.week != 0 &&
             std::fabs(nav::seconds_between(epoch.week, epoch.tow_s, geometry_week_, geometry_tow_s_)) <=
                 config_.max_geometry_age_s) {
    rx = geometry_ecef_m_;
    sol.held_position = true;
  } else {
    rx = nullptr;
  }
  if (rx != nullptr) {
    sol.geometry_valid = true;
    for (int k = 0; k < 3; ++k) sol.geometry_ecef_m[k] = rx[k];
  }
  write_measurements(epoch, rx);
  if (sol.held_position) {  // held for nothing when no satellite got an az/el (no ephemeris)
    bool any = false;
    for (const Measurement& m : epoch.meas) any = any || std::isfinite(m.elevation_deg);
    sol.held_position = any;
  }
  if (rx != nullptr) {
    double clock_bias_s = 0;
    if (sol.fix) {
      for (std::size_t s = 0; s < kMaxClockSystems; ++s) {
        if (sol.clock_systems_used & (1u << s)) {
          clock_bias_s = sol.clock_bias_m[s] / kC;
          break;
        }
      }
    }
    list_sky(ephemerides, epoch, rx, clock_bias_s);
  }
}

bool PositionStage::approximate_position(const nav::EphemerisStore& eph, const EpochResult& epoch,
                                         double out_ecef[3]) {
  SolverConfig cfg = config_.solver;
  cfg.raim = false;
  cfg.elevation_mask_deg = -90.0;
  double x[3] = {0, 0, 0};
  bool known = false;
  for (int pass = 0; pass < 2; ++pass) {
    build_measurements(eph, epoch, known ? x : nullptr, nullptr, nullptr);
    for (SolverMeasurement& m : solver_in_) m.system_index = 0;  // one clock for every system
    const double zero[3] = {0, 0, 0};
    if (solve_position(Span<const SolverMeasurement>(solver_in_.data(), solver_in_.size()), cfg,
                       known ? x : zero, solver_out_) != Status::Ok) {
      break;
    }
    for (int k = 0; k < 3; ++k) x[k] = solver_out_.ecef_m[k];
    known = true;
  }
  solver_out_.residual_m.clear();  // these residuals are no fix's: write_measurements skips them
  if (!known || !near_earth_surface(x)) return false;
  for (int k = 0; k < 3; ++k) out_ecef[k] = x[k];
  return true;
}

double PositionStage::seconds_between_epochs(const EpochResult& epoch) const {
  return nav::seconds_between(epoch.week, epoch.tow_s, prior_week_, prior_tow_s_);
}

void PositionStage::write_measurements(EpochResult& epoch, const double* rx_ecef) const {
  // Candidate (and solver row) of each satellite, for its other signals too.
  std::int16_t cand_of[kNumGnssIds][kMaxSvId];
  for (auto& row : cand_of)
    for (auto& v : row) v = -1;
  for (std::size_t k = 0; k < candidates_.size(); ++k) {
    const Measurement& m = epoch.meas[candidates_[k].meas_index];
    cand_of[m.gnss_id][m.sv_id] = static_cast<std::int16_t>(k);
  }
  const bool solved = solver_out_.residual_m.size() == solver_in_.size() && !solver_in_.empty();
  nav::LocalFrame frame;
  if (rx_ecef != nullptr && nav::make_local_frame(rx_ecef, frame) != Status::Ok) rx_ecef = nullptr;
  for (std::size_t k = 0; solved && k < candidates_.size(); ++k) {
    Measurement& m = epoch.meas[candidates_[k].meas_index];
    m.residual_m = static_cast<float>(solver_out_.residual_m[k]);
    m.weight = static_cast<float>(solver_out_.weight[k]);
    m.used = solver_out_.used[k] ? 1 : 0;
  }
  bool listed[kNumGnssIds][kMaxSvId] = {};
  bool listed_sbas[kSbasLastPrn - kSbasFirstPrn + 1] = {};
  for (std::size_t i = 0; i < epoch.meas.size(); ++i) {
    Measurement& m = epoch.meas[i];
    const bool in_table = m.gnss_id < kNumGnssIds && m.sv_id < kMaxSvId;
    const std::int16_t k = in_table ? cand_of[m.gnss_id][m.sv_id] : -1;
    if (k >= 0 && rx_ecef != nullptr && !solver_in_.empty()) {
      double az = 0, el = 0;
      if (nav::azimuth_elevation(frame, solver_in_[static_cast<std::size_t>(k)].sat_pos_m, az, el) ==
          Status::Ok) {
        m.azimuth_deg = static_cast<float>(az);
        m.elevation_deg = static_cast<float>(el);
      }
    }
    // SBAS PRNs lie beyond the gnssId × svId tables, but no SBAS satellite solves here (no
    // ephemeris): its row only needs its own de-duplication. An unknown GLONASS slot (255) stays
    // in the measurements only.
    const bool sbas = m.gnss_id == kGnssSbas && m.sv_id >= kSbasFirstPrn && m.sv_id <= kSbasLastPrn;
    if (!in_table && !sbas) continue;
    bool& seen = in_table ? listed[m.gnss_id][m.sv_id] : listed_sbas[m.sv_id - kSbasFirstPrn];
    if (seen) continue;
    seen = true;
    SatelliteRow row;
    row.gnss_id = m.gnss_id;
    row.sv_id = m.sv_id;
    row.tracked = 1;
    row.has_ephemeris = k >= 0;
    const std::size_t primary = k >= 0 ? candidates_[static_cast<std::size_t>(k)].meas_index : i;
    const Measurement& p = epoch.meas[primary];
    row.meas_index = static_cast<std::int16_t>(primary);
    row.azimuth_deg = m.azimuth_deg;
    row.elevation_deg = m.elevation_deg;
    row.cn0_dbhz = p.cn0_dbhz;
    row.residual_m = p.residual_m;
    row.weight = p.weight;
    row.used = p.used;
    if (!epoch.sats.push_back(row)) ++epoch.dropped_sky_satellites;
  }
}

void PositionStage::list_sky(const nav::EphemerisStore& eph, EpochResult& epoch,
                             const double rx_ecef[3], double clock_bias_s) {
  bool tracked[kNumGnssIds][kMaxSvId] = {};
  for (const Measurement& m : epoch.meas) {
    if (m.gnss_id < kNumGnssIds && m.sv_id < kMaxSvId) tracked[m.gnss_id][m.sv_id] = true;
  }
  nav::LocalFrame frame;
  if (nav::make_local_frame(rx_ecef, frame) != Status::Ok) return;
  // True reception time: the receiver time tag minus its clock bias.
  const nav::GpsTime t_rx = nav::add_seconds(nav::GpsTime{epoch.week, epoch.tow_s}, -clock_bias_s);
  static constexpr std::uint8_t kSystems[] = {0, 2, 3, 5, 6};
  for (const std::uint8_t gnss : kSystems) {
    if ((config_.systems & system_bit(gnss)) == 0) continue;
    for (std::size_t sv = 1; sv <= max_sv(gnss); ++sv) {
      if (tracked[gnss][sv]) continue;
      double az = 0, el = 0;
      if (!satellite_az_el(eph, gnss, static_cast<std::uint8_t>(sv), t_rx, frame, az, el, glonass_arcs_)) continue;
      if (el < config_.sky_min_elevation_deg) continue;
      SatelliteRow row;
      row.gnss_id = gnss;
      row.sv_id = static_cast<std::uint8_t>(sv);
      row.azimuth_deg = static_cast<float>(az);
      row.elevation_deg = static_cast<float>(el);
      row.has_ephemeris = 1;
      if (!epoch.sats.push_back(row)) ++epoch.dropped_sky_satellites;
    }
  }
}

}  // namespace skyvis::solve
