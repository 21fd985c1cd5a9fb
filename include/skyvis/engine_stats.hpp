// SPDX-License-Identifier: BSD-3-Clause
/// @brief Counters the engine keeps for everything it saw, decoded, dropped or rejected.
#pragma once

#include <cstdint>

#include "skyvis/config.hpp"
#include "skyvis/fixed_vector.hpp"
#include "skyvis/ubx/parser.hpp"

namespace skyvis {

struct MessageCount {
  std::uint8_t msg_class = 0;
  std::uint8_t msg_id = 0;
  std::uint64_t count = 0;
};

struct EngineStats {
  ubx::FramerStats framer;
  /// Valid frames per (class, id), in order of first appearance.
  FixedVector<MessageCount, kMaxMessageTypes> messages;
  std::uint64_t other_message_types = 0;   ///< frames of types beyond kMaxMessageTypes
  std::uint64_t undecoded_frames = 0;      ///< valid frames of types skyvis does not decode
  std::uint64_t malformed_payloads = 0;    ///< decodable type, but length/content invalid
  std::uint64_t epochs = 0;                ///< EpochResults emitted
  std::uint64_t dropped_measurements = 0;  ///< RAWX measurements over kMaxMeasurements
  std::uint64_t dropped_navsat_svs = 0;    ///< NAV-SAT entries over kMaxNavSatSvs
  std::uint64_t dropped_monver_extensions = 0;
  std::uint64_t dropped_sfrbx = 0;         ///< SFRBX with more words than kMaxSfrbxWords
  std::uint64_t dropped_sky_satellites = 0;  ///< satellite-table rows over kMaxSkySatellites
  std::uint64_t dropped_solve_satellites = 0;  ///< satellites over kMaxSolveSatellites or kMaxClockSystems
  std::uint64_t dropped_skymask_points = 0;  ///< oldest skymask points dropped at kMaxSkymaskPoints
  /// Skymask points not kept at capacity because stored ones bound the skymask better.
  std::uint64_t thinned_skymask_points = 0;
  /// Skymask windows cleared (SkymaskOutput::window_reset): the receiver moved, its clock was
  /// reset, time went back.
  std::uint64_t skymask_motion_resets = 0, skymask_clock_resets = 0, skymask_time_resets = 0;
  std::uint64_t epochs_with_fix = 0;       ///< epochs the positioning stage solved

  /// Frames counted for (class, id); 0 when never seen.
  std::uint64_t count(std::uint8_t msg_class, std::uint8_t msg_id) const {
    for (const MessageCount& m : messages) {
      if (m.msg_class == msg_class && m.msg_id == msg_id) return m.count;
    }
    return 0;
  }
};

}  // namespace skyvis
