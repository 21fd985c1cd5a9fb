// SPDX-License-Identifier: BSD-3-Clause
/// @brief Decoded UBX messages as plain structs, field names and units from the u-blox
///        interface descriptions (F9 HPG 1.32 / M8 protocol 23.01, "UBX messages").
///
/// Fields keep their raw integer encodings and spec names; the scale of each is noted beside it.
/// Repeated blocks live in fixed-capacity vectors; entries beyond capacity are counted in
/// `dropped`, never silently cut.
#pragma once

#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/fixed_vector.hpp"

namespace skyvis::ubx {

// Class and message ids (interface description "UBX messages overview").
constexpr std::uint8_t kClassNav = 0x01;
constexpr std::uint8_t kClassRxm = 0x02;
constexpr std::uint8_t kClassMon = 0x0A;
constexpr std::uint8_t kIdNavSol = 0x06;
constexpr std::uint8_t kIdNavPvt = 0x07;
constexpr std::uint8_t kIdNavTimeGps = 0x20;
constexpr std::uint8_t kIdNavClock = 0x22;
constexpr std::uint8_t kIdNavSat = 0x35;
constexpr std::uint8_t kIdNavEoe = 0x61;
constexpr std::uint8_t kIdRxmSfrbx = 0x13;
constexpr std::uint8_t kIdRxmRawx = 0x15;
constexpr std::uint8_t kIdMonVer = 0x04;

/// gnssId values (interface description "GNSS identifiers").
enum class GnssId : std::uint8_t { Gps = 0, Sbas = 1, Galileo = 2, BeiDou = 3, Imes = 4, Qzss = 5, Glonass = 6, NavIC = 7 };

/// UBX-RXM-RAWX repeated block: one measurement (32 bytes).
struct RawxMeas {
  double prMes = 0;         ///< pseudorange [m]
  double cpMes = 0;         ///< carrier phase [cycles]
  float doMes = 0;          ///< Doppler [Hz], positive for approaching satellites
  std::uint8_t gnssId = 0;
  std::uint8_t svId = 0;
  std::uint8_t sigId = 0;   ///< signal id (reserved, 0, in version 0 / M8)
  std::uint8_t freqId = 0;  ///< GLONASS frequency slot + 7
  std::uint16_t locktime = 0;  ///< carrier lock time [ms], capped at 64500
  std::uint8_t cno = 0;        ///< C/N0 [dB-Hz]
  std::uint8_t prStdev = 0;    ///< bits 0-3 n: pseudorange std 0.01 * 2^n [m]
  std::uint8_t cpStdev = 0;    ///< bits 0-3 n: carrier std 0.004 * n [cycles]
  std::uint8_t doStdev = 0;    ///< bits 0-3 n: Doppler std 0.002 * 2^n [Hz]
  std::uint8_t trkStat = 0;    ///< bit0 prValid, bit1 cpValid, bit2 halfCyc, bit3 subHalfCyc
};

/// UBX-RXM-RAWX (0x02 0x15): multi-GNSS raw measurements of one epoch.
/// UBX-RXM-RAWX header fields.
struct RxmRawxHeader {
  double rcvTow = 0;         ///< receiver time of week [s]
  std::uint16_t week = 0;    ///< GPS week
  std::int8_t leapS = 0;     ///< GPS-UTC leap seconds [s]
  std::uint8_t numMeas = 0;  ///< measurements announced by the receiver
  std::uint8_t recStat = 0;  ///< bit0 leapSec (leapS valid), bit1 clkReset
  std::uint8_t version = 0;  ///< 0 on M8 (reserved byte), 1 on F9
};

struct RxmRawx : RxmRawxHeader {
  FixedVector<RawxMeas, kMaxMeasurements> meas;
  std::uint16_t dropped = 0;  ///< numMeas - meas.size(): over capacity
};

/// UBX-RXM-SFRBX (0x02 0x13): one broadcast navigation data subframe, words as received.
struct RxmSfrbx {
  std::uint8_t gnssId = 0;
  std::uint8_t svId = 0;
  std::uint8_t sigId = 0;    ///< reserved in version 1 firmware
  std::uint8_t freqId = 0;   ///< GLONASS frequency slot + 7
  std::uint8_t numWords = 0;
  std::uint8_t chn = 0;      ///< tracking channel
  std::uint8_t version = 0;
  FixedVector<std::uint32_t, kMaxSfrbxWords> dwrd;  ///< data words, layout per signal
};

/// UBX-NAV-PVT (0x01 0x07, 92 bytes): navigation position velocity time solution.
struct NavPvt {
  std::uint32_t iTOW = 0;  ///< GPS time of week of the navigation epoch [ms]
  std::uint16_t year = 0;
  std::uint8_t month = 0, day = 0, hour = 0, min = 0, sec = 0;  ///< UTC
  std::uint8_t valid = 0;  ///< bit0 validDate, bit1 validTime, bit2 fullyResolved, bit3 validMag
  std::uint32_t tAcc = 0;  ///< time accuracy [ns]
  std::int32_t nano = 0;   ///< fraction of second [ns]
  std::uint8_t fixType = 0;  ///< 0 none, 1 DR, 2 2D, 3 3D, 4 GNSS+DR, 5 time only
  std::uint8_t flags = 0;    ///< bit0 gnssFixOK, bit1 diffSoln, bits 6-7 carrSoln
  std::uint8_t flags2 = 0;
  std::uint8_t numSV = 0;
  std::int32_t lon = 0;     ///< [1e-7 deg]
  std::int32_t lat = 0;     ///< [1e-7 deg]
  std::int32_t height = 0;  ///< above ellipsoid [mm]
  std::int32_t hMSL = 0;    ///< above mean sea level [mm]
  std::uint32_t hAcc = 0;   ///< [mm]
  std::uint32_t vAcc = 0;   ///< [mm]
  std::int32_t velN = 0, velE = 0, velD = 0;  ///< [mm/s]
  std::int32_t gSpeed = 0;  ///< [mm/s]
  std::int32_t headMot = 0;  ///< [1e-5 deg]
  std::uint32_t sAcc = 0;    ///< [mm/s]
  std::uint32_t headAcc = 0;  ///< [1e-5 deg]
  std::uint16_t pDOP = 0;     ///< [0.01]
  std::uint16_t flags3 = 0;   ///< bit0 invalidLlh
  std::int32_t headVeh = 0;   ///< [1e-5 deg]
  std::int16_t magDec = 0;    ///< [1e-2 deg]
  std::uint16_t magAcc = 0;   ///< [1e-2 deg]
};

/// UBX-NAV-SOL (0x01 0x06, 52 bytes): ECEF solution (M8 and older).
struct NavSol {
  std::uint32_t iTOW = 0;  ///< [ms]
  std::int32_t fTOW = 0;   ///< [ns]
  std::int16_t week = 0;
  std::uint8_t gpsFix = 0;  ///< 0 none, 1 DR, 2 2D, 3 3D, 4 GNSS+DR, 5 time only
  std::uint8_t flags = 0;   ///< bit0 gpsFixOK, bit1 diffSoln, bit2 wknSet, bit3 towSet
  std::int32_t ecefX = 0, ecefY = 0, ecefZ = 0;  ///< [cm]
  std::uint32_t pAcc = 0;                        ///< [cm]
  std::int32_t ecefVX = 0, ecefVY = 0, ecefVZ = 0;  ///< [cm/s]
  std::uint32_t sAcc = 0;                           ///< [cm/s]
  std::uint16_t pDOP = 0;                           ///< [0.01]
  std::uint8_t numSV = 0;
};

/// UBX-NAV-TIMEGPS (0x01 0x20, 16 bytes).
struct NavTimeGps {
  std::uint32_t iTOW = 0;  ///< [ms]
  std::int32_t fTOW = 0;   ///< [ns]
  std::int16_t week = 0;
  std::int8_t leapS = 0;   ///< [s]
  std::uint8_t valid = 0;  ///< bit0 towValid, bit1 weekValid, bit2 leapSValid
  std::uint32_t tAcc = 0;  ///< [ns]
};

/// UBX-NAV-CLOCK (0x01 0x22, 20 bytes): receiver clock solution.
struct NavClock {
  std::uint32_t iTOW = 0;  ///< [ms]
  std::int32_t clkB = 0;   ///< clock bias [ns]
  std::int32_t clkD = 0;   ///< clock drift [ns/s]
  std::uint32_t tAcc = 0;  ///< [ns]
  std::uint32_t fAcc = 0;  ///< [ps/s]
};

/// UBX-NAV-SAT repeated block (12 bytes): the receiver's view of one satellite.
struct NavSatSv {
  std::uint8_t gnssId = 0;
  std::uint8_t svId = 0;
  std::uint8_t cno = 0;     ///< [dB-Hz]
  std::int8_t elev = 0;     ///< [deg], -91 .. 90 (outside: unknown)
  std::int16_t azim = 0;    ///< [deg], 0 .. 360
  std::int16_t prRes = 0;   ///< pseudorange residual [0.1 m]
  std::uint32_t flags = 0;  ///< bits 0-2 qualityInd, bit3 svUsed, bits 4-5 health, ...
};

/// UBX-NAV-SAT (0x01 0x35): satellite information.
struct NavSat {
  std::uint32_t iTOW = 0;  ///< [ms]
  std::uint8_t version = 0;
  std::uint8_t numSvs = 0;
  FixedVector<NavSatSv, kMaxNavSatSvs> svs;
  std::uint16_t dropped = 0;  ///< numSvs - svs.size(): over capacity
};

/// UBX-MON-VER (0x0A 0x04): receiver and firmware version strings (NUL-terminated here).
struct MonVer {
  char swVersion[31] = {};
  char hwVersion[11] = {};
  struct Extension {
    char text[31] = {};
  };
  FixedVector<Extension, kMaxMonVerExtensions> extension;
  std::uint16_t dropped = 0;
};

}  // namespace skyvis::ubx
