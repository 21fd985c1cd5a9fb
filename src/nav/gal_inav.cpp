// SPDX-License-Identifier: BSD-3-Clause
/// @brief Galileo I/NAV page and word decoding (OS SIS ICD §4.3.5, Tables 39-47); see
///        gal_inav.hpp.
#include "skyvis/nav/gal_inav.hpp"

namespace skyvis::nav {

namespace {

constexpr std::uint8_t kSigE1B = 1;
constexpr std::uint8_t kSigE5bI = 5;
constexpr std::size_t kOdd = 128;  ///< first bit of the odd part in the 8-word page pair

// Scale factors, OS SIS ICD Tables 60 (ephemeris), 63 (clock), 66 (BGD), 67 (NeQuick), 68 (UTC).
constexpr double kSc = kIcdPi;                       ///< semicircles → rad
constexpr double kScale_toe_s = 60.0;
constexpr double kScale_M0 = pow2(-31) * kSc;        ///< [rad] (also OMEGA0, i0, omega)
constexpr double kScale_e = pow2(-33);
constexpr double kScale_sqrtA = pow2(-19);           ///< [m^1/2]
constexpr double kScale_IDOT = pow2(-43) * kSc;      ///< [rad/s] (also OMEGADOT, deltaN)
constexpr double kScale_Cuc = pow2(-29);             ///< [rad] (also Cus, Cic, Cis)
constexpr double kScale_Crc = pow2(-5);              ///< [m] (also Crs)
constexpr double kScale_toc_s = 60.0;
constexpr double kScale_af0 = pow2(-34);             ///< [s]
constexpr double kScale_af1 = pow2(-46);             ///< [s/s]
constexpr double kScale_af2 = pow2(-59);             ///< [s/s^2]
constexpr double kScale_BGD = pow2(-32);             ///< [s]
constexpr double kScale_ai0 = pow2(-2);              ///< [sfu]
constexpr double kScale_ai1 = pow2(-8);              ///< [sfu/deg]
constexpr double kScale_ai2 = pow2(-15);             ///< [sfu/deg^2]
constexpr double kScale_A0 = pow2(-30);              ///< [s]
constexpr double kScale_A1 = pow2(-50);              ///< [s/s]
constexpr std::uint32_t kScale_tot_s = 3600;


}  // namespace

Status GalInavDecoder::decode(const ubx::RxmSfrbx& sf, EphemerisStore& store) {
  NavSystemCounters& cnt = store.stats()[NavSystem::Galileo];
  if (sf.sigId != kSigE1B && sf.sigId != kSigE5bI) {
    ++cnt.unsupported;
    return Status::Ok;
  }
  if (sf.dwrd.size() < 8) {
    ++cnt.malformed;
    return Status::BadLength;
  }
  if (!count_sv_number(sf.svId, kMaxGalileoSats, kSystemSvIds[static_cast<int>(NavSystem::Galileo)], cnt)) {
    return Status::InvalidArgument;
  }
  NavBits<256> page;
  for (std::size_t i = 0; i < 8; ++i) page.set(i * 32, 32, sf.dwrd[i]);
  // §4.3.2.1: the even part (bit 0 = 0) precedes the odd part (bit 0 = 1).
  if (page.bit(0) || !page.bit(kOdd)) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }
  // Page type 1 = alert page (§4.3.2.2): integrity data, not navigation.
  if (page.bit(1) || page.bit(kOdd + 1)) {
    ++cnt.unsupported;
    return Status::Ok;
  }
  // §4.3.3.4: CRC-24Q over even/odd, page type and data of both parts: 114 + 82 bits.
  if (crc24q(page, kOdd, 82, crc24q(page, 0, 114)) != page.u(kOdd + 82, 24)) {
    ++cnt.parity_failures;
    return Status::BadChecksum;
  }
  // The 128-bit word: 112 data bits of the even part + 16 of the odd part (§4.3.2.1, Table 38).
  NavBits<128> word;
  word.copy_from(0, page, 2, 112);
  word.copy_from(112, page, kOdd + 2, 16);

  const unsigned type = word.u(0, 6);
  if (type > 6) {
    ++cnt.unsupported;  // almanac (7-10), reduced CED, FEC2, dummy: not used here
    return Status::Ok;
  }
  SatWords& s = sats_[sf.svId - 1u];
  s.word[type] = word;
  s.have[type] = true;
  const std::uint8_t source = sf.sigId == kSigE1B ? 0x1 : 0x4;

  if (type == 0) {
    // Word 0 (Table 47): time field 10b means WN and TOW are valid.
    if (word.u(6, 2) == 2) {
      s.gst_week = static_cast<std::int32_t>(word.u(96, 12));
      s.gst_tow_s = word.u(108, 20);
    }
    return Status::Ok;
  }
  if (type == 5) {
    s.gst_week = static_cast<std::int32_t>(word.u(73, 12));
    s.gst_tow_s = word.u(85, 20);
    // §5.1.6, Table 67: NeQuick-G effective ionisation level coefficients and storm flags.
    NequickParams nq;
    nq.ai[0] = word.u(6, 11) * kScale_ai0;
    nq.ai[1] = static_cast<double>(word.s(17, 11)) * kScale_ai1;
    nq.ai[2] = static_cast<double>(word.s(28, 14)) * kScale_ai2;
    nq.flags = static_cast<std::uint8_t>(word.u(42, 5));
    nq.valid = true;
    store.set_nequick(nq);
  }
  if (type == 6) {
    // §5.1.7, Table 68: GST-UTC conversion; 8-bit weeks resolved against the current GST week.
    if (s.gst_week >= 0) {
      UtcParams u;
      u.A0 = static_cast<double>(word.s(6, 32)) * kScale_A0;
      u.A1 = static_cast<double>(word.s(38, 24)) * kScale_A1;
      u.dtLS = static_cast<std::int8_t>(word.s(62, 8));
      u.tot = word.u(70, 8) * kScale_tot_s;
      u.WNt = static_cast<std::uint16_t>(resolve_week(word.u(78, 8), 8, s.gst_week));
      u.DN = static_cast<std::uint8_t>(word.u(94, 3));
      u.dtLSF = static_cast<std::int8_t>(word.s(97, 8));
      u.WNLSF = static_cast<std::uint16_t>(resolve_wnlsf(word.u(86, 8), s.gst_week, u.dtLSF == u.dtLS));
      u.valid = true;
      store.set_utc_galileo(u);
    }
    return Status::Ok;
  }
  s.source = static_cast<std::uint8_t>(s.source | source);
  try_complete(sf.svId, s, store);
  return Status::Ok;
}

/// §4.3.5 Tables 39-43 (word types 1-5) and §5.1.1-5.1.5 for the parameter definitions.
void GalInavDecoder::try_complete(std::uint8_t sv_id, SatWords& s, EphemerisStore& store) {
  for (int t = 1; t <= 5; ++t) {
    if (!s.have[t]) return;
  }
  if (s.gst_week < 0) return;
  const unsigned iod = s.word[1].u(6, 10);
  for (int t = 2; t <= 4; ++t) {
    if (s.word[t].u(6, 10) != iod) return;  // §5.1.9.2: words 1-4 of one batch share IODnav
  }
  NavSystemCounters& cnt = store.stats()[NavSystem::Galileo];
  const NavBits<128>& w1 = s.word[1];
  const NavBits<128>& w2 = s.word[2];
  const NavBits<128>& w3 = s.word[3];
  const NavBits<128>& w4 = s.word[4];
  const NavBits<128>& w5 = s.word[5];
  if (w4.u(16, 6) != sv_id) {
    ++cnt.malformed;
    s.have[4] = false;
    return;
  }
  KeplerEphemeris e;
  e.gnss_id = 2;
  e.sv_id = sv_id;
  e.iode = static_cast<std::uint16_t>(iod);
  e.iodc = e.iode;
  e.toe_s = w1.u(16, 14) * kScale_toe_s;
  e.M0 = static_cast<double>(w1.s(30, 32)) * kScale_M0;
  e.e = w1.u(62, 32) * kScale_e;
  e.sqrtA = w1.u(94, 32) * kScale_sqrtA;
  e.OMEGA0 = static_cast<double>(w2.s(16, 32)) * kScale_M0;
  e.i0 = static_cast<double>(w2.s(48, 32)) * kScale_M0;
  e.omega = static_cast<double>(w2.s(80, 32)) * kScale_M0;
  e.IDOT = static_cast<double>(w2.s(112, 14)) * kScale_IDOT;
  e.OMEGADOT = static_cast<double>(w3.s(16, 24)) * kScale_IDOT;
  e.deltaN = static_cast<double>(w3.s(40, 16)) * kScale_IDOT;
  e.Cuc = static_cast<float>(static_cast<double>(w3.s(56, 16)) * kScale_Cuc);
  e.Cus = static_cast<float>(static_cast<double>(w3.s(72, 16)) * kScale_Cuc);
  e.Crc = static_cast<float>(static_cast<double>(w3.s(88, 16)) * kScale_Crc);
  e.Crs = static_cast<float>(static_cast<double>(w3.s(104, 16)) * kScale_Crc);
  e.accuracy_index = static_cast<std::uint16_t>(w3.u(120, 8));  // SISA index (§5.1.11)
  e.Cic = static_cast<float>(static_cast<double>(w4.s(22, 16)) * kScale_Cuc);
  e.Cis = static_cast<float>(static_cast<double>(w4.s(38, 16)) * kScale_Cuc);
  e.toc_s = w4.u(54, 14) * kScale_toc_s;
  e.af0 = static_cast<double>(w4.s(68, 31)) * kScale_af0;
  e.af1 = static_cast<float>(static_cast<double>(w4.s(99, 21)) * kScale_af1);
  e.af2 = static_cast<float>(static_cast<double>(w4.s(120, 6)) * kScale_af2);
  e.tgd_s[0] = static_cast<double>(w5.s(47, 10)) * kScale_BGD;  // BGD(E1,E5a)
  e.tgd_s[1] = static_cast<double>(w5.s(57, 10)) * kScale_BGD;  // BGD(E1,E5b)
  // Health in the RINEX 3 layout: bit0 E1-B DVS, bits 1-2 E1-B HS, bit6 E5b DVS, bits 7-8 E5b HS.
  const unsigned e5b_hs = w5.u(67, 2), e1b_hs = w5.u(69, 2), e5b_dvs = w5.u(71, 1), e1b_dvs = w5.u(72, 1);
  e.health = static_cast<std::uint16_t>((e5b_hs << 7) | (e5b_dvs << 6) | (e1b_hs << 1) | e1b_dvs);
  e.fit_interval_h = 4.0;
  const double tow = s.gst_tow_s;
  e.week = static_cast<std::uint16_t>(week_near(s.gst_week, tow, e.toe_s));
  e.toc_week = static_cast<std::uint16_t>(week_near(s.gst_week, tow, e.toc_s));
  e.tow_received_s = s.gst_tow_s;
  e.data_source = s.source;
  e.valid = true;
  ++cnt.ephemerides_decoded;
  (void)store.update(e, EphemerisStore::Origin::Broadcast);
}

}  // namespace skyvis::nav
