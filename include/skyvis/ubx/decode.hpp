// SPDX-License-Identifier: BSD-3-Clause
/// @brief Payload decoders for the UBX messages skyvis uses (see messages.hpp).
///
/// Each takes the payload of a checksum-valid frame. A length that does not match the message
/// definition returns BadLength and leaves `out` unspecified; more repeated blocks than capacity
/// returns CapacityExceeded with the first blocks decoded and the rest counted in `out.dropped`.
#pragma once

#include <cstdint>

#include "skyvis/status.hpp"
#include "skyvis/ubx/messages.hpp"

namespace skyvis::ubx {

[[nodiscard]] Status decode_rxm_rawx(const std::uint8_t* payload, std::uint16_t length, RxmRawx& out);
/// RAWX in two steps for a caller that keeps no RxmRawx (the engine decodes straight into its
/// epoch): the header, which checks the length, then measurement i < numMeas.
[[nodiscard]] Status decode_rxm_rawx_header(const std::uint8_t* payload, std::uint16_t length, RxmRawxHeader& out);
void decode_rxm_rawx_meas(const std::uint8_t* payload, std::uint8_t i, RawxMeas& out);
[[nodiscard]] Status decode_rxm_sfrbx(const std::uint8_t* payload, std::uint16_t length, RxmSfrbx& out);
[[nodiscard]] Status decode_nav_pvt(const std::uint8_t* payload, std::uint16_t length, NavPvt& out);
[[nodiscard]] Status decode_nav_sol(const std::uint8_t* payload, std::uint16_t length, NavSol& out);
[[nodiscard]] Status decode_nav_timegps(const std::uint8_t* payload, std::uint16_t length, NavTimeGps& out);
[[nodiscard]] Status decode_nav_clock(const std::uint8_t* payload, std::uint16_t length, NavClock& out);
[[nodiscard]] Status decode_nav_sat(const std::uint8_t* payload, std::uint16_t length, NavSat& out);
[[nodiscard]] Status decode_mon_ver(const std::uint8_t* payload, std::uint16_t length, MonVer& out);

}  // namespace skyvis::ubx
