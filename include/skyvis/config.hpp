// SPDX-License-Identifier: BSD-3-Clause
/// @brief Every compile-time capacity of skyvis, in one place (DESIGN.md "Memory").
///
/// Each limit is a `#ifndef SKYVIS_MAX_...` default so a firmware build can shrink it with a
/// compiler flag, mirrored into a `constexpr` that the code uses. Exceeding any capacity at run
/// time is counted in the engine's statistics; nothing is truncated silently.
#pragma once

#include <cstddef>
#include <cstdint>

// Largest UBX payload we accept. The largest message we decode is UBX-RXM-RAWX: a 16-byte header
// plus 32 bytes per measurement, and numMeas is a U1, so 16 + 32 * 255 = 8176 bytes covers every
// RAWX a receiver can send. Anything longer is treated as noise (a damaged length field), which
// also bounds how far the framer buffers before it can reject a candidate frame.
#ifndef SKYVIS_MAX_UBX_PAYLOAD
#define SKYVIS_MAX_UBX_PAYLOAD 8176
#endif

// Measurements kept per RAWX epoch. A ZED-F9P tracking GPS/GLO/GAL/BDS on two frequencies reports
// 60-90 measurements under open sky (the shared logs peak at 48); 128 leaves headroom for QZSS,
// SBAS and NavIC. Extra measurements are counted in stats().dropped_measurements.
#ifndef SKYVIS_MAX_MEASUREMENTS
#define SKYVIS_MAX_MEASUREMENTS 128
#endif

// Satellites kept from one UBX-NAV-SAT. The receiver lists every satellite it tracks or knows
// from almanac/ephemeris; with four constellations that is ~100-130. Extra entries are counted.
#ifndef SKYVIS_MAX_NAVSAT_SVS
#define SKYVIS_MAX_NAVSAT_SVS 160
#endif

// 32-bit words in one UBX-RXM-SFRBX. GPS LNAV and BDS D1/D2 use 10, Galileo I/NAV 8, GLONASS 4,
// but newer signals are longer: the shared F9 logs carry 16-word Galileo and 19-word BeiDou
// (B1C) subframes. 32 words leave headroom; a longer one is counted in stats().dropped_sfrbx.
#ifndef SKYVIS_MAX_SFRBX_WORDS
#define SKYVIS_MAX_SFRBX_WORDS 32
#endif

// MON-VER extension strings (30 chars each). F9 firmware sends 6-8 (ROM BASE, FWVER, PROTVER,
// MOD, GPS;GLO;GAL;BDS, SBAS;QZSS ...).
#ifndef SKYVIS_MAX_MONVER_EXTENSIONS
#define SKYVIS_MAX_MONVER_EXTENSIONS 10
#endif

// Distinct UBX (class, id) pairs counted individually; more distinct types fall into
// stats().other_message_types. A receiver with every message enabled emits ~60 types.
#ifndef SKYVIS_MAX_MESSAGE_TYPES
#define SKYVIS_MAX_MESSAGE_TYPES 64
#endif

// Ephemeris-store table sizes, one row per satellite number of each system (u-blox svId):
// GPS PRN 1-32: the PRNs IS-GPS-200 assigns to the operational constellation.
#ifndef SKYVIS_MAX_GPS_SATS
#define SKYVIS_MAX_GPS_SATS 32
#endif
// QZSS svId 1-10 (PRN 193-202): the L1C/A PRNs IS-QZSS-PNT reserves for QZS-1..7 and spares.
#ifndef SKYVIS_MAX_QZSS_SATS
#define SKYVIS_MAX_QZSS_SATS 10
#endif
// Galileo E01-E36: the I/NAV SVID is 6 bits but the OS SIS ICD assigns only 1-36.
#ifndef SKYVIS_MAX_GALILEO_SATS
#define SKYVIS_MAX_GALILEO_SATS 36
#endif
// BeiDou C01-C63: the PRN range of BDS-SIS-ICD-B1I (GEO 1-5 and 59-63, MEO/IGSO the rest).
#ifndef SKYVIS_MAX_BEIDOU_SATS
#define SKYVIS_MAX_BEIDOU_SATS 63
#endif
// GLONASS slots 1-24 plus 3 for in-orbit spares reported with slot numbers above 24 (RTKLIB's
// MAXPRNGLO is 27 for the same reason).
#ifndef SKYVIS_MAX_GLONASS_SATS
#define SKYVIS_MAX_GLONASS_SATS 27
#endif
// Ephemeris sets kept per satellite. One: a receiver always solves with the newest set (a new
// issue of data is valid from its first broadcast), and one set per satellite keeps the store
// at 34 KB of the 128 KiB RAM budget (README "Footprint"). 2 keeps the predecessor too, for
// replays that ask for times before a newer set's validity; RINEX files are loaded in windows
// around the epoch for the same reason (nav/rinex_nav.hpp).
#ifndef SKYVIS_EPH_SETS_PER_SAT
#define SKYVIS_EPH_SETS_PER_SAT 1
#endif

// Measurements in one position solve: one primary signal per tracked satellite. Four full
// constellations put ~45-60 satellites above the horizon; the solver's scratch (per-epoch
// stack and the stage's tables) scales with this. More are counted in
// stats().dropped_solve_satellites.
#ifndef SKYVIS_MAX_SOLVE_SATELLITES
#define SKYVIS_MAX_SOLVE_SATELLITES (SKYVIS_MAX_MEASUREMENTS < 64 ? SKYVIS_MAX_MEASUREMENTS : 64)
#endif

// Receiver clock unknowns of the position solver, one per constellation with its own system time:
// GPS (and QZSS, which keeps GPS time), GLONASS, Galileo, BeiDou, NavIC and one for any other
// (solution.hpp ClockSystem). At most 8: the solver reports the systems it used as a uint8 bit mask.
// Slots are fixed (GPS/QZSS 0, GLONASS 1, Galileo 2, BeiDou 3, NavIC 4, other 5): with fewer, the
// satellites of the systems beyond are not solved with and are counted in
// stats().dropped_solve_satellites (e.g. 3 keeps GPS, QZSS, GLONASS and Galileo).
#ifndef SKYVIS_MAX_CLOCK_SYSTEMS
#define SKYVIS_MAX_CLOCK_SYSTEMS 6
#endif

// Rows of the per-epoch satellite table: every tracked satellite plus every satellite with a
// valid, healthy ephemeris above the horizon. Four full constellations put ~45-60 satellites
// above a site at once (more in East Asia, where BeiDou GEO/IGSO and QZSS add ~15); 96 leaves
// headroom. Extra satellites are counted in stats().dropped_sky_satellites.
#ifndef SKYVIS_MAX_SKY_SATELLITES
#define SKYVIS_MAX_SKY_SATELLITES 96
#endif

// SVM (classify/svm.hpp). Training points per SmoTrainer::train: a few hundred labelled LOS/NLOS
// measurements (one urban drive of ~60 s x ~8 satellites); the trainer's scratch is ~155 KiB at 512 (mostly its cache of 64 kernel rows, classify/svm.hpp).
#ifndef SKYVIS_MAX_SVM_POINTS
#define SKYVIS_MAX_SVM_POINTS 512
#endif
// SVM feature dimension: C/N0, elevation, residual, their changes and a few spares (8 floats).
#ifndef SKYVIS_MAX_SVM_FEATURES
#define SKYVIS_MAX_SVM_FEATURES 8
#endif
// Support vectors kept in an SvmModel (static memory: 128 x (8 + 1) x 4 B = 4.6 KiB); a quarter
// of the training capacity, as overlapping classes at C ~ 1 keep 20-50 % of the points.
#ifndef SKYVIS_MAX_SUPPORT_VECTORS
#define SKYVIS_MAX_SUPPORT_VECTORS 128
#endif

// Per-signal C/N0 thresholds of the C/N0 LOS/NLOS rule (classify/classifier.hpp) besides the
// default: one per signal a receiver tracks (an F9 tracks ~12 signal types across four systems).
#ifndef SKYVIS_MAX_CN0_THRESHOLDS
#define SKYVIS_MAX_CN0_THRESHOLDS 16
#endif

// Skymask estimation (skymask/): points one estimate takes — satellites of every constellation
// above the horizon (~60), LEO satellites (~200 over a site at once for Starlink + OneWeb +
// Iridium, paper 001 Table 3) and the estimators' virtual points (~50).
#ifndef SKYVIS_MAX_SKYMASK_POINTS
#define SKYVIS_MAX_SKYMASK_POINTS 320
#endif

namespace skyvis {

constexpr std::size_t kMaxUbxPayload = SKYVIS_MAX_UBX_PAYLOAD;
/// Sync (2) + class/id (2) + length (2) + payload + checksum (2).
constexpr std::size_t kMaxUbxFrame = kMaxUbxPayload + 8;
constexpr std::size_t kMaxMeasurements = SKYVIS_MAX_MEASUREMENTS;
constexpr std::size_t kMaxNavSatSvs = SKYVIS_MAX_NAVSAT_SVS;
constexpr std::size_t kMaxSfrbxWords = SKYVIS_MAX_SFRBX_WORDS;
constexpr std::size_t kMaxMonVerExtensions = SKYVIS_MAX_MONVER_EXTENSIONS;
constexpr std::size_t kMaxMessageTypes = SKYVIS_MAX_MESSAGE_TYPES;
constexpr std::size_t kMaxGpsSats = SKYVIS_MAX_GPS_SATS;
constexpr std::size_t kMaxQzssSats = SKYVIS_MAX_QZSS_SATS;
constexpr std::size_t kMaxGalileoSats = SKYVIS_MAX_GALILEO_SATS;
constexpr std::size_t kMaxBeidouSats = SKYVIS_MAX_BEIDOU_SATS;
constexpr std::size_t kMaxGlonassSats = SKYVIS_MAX_GLONASS_SATS;
constexpr std::size_t kEphSetsPerSat = SKYVIS_EPH_SETS_PER_SAT;
constexpr std::size_t kMaxClockSystems = SKYVIS_MAX_CLOCK_SYSTEMS;
constexpr std::size_t kMaxSkySatellites = SKYVIS_MAX_SKY_SATELLITES;
constexpr std::size_t kMaxSolveSatellites = SKYVIS_MAX_SOLVE_SATELLITES;
constexpr std::size_t kMaxSvmPoints = SKYVIS_MAX_SVM_POINTS;
constexpr std::size_t kMaxSvmFeatures = SKYVIS_MAX_SVM_FEATURES;
constexpr std::size_t kMaxSupportVectors = SKYVIS_MAX_SUPPORT_VECTORS;
constexpr std::size_t kMaxCn0Thresholds = SKYVIS_MAX_CN0_THRESHOLDS;
constexpr std::size_t kMaxSkymaskPoints = SKYVIS_MAX_SKYMASK_POINTS;
/// Skymask resolution: one boundary elevation per degree of azimuth, element i for azimuth i+1°
/// (paper 000: ol(az), az = 1°, 2°, …, 360°; paper 001 eq. 1: sky(az)). Not a capacity: part
/// of the output format.
constexpr std::size_t kSkymaskBins = 360;
/// Per-satellite lookup tables of an epoch (satellite table, classifier, WLS-NE counts) are
/// indexed by u-blox gnssId × svId: gnssId 0–7, svId 0–63, every navigation system's numbers.
/// Not a capacity of the input: SBAS PRNs (120–158, no navigation use here) lie beyond these
/// tables and get their satellite-table row without them (tracked, no az/el); an unknown
/// GLONASS slot (255) stays in the measurements only.
constexpr std::size_t kSatTableGnssIds = 8;
constexpr std::size_t kSatTableSvIds = 64;

static_assert(kMaxUbxPayload >= 100, "payload buffer must hold at least NAV-PVT (92 bytes)");
static_assert(kMaxUbxPayload <= 65535, "UBX length field is 16 bits");
static_assert(kMaxMeasurements >= 4, "a position needs at least four measurements");
static_assert(kMaxMeasurements <= 255, "RAWX numMeas is a U1");
static_assert(kMaxSfrbxWords >= 10, "GPS LNAV subframes need 10 words");
static_assert(kMaxSolveSatellites >= 4 && kMaxSolveSatellites <= kMaxMeasurements,
              "a fix needs four satellites; there are no more than the measurements");
static_assert(kEphSetsPerSat >= 1, "the ephemeris store keeps at least the current set");
static_assert(kMaxClockSystems >= 1 && kMaxClockSystems <= 8,
              "one receiver clock at least; the used-systems mask is 8 bits");
static_assert(kMaxGpsSats <= 63 && kMaxGalileoSats <= 63 && kMaxBeidouSats <= 63,
              "satellite numbers are 6-bit in the navigation messages");
static_assert(kMaxSvmPoints >= 2 && kMaxSupportVectors >= 1 && kMaxSvmFeatures >= 1,
              "an SVM needs two training points, one support vector and one feature");
static_assert(kMaxUbxPayload >= 16 + 32 * kMaxMeasurements,
              "SKYVIS_MAX_UBX_PAYLOAD must hold a RAWX of SKYVIS_MAX_MEASUREMENTS (16 + 32 per measurement): "
              "a longer RAWX is skipped as noise, its whole epoch lost");
static_assert(kMaxGpsSats >= 1 && kMaxQzssSats >= 1 && kMaxGalileoSats >= 1 && kMaxBeidouSats >= 1 &&
                  kMaxGlonassSats >= 1,
              "every SKYVIS_MAX_*_SATS is at least 1 (a system not used is left out with --systems, not here)");
static_assert(kMaxNavSatSvs >= 1 && kMaxMonVerExtensions >= 1 && kMaxMessageTypes >= 1 && kMaxSkySatellites >= 1 &&
                  kMaxCn0Thresholds >= 1,
              "SKYVIS_MAX_NAVSAT_SVS, _MONVER_EXTENSIONS, _MESSAGE_TYPES, _SKY_SATELLITES, _CN0_THRESHOLDS >= 1");
static_assert(kMaxSkymaskPoints >= 16 && kMaxSkymaskPoints <= 32767,
              "SKYVIS_MAX_SKYMASK_POINTS in [16, 32767]: the estimators add virtual points, bounds are int16 indices");

/// Every capacity above as one type. The Engine's constructor takes it (engine.hpp), so code
/// that constructs an Engine with other SKYVIS_MAX_* values than the library it links fails to
/// link ("undefined reference to skyvis::Engine::Engine(…, CapacitiesTag<…>)") instead of
/// running with another layout of the same classes. Classes used without an Engine are not
/// checked. Build both with the same values (CMake: SKYVIS_CAPACITIES, which
/// the installed package passes on to its consumers).
template <std::size_t...>
struct CapacitiesTag {};
using Capacities =
    CapacitiesTag<kMaxUbxPayload, kMaxMeasurements, kMaxNavSatSvs, kMaxSfrbxWords, kMaxMonVerExtensions,
                  kMaxMessageTypes, kMaxGpsSats, kMaxQzssSats, kMaxGalileoSats, kMaxBeidouSats, kMaxGlonassSats,
                  kEphSetsPerSat, kMaxClockSystems, kMaxSkySatellites, kMaxSolveSatellites, kMaxSvmPoints,
                  kMaxSvmFeatures, kMaxSupportVectors, kMaxCn0Thresholds, kMaxSkymaskPoints>;

}  // namespace skyvis
