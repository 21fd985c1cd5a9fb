// SPDX-License-Identifier: BSD-3-Clause
/// @brief The per-epoch pipeline: bytes in, one EpochResult per completed RAWX epoch out.
///
/// Construct once, feed arbitrary chunks of bytes, receive results through an EpochSink. After
/// construction nothing allocates: every buffer is a member sized by config.hpp.
///
/// Epoch completion: u-blox receivers send RXM-RAWX first and the NAV messages of the same
/// epoch after it, so an epoch is emitted when it cannot gain anything more: on NAV-EOE for it,
/// on a NAV message or RAWX of a later epoch, or on flush() at the end of the stream.
#pragma once

#include <cstddef>
#include <cstdint>

#include "skyvis/classify/classifier.hpp"
#include "skyvis/engine_stats.hpp"
#include "skyvis/epoch_result.hpp"
#include "skyvis/nav/ephemeris_store.hpp"
#include "skyvis/nav/nav_decoder.hpp"
#include "skyvis/skymask/skymask_stage.hpp"
#include "skyvis/solve/position_stage.hpp"
#include "skyvis/subframe_sink.hpp"
#include "skyvis/ubx/messages.hpp"
#include "skyvis/ubx/parser.hpp"

namespace skyvis {

/// Receives completed epochs from Engine::feed() / Engine::flush().
class EpochSink {
 public:
  virtual void on_epoch(const EpochResult& epoch) = 0;

 protected:
  ~EpochSink() = default;
};

struct EngineConfig {
  /// Time a NAV message may differ from the RAWX receiver time and still belong to the epoch
  /// [s]. Receiver clock bias keeps rcvTow within ~1 ms of the navigation epoch. In [0, 1];
  /// another value keeps the default and status() reports InvalidArgument.
  double epoch_match_tolerance_s = 0.05;
  /// Satellite states, corrections and the LS/WLS solve of every epoch.
  solve::PositionConfig position;
  /// LOS/NLOS classification (stage 3); mode WlsNe leaves the NLOS satellites out of the fix.
  classify::ClassifyConfig classify;
  /// Skymask and sky visibility (stage 5) from the labelled satellites.
  skymask::SkymaskConfig skymask;
};

/// Not thread-safe, not re-entrant: one caller at a time, and never from inside its own sink
/// (a feed(), flush() or process_measurements() called from on_epoch() returns InvalidArgument
/// and does nothing). The EpochResult an EpochSink receives, sky_view(), mon_ver() and
/// ephemerides() are the engine's own memory: valid until the next feed(), flush() or
/// process_measurements(); copy what must outlive that. feed() needs the stack of the deepest
/// stage (~14 KiB with the spline skymask; README, firmware footprint).
class Engine final : private ubx::FrameHandler {
 public:
  /// Settings the stages refuse keep that stage's defaults; status() says whether all were taken.
  explicit Engine(const EngineConfig& config = EngineConfig{}) : Engine(config, Capacities{}) {}
  /// The stages point into the engine's own members: never copied or moved.
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Ok when the constructor took every setting it was given; InvalidArgument when a stage
  /// refused its part (positioning, classification or skymask settings, which then keep their
  /// defaults).
  Status status() const { return init_status_; }

  /// Scans `n` bytes; calls sink.on_epoch() for every epoch they complete. InvalidArgument
  /// (nothing read) when called from inside a sink.
  Status feed(const std::uint8_t* data, std::size_t n, EpochSink& sink);
  /// End of stream: finishes the framer and emits the pending epoch, if any. InvalidArgument
  /// when called from inside a sink.
  Status flush(EpochSink& sink);
  /// A stream stopped, not ended: drops the bytes of an unfinished frame and the epoch still
  /// waiting for its messages, neither emitted nor counted (flush() would count the frame as
  /// cut and the epoch as processed). The next feed() starts clean. InvalidArgument from inside
  /// a sink.
  Status discard_pending();

  /// Runs one epoch of measurements that did not come as UBX (e.g. RINEX observations) through
  /// the same stages and emits it; a pending UBX epoch is emitted first. Rows beyond
  /// kMaxMeasurements are counted as dropped. `week`/`tow_s`: receiver time tag, GPS time;
  /// InvalidArgument (and nothing emitted) for a tow_s outside [0, 604800] s or a call from
  /// inside a sink.
  Status process_measurements(std::uint16_t week, double tow_s, Span<const Measurement> meas,
                              EpochSink& sink);

  const EngineStats& stats() const { return stats_; }
  /// Latest UBX-NAV-SAT (the receiver's sky view), or nullptr before the first.
  const ubx::NavSat* sky_view() const { return have_navsat_ ? &navsat_ : nullptr; }
  /// Latest UBX-MON-VER, or nullptr when none was seen.
  const ubx::MonVer* mon_ver() const { return have_monver_ ? &monver_ : nullptr; }
  /// Broadcast ephemerides and ionosphere/UTC parameters decoded from the stream's SFRBX.
  const nav::EphemerisStore& ephemerides() const { return ephemerides_; }
  /// Writable store, to load ephemerides from elsewhere (a RINEX navigation file).
  nav::EphemerisStore& ephemerides() { return ephemerides_; }
  /// Changes the positioning settings between epochs; InvalidArgument (nothing changed) for
  /// solver settings solve_position() would refuse (solve::config_valid).
  [[nodiscard]] Status set_position_config(const solve::PositionConfig& config) { return position_.configure(config); }
  const solve::PositionConfig& position_config() const { return position_.config(); }
  /// Changes the classification settings between epochs. Method::Svm needs set_svm_model():
  /// without a model every label is Unknown and EpochResult::classify_status InvalidArgument.
  /// A NaN skymask label margin follows the new classifier. InvalidArgument (nothing changed)
  /// for settings ClassifyStage::configure refuses.
  [[nodiscard]] Status set_classify_config(const classify::ClassifyConfig& config);
  const classify::ClassifyConfig& classify_config() const { return classify_.config(); }
  /// Changes the skymask settings between epochs (InvalidArgument: nothing changed).
  /// A NaN label margin becomes the classifier's, now and whenever the classifier changes
  /// (SkymaskConfig::label_margin).
  [[nodiscard]] Status set_skymask_config(const skymask::SkymaskConfig& config);
  /// The stage's settings in effect (the label margin resolved).
  const skymask::SkymaskConfig& skymask_config() const { return skymask_.config(); }
  /// Scratch for skymask::Method::Svm and Combined (caller-owned, see SkymaskStage::set_svm_estimator).
  void set_skymask_svm_estimator(skymask::SvmEstimator* estimator) { skymask_.set_svm_estimator(estimator); }
  /// Extra sky points per epoch (LEO, …); nullptr removes the source.
  void set_sky_point_source(skymask::SkyPointSource* source) { skymask_.set_source(source); }
  const skymask::SkymaskStage& skymask_stage() const { return skymask_; }
  /// Installs the SVM of Method::Svm (see ClassifyStage::set_svm_model).
  [[nodiscard]] Status set_svm_model(const classify::SvmModelFile& file, classify::SvmParseError& why) {
    return classify_.set_svm_model(file, why);
  }
  /// Optional extra observer of SFRBX subframes (not owned; nullptr to detach). The engine's
  /// own navigation decoders see every subframe regardless.
  void set_subframe_sink(SubframeSink* sink) { subframe_sink_ = sink; }

 private:
  Engine(const EngineConfig& config, Capacities);  // defined with the library's capacities
  void on_frame(const ubx::Frame& frame) override;
  void count_message(std::uint8_t msg_class, std::uint8_t msg_id);
  /// Resets result_ for a new epoch at (week, tow) and marks it pending.
  void begin_epoch(std::uint16_t week, double tow_s);
  void on_rawx(const std::uint8_t* payload);
  void on_nav_time(std::uint32_t iTOW_ms);
  bool matches_pending(std::uint32_t iTOW_ms) const;
  void attach_receiver_fix();
  void emit_pending();
  /// Stages 2–3 and 7: first fix, classification, the final fix of WLS-NE, satellite labels.
  void process_epoch();

  EngineConfig config_;
  ubx::Framer framer_;
  EngineStats stats_;
  EpochSink* sink_ = nullptr;  ///< valid only inside feed()/flush(); non-null: busy
  Status init_status_ = Status::Ok;
  SubframeSink* subframe_sink_ = nullptr;
  nav::EphemerisStore ephemerides_;
  nav::NavDecoder nav_decoder_{ephemerides_};
  solve::PositionStage position_;
  classify::ClassifyStage classify_;
  skymask::SkymaskStage skymask_;
  /// The skymask settings as given (a NaN label margin is resolved per classifier).
  skymask::SkymaskConfig skymask_requested_;
  bool include_[kMaxMeasurements] = {};  ///< WLS-NE: measurement used in the final solve

  // Scratch for the decoders: one of each message, reused.
  ubx::RxmRawxHeader rawx_;  ///< the header of the RAWX being read (its measurements go to result_)
  ubx::RxmSfrbx sfrbx_;
  ubx::NavPvt navpvt_;
  ubx::NavSol navsol_;
  ubx::NavClock navclock_;
  ubx::NavTimeGps navtimegps_;
  ubx::NavSat navsat_;
  ubx::MonVer monver_;
  bool have_navpvt_ = false, have_navsol_ = false, have_navclock_ = false;
  bool have_navsat_ = false, have_monver_ = false;

  bool pending_ = false;  ///< result_ holds an epoch not yet emitted
  EpochResult result_;
};

}  // namespace skyvis
