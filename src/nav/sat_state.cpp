// SPDX-License-Identifier: BSD-3-Clause
/// @brief Broadcast-ephemeris satellite state, transmit time and Sagnac rotation; see
///        sat_state.hpp.
#include "skyvis/nav/sat_state.hpp"

#include <cmath>

#include "skyvis/nav/gnss_constants.hpp"

namespace skyvis::nav {

namespace {

struct KeplerConstants {
  double mu_m3_s2;
  double omega_e_rad_s;
  double F_s_sqrtm;
  double max_age_s;
};

Status constants_for(const KeplerEphemeris& eph, KeplerConstants& k) {
  switch (eph.gnss_id) {
    case 0:  // GPS
    case 5:  // QZSS (IS-QZSS-PNT uses the GPS constants)
      k = {kGpsMu_m3_s2, kGpsOmegaE_rad_s, kGpsF_s_sqrtm,
           std::fmax(kGpsMaxAge_s, eph.fit_interval_h * 1800.0)};
      return Status::Ok;
    case 2:
      k = {kGalMu_m3_s2, kGalOmegaE_rad_s, kGalF_s_sqrtm, kGalMaxAge_s};
      return Status::Ok;
    case 3:
      k = {kBdsMu_m3_s2, kBdsOmegaE_rad_s, kBdsF_s_sqrtm, kBdsMaxAge_s};
      return Status::Ok;
    default:
      return Status::InvalidArgument;
  }
}

/// IS-GPS-200 Table 20-IV: "if tk > 302400 s, subtract 604800 s; if tk < -302400 s, add".
double wrap_half_week(double dt_s) {
  if (dt_s > kHalfWeek_s) return dt_s - kSecondsPerWeek_s;
  if (dt_s < -kHalfWeek_s) return dt_s + kSecondsPerWeek_s;
  return dt_s;
}

/// tk = t - toe and tc = t - toc in the ephemeris' time scale, checked against the age bound.
Status kepler_times(const KeplerEphemeris& eph, const GpsTime& t, const KeplerConstants& k,
                    double& tk_s, double& tc_s) {
  if (!eph.valid || !(eph.sqrtA > 0.0) || !(eph.e >= 0.0 && eph.e < 1.0) ||
      !std::isfinite(t.tow_s)) {
    return Status::InvalidArgument;
  }
  const WeekTime ts = to_system_time(t, eph.gnss_id);
  const std::int32_t toc_week = eph.toc_week != 0 ? eph.toc_week : eph.week;
  tk_s = wrap_half_week(seconds_between(ts.week, ts.sow_s, eph.week, eph.toe_s));
  tc_s = wrap_half_week(seconds_between(ts.week, ts.sow_s, toc_week, eph.toc_s));
  if (std::fabs(tk_s) > k.max_age_s) return Status::EphemerisStale;
  return Status::Ok;
}

/// cos and sin of the Earth's rotation angle ω_e·τ. Signal travel times give angles of ~5e-6
/// rad, where the Taylor series to the 6th order is exact in double precision (next term
/// < 1e-24) and far cheaper than the library calls.
void earth_rotation(double tau_s, double& c, double& s) {
  const double a = kGpsOmegaE_rad_s * tau_s;
  if (std::fabs(a) > 1e-3) {
    c = std::cos(a);
    s = std::sin(a);
    return;
  }
  const double a2 = a * a;
  c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0));
  s = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0));
}

/// Kepler's equation M = E - e sin E by Newton's method (|ΔE| < 1e-14 in <= 6 steps for e < 0.1).
double eccentric_anomaly(double M_rad, double e) {
  double E = M_rad;
  for (int i = 0; i < 30; ++i) {
    const double dE = (E - e * std::sin(E) - M_rad) / (1.0 - e * std::cos(E));
    E -= dE;
    if (std::fabs(dE) < 1e-14) break;
  }
  return E;
}

struct KeplerClock {
  double bias_s;
  double drift_s_s;
  double relativistic_s;
};

/// IS-GPS-200 §20.3.3.3.3.1: Δt_sv = af0 + af1 tc + af2 tc^2 + Δt_r, Δt_r = F e sqrtA sin E.
KeplerClock kepler_clock(const KeplerEphemeris& eph, const KeplerConstants& k, double tc_s,
                         double E_rad, double Edot_rad_s) {
  KeplerClock c;
  c.relativistic_s = k.F_s_sqrtm * eph.e * eph.sqrtA * std::sin(E_rad);
  c.bias_s = eph.af0 + tc_s * (eph.af1 + tc_s * eph.af2) + c.relativistic_s;
  c.drift_s_s = eph.af1 + 2.0 * eph.af2 * tc_s +
                k.F_s_sqrtm * eph.e * eph.sqrtA * std::cos(E_rad) * Edot_rad_s;
  return c;
}

/// Mean motion n [rad/s] and eccentric anomaly at tk.
void kepler_anomaly(const KeplerEphemeris& eph, const KeplerConstants& k, double tk_s,
                    double& n_rad_s, double& E_rad) {
  const double A_m = eph.sqrtA * eph.sqrtA;
  const double n0 = std::sqrt(k.mu_m3_s2 / (A_m * A_m * A_m));
  n_rad_s = n0 + eph.deltaN;
  E_rad = eccentric_anomaly(eph.M0 + n_rad_s * tk_s, eph.e);
}

// GLONASS ICD 5.1 Appendix A.3.1.2: equations of motion in the rotating PZ-90 frame, central
// field with J2, centrifugal and Coriolis terms, lunisolar acceleration held constant.
void glonass_derivative(const double x[6], const double acc_m_s2[3], double xdot[6]) {
  const double r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
  const double r = std::sqrt(r2);
  const double r3 = r2 * r;
  const double w2 = kGloOmegaE_rad_s * kGloOmegaE_rad_s;
  // a = 3/2 J2 mu ae^2 / r^5, b = 5 z^2 / r^2
  const double a = 1.5 * kGloJ2 * kGloMu_m3_s2 * kGloAe_m * kGloAe_m / (r2 * r3);
  const double b = 5.0 * x[2] * x[2] / r2;
  const double c = -kGloMu_m3_s2 / r3 - a * (1.0 - b);
  xdot[0] = x[3];
  xdot[1] = x[4];
  xdot[2] = x[5];
  xdot[3] = (c + w2) * x[0] + 2.0 * kGloOmegaE_rad_s * x[4] + acc_m_s2[0];
  xdot[4] = (c + w2) * x[1] - 2.0 * kGloOmegaE_rad_s * x[3] + acc_m_s2[1];
  xdot[5] = (c - 2.0 * a) * x[2] + acc_m_s2[2];
}

/// Classical 4th-order Runge-Kutta step of length h [s] (ICD 5.1 A.3.1.2 recommends RK4).
void glonass_rk4_step(double x[6], const double acc_m_s2[3], double h_s) {
  double k1[6], k2[6], k3[6], k4[6], w[6];
  glonass_derivative(x, acc_m_s2, k1);
  for (int i = 0; i < 6; ++i) w[i] = x[i] + k1[i] * h_s / 2.0;
  glonass_derivative(w, acc_m_s2, k2);
  for (int i = 0; i < 6; ++i) w[i] = x[i] + k2[i] * h_s / 2.0;
  glonass_derivative(w, acc_m_s2, k3);
  for (int i = 0; i < 6; ++i) w[i] = x[i] + k3[i] * h_s;
  glonass_derivative(w, acc_m_s2, k4);
  for (int i = 0; i < 6; ++i) x[i] += (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * h_s / 6.0;
}

Status glonass_age(const GlonassEphemeris& eph, const GpsTime& t, double& age_s) {
  if (!eph.valid || !std::isfinite(t.tow_s)) return Status::InvalidArgument;
  age_s = wrap_half_week(seconds_between(t.week, t.tow_s, eph.week, eph.toe_s));
  if (std::fabs(age_s) > kGloMaxAge_s) return Status::EphemerisStale;
  return Status::Ok;
}

// Clock-only evaluation, for the transmit-time iteration.
Status clock_bias(const KeplerEphemeris& eph, const GpsTime& t, double& bias_s) {
  KeplerConstants k{};
  Status s = constants_for(eph, k);
  if (s != Status::Ok) return s;
  double tk = 0, tc = 0;
  s = kepler_times(eph, t, k, tk, tc);
  if (s != Status::Ok) return s;
  double n = 0, E = 0;
  kepler_anomaly(eph, k, tk, n, E);
  bias_s = kepler_clock(eph, k, tc, E, 0.0).bias_s;
  return Status::Ok;
}

Status clock_bias(const GlonassEphemeris& eph, const GpsTime& t, double& bias_s) {
  double age = 0;
  const Status s = glonass_age(eph, t, age);
  if (s != Status::Ok) return s;
  bias_s = -eph.tau_n_s + eph.gamma_n * age;
  return Status::Ok;
}

template <class Eph>
Status transmit_time_impl(const Eph& eph, const GpsTime& t_rx, double pseudorange_m,
                          double group_delay_s, GpsTime& t_tx) {
  if (!(pseudorange_m >= 0.0 && pseudorange_m <= 1e9) || !std::isfinite(group_delay_s)) {
    return Status::InvalidArgument;
  }
  const double range_time_s = pseudorange_m / kSpeedOfLight_m_s;
  // dt_sv changes by < 1e-10 s per second of t, so the error after step k is ~1e-10^k of the
  // first guess (~1 ms): two steps leave < 1e-20 s.
  double dt_s = 0.0;
  for (int i = 0; i < 2; ++i) {
    double bias_s = 0.0;
    const Status s = clock_bias(eph, add_seconds(t_rx, -range_time_s - dt_s), bias_s);
    if (s != Status::Ok) return s;
    dt_s = bias_s - group_delay_s;
  }
  t_tx = add_seconds(t_rx, -range_time_s - dt_s);
  return Status::Ok;
}

double distance_m(const double a[3], const double b[3]) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

template <class Eph>
Status light_time_impl(const Eph& eph, const GpsTime& t_rx, const double rx_ecef_m[3],
                       SatState& in_rx_frame, GpsTime& t_tx, double& travel_time_s) {
  double tau_s = 0.075;  // typical MEO path; the fixed point converges from anywhere < 1 s
  for (int i = 0; i < 10; ++i) {
    const GpsTime t = add_seconds(t_rx, -tau_s);
    SatState at_tx;
    const Status s = compute_sat_state(eph, t, at_tx);
    if (s != Status::Ok) return s;
    SatState rotated;
    sagnac_rotate(at_tx, tau_s, rotated);
    const double next_s = distance_m(rotated.pos_m, rx_ecef_m) / kSpeedOfLight_m_s;
    if (!std::isfinite(next_s)) return Status::InvalidArgument;
    if (std::fabs(next_s - tau_s) < 1e-14) {  // 3 µm; contraction factor v/c ~ 1e-5
      in_rx_frame = rotated;
      t_tx = t;
      travel_time_s = tau_s;
      return Status::Ok;
    }
    tau_s = next_s;
  }
  return Status::InvalidArgument;
}

}  // namespace

// IS-GPS-200 Table 20-IV (position and velocity), Galileo OS SIS ICD §5.1.1 Table 58,
// BDS-SIS-ICD-B1I §5.2.4.12 Table 5-11 (incl. the GEO rotation by -5° about x).
Status compute_sat_state(const KeplerEphemeris& eph, const GpsTime& t, SatState& out) {
  KeplerConstants k{};
  Status s = constants_for(eph, k);
  if (s != Status::Ok) return s;
  double tk = 0, tc = 0;
  s = kepler_times(eph, t, k, tk, tc);
  if (s != Status::Ok) return s;

  const double A = eph.sqrtA * eph.sqrtA;
  double n = 0, E = 0;
  kepler_anomaly(eph, k, tk, n, E);
  const double sinE = std::sin(E), cosE = std::cos(E);
  const double one_m_ecosE = 1.0 - eph.e * cosE;
  const double sqrt1me2 = std::sqrt(1.0 - eph.e * eph.e);
  const double v = std::atan2(sqrt1me2 * sinE, cosE - eph.e);  // true anomaly
  const double phi = v + eph.omega;                             // argument of latitude
  const double sin2p = std::sin(2.0 * phi), cos2p = std::cos(2.0 * phi);
  const double u = phi + eph.Cus * sin2p + eph.Cuc * cos2p;
  const double r = A * one_m_ecosE + eph.Crs * sin2p + eph.Crc * cos2p;
  const double inc = eph.i0 + eph.IDOT * tk + eph.Cis * sin2p + eph.Cic * cos2p;

  // Rates (IS-GPS-200 Table 20-IV, second part).
  const double Edot = n / one_m_ecosE;
  const double vdot = Edot * sqrt1me2 / one_m_ecosE;
  const double udot = vdot * (1.0 + 2.0 * (eph.Cus * cos2p - eph.Cuc * sin2p));
  const double rdot = A * eph.e * sinE * Edot + 2.0 * vdot * (eph.Crs * cos2p - eph.Crc * sin2p);
  const double idot = eph.IDOT + 2.0 * vdot * (eph.Cis * cos2p - eph.Cic * sin2p);

  const double xp = r * std::cos(u), yp = r * std::sin(u);  // in the orbital plane
  const double xpdot = rdot * std::cos(u) - yp * udot;
  const double ypdot = rdot * std::sin(u) + xp * udot;

  const bool geo = eph.gnss_id == 3 && is_bds_geo(eph.sv_id);
  // GEO: node longitude in an inertial-like frame, rotated into ECEF below.
  const double Omegadot = geo ? eph.OMEGADOT : eph.OMEGADOT - k.omega_e_rad_s;
  const double Omega = eph.OMEGA0 + Omegadot * tk - k.omega_e_rad_s * eph.toe_s;
  const double sO = std::sin(Omega), cO = std::cos(Omega);
  const double si = std::sin(inc), ci = std::cos(inc);

  double p[3] = {xp * cO - yp * ci * sO, xp * sO + yp * ci * cO, yp * si};
  double pd[3] = {-xp * Omegadot * sO + xpdot * cO - ypdot * sO * ci -
                      yp * (Omegadot * cO * ci - idot * sO * si),
                  xp * Omegadot * cO + xpdot * sO + ypdot * cO * ci -
                      yp * (Omegadot * sO * ci + idot * cO * si),
                  ypdot * si + yp * idot * ci};

  if (geo) {
    // [X Y Z]_ECEF = Rz(ω_e tk) · Rx(-5°) · [X Y Z]_GK
    constexpr double kGeoTilt_rad = -5.0 * 3.14159265358979323846 / 180.0;
    const double c5 = std::cos(kGeoTilt_rad), s5 = std::sin(kGeoTilt_rad);
    const double q[3] = {p[0], c5 * p[1] + s5 * p[2], -s5 * p[1] + c5 * p[2]};
    const double qd[3] = {pd[0], c5 * pd[1] + s5 * pd[2], -s5 * pd[1] + c5 * pd[2]};
    const double w = k.omega_e_rad_s;
    const double sw = std::sin(w * tk), cw = std::cos(w * tk);
    p[0] = cw * q[0] + sw * q[1];
    p[1] = -sw * q[0] + cw * q[1];
    p[2] = q[2];
    pd[0] = cw * qd[0] + sw * qd[1] + w * (-sw * q[0] + cw * q[1]);
    pd[1] = -sw * qd[0] + cw * qd[1] + w * (-cw * q[0] - sw * q[1]);
    pd[2] = qd[2];
  }

  const KeplerClock clk = kepler_clock(eph, k, tc, E, Edot);
  for (int i = 0; i < 3; ++i) {
    out.pos_m[i] = p[i];
    out.vel_m_s[i] = pd[i];
  }
  out.clock_bias_s = clk.bias_s;
  out.clock_drift_s_s = clk.drift_s_s;
  out.relativistic_s = clk.relativistic_s;
  out.age_s = tk;
  return Status::Ok;
}

// GLONASS ICD 5.1 Appendix A.3.1.2 (RK4, J2, constant lunisolar acceleration) and §3.3.3
// (t_sys = t_sv + tau_n - gamma_n (t - tb)). Steps of kGloStep_s from tb, the last one shorter:
// the same scheme as RTKLIB geph2pos, so both integrate identically.
namespace {

/// RK4 from age `from_s` to `to_s` (relative to tb) in steps of at most kGloStep_s.
void glonass_integrate(const GlonassEphemeris& eph, double x[6], double from_s, double to_s) {
  double remaining_s = to_s - from_s;
  while (std::fabs(remaining_s) > 1e-9) {
    const double h_s = std::fabs(remaining_s) < kGloStep_s
                           ? remaining_s
                           : (remaining_s < 0.0 ? -kGloStep_s : kGloStep_s);
    glonass_rk4_step(x, eph.acc_m_s2, h_s);
    remaining_s -= h_s;
  }
}

Status glonass_state(const GlonassEphemeris& eph, const GpsTime& t, SatState& out, GlonassArc* arc) {
  double age_s = 0;
  const Status s = glonass_age(eph, t, age_s);
  if (s != Status::Ok) return s;
  const double r0 = std::sqrt(eph.pos_m[0] * eph.pos_m[0] + eph.pos_m[1] * eph.pos_m[1] +
                              eph.pos_m[2] * eph.pos_m[2]);
  if (!(r0 > kGloAe_m)) return Status::InvalidArgument;

  double x[6] = {eph.pos_m[0], eph.pos_m[1], eph.pos_m[2],
                 eph.vel_m_s[0], eph.vel_m_s[1], eph.vel_m_s[2]};
  double from_s = 0.0;
  const bool resume = arc != nullptr && arc->valid && arc->sv_id == eph.sv_id &&
                      arc->toe_s == eph.toe_s && arc->week == eph.week &&
                      std::fabs(age_s - arc->age_s) < std::fabs(age_s);
  if (resume) {
    for (int i = 0; i < 6; ++i) x[i] = arc->x[i];
    from_s = arc->age_s;
  }
  glonass_integrate(eph, x, from_s, age_s);
  if (arc != nullptr) {
    arc->valid = true;
    arc->sv_id = eph.sv_id;
    arc->week = eph.week;
    arc->toe_s = eph.toe_s;
    arc->age_s = age_s;
    for (int i = 0; i < 6; ++i) arc->x[i] = x[i];
  }
  for (int i = 0; i < 3; ++i) {
    out.pos_m[i] = x[i];
    out.vel_m_s[i] = x[i + 3];
  }
  out.clock_bias_s = -eph.tau_n_s + eph.gamma_n * age_s;
  out.clock_drift_s_s = eph.gamma_n;
  out.relativistic_s = 0.0;  // included in the broadcast tau_n / gamma_n
  out.age_s = age_s;
  return Status::Ok;
}

}  // namespace

Status compute_sat_state(const GlonassEphemeris& eph, const GpsTime& t, SatState& out) {
  return glonass_state(eph, t, out, nullptr);
}

Status compute_sat_state(const GlonassEphemeris& eph, const GpsTime& t, SatState& out,
                         GlonassArc& arc) {
  return glonass_state(eph, t, out, &arc);
}

Status group_delay(const KeplerEphemeris& eph, std::uint8_t sig_id, double& group_delay_s) {
  switch (eph.gnss_id) {
    case 0:    // GPS: 0 L1C/A, 3/4 L2C, 6/7 L5
    case 5: {  // QZSS: 0 L1C/A, 1 L1S, 4/5 L2C, 8/9 L5
      const bool qzss = eph.gnss_id == 5;
      double f_Hz = 0.0;
      if (sig_id == 0 || (qzss && sig_id == 1)) f_Hz = kFreqL1_Hz;
      else if ((!qzss && (sig_id == 3 || sig_id == 4)) || (qzss && (sig_id == 4 || sig_id == 5)))
        f_Hz = kFreqL2_Hz;
      else if ((!qzss && (sig_id == 6 || sig_id == 7)) || (qzss && (sig_id == 8 || sig_id == 9)))
        f_Hz = kFreqL5_Hz;
      else return Status::InvalidArgument;
      const double ratio = kFreqL1_Hz / f_Hz;
      group_delay_s = ratio * ratio * eph.tgd_s[0];
      return Status::Ok;
    }
    case 2: {  // Galileo: 0/1 E1, 3/4 E5a, 5/6 E5b
      if (sig_id == 0 || sig_id == 1) {
        const bool fnav_only = (eph.data_source & 0x2) != 0 && (eph.data_source & 0x5) == 0;
        group_delay_s = fnav_only ? eph.tgd_s[0] : eph.tgd_s[1];
      } else if (sig_id == 3 || sig_id == 4) {
        const double ratio = kFreqL1_Hz / kFreqL5_Hz;
        group_delay_s = ratio * ratio * eph.tgd_s[0];
      } else if (sig_id == 5 || sig_id == 6) {
        const double ratio = kFreqL1_Hz / kFreqE5b_Hz;
        group_delay_s = ratio * ratio * eph.tgd_s[1];
      } else {
        return Status::InvalidArgument;
      }
      return Status::Ok;
    }
    case 3:  // BeiDou: 0/1 B1I, 2/3 B2I
      if (sig_id == 0 || sig_id == 1) group_delay_s = eph.tgd_s[0];
      else if (sig_id == 2 || sig_id == 3) group_delay_s = eph.tgd_s[1];
      else return Status::InvalidArgument;
      return Status::Ok;
    default:
      return Status::InvalidArgument;
  }
}

Status group_delay(const GlonassEphemeris& eph, std::uint8_t sig_id, double& group_delay_s) {
  if (sig_id == 0) {
    group_delay_s = 0.0;
  } else if (sig_id == 2) {
    group_delay_s = eph.delta_tau_n_s;
  } else {
    return Status::InvalidArgument;
  }
  return Status::Ok;
}

Status transmit_time(const KeplerEphemeris& eph, const GpsTime& t_rx, double pseudorange_m,
                     double group_delay_s, GpsTime& t_tx) {
  return transmit_time_impl(eph, t_rx, pseudorange_m, group_delay_s, t_tx);
}

Status transmit_time(const GlonassEphemeris& eph, const GpsTime& t_rx, double pseudorange_m,
                     double group_delay_s, GpsTime& t_tx) {
  return transmit_time_impl(eph, t_rx, pseudorange_m, group_delay_s, t_tx);
}

// IS-GPS-200 §20.3.3.4.3.4 (Earth-rotation correction): R_z(ω_e τ) applied to the
// transmit-time ECEF vector.
void sagnac_rotate(const SatState& in_tx_frame, double travel_time_s, SatState& in_rx_frame) {
  double ca = 0, sa = 0;
  earth_rotation(travel_time_s, ca, sa);
  const SatState in = in_tx_frame;  // in and out may alias
  in_rx_frame = in;
  in_rx_frame.pos_m[0] = ca * in.pos_m[0] + sa * in.pos_m[1];
  in_rx_frame.pos_m[1] = -sa * in.pos_m[0] + ca * in.pos_m[1];
  in_rx_frame.vel_m_s[0] = ca * in.vel_m_s[0] + sa * in.vel_m_s[1];
  in_rx_frame.vel_m_s[1] = -sa * in.vel_m_s[0] + ca * in.vel_m_s[1];
}

Status geometric_travel_time(const double sat_ecef_m[3], const double rx_ecef_m[3],
                             double& travel_time_s) {
  double tau_s = distance_m(sat_ecef_m, rx_ecef_m) / kSpeedOfLight_m_s;
  for (int i = 0; i < 10; ++i) {
    if (!std::isfinite(tau_s)) return Status::InvalidArgument;
    double ca = 0, sa = 0;
    earth_rotation(tau_s, ca, sa);
    const double rotated[3] = {ca * sat_ecef_m[0] + sa * sat_ecef_m[1],
                               -sa * sat_ecef_m[0] + ca * sat_ecef_m[1], sat_ecef_m[2]};
    const double next_s = distance_m(rotated, rx_ecef_m) / kSpeedOfLight_m_s;
    const bool done = std::fabs(next_s - tau_s) < 1e-13;
    tau_s = next_s;
    if (done) {
      travel_time_s = tau_s;
      return Status::Ok;
    }
  }
  return Status::InvalidArgument;
}

Status light_time_sat_state(const KeplerEphemeris& eph, const GpsTime& t_rx,
                            const double rx_ecef_m[3], SatState& in_rx_frame, GpsTime& t_tx,
                            double& travel_time_s) {
  return light_time_impl(eph, t_rx, rx_ecef_m, in_rx_frame, t_tx, travel_time_s);
}

Status light_time_sat_state(const GlonassEphemeris& eph, const GpsTime& t_rx,
                            const double rx_ecef_m[3], SatState& in_rx_frame, GpsTime& t_tx,
                            double& travel_time_s) {
  return light_time_impl(eph, t_rx, rx_ecef_m, in_rx_frame, t_tx, travel_time_s);
}

}  // namespace skyvis::nav
