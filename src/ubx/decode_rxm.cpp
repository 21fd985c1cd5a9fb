// SPDX-License-Identifier: BSD-3-Clause
/// @brief UBX-RXM-RAWX and UBX-RXM-SFRBX decoders (interface description, RXM class).
#include "skyvis/ubx/byte_reader.hpp"
#include "skyvis/ubx/decode.hpp"

#include <cmath>

namespace skyvis::ubx {

Status decode_rxm_rawx_header(const std::uint8_t* p, std::uint16_t length, RxmRawxHeader& out) {
  // 16-byte header + 32 bytes per measurement, for both version 0 (M8) and 1 (F9).
  if (length < 16) return Status::BadLength;
  const std::uint8_t num_meas = u1(p + 11);
  if (length != 16 + 32 * num_meas) return Status::BadLength;
  out.rcvTow = r8(p);
  // A time of week outside the week (or NaN) cannot be placed in time: the frame is malformed.
  if (!(out.rcvTow >= 0.0 && out.rcvTow <= 604800.0)) return Status::BadLength;
  out.week = u2(p + 8);
  out.leapS = i1(p + 10);
  out.numMeas = num_meas;
  out.recStat = u1(p + 12);
  out.version = u1(p + 13);
  return Status::Ok;
}

void decode_rxm_rawx_meas(const std::uint8_t* p, std::uint8_t i, RawxMeas& m) {
  const std::uint8_t* b = p + 16 + 32 * i;
  m.prMes = r8(b);
  m.cpMes = r8(b + 8);
  m.doMes = r4(b + 16);
  m.gnssId = u1(b + 20);
  m.svId = u1(b + 21);
  m.sigId = u1(b + 22);
  m.freqId = u1(b + 23);
  m.locktime = u2(b + 24);
  m.cno = u1(b + 26);
  m.prStdev = u1(b + 27) & 0x0F;
  m.cpStdev = u1(b + 28) & 0x0F;
  m.doStdev = u1(b + 29) & 0x0F;
  m.trkStat = u1(b + 30);
}

Status decode_rxm_rawx(const std::uint8_t* p, std::uint16_t length, RxmRawx& out) {
  const Status st = decode_rxm_rawx_header(p, length, out);
  if (st != Status::Ok) return st;
  out.meas.clear();
  out.dropped = 0;
  for (std::uint8_t i = 0; i < out.numMeas; ++i) {
    RawxMeas* m = out.meas.emplace_back();
    if (m == nullptr) {
      out.dropped = static_cast<std::uint16_t>(out.numMeas - i);
      return Status::CapacityExceeded;
    }
    decode_rxm_rawx_meas(p, i, *m);
  }
  return Status::Ok;
}

Status decode_rxm_sfrbx(const std::uint8_t* p, std::uint16_t length, RxmSfrbx& out) {
  if (length < 8) return Status::BadLength;
  const std::uint8_t num_words = u1(p + 4);
  if (length != 8 + 4 * num_words) return Status::BadLength;
  out.gnssId = u1(p);
  out.svId = u1(p + 1);
  out.sigId = u1(p + 2);
  out.freqId = u1(p + 3);
  out.numWords = num_words;
  out.chn = u1(p + 5);
  out.version = u1(p + 6);
  out.dwrd.clear();
  for (std::uint8_t i = 0; i < num_words; ++i) {
    // A subframe cut short would be useless to the navigation decoders: report it whole.
    if (!out.dwrd.push_back(u4(p + 8 + 4 * i))) return Status::CapacityExceeded;
  }
  return Status::Ok;
}

}  // namespace skyvis::ubx
