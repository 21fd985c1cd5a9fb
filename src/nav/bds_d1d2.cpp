// SPDX-License-Identifier: BSD-3-Clause
/// @brief BeiDou D1/D2 subframe decoding (BDS-SIS-ICD-B1I v3.0 §5.2.3-5.2.4 for D1,
///        §5.3.3 for D2); see bds_d1d2.hpp.
#include "skyvis/nav/bds_d1d2.hpp"

namespace skyvis::nav {

namespace {

constexpr std::uint32_t kPreamble = 0x712;  ///< 11100010010b (§5.2.3.1)
constexpr std::size_t kWords = 10;

/// Position in the information-bit stream of ICD subframe bit `b` (1..300, as numbered in the
/// ICD's subframe figures). Word 1 contributes bits 1-26, each further word its first 22 bits,
/// so a field broken by parity bits is contiguous in the stream.
constexpr std::size_t ib(unsigned b) {
  const unsigned word = (b - 1u) / 30u;
  const unsigned j = (b - 1u) % 30u;
  return word == 0 ? j : 26u + (word - 1u) * 22u + j;
}

// Scale factors, BDS-SIS-ICD-B1I Tables 5-6 (clock), 5-8 (ionosphere), 5-11 (ephemeris).
constexpr double kSc = kIcdPi;                      ///< semicircles → rad
constexpr double kScale_toc_s = 8.0;                ///< 2^3 (also toe)
constexpr double kScale_TGD = 0.1e-9;               ///< [s]
constexpr double kScale_a0 = pow2(-33);             ///< [s]
constexpr double kScale_a1 = pow2(-50);             ///< [s/s]
constexpr double kScale_a2 = pow2(-66);             ///< [s/s^2]
constexpr double kScale_deltaN = pow2(-43) * kSc;   ///< [rad/s] (also OMEGADOT, IDOT)
constexpr double kScale_Cuc = pow2(-31);            ///< [rad] (also Cus, Cic, Cis)
constexpr double kScale_M0 = pow2(-31) * kSc;       ///< [rad] (also i0, OMEGA0, omega)
constexpr double kScale_e = pow2(-33);
constexpr double kScale_Crc = pow2(-6);             ///< [m] (also Crs)
constexpr double kScale_sqrtA = pow2(-19);          ///< [m^1/2]
constexpr double kScale_alpha[4] = {pow2(-30), pow2(-27), pow2(-24), pow2(-24)};
constexpr double kScale_beta[4] = {pow2(11), pow2(14), pow2(16), pow2(16)};

/// Remainder of info(x)·x^4 modulo g(x) = x^4 + x + 1 for 11 information bits, MSB first.
std::uint32_t bch15_11_parity(std::uint32_t info11) {
  std::uint32_t r = 0;
  for (int i = 10; i >= 0; --i) {
    const std::uint32_t fb = ((r >> 3) & 1u) ^ ((info11 >> i) & 1u);
    r = (r << 1) & 0xFu;
    if (fb != 0) r ^= 0x3u;
  }
  return r;
}

double d(std::int64_t v) { return static_cast<double>(v); }


std::uint32_t sow_of(const BdsD1D2Decoder::InfoBits& b) { return b.u(ib(19), 20); }

}  // namespace

int BdsD1D2Decoder::bch_errors(const std::uint32_t* dwrd) {
  int errors = 0;
  // Word 1: bits 1-15 (preamble, Rev) are not encoded; bits 16-26 + parity 27-30 are.
  const std::uint32_t w1 = dwrd[0] & 0x3FFFFFFFu;
  if (bch15_11_parity((w1 >> 4) & 0x7FFu) != (w1 & 0xFu)) ++errors;
  for (std::size_t i = 1; i < kWords; ++i) {
    const std::uint32_t w = dwrd[i] & 0x3FFFFFFFu;
    if (bch15_11_parity((w >> 19) & 0x7FFu) != ((w >> 4) & 0xFu)) ++errors;
    if (bch15_11_parity((w >> 8) & 0x7FFu) != (w & 0xFu)) ++errors;
  }
  return errors;
}

Status BdsD1D2Decoder::decode(const ubx::RxmSfrbx& sf, EphemerisStore& store) {
  NavSystemCounters& cnt = store.stats()[NavSystem::BeiDou];
  if (sf.dwrd.size() != kWords || ((sf.dwrd[0] >> 19) & 0x7FFu) != kPreamble) {
    ++cnt.unsupported;  // B1C / B2a / B2b frames: other formats
    return Status::Ok;
  }
  if (!count_sv_number(sf.svId, kMaxBeidouSats, kSystemSvIds[static_cast<int>(NavSystem::BeiDou)], cnt)) {
    return Status::InvalidArgument;
  }
  if (bch_errors(sf.dwrd.data()) != 0) {
    ++cnt.parity_failures;
    return Status::BadChecksum;
  }
  InfoBits b;
  b.set(0, 26, (sf.dwrd[0] >> 4) & 0x3FFFFFFu);
  for (std::size_t i = 1; i < kWords; ++i) b.set(26 + (i - 1) * 22, 22, (sf.dwrd[i] >> 8) & 0x3FFFFFu);
  const unsigned fra_id = b.u(ib(16), 3);
  if (fra_id < 1 || fra_id > 5) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }

  if (!bds_is_geo(sf.svId)) {
    if (fra_id > 3) return Status::Ok;  // subframes 4-5: almanac, not decoded
    if (fra_id == 1) {
      // §5.2.4.7, Table 5-8: Klobuchar coefficients in every D1 subframe 1.
      KlobucharParams k;
      const unsigned a_pos[4] = {127, 135, 151, 159};
      const unsigned b_pos[4] = {167, 183, 191, 199};
      for (int i = 0; i < 4; ++i) {
        k.alpha[i] = d(b.s(ib(a_pos[i]), 8)) * kScale_alpha[i];
        k.beta[i] = d(b.s(ib(b_pos[i]), 8)) * kScale_beta[i];
      }
      k.valid = true;
      store.set_klobuchar_bds(k);
    }
    SatD1& s = d1_[sf.svId - 1u];
    s.sf[fra_id - 1u] = b;
    s.have[fra_id - 1u] = true;
    try_complete_d1(sf.svId, s, store);
    return Status::Ok;
  }
  if (fra_id != 1) return Status::Ok;  // D2 subframes 2-5: integrity, almanac
  const unsigned pnum = b.u(ib(43), 4);
  if (pnum < 1 || pnum > 10) {
    ++cnt.malformed;
    return Status::InvalidArgument;
  }
  SatD2& s = d2_geo_[sf.svId <= 5 ? sf.svId - 1u : sf.svId - 59u + 5u];
  s.page[pnum - 1u] = b;
  s.have[pnum - 1u] = true;
  try_complete_d2(sf.svId, s, store);
  return Status::Ok;
}

/// D1 subframes 1-3: §5.2.4, Figures 5-6 to 5-8.
void BdsD1D2Decoder::try_complete_d1(std::uint8_t sv_id, SatD1& s, EphemerisStore& store) {
  if (!(s.have[0] && s.have[1] && s.have[2])) return;
  const InfoBits& s1 = s.sf[0];
  const InfoBits& s2 = s.sf[1];
  const InfoBits& s3 = s.sf[2];
  // toe is split over subframes 2 and 3: they must come from one frame (6 s apart).
  if (sow_of(s3) != sow_of(s2) + 6) return;
  const double toe_s = ((s2.u(ib(291), 2) << 15) | s3.u(ib(43), 15)) * kScale_toc_s;
  const double toc_s = s1.u(ib(74), 17) * kScale_toc_s;
  if (toc_s != toe_s) return;  // clock and orbit of different uploads

  KeplerEphemeris e;
  e.gnss_id = 3;
  e.sv_id = sv_id;
  e.health = static_cast<std::uint16_t>(s1.u(ib(43), 1));  // SatH1
  e.iodc = static_cast<std::uint16_t>(s1.u(ib(44), 5));    // AODC
  e.accuracy_index = static_cast<std::uint16_t>(s1.u(ib(49), 4));  // URAI
  const auto wn = static_cast<std::int32_t>(s1.u(ib(61), 13));
  e.toc_s = toc_s;
  e.tgd_s[0] = d(s1.s(ib(99), 10)) * kScale_TGD;
  e.tgd_s[1] = d(s1.s(ib(109), 10)) * kScale_TGD;
  e.af2 = static_cast<float>(d(s1.s(ib(215), 11)) * kScale_a2);
  e.af0 = d(s1.s(ib(226), 24)) * kScale_a0;
  e.af1 = static_cast<float>(d(s1.s(ib(258), 22)) * kScale_a1);
  e.iode = static_cast<std::uint16_t>(s1.u(ib(288), 5));   // AODE

  e.deltaN = d(s2.s(ib(43), 16)) * kScale_deltaN;
  e.Cuc = static_cast<float>(d(s2.s(ib(67), 18)) * kScale_Cuc);
  e.M0 = d(s2.s(ib(93), 32)) * kScale_M0;
  e.e = s2.u(ib(133), 32) * kScale_e;
  e.Cus = static_cast<float>(d(s2.s(ib(181), 18)) * kScale_Cuc);
  e.Crc = static_cast<float>(d(s2.s(ib(199), 18)) * kScale_Crc);
  e.Crs = static_cast<float>(d(s2.s(ib(225), 18)) * kScale_Crc);
  e.sqrtA = s2.u(ib(251), 32) * kScale_sqrtA;

  e.toe_s = toe_s;
  e.i0 = d(s3.s(ib(66), 32)) * kScale_M0;
  e.Cic = static_cast<float>(d(s3.s(ib(106), 18)) * kScale_Cuc);
  e.OMEGADOT = d(s3.s(ib(132), 24)) * kScale_deltaN;
  e.Cis = static_cast<float>(d(s3.s(ib(164), 18)) * kScale_Cuc);
  e.IDOT = d(s3.s(ib(190), 14)) * kScale_deltaN;
  e.OMEGA0 = d(s3.s(ib(212), 32)) * kScale_M0;
  e.omega = d(s3.s(ib(252), 32)) * kScale_M0;

  const double sow1 = sow_of(s1);
  e.week = static_cast<std::uint16_t>(week_near(wn, sow1, toe_s));
  e.toc_week = e.week;
  e.fit_interval_h = 1.0;  // one upload period (§5.2.4.11: refreshed every hour)
  e.tow_received_s = sow_of(s3);
  e.data_source = 1;
  e.valid = true;
  ++store.stats()[NavSystem::BeiDou].ephemerides_decoded;
  (void)store.update(e, EphemerisStore::Origin::Broadcast);
}

/// D2 subframe 1 pages 1, 3-10: §5.3.3, Figure 5-11 and Table 5-19.
void BdsD1D2Decoder::try_complete_d2(std::uint8_t sv_id, SatD2& s, EphemerisStore& store) {
  for (unsigned p = 0; p < 10; ++p) {
    if (p != 1 && !s.have[p]) return;
  }
  // All pages of one 30 s cycle: page p is sent 3 s after page p-1.
  const std::uint32_t sow1 = sow_of(s.page[0]);
  for (unsigned p = 2; p < 10; ++p) {
    if (sow_of(s.page[p]) != sow1 + 3u * p) return;
  }
  const InfoBits* pg = s.page;  // pg[n - 1] = page n
  const double toc_s = pg[0].u(ib(78), 17) * kScale_toc_s;
  const double toe_s = pg[6].u(ib(81), 17) * kScale_toc_s;
  if (toc_s != toe_s) return;

  KeplerEphemeris e;
  e.gnss_id = 3;
  e.sv_id = sv_id;
  e.health = static_cast<std::uint16_t>(pg[0].u(ib(47), 1));
  e.iodc = static_cast<std::uint16_t>(pg[0].u(ib(48), 5));
  e.accuracy_index = static_cast<std::uint16_t>(pg[0].u(ib(61), 4));
  const auto wn = static_cast<std::int32_t>(pg[0].u(ib(65), 13));
  e.toc_s = toc_s;
  e.tgd_s[0] = d(pg[0].s(ib(103), 10)) * kScale_TGD;
  e.tgd_s[1] = d(pg[0].s(ib(121), 10)) * kScale_TGD;
  e.af0 = d(pg[2].s(ib(101), 24)) * kScale_a0;
  e.af1 = static_cast<float>(d(join_signed(pg[2].s(ib(133), 4), pg[3].u(ib(47), 18), 18)) * kScale_a1);
  e.af2 = static_cast<float>(d(pg[3].s(ib(73), 11)) * kScale_a2);
  e.iode = static_cast<std::uint16_t>(pg[3].u(ib(92), 5));
  e.deltaN = d(pg[3].s(ib(97), 16)) * kScale_deltaN;
  e.Cuc = static_cast<float>(d(join_signed(pg[3].s(ib(121), 14), pg[4].u(ib(47), 4), 4)) * kScale_Cuc);
  e.M0 = d(pg[4].s(ib(51), 32)) * kScale_M0;
  e.Cus = static_cast<float>(d(pg[4].s(ib(99), 18)) * kScale_Cuc);
  e.e = static_cast<double>((std::uint64_t{pg[4].u(ib(125), 10)} << 22) | pg[5].u(ib(47), 22)) * kScale_e;
  e.sqrtA = pg[5].u(ib(77), 32) * kScale_sqrtA;
  e.Cic = static_cast<float>(d(join_signed(pg[5].s(ib(125), 10), pg[6].u(ib(47), 8), 8)) * kScale_Cuc);
  e.Cis = static_cast<float>(d(pg[6].s(ib(63), 18)) * kScale_Cuc);
  e.toe_s = toe_s;
  e.i0 = d(join_signed(pg[6].s(ib(106), 21), pg[7].u(ib(47), 11), 11)) * kScale_M0;
  e.Crc = static_cast<float>(d(pg[7].s(ib(66), 18)) * kScale_Crc);
  e.Crs = static_cast<float>(d(pg[7].s(ib(92), 18)) * kScale_Crc);
  e.OMEGADOT = d(join_signed(pg[7].s(ib(110), 19), pg[8].u(ib(47), 5), 5)) * kScale_deltaN;
  e.OMEGA0 = d(pg[8].s(ib(52), 32)) * kScale_M0;
  e.omega = d(join_signed(pg[8].s(ib(100), 27), pg[9].u(ib(47), 5), 5)) * kScale_M0;
  e.IDOT = d(pg[9].s(ib(52), 14)) * kScale_deltaN;

  e.week = static_cast<std::uint16_t>(week_near(wn, sow1, toe_s));
  e.toc_week = e.week;
  e.fit_interval_h = 1.0;
  e.tow_received_s = sow_of(pg[9]);
  e.data_source = 2;
  e.valid = true;
  ++store.stats()[NavSystem::BeiDou].ephemerides_decoded;
  (void)store.update(e, EphemerisStore::Origin::Broadcast);
}

}  // namespace skyvis::nav
