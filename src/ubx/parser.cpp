// SPDX-License-Identifier: BSD-3-Clause
/// @brief UBX framing state machine; see parser.hpp.
#include "skyvis/ubx/parser.hpp"

#include <cstring>

namespace skyvis::ubx {

namespace {

int hex_value(std::uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// CRC-24Q (RTCM 10403.3 §4.2), polynomial 0x1864CFB, computed bitwise: the counter only runs
// over bytes outside UBX frames, so a 1 KiB table is not worth its flash.
std::uint32_t crc24q_update(std::uint32_t crc, std::uint8_t byte) {
  crc ^= static_cast<std::uint32_t>(byte) << 16;
  for (int i = 0; i < 8; ++i) {
    crc <<= 1;
    if (crc & 0x1000000u) crc ^= 0x1864CFBu;
  }
  return crc & 0xFFFFFFu;
}

}  // namespace

bool NmeaCounter::push_slow(std::uint8_t c) {
  // NMEA 0183 sentences are at most 82 characters including $ and CR LF.
  if (c == '$') {
    state_ = State::Body;
    xor_ = 0;
    length_ = 0;
    return false;
  }
  switch (state_) {
    case State::Idle:
      return false;
    case State::Body:
      if (c == '*') {
        state_ = State::Hex1;
      } else if (c < 0x20 || c > 0x7E || ++length_ > 79) {
        state_ = State::Idle;
      } else {
        xor_ = static_cast<std::uint8_t>(xor_ ^ c);
      }
      return false;
    case State::Hex1: {
      const int v = hex_value(c);
      if (v < 0) {
        state_ = State::Idle;
      } else {
        expected_ = static_cast<std::uint8_t>(v << 4);
        state_ = State::Hex2;
      }
      return false;
    }
    case State::Hex2: {
      const int v = hex_value(c);
      state_ = (v < 0 || (expected_ | v) != xor_) ? State::Idle : State::Cr;
      return false;
    }
    case State::Cr:
      state_ = c == '\r' ? State::Lf : State::Idle;
      return false;
    case State::Lf:
      state_ = State::Idle;
      return c == '\n';
  }
  return false;
}

bool Rtcm3Counter::push_slow(std::uint8_t c) {
  if (index_ == 0) {
    if (c != 0xD3) return false;
    crc_ = crc24q_update(0, c);
    index_ = 1;
    return false;
  }
  ++index_;
  if (index_ == 2) {
    if (c & 0xFC) {  // six reserved bits must be zero
      index_ = 0;
      return false;
    }
    length_ = static_cast<std::uint16_t>((c & 0x03) << 8);
  } else if (index_ == 3) {
    length_ = static_cast<std::uint16_t>(length_ | c);
  }
  const std::uint16_t body_end = static_cast<std::uint16_t>(3 + length_);
  if (index_ <= body_end) {
    crc_ = crc24q_update(crc_, c);
    return false;
  }
  received_crc_ = (received_crc_ << 8) | c;
  if (index_ < body_end + 3) return false;
  const bool ok = (received_crc_ & 0xFFFFFFu) == crc_;
  index_ = 0;
  received_crc_ = 0;
  return ok;
}

void Framer::reset() {
  head_ = pos_ = tail_ = 0;
  state_ = State::Sync1;
  stats_ = FramerStats{};
  nmea_ = NmeaCounter{};
  rtcm3_ = Rtcm3Counter{};
}

void Framer::discard() {
  head_ = pos_ = tail_ = 0;
  state_ = State::Sync1;
}

void Framer::compact() {
  if (head_ == 0) return;
  const std::size_t n = tail_ - head_;
  std::memmove(buf_, buf_ + head_, n);
  pos_ -= head_;
  tail_ = n;
  head_ = 0;
}

void Framer::feed(const std::uint8_t* data, std::size_t n, FrameHandler& handler) {
  stats_.bytes_in += n;
  for (std::size_t i = 0; i < n; ++i) {
    if (nmea_.push(data[i])) ++stats_.nmea_sentences;
    if (rtcm3_.push(data[i])) ++stats_.rtcm3_frames;
  }
  while (n > 0) {
    if (tail_ == kBufferSize) compact();
    const std::size_t room = kBufferSize - tail_;
    const std::size_t k = n < room ? n : room;
    std::memcpy(buf_ + tail_, data, k);
    tail_ += k;
    data += k;
    n -= k;
    scan(handler);
  }
}

void Framer::finish(FrameHandler& handler) {
  if (state_ != State::Sync1) ++stats_.truncated;
  // The pending candidate can never complete; drop its first byte and look again inside it,
  // exactly as a bad checksum would, until nothing is left.
  while (state_ != State::Sync1) {
    reject_candidate();
    scan(handler);
  }
  head_ = pos_ = tail_ = 0;
}

void Framer::reject_candidate() {
  ++stats_.bytes_skipped;
  ++head_;
  pos_ = head_;
  state_ = State::Sync1;
}

void Framer::scan(FrameHandler& handler) {
  while (pos_ < tail_) {
    const std::uint8_t c = buf_[pos_];
    switch (state_) {
      case State::Sync1:
        if (c == kSync1) {
          state_ = State::Sync2;
          ++pos_;
        } else {
          ++stats_.bytes_skipped;
          head_ = ++pos_;
        }
        break;
      case State::Sync2:
        if (c == kSync2) {
          state_ = State::Class;
          ck_a_ = ck_b_ = 0;
          ++pos_;
        } else {
          reject_candidate();
        }
        break;
      case State::Class:
      case State::Id:
      case State::Length1:
      case State::Length2:
        ck_a_ = static_cast<std::uint8_t>(ck_a_ + c);
        ck_b_ = static_cast<std::uint8_t>(ck_b_ + ck_a_);
        ++pos_;
        if (state_ == State::Class) {
          state_ = State::Id;
        } else if (state_ == State::Id) {
          state_ = State::Length1;
        } else if (state_ == State::Length1) {
          length_ = c;
          state_ = State::Length2;
        } else {
          length_ = static_cast<std::uint16_t>(length_ | (c << 8));
          if (length_ > kMaxUbxPayload) {
            ++stats_.oversize;
            reject_candidate();
          } else {
            state_ = length_ ? State::Payload : State::ChecksumA;
          }
        }
        break;
      case State::Payload: {
        // Checksum the run of payload bytes available now in one tight loop.
        const std::size_t end_of_payload = head_ + 6 + length_;
        const std::size_t stop = end_of_payload < tail_ ? end_of_payload : tail_;
        std::uint8_t a = ck_a_, b = ck_b_;
        for (; pos_ < stop; ++pos_) {
          a = static_cast<std::uint8_t>(a + buf_[pos_]);
          b = static_cast<std::uint8_t>(b + a);
        }
        ck_a_ = a;
        ck_b_ = b;
        if (pos_ == end_of_payload) state_ = State::ChecksumA;
        break;
      }
      case State::ChecksumA:
        if (c != ck_a_) {
          ++stats_.bad_checksum;
          reject_candidate();
        } else {
          state_ = State::ChecksumB;
          ++pos_;
        }
        break;
      case State::ChecksumB:
        if (c != ck_b_) {
          ++stats_.bad_checksum;
          reject_candidate();
        } else {
          ++pos_;
          ++stats_.frames;
          Frame frame;
          frame.msg_class = buf_[head_ + 2];
          frame.msg_id = buf_[head_ + 3];
          frame.length = length_;
          frame.payload = buf_ + head_ + 6;
          state_ = State::Sync1;
          head_ = pos_;
          handler.on_frame(frame);
        }
        break;
    }
  }
  if (state_ == State::Sync1) head_ = pos_ = tail_ = 0;  // nothing pending: restart at the front
}

}  // namespace skyvis::ubx
