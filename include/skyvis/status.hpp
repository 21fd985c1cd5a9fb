// SPDX-License-Identifier: BSD-3-Clause
/// @brief Status codes returned by every fallible function of the core (no exceptions).
#pragma once

#include <cstdint>

namespace skyvis {

enum class Status : std::int8_t {
  Ok = 0,
  NeedMoreData,         ///< not an error: feed more bytes
  BadChecksum,          ///< UBX Fletcher checksum mismatch
  BadLength,            ///< payload length (or a field) inconsistent with the message definition
  CapacityExceeded,     ///< output filled to capacity; the rest was counted and dropped
  UnsupportedVersion,   ///< message version this decoder does not know
  NotEnoughSatellites,  ///< fewer usable measurements than unknowns
  SingularGeometry,     ///< normal matrix not invertible
  EphemerisStale,       ///< ephemeris outside its fit interval
  NoEphemeris,          ///< no ephemeris for the satellite
  InvalidArgument,      ///< caller passed a value outside the documented range
};

/// Constant, human-readable name of a status (never null).
const char* status_name(Status s);

}  // namespace skyvis
