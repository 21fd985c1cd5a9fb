// SPDX-License-Identifier: BSD-3-Clause
/// @brief GPS/QZSS LNAV subframe decoding (IS-GPS-200 §20.3.3, §20.3.5); see gps_lnav.hpp.
#include "skyvis/nav/gps_lnav.hpp"

namespace skyvis::nav {

namespace {

constexpr std::uint8_t kGnssQzss = 5;
constexpr std::uint8_t kSigL1CA = 0;
constexpr std::uint32_t kPreamble = 0x8B;  ///< TLM preamble 10001011 (§20.3.3.1)
constexpr std::size_t kWords = 10;

/// Position of data bit `bit` (1..24) of word `word` (1..10) in the 240-bit subframe buffer.
constexpr std::size_t w(unsigned word, unsigned bit) { return (word - 1u) * 24u + (bit - 1u); }

// Scale factors, IS-GPS-200 Tables 20-I, 20-III, 20-IX, 20-X (units after the semicircle
// conversion where it applies).
constexpr double kSc = kIcdPi;                 ///< semicircles → rad
constexpr double kScale_toc_s = 16.0;          ///< 2^4
constexpr double kScale_toe_s = 16.0;          ///< 2^4
constexpr double kScale_af0 = pow2(-31);       ///< [s]
constexpr double kScale_af1 = pow2(-43);       ///< [s/s]
constexpr double kScale_af2 = pow2(-55);       ///< [s/s^2]
constexpr double kScale_TGD = pow2(-31);       ///< [s]
constexpr double kScale_Crs = pow2(-5);        ///< [m]  (also Crc)
constexpr double kScale_deltaN = pow2(-43) * kSc;  ///< [rad/s]
constexpr double kScale_M0 = pow2(-31) * kSc;      ///< [rad] (also OMEGA0, i0, omega)
constexpr double kScale_Cuc = pow2(-29);           ///< [rad] (also Cus, Cic, Cis)
constexpr double kScale_e = pow2(-33);
constexpr double kScale_sqrtA = pow2(-19);         ///< [m^1/2]
constexpr double kScale_OMEGADOT = pow2(-43) * kSc;  ///< [rad/s] (also IDOT)
constexpr double kScale_alpha[4] = {pow2(-30), pow2(-27), pow2(-24), pow2(-24)};
constexpr double kScale_beta[4] = {pow2(11), pow2(14), pow2(16), pow2(16)};
constexpr double kScale_A0 = pow2(-30);        ///< [s]
constexpr double kScale_A1 = pow2(-50);        ///< [s/s]
constexpr std::uint32_t kScale_tot_s = 4096;   ///< 2^12

// Table 20-XIV parity equations as masks over d1..d24 (d1 = bit 23), each with the D29*/D30*
// term it starts from: D25 = D29* ^ d1^d2^d3^d5^d6^d10^d11^d12^d13^d14^d17^d18^d20^d23, etc.
constexpr std::uint32_t kParityMask[6] = {0xEC7CD2, 0x763E69, 0xBB1F34, 0x5D8F9A, 0xAEC7CD, 0x2DEA27};
constexpr bool kParityUsesD30[6] = {false, true, false, true, true, false};

unsigned popcount_parity(std::uint32_t v) {
  unsigned p = 0;
  for (; v != 0; v &= v - 1) p ^= 1u;
  return p;
}

/// IS-GPS-200 §20.3.4.4 / Table 20-XII: curve-fit interval from the fit flag and IODC [h].
/// QZSS (IS-QZSS-PNT §5.2.2.2.4): flag 0 means 2 h; flag 1 follows the GPS table.
double fit_interval_h(bool qzss, unsigned fit_flag, unsigned iodc) {
  if (fit_flag == 0) return qzss ? 2.0 : 4.0;
  if (iodc >= 240 && iodc <= 247) return 8.0;
  if ((iodc >= 248 && iodc <= 255) || iodc == 496) return 14.0;
  if ((iodc >= 497 && iodc <= 503) || (iodc >= 1021 && iodc <= 1023)) return 26.0;
  return 6.0;
}


}  // namespace

std::int32_t GpsLnavDecoder::full_week(std::uint32_t wn10) const {
  return week_min_ + ((static_cast<std::int32_t>(wn10) - week_min_) % 1024 + 1024) % 1024;
}

int GpsLnavDecoder::parity_errors(const std::uint32_t* dwrd) {
  int errors = 0;
  unsigned d29s = 0, d30s = 0;  // D29*, D30* of the previous transmitted word
  for (std::size_t i = 0; i < kWords; ++i) {
    // Transmitted word: u-blox complemented all 30 bits when the previous D30* was 1.
    const std::uint32_t tx = (dwrd[i] & 0x3FFFFFFFu) ^ (d30s != 0 ? 0x3FFFFFFFu : 0u);
    const std::uint32_t d = ((tx >> 6) & 0xFFFFFFu) ^ (d30s != 0 ? 0xFFFFFFu : 0u);  // source data
    std::uint32_t parity = 0;
    for (int k = 0; k < 6; ++k) {
      const unsigned star = kParityUsesD30[k] ? d30s : d29s;
      parity = (parity << 1) | (star ^ popcount_parity(d & kParityMask[k]));
    }
    if (parity != (tx & 0x3Fu)) ++errors;
    d29s = (tx >> 1) & 1u;
    d30s = tx & 1u;
  }
  return errors;
}

Status GpsLnavDecoder::decode(const ubx::RxmSfrbx& sf, EphemerisStore& store) {
  const bool qzss = sf.gnssId == kGnssQzss;
  NavSystemCounters& cnt = store.stats()[qzss ? NavSystem::Qzss : NavSystem::Gps];
  if (sf.sigId != kSigL1CA) {
    ++cnt.unsupported;  // L2C / L5 CNAV: not decoded here
    return Status::Ok;
  }
  if (sf.dwrd.size() != kWords) {
    ++cnt.malformed;
    return Status::BadLength;
  }
  const std::size_t max_sv = qzss ? kMaxQzssSats : kMaxGpsSats;
  const NavSystem system = qzss ? NavSystem::Qzss : NavSystem::Gps;
  if (!count_sv_number(sf.svId, max_sv, kSystemSvIds[static_cast<int>(system)], cnt)) {
    return Status::InvalidArgument;
  }
  if (parity_errors(sf.dwrd.data()) != 0) {
    ++cnt.parity_failures;
    return Status::BadChecksum;
  }
  NavBits<240> d;
  for (std::size_t i = 0; i < kWords; ++i) d.set(i * 24, 24, (sf.dwrd[i] >> 6) & 0xFFFFFFu);
  const unsigned subframe_id = d.u(w(2, 20), 3);
  if (d.u(w(1, 1), 8) != kPreamble || subframe_id < 1 || subframe_id > 5) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }
  const std::uint32_t how_tow_s = d.u(w(2, 1), 17) * 6u;  // start of the next subframe

  if (subframe_id <= 3) {
    SatFrames& s = qzss ? qzss_[sf.svId - 1u] : gps_[sf.svId - 1u];
    const unsigned k = subframe_id - 1u;
    s.sf[k] = d;
    s.how_tow_s[k] = how_tow_s;
    s.have[k] = true;
    if (k == 0) {
      last_week_ = full_week(d.u(w(3, 1), 10));
    }
    try_complete(sf.gnssId, sf.svId, s, store);
  } else if (subframe_id == 4 && !qzss) {
    // Page 18 carries SV ID 56 (§20.3.3.5.1, Table 20-V). QZSS's page with the same id holds
    // coefficients for the Japan area and is not mixed into the GPS parameters.
    if (d.u(w(3, 3), 6) == 56) decode_page18(d, store);
  }
  return Status::Ok;
}

/// IS-GPS-200 §20.3.3.3 (subframe 1), §20.3.3.4 (subframes 2-3), Tables 20-I and 20-III.
void GpsLnavDecoder::try_complete(std::uint8_t gnss_id, std::uint8_t sv_id, SatFrames& s,
                                  EphemerisStore& store) {
  if (!(s.have[0] && s.have[1] && s.have[2])) return;
  const NavBits<240>& s1 = s.sf[0];
  const NavBits<240>& s2 = s.sf[1];
  const NavBits<240>& s3 = s.sf[2];
  const unsigned iodc = (s1.u(w(3, 23), 2) << 8) | s1.u(w(8, 1), 8);
  const unsigned iode2 = s2.u(w(3, 1), 8);
  const unsigned iode3 = s3.u(w(10, 1), 8);
  // §20.3.4.4: a set is consistent only if IODE (subframes 2, 3) equals the 8 LSBs of IODC.
  if (iode2 != iode3 || iode2 != (iodc & 0xFFu)) return;

  const bool qzss = gnss_id == kGnssQzss;
  KeplerEphemeris e;
  e.gnss_id = gnss_id;
  e.sv_id = sv_id;
  const std::int32_t wn = full_week(s1.u(w(3, 1), 10));
  const double tow1_s = s.how_tow_s[0];
  e.accuracy_index = static_cast<std::uint16_t>(s1.u(w(3, 13), 4));
  e.health = static_cast<std::uint16_t>(s1.u(w(3, 17), 6));
  e.iodc = static_cast<std::uint16_t>(iodc);
  const auto tgd = s1.s(w(7, 17), 8);
  // IS-QZSS-PNT §5.2.2.2.5: TGD = 10000000b means "not available".
  e.tgd_s[0] = (qzss && tgd == -128) ? 0.0 : static_cast<double>(tgd) * kScale_TGD;
  e.toc_s = s1.u(w(8, 9), 16) * kScale_toc_s;
  e.af2 = static_cast<float>(static_cast<double>(s1.s(w(9, 1), 8)) * kScale_af2);
  e.af1 = static_cast<float>(static_cast<double>(s1.s(w(9, 9), 16)) * kScale_af1);
  e.af0 = static_cast<double>(s1.s(w(10, 1), 22)) * kScale_af0;

  e.iode = static_cast<std::uint16_t>(iode2);
  e.Crs = static_cast<float>(static_cast<double>(s2.s(w(3, 9), 16)) * kScale_Crs);
  e.deltaN = static_cast<double>(s2.s(w(4, 1), 16)) * kScale_deltaN;
  e.M0 = static_cast<double>(s2.s(w(4, 17), 32)) * kScale_M0;
  e.Cuc = static_cast<float>(static_cast<double>(s2.s(w(6, 1), 16)) * kScale_Cuc);
  e.e = s2.u(w(6, 17), 32) * kScale_e;
  e.Cus = static_cast<float>(static_cast<double>(s2.s(w(8, 1), 16)) * kScale_Cuc);
  e.sqrtA = s2.u(w(8, 17), 32) * kScale_sqrtA;
  e.toe_s = s2.u(w(10, 1), 16) * kScale_toe_s;
  e.fit_interval_h = static_cast<float>(fit_interval_h(qzss, s2.u(w(10, 17), 1), iodc));

  e.Cic = static_cast<float>(static_cast<double>(s3.s(w(3, 1), 16)) * kScale_Cuc);
  e.OMEGA0 = static_cast<double>(s3.s(w(3, 17), 32)) * kScale_M0;
  e.Cis = static_cast<float>(static_cast<double>(s3.s(w(5, 1), 16)) * kScale_Cuc);
  e.i0 = static_cast<double>(s3.s(w(5, 17), 32)) * kScale_M0;
  e.Crc = static_cast<float>(static_cast<double>(s3.s(w(7, 1), 16)) * kScale_Crs);
  e.omega = static_cast<double>(s3.s(w(7, 17), 32)) * kScale_M0;
  e.OMEGADOT = static_cast<double>(s3.s(w(9, 1), 24)) * kScale_OMEGADOT;
  e.IDOT = static_cast<double>(s3.s(w(10, 9), 14)) * kScale_OMEGADOT;

  // WN counts the week of the subframe-1 transmission; toe/toc can be across a week boundary.
  e.week = static_cast<std::uint16_t>(week_near(wn, tow1_s, e.toe_s));
  e.toc_week = static_cast<std::uint16_t>(week_near(wn, tow1_s, e.toc_s));
  std::uint32_t last = s.how_tow_s[0];
  for (std::uint32_t t : s.how_tow_s) last = t > last ? t : last;
  e.tow_received_s = last;
  e.valid = true;

  NavSystemCounters& cnt = store.stats()[qzss ? NavSystem::Qzss : NavSystem::Gps];
  ++cnt.ephemerides_decoded;
  (void)store.update(e, EphemerisStore::Origin::Broadcast);
}

/// IS-GPS-200 §20.3.3.5.1.6 (UTC) and §20.3.3.5.1.7 (ionosphere), Table 20-IX / 20-X, Figure
/// 20-1 sheet 8 (subframe 4 page 18).
void GpsLnavDecoder::decode_page18(const NavBits<240>& d, EphemerisStore& store) const {
  KlobucharParams k;
  const std::size_t pos[8] = {w(3, 9), w(3, 17), w(4, 1), w(4, 9), w(4, 17), w(5, 1), w(5, 9), w(5, 17)};
  for (int i = 0; i < 4; ++i) {
    k.alpha[i] = static_cast<double>(d.s(pos[i], 8)) * kScale_alpha[i];
    k.beta[i] = static_cast<double>(d.s(pos[4 + i], 8)) * kScale_beta[i];
  }
  k.valid = true;
  store.set_klobuchar_gps(k);

  // WNt and WNLSF are the 8 LSBs of the week and need a full week to resolve (see
  // resolve_wnlsf), so UTC waits for a subframe 1.
  if (last_week_ == 0) return;
  UtcParams u;
  u.A1 = static_cast<double>(d.s(w(6, 1), 24)) * kScale_A1;
  u.A0 = static_cast<double>(d.s(w(7, 1), 32)) * kScale_A0;
  u.tot = d.u(w(8, 9), 8) * kScale_tot_s;
  u.WNt = static_cast<std::uint16_t>(resolve_week(d.u(w(8, 17), 8), 8, last_week_));
  u.dtLS = static_cast<std::int8_t>(d.s(w(9, 1), 8));
  u.DN = static_cast<std::uint8_t>(d.u(w(9, 17), 8));
  u.dtLSF = static_cast<std::int8_t>(d.s(w(10, 1), 8));
  u.WNLSF = static_cast<std::uint16_t>(resolve_wnlsf(d.u(w(9, 9), 8), last_week_, u.dtLSF == u.dtLS));
  u.valid = true;
  store.set_utc_gps(u);
}

}  // namespace skyvis::nav
