// SPDX-License-Identifier: BSD-3-Clause
/// @brief Bit-field access to navigation-message bit strings, most significant bit first, as the
///        ICDs number them (used by the gps_lnav, gal_inav, bds_d1d2 and glo_strings decoders).
#pragma once

#include <cstddef>
#include <cstdint>

namespace skyvis::nav {

/// 2^n as a constant expression, for ICD scale factors (n may be negative).
constexpr double pow2(int n) {
  double v = 1.0;
  for (; n > 0; --n) v *= 2.0;
  for (; n < 0; ++n) v *= 0.5;
  return v;
}

/// The ICDs' value of pi for semicircle → radian conversion (IS-GPS-200 §20.3.3.4.3,
/// Galileo OS SIS ICD §5.1.1, BDS-SIS-ICD-B1I §5.2.4.11 all give 3.1415926535898).
constexpr double kIcdPi = 3.1415926535898;

/// Fixed-size bit string; bit 0 is the first transmitted bit (the MSB of byte 0).
template <std::size_t NBits>
class NavBits {
 public:
  static constexpr std::size_t kBits = NBits;

  void clear() {
    for (auto& b : bytes_) b = 0;
  }
  /// Writes the low `len` bits of `v` at [pos, pos + len); len <= 32, out-of-range bits ignored.
  void set(std::size_t pos, unsigned len, std::uint32_t v) {
    if (pos % 8 == 0 && len % 8 == 0 && pos + len <= NBits) {  // whole bytes: the common case
      for (unsigned k = len / 8; k > 0; --k) {
        // In range by the test above; checked again because GCC 12's -Warray-bounds misreads
        // copy_from() inlined between NavBits of two sizes.
        const std::size_t at = pos / 8 + (len / 8 - k);
        if (at < sizeof bytes_) bytes_[at] = static_cast<std::uint8_t>(v >> (8 * (k - 1)));
      }
      return;
    }
    for (unsigned i = 0; i < len; ++i) {
      const std::size_t p = pos + i;
      if (p >= NBits) return;
      const auto mask = static_cast<std::uint8_t>(0x80u >> (p % 8));
      if ((v >> (len - 1 - i)) & 1u) {
        bytes_[p / 8] = static_cast<std::uint8_t>(bytes_[p / 8] | mask);
      } else {
        bytes_[p / 8] = static_cast<std::uint8_t>(bytes_[p / 8] & ~mask);
      }
    }
  }
  bool bit(std::size_t pos) const {
    return pos < NBits && ((bytes_[pos / 8] >> (7 - pos % 8)) & 1u) != 0;
  }
  /// Unsigned field of `len` <= 32 bits starting at `pos` (bits past the end read as 0).
  std::uint32_t u(std::size_t pos, unsigned len) const {
    if (len == 0) return 0;
    if (pos + len > NBits) {  // rare: the slow path keeps the past-the-end rule
      std::uint32_t v = 0;
      for (unsigned i = 0; i < len; ++i) v = (v << 1) | (bit(pos + i) ? 1u : 0u);
      return v;
    }
    // The (at most 5) bytes that hold the field, then one shift and mask.
    const std::size_t first = pos / 8, last = (pos + len - 1) / 8;
    std::uint64_t v = 0;
    for (std::size_t b = first; b <= last; ++b) v = (v << 8) | bytes_[b];
    const unsigned shift = static_cast<unsigned>((last - first + 1) * 8 - pos % 8 - len);
    return static_cast<std::uint32_t>((v >> shift) & ((std::uint64_t{1} << len) - 1));
  }
  /// Copies `len` bits of `src` from `src_pos` to [pos, pos + len) in 32-bit pieces.
  template <std::size_t M>
  void copy_from(std::size_t pos, const NavBits<M>& src, std::size_t src_pos, std::size_t len) {
    for (std::size_t i = 0; i < len; i += 32) {
      const unsigned n = static_cast<unsigned>(len - i < 32 ? len - i : 32);
      set(pos + i, n, src.u(src_pos + i, n));
    }
  }
  /// Two's-complement field of `len` <= 32 bits.
  std::int64_t s(std::size_t pos, unsigned len) const {
    const std::int64_t v = u(pos, len);
    return bit(pos) ? v - (std::int64_t{1} << len) : v;
  }
  /// Sign-magnitude field of `len` bits (GLONASS ICD 5.1 §4.4: the MSB is the sign).
  std::int64_t sm(std::size_t pos, unsigned len) const {
    const std::int64_t mag = u(pos + 1, len - 1);
    return bit(pos) ? -mag : mag;
  }
  bool operator==(const NavBits& o) const {
    for (std::size_t i = 0; i < sizeof bytes_; ++i) {
      if (bytes_[i] != o.bytes_[i]) return false;
    }
    return true;
  }

 private:
  std::uint8_t bytes_[(NBits + 7) / 8] = {};
};

/// A field split over two places in a message: signed most significant part `msb` followed by
/// `lsb_len` unsigned least significant bits (BDS D1/D2 fields broken by the parity bits).
constexpr std::int64_t join_signed(std::int64_t msb, std::uint32_t lsb, unsigned lsb_len) {
  return msb * (std::int64_t{1} << lsb_len) + static_cast<std::int64_t>(lsb);
}

/// Week `resolved` nearest to `reference` that equals `truncated` modulo 2^bits.
constexpr std::int32_t resolve_week(std::uint32_t truncated, unsigned bits, std::int32_t reference) {
  const std::int32_t span = std::int32_t{1} << bits;
  const std::int32_t half = span / 2;
  std::int32_t w = reference - ((reference % span) + span) % span + static_cast<std::int32_t>(truncated);
  if (w < reference - half) w += span;
  if (w >= reference + half) w -= span;
  return w;
}

/// Week of a time of week `t_s` broadcast close to (ref_week, ref_s): toe/toc may belong to the
/// next or the previous week of the transmission time (IS-GPS-200 §20.3.3.4.3 and the other
/// ICDs' "week crossover" rule: |t - ref| <= half a week).
constexpr std::int32_t week_near(std::int32_t ref_week, double ref_s, double t_s) {
  return t_s < ref_s - 302400.0 ? ref_week + 1 : (t_s > ref_s + 302400.0 ? ref_week - 1 : ref_week);
}

/// Latest week not after `reference` that equals `truncated` modulo 2^bits.
constexpr std::int32_t resolve_past_week(std::uint32_t truncated, unsigned bits, std::int32_t reference) {
  const std::int32_t w = resolve_week(truncated, bits, reference);
  return w > reference ? w - (std::int32_t{1} << bits) : w;
}

/// Week of the leap-second event WNLSF (8 bits, IS-GPS-200 §20.3.3.5.2.4 / Galileo OS SIS ICD
/// §5.1.7): within ±127 weeks of now while an announced event is pending (dtLSF != dtLS); once
/// it has happened (dtLSF == dtLS) the value repeats unchanged for years and only "in the past"
/// is known, so it resolves to the latest matching week not after `reference`.
constexpr std::int32_t resolve_wnlsf(std::uint32_t truncated, std::int32_t reference, bool event_past) {
  return event_past ? resolve_past_week(truncated, 8, reference) : resolve_week(truncated, 8, reference);
}

}  // namespace skyvis::nav
