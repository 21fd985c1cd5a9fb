// SPDX-License-Identifier: BSD-3-Clause
/// @brief Broadcast ephemeris records, one struct per orbit model, ICD symbol names and units.
///
/// Times are kept in each system's own time scale, as the ICDs and RINEX 3 do:
///   GPS/QZSS: GPS week and seconds of week (IS-GPS-200 §20.3.3.4, IS-QZSS-PNT)
///   Galileo:  GST week (= GPS week - 1024, continuous, not mod 4096) and seconds of week
///   BeiDou:   BDT week and seconds of week (BDT = GPST - 14 s, BDT week 0 = GPS week 1356)
///   GLONASS:  converted by the decoder to GPS week/seconds using the GPS-UTC leap seconds
/// Satellite-state code converts the request time into the ephemeris' scale.
#pragma once

#include <cstdint>

namespace skyvis::nav {

/// Keplerian broadcast ephemeris + clock: GPS/QZSS LNAV, Galileo I/NAV (or F/NAV), BDS D1/D2.
struct KeplerEphemeris {
  std::uint8_t gnss_id = 0;  ///< ubx::GnssId numbering (0 GPS, 2 Galileo, 3 BeiDou, 5 QZSS)
  std::uint8_t sv_id = 0;    ///< PRN (GPS/QZSS 1-10 as u-blox svId 1..10 for QZSS), E-number, C-number
  std::uint16_t week = 0;    ///< week of toe in the system's time scale (full, not modulo)
  double toe_s = 0;          ///< ephemeris reference time [s of week]
  double toc_s = 0;          ///< clock reference time [s of week]
  std::uint16_t toc_week = 0;  ///< week of toc (differs from week only across a rollover)
  double sqrtA = 0;     ///< [m^1/2]
  double e = 0;         ///< eccentricity
  double i0 = 0;        ///< inclination at toe [rad]
  double OMEGA0 = 0;    ///< longitude of ascending node at weekly epoch [rad]
  double omega = 0;     ///< argument of perigee [rad]
  double M0 = 0;        ///< mean anomaly at toe [rad]
  // Single precision for the terms broadcast as an integer of ≤ 24 bits times a power of two in
  // the stored unit (exact in a float; GPS, Galileo and BeiDou ICDs), which keeps the store 5 KB
  // smaller. Terms broadcast in semicircles (×π to radians), in decimal units or with more bits
  // stay double.
  double deltaN = 0;    ///< mean motion difference [rad/s]
  double IDOT = 0;      ///< inclination rate [rad/s]
  double OMEGADOT = 0;  ///< right ascension rate [rad/s]
  float Cuc = 0, Cus = 0;  ///< argument of latitude harmonic corrections [rad] (16–18 bits)
  float Crc = 0, Crs = 0;  ///< orbit radius harmonic corrections [m] (16–18 bits)
  float Cic = 0, Cis = 0;  ///< inclination harmonic corrections [rad] (16–18 bits)
  double af0 = 0;  ///< clock bias [s]   (BDS a0, Galileo af0)
  float af1 = 0;   ///< clock drift [s/s] (16–22 bits)
  float af2 = 0;   ///< clock drift rate [s/s^2] (6–11 bits)
  /// Group delays [s]: GPS/QZSS TGD, -; Galileo BGD(E1,E5a), BGD(E1,E5b); BDS TGD1 (B1I), TGD2 (B2I).
  double tgd_s[2] = {0, 0};  // BeiDou's 0.1 ns unit is not a power of two
  std::uint16_t iode = 0;   ///< GPS IODE, Galileo IODnav, BDS AODE
  std::uint16_t iodc = 0;   ///< GPS IODC, BDS AODC
  std::uint16_t health = 0; ///< GPS SV health (6 bits), Galileo (E1B HS/DVS, E5b HS/DVS bits), BDS SatH1
  std::uint16_t accuracy_index = 0;  ///< GPS URA index, Galileo SISA index, BDS URAI
  float fit_interval_h = 4;  ///< GPS fit interval [h]; others use the system's nominal validity
  std::uint32_t tow_received_s = 0;  ///< time of week the last subframe of this set was received
  std::uint8_t data_source = 0;      ///< Galileo: bit0 I/NAV E1-B, bit1 F/NAV, bit2 I/NAV E5b; BDS: 1 D1, 2 D2
  bool valid = false;
};

/// GLONASS FDMA broadcast ephemeris (GLONASS ICD 5.1 §4.4, strings 1-5), PZ-90 frame.
struct GlonassEphemeris {
  std::uint8_t sv_id = 0;     ///< slot number 1..24
  std::int8_t freq_num = 0;   ///< frequency channel k, -7..+6
  std::uint16_t week = 0;     ///< GPS week of toe
  double toe_s = 0;           ///< GPS seconds of week of tb (converted from UTC(SU) + 3 h)
  double tof_s = 0;           ///< GPS seconds of week of the frame time tk
  std::uint16_t tb = 0;       ///< tb index [15 min] within the Moscow day
  double pos_m[3] = {0, 0, 0};     ///< x, y, z at tb [m]
  double vel_m_s[3] = {0, 0, 0};   ///< [m/s]
  double acc_m_s2[3] = {0, 0, 0};  ///< lunisolar acceleration [m/s^2]
  double tau_n_s = 0;      ///< -clock bias: t_sv - tau_n = GLONASS time [s]
  double gamma_n = 0;      ///< relative frequency offset
  double delta_tau_n_s = 0;  ///< L1/L2 group delay difference [s]
  std::uint8_t health = 0;   ///< Bn (MSB) or l_n flags: bit0 = MSB of Bn, bit1 = l_n; 0 = healthy
  std::uint8_t age_days = 0;  ///< En
  std::uint16_t iode = 0;     ///< tb used as issue of data, as RTKLIB does
  std::uint8_t Bn = 0;        ///< string 2 health word Bn (3 bits, as broadcast)
  std::uint8_t ln = 0;        ///< string 3 health flag l_n (GLONASS-M)
  std::uint8_t FT = 0;        ///< string 4 accuracy index F_T (GLONASS-M)
  std::uint8_t M = 0;         ///< string 4 satellite type: 0 GLONASS, 1 GLONASS-M
  std::uint16_t NT = 0;       ///< string 4 day number within the four-year interval (Moscow date)
  std::uint8_t N4 = 0;        ///< string 5 four-year interval number since 1996
  bool valid = false;
};

/// Klobuchar ionosphere coefficients (IS-GPS-200 §20.3.3.5.1.7; BDS D1 subframe 1).
struct KlobucharParams {
  double alpha[4] = {0, 0, 0, 0};  ///< [s, s/semicircle, s/semicircle^2, s/semicircle^3]
  double beta[4] = {0, 0, 0, 0};   ///< [s, s/semicircle, s/semicircle^2, s/semicircle^3]
  bool valid = false;
};

/// Galileo NeQuick-G effective ionisation coefficients (Galileo OS SIS ICD §5.1.6).
struct NequickParams {
  double ai[3] = {0, 0, 0};  ///< [sfu, sfu/deg, sfu/deg^2]
  std::uint8_t flags = 0;    ///< storm flags of regions 1-5
  bool valid = false;
};

/// GPS-UTC parameters (IS-GPS-200 §20.3.3.5.1.6).
struct UtcParams {
  double A0 = 0, A1 = 0;
  std::uint32_t tot = 0;
  std::uint16_t WNt = 0;
  std::int8_t dtLS = 0;
  std::uint16_t WNLSF = 0;
  std::uint8_t DN = 0;
  std::int8_t dtLSF = 0;
  bool valid = false;
};

}  // namespace skyvis::nav
