// SPDX-License-Identifier: BSD-3-Clause
/// @brief UBX framing state machine (u-blox F9 interface description, "UBX protocol" 3.2).
///
/// Byte-at-a-time, fixed buffer, Fletcher-8 checksum updated per byte. A candidate frame that
/// fails (bad sync, oversize length, bad checksum) loses only its first byte: the bytes after it
/// are scanned again, so a damaged length field can never swallow the valid frames behind it.
/// Bytes between frames (NMEA, RTCM3, noise) are skipped and counted; NMEA sentences and RTCM3
/// frames among them are recognised and counted too, so nothing the user gave vanishes unseen.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/config.hpp"

namespace skyvis::ubx {

constexpr std::uint8_t kSync1 = 0xB5;
constexpr std::uint8_t kSync2 = 0x62;

/// One checksum-valid frame; `payload` points into the framer's buffer and is valid only
/// during the FrameHandler callback.
struct Frame {
  std::uint8_t msg_class = 0;
  std::uint8_t msg_id = 0;
  std::uint16_t length = 0;
  const std::uint8_t* payload = nullptr;
};

struct FramerStats {
  std::uint64_t bytes_in = 0;        ///< every byte fed
  std::uint64_t bytes_skipped = 0;   ///< bytes not part of any valid UBX frame
  std::uint64_t frames = 0;          ///< checksum-valid UBX frames
  std::uint64_t bad_checksum = 0;    ///< candidates rejected by checksum
  std::uint64_t oversize = 0;        ///< candidates whose length exceeds kMaxUbxPayload
  std::uint64_t truncated = 0;       ///< stream ended inside a candidate frame
  std::uint64_t nmea_sentences = 0;  ///< checksum-valid NMEA 0183 sentences among the bytes
  std::uint64_t rtcm3_frames = 0;    ///< CRC-24Q-valid RTCM3 frames among the bytes
};

/// Receives frames from Framer::feed(), in stream order.
class FrameHandler {
 public:
  virtual void on_frame(const Frame& frame) = 0;

 protected:
  ~FrameHandler() = default;
};

/// Recognises NMEA 0183 sentences ($...*hh CR LF) in a byte stream, for counting only.
class NmeaCounter {
 public:
  /// Returns true when `c` completes a checksum-valid sentence. Inline idle test: the counter
  /// sees every byte of the stream, and almost all of them start nothing.
  bool push(std::uint8_t c) { return (state_ == State::Idle && c != '$') ? false : push_slow(c); }

 private:
  bool push_slow(std::uint8_t c);
  enum class State : std::uint8_t { Idle, Body, Hex1, Hex2, Cr, Lf };
  State state_ = State::Idle;
  std::uint8_t xor_ = 0;
  std::uint8_t expected_ = 0;
  std::uint8_t length_ = 0;
};

/// Recognises RTCM 3 frames (0xD3, 10-bit length, CRC-24Q), for counting only.
class Rtcm3Counter {
 public:
  bool push(std::uint8_t c) { return (index_ == 0 && c != 0xD3) ? false : push_slow(c); }

 private:
  bool push_slow(std::uint8_t c);
  std::uint32_t crc_ = 0;
  std::uint16_t length_ = 0;
  std::uint16_t index_ = 0;  ///< bytes of the candidate seen so far; 0 = idle
  std::uint32_t received_crc_ = 0;
};

class Framer {
 public:
  /// Scans `n` bytes and calls handler.on_frame() for every valid frame they complete.
  void feed(const std::uint8_t* data, std::size_t n, FrameHandler& handler);
  /// End of stream: rescans any buffered incomplete candidate so frames inside it are found.
  void finish(FrameHandler& handler);
  void reset();
  /// Drops the buffered bytes (an unfinished frame) without counting them; counters stay.
  void discard();

  const FramerStats& stats() const { return stats_; }
  /// Bytes held in an incomplete candidate frame.
  std::size_t pending_bytes() const { return tail_ - head_; }

 private:
  enum class State : std::uint8_t { Sync1, Sync2, Class, Id, Length1, Length2, Payload, ChecksumA, ChecksumB };

  void scan(FrameHandler& handler);
  void reject_candidate();
  void compact();

  // A candidate is at most kMaxUbxFrame bytes; the slack lets input be copied in sizeable
  // chunks between compactions.
  static constexpr std::size_t kSlack = 1024;
  static constexpr std::size_t kBufferSize = kMaxUbxFrame + kSlack;

  std::uint8_t buf_[kBufferSize];
  std::size_t head_ = 0;  ///< first byte of the current candidate (or of unscanned bytes)
  std::size_t pos_ = 0;   ///< next byte to examine
  std::size_t tail_ = 0;  ///< end of buffered bytes
  State state_ = State::Sync1;
  std::uint16_t length_ = 0;
  std::uint8_t ck_a_ = 0;
  std::uint8_t ck_b_ = 0;
  FramerStats stats_;
  NmeaCounter nmea_;
  Rtcm3Counter rtcm3_;
};

}  // namespace skyvis::ubx
