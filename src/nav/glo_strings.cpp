// SPDX-License-Identifier: BSD-3-Clause
/// @brief GLONASS string decoding (ICD 5.1 §4.4-4.7) and tb → GPS time; see glo_strings.hpp.
#include "skyvis/nav/glo_strings.hpp"

#include <cmath>

namespace skyvis::nav {

namespace {

constexpr std::uint8_t kSigL1OF = 0;
constexpr std::uint8_t kSigL2OF = 2;

/// Index in StringBits of string bit `hi` (85..1), the first bit of a field hi..lo.
constexpr std::size_t at(unsigned hi) { return 85u - hi; }
/// Length of the field hi..lo.
constexpr unsigned len(unsigned hi, unsigned lo) { return hi - lo + 1u; }

// Scale factors, ICD 5.1 Table 4.5 (converted from km to m).
constexpr double kScale_pos_m = pow2(-11) * 1e3;
constexpr double kScale_vel_m_s = pow2(-20) * 1e3;
constexpr double kScale_acc_m_s2 = pow2(-30) * 1e3;
constexpr double kScale_tau_n_s = pow2(-30);       ///< also delta_tau_n
constexpr double kScale_gamma_n = pow2(-40);
constexpr double kTb_s = 900.0;                     ///< tb counts 15 min intervals

/// Days from the GPS epoch (1980-01-06) to 1996-01-01, the start of four-year interval N4 = 1.
constexpr std::int64_t kDaysGpsEpochTo1996 = 5839;
/// Moscow time UTC(SU) + 3 h (ICD 5.1 §3.3.3).
constexpr double kMoscowOffset_s = 10800.0;

std::int64_t mag_sign(const GloStringDecoder::StringBits& s, unsigned hi, unsigned lo) {
  return s.sm(at(hi), len(hi, lo));
}

}  // namespace

bool GloStringDecoder::hamming_ok(const StringBits& s) {
  // §4.7: data bits b9..b85 occupy, in order, the Hamming positions that are not powers of two;
  // check bit beta_k (string bit k, k = 1..7) covers the positions with bit k-1 set.
  // Bit k of the syndrome is c_k: the XOR of the positions of the set data bits and the check
  // bits themselves.
  unsigned syndrome = 0, c_sum = 0;
  for (unsigned k = 0; k < 7; ++k) {
    if (s.bit(at(k + 1))) {
      syndrome ^= 1u << k;
      c_sum ^= 1u;
    }
  }
  c_sum ^= s.bit(at(8)) ? 1u : 0u;
  unsigned pos = 2;
  for (unsigned b = 9; b <= 85; ++b) {
    ++pos;
    while ((pos & (pos - 1)) == 0) ++pos;
    if (!s.bit(at(b))) continue;
    syndrome ^= pos;
    c_sum ^= 1u;
  }
  unsigned n = 0;
  for (unsigned k = 0; k < 7; ++k) n += (syndrome >> k) & 1u;
  return (n == 0 && c_sum == 0) || (n == 1 && c_sum == 1);
}

Status GloStringDecoder::decode(const ubx::RxmSfrbx& sf, EphemerisStore& store) {
  NavSystemCounters& cnt = store.stats()[NavSystem::Glonass];
  if (sf.sigId != kSigL1OF && sf.sigId != kSigL2OF) {
    ++cnt.unsupported;
    return Status::Ok;
  }
  if (sf.dwrd.size() != 4) {
    ++cnt.malformed;
    return Status::BadLength;
  }
  // svId 255 (strings before the slot is identified) counts as malformed
  if (!count_sv_number(sf.svId, kMaxGlonassSats, kSystemSvIds[static_cast<int>(NavSystem::Glonass)], cnt)) {
    return Status::InvalidArgument;
  }
  StringBits s;
  s.set(0, 32, sf.dwrd[0]);
  s.set(32, 32, sf.dwrd[1]);
  s.set(64, 21, sf.dwrd[2] >> 11);
  if (!hamming_ok(s)) {
    ++cnt.parity_failures;
    return Status::BadChecksum;
  }
  if (s.bit(at(85))) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }
  const unsigned m = s.u(at(84), 4);
  if (m == 0) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }
  if (m == 5) {
    const auto n4 = static_cast<std::uint8_t>(s.u(at(36), 5));
    if (n4 != 0) last_N4_ = n4;
  }
  Frame& f = frames_[sf.svId - 1u][sf.sigId == kSigL1OF ? 0 : 1];
  const std::uint32_t frame_id = sf.dwrd[3];
  if (m == 1) {
    f.have = 1;
    f.str[0] = s;
    f.frame_id = frame_id;
  } else {
    // Strings of a frame arrive in order 1..15 every 2 s; a lower number than the last one, or
    // another frame id, means a new frame whose string 1 was missed.
    const bool other_frame = frame_id != 0 && f.frame_id != 0 && frame_id != f.frame_id;
    if (other_frame || m < f.last_m) f.have = 0;
    if (m <= 5) {
      const auto before = static_cast<std::uint8_t>((1u << (m - 1u)) - 1u);
      if ((f.have & before) == before) {
        f.str[m - 1u] = s;
        f.have = static_cast<std::uint8_t>(f.have | (1u << (m - 1u)));
      }
    }
  }
  f.last_m = static_cast<std::uint8_t>(m);
  if ((m == 4 || m == 5) && (f.have & (1u << (m - 1u))) != 0) {
    const auto freq = static_cast<std::int8_t>(static_cast<int>(sf.freqId) - 7);
    try_complete(sf.svId, freq, f, store);
  }
  return Status::Ok;
}

/// Strings 1-4 (5 for N4): ICD 5.1 §4.4 Table 4.5; tb and NT/N4 dating per §4.4 and §A.3.1.3.
void GloStringDecoder::try_complete(std::uint8_t slot, std::int8_t freq_num, const Frame& f,
                                    EphemerisStore& store) {
  const StringBits& s1 = f.str[0];
  const StringBits& s2 = f.str[1];
  const StringBits& s3 = f.str[2];
  const StringBits& s4 = f.str[3];
  const std::uint8_t N4 = (f.have & 0x10) != 0 && f.str[4].u(at(36), 5) != 0
                              ? static_cast<std::uint8_t>(f.str[4].u(at(36), 5))
                              : last_N4_;
  const auto NT = static_cast<std::uint16_t>(s4.u(at(26), 11));
  const unsigned n = s4.u(at(15), 5);
  // Without NT and N4 (GLONASS satellites before GLONASS-M) tb cannot be dated.
  if (N4 == 0 || NT == 0 || (n != 0 && n != slot)) return;

  GlonassEphemeris e;
  e.sv_id = slot;
  e.freq_num = freq_num;
  const unsigned tk_h = s1.u(at(76), 5), tk_min = s1.u(at(71), 6), tk_30s = s1.u(at(65), 1);
  e.vel_m_s[0] = static_cast<double>(mag_sign(s1, 64, 41)) * kScale_vel_m_s;
  e.acc_m_s2[0] = static_cast<double>(mag_sign(s1, 40, 36)) * kScale_acc_m_s2;
  e.pos_m[0] = static_cast<double>(mag_sign(s1, 35, 9)) * kScale_pos_m;
  e.Bn = static_cast<std::uint8_t>(s2.u(at(80), 3));
  e.tb = static_cast<std::uint16_t>(s2.u(at(76), 7));
  e.vel_m_s[1] = static_cast<double>(mag_sign(s2, 64, 41)) * kScale_vel_m_s;
  e.acc_m_s2[1] = static_cast<double>(mag_sign(s2, 40, 36)) * kScale_acc_m_s2;
  e.pos_m[1] = static_cast<double>(mag_sign(s2, 35, 9)) * kScale_pos_m;
  e.gamma_n = static_cast<double>(mag_sign(s3, 79, 69)) * kScale_gamma_n;
  e.ln = static_cast<std::uint8_t>(s3.u(at(65), 1));
  e.vel_m_s[2] = static_cast<double>(mag_sign(s3, 64, 41)) * kScale_vel_m_s;
  e.acc_m_s2[2] = static_cast<double>(mag_sign(s3, 40, 36)) * kScale_acc_m_s2;
  e.pos_m[2] = static_cast<double>(mag_sign(s3, 35, 9)) * kScale_pos_m;
  e.tau_n_s = static_cast<double>(mag_sign(s4, 80, 59)) * kScale_tau_n_s;
  e.delta_tau_n_s = static_cast<double>(mag_sign(s4, 58, 54)) * kScale_tau_n_s;
  e.age_days = static_cast<std::uint8_t>(s4.u(at(53), 5));
  e.FT = static_cast<std::uint8_t>(s4.u(at(33), 4));
  e.M = static_cast<std::uint8_t>(s4.u(at(10), 2));
  e.NT = NT;
  e.N4 = N4;
  e.health = static_cast<std::uint8_t>(((e.Bn >> 2) & 1u) | (e.ln << 1));
  e.iode = e.tb;

  // Moscow-time day of NT in interval N4 → seconds since the GPS epoch (UTC(SU) = MT - 3 h,
  // GPST = UTC + leap seconds).
  const std::int64_t day = kDaysGpsEpochTo1996 + (std::int64_t{N4} - 1) * 1461 + (NT - 1);
  const double day_start_s = static_cast<double>(day) * 86400.0 - kMoscowOffset_s + leap_s_;
  const double tof_s = day_start_s + tk_h * 3600.0 + tk_min * 60.0 + tk_30s * 30.0;
  double toe_s = day_start_s + e.tb * kTb_s;
  if (toe_s < tof_s - 43200.0) toe_s += 86400.0;
  if (toe_s > tof_s + 43200.0) toe_s -= 86400.0;
  const double week = std::floor(toe_s / 604800.0);
  e.week = static_cast<std::uint16_t>(week);
  e.toe_s = toe_s - week * 604800.0;
  e.tof_s = tof_s - week * 604800.0;  // may be < 0 or >= 604800 across a week boundary
  e.valid = true;
  ++store.stats()[NavSystem::Glonass].ephemerides_decoded;
  (void)store.update(e, EphemerisStore::Origin::Broadcast);
}

}  // namespace skyvis::nav
