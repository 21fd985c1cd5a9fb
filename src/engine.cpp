// SPDX-License-Identifier: BSD-3-Clause
/// @brief The per-epoch pipeline; see engine.hpp.
#include "skyvis/engine.hpp"

#include <cmath>
#include <limits>

#include "skyvis/geodesy.hpp"
#include "skyvis/ubx/byte_reader.hpp"
#include "skyvis/ubx/decode.hpp"

namespace skyvis {

namespace {

constexpr double kSecondsPerWeek = 604800.0;
// Pseudoranges no satellite gives: the nearest (GLONASS at the zenith) is ~1.9e7 m away, GEO
// satellites ~4e7 m; receiver clocks drift by milliseconds between their jumps (the HK M8T's
// bias spans -7 to +3 ms, 2e6 m), well inside the ~30 ms (9e6 m) these limits leave.
constexpr double kMinPseudorange_m = 1e7;
constexpr double kMaxPseudorange_m = 1e8;

bool plausible_pseudorange(double pr_m) { return pr_m > kMinPseudorange_m && pr_m < kMaxPseudorange_m; }

// RAWX stdev fields are 4-bit exponents/multipliers (interface description, RXM-RAWX).
float pr_std_from_field(std::uint8_t n) { return 0.01f * static_cast<float>(1u << n); }
float cp_std_from_field(std::uint8_t n) { return 0.004f * static_cast<float>(n); }
float do_std_from_field(std::uint8_t n) { return 0.002f * static_cast<float>(1u << n); }

Measurement measurement_from_rawx(const ubx::RawxMeas& r) {
  Measurement m;
  m.pseudorange_m = r.prMes;
  m.carrier_phase_cyc = r.cpMes;
  m.doppler_hz = r.doMes;
  m.cn0_dbhz = static_cast<float>(r.cno);
  m.locktime_s = static_cast<float>(r.locktime) * 1e-3f;
  m.pr_std_m = pr_std_from_field(r.prStdev);
  m.cp_std_cyc = cp_std_from_field(r.cpStdev);
  m.do_std_hz = do_std_from_field(r.doStdev);
  m.gnss_id = r.gnssId;
  m.sv_id = r.svId;
  m.sig_id = r.sigId;
  m.freq_id = r.freqId;
  // Values no satellite can give (a damaged but checksum-valid frame) are invalid, not numbers
  // that poison the solution: a pseudorange within 10 000–100 000 km, finite phase and Doppler.
  m.pr_valid = (r.trkStat & 0x01) && plausible_pseudorange(r.prMes);
  m.cp_valid = ((r.trkStat >> 1) & 0x01) && std::isfinite(r.cpMes);
  if (!std::isfinite(m.doppler_hz)) m.doppler_hz = std::numeric_limits<float>::quiet_NaN();
  m.half_cyc = (r.trkStat >> 2) & 0x01;
  m.sub_half_cyc = (r.trkStat >> 3) & 0x01;
  return m;
}

ReceiverFix fix_from_navpvt(const ubx::NavPvt& p) {
  ReceiverFix f;
  f.source = ReceiverFix::Source::NavPvt;
  f.fix_type = p.fixType;
  f.fix_ok = (p.flags & 0x01) != 0;
  f.num_sv = p.numSV;
  f.iTOW_ms = p.iTOW;
  f.lat_deg = p.lat * 1e-7;
  f.lon_deg = p.lon * 1e-7;
  f.height_m = p.height * 1e-3;
  Geodetic g{f.lat_deg * kDegToRad, f.lon_deg * kDegToRad, f.height_m};
  geodetic_to_ecef(g, f.ecef_m);
  f.h_acc_m = static_cast<float>(p.hAcc) * 1e-3f;
  f.v_acc_m = static_cast<float>(p.vAcc) * 1e-3f;
  f.pdop = static_cast<float>(p.pDOP) * 0.01f;
  return f;
}

ReceiverFix fix_from_navsol(const ubx::NavSol& s) {
  ReceiverFix f;
  f.source = ReceiverFix::Source::NavSol;
  f.fix_type = s.gpsFix;
  f.fix_ok = (s.flags & 0x01) != 0;
  f.num_sv = s.numSV;
  f.iTOW_ms = s.iTOW;
  f.ecef_m[0] = s.ecefX * 1e-2;
  f.ecef_m[1] = s.ecefY * 1e-2;
  f.ecef_m[2] = s.ecefZ * 1e-2;
  const Geodetic g = ecef_to_geodetic(f.ecef_m);
  f.lat_deg = g.lat_rad * kRadToDeg;
  f.lon_deg = g.lon_rad * kRadToDeg;
  f.height_m = g.height_m;
  f.h_acc_m = f.v_acc_m = static_cast<float>(s.pAcc) * 1e-2f;
  f.pdop = static_cast<float>(s.pDOP) * 0.01f;
  return f;
}

/// a - b in seconds of week, wrapped into [-half week, +half week).
double tow_difference_s(double a, double b) {
  double d = std::fmod(a - b, kSecondsPerWeek);
  if (d >= kSecondsPerWeek / 2) d -= kSecondsPerWeek;
  if (d < -kSecondsPerWeek / 2) d += kSecondsPerWeek;
  return d;
}

}  // namespace

Engine::Engine(const EngineConfig& config, Capacities) : config_(config) {
  // A stage that refuses its settings keeps its defaults, and status() says so.
  const Status position = position_.configure(config.position);
  const Status classify = classify_.configure(config.classify);
  const Status skymask = set_skymask_config(config.skymask);
  // A NaN or negative tolerance would match no NAV-PVT / NAV-SAT to its epoch: the default stays.
  const bool tolerance_ok = config.epoch_match_tolerance_s >= 0.0 && config.epoch_match_tolerance_s <= 1.0;
  if (!tolerance_ok) config_.epoch_match_tolerance_s = EngineConfig{}.epoch_match_tolerance_s;
  init_status_ = position == Status::Ok && classify == Status::Ok && skymask == Status::Ok && tolerance_ok
                     ? Status::Ok
                     : Status::InvalidArgument;
}

Status Engine::set_skymask_config(const skymask::SkymaskConfig& config) {
  skymask::SkymaskConfig c = config;
  if (std::isnan(c.label_margin)) {  // by classifier: the C/N0 rule's scores are dB from the threshold
    c.label_margin = classify_.config().method == classify::Method::Cn0 ? skymask::kCn0LabelMarginDb : 0.0f;
  }
  const Status st = skymask_.configure(c);
  if (st == Status::Ok) skymask_requested_ = config;
  return st;
}

Status Engine::set_classify_config(const classify::ClassifyConfig& config) {
  const Status st = classify_.configure(config);
  if (st == Status::Ok) (void)set_skymask_config(skymask_requested_);  // valid before, so valid now
  return st;
}

Status Engine::feed(const std::uint8_t* data, std::size_t n, EpochSink& sink) {
  if (sink_ != nullptr) return Status::InvalidArgument;  // from inside a sink: result_ is in use
  sink_ = &sink;
  framer_.feed(data, n, *this);
  stats_.framer = framer_.stats();
  sink_ = nullptr;
  return Status::Ok;
}

Status Engine::flush(EpochSink& sink) {
  if (sink_ != nullptr) return Status::InvalidArgument;
  sink_ = &sink;
  framer_.finish(*this);
  stats_.framer = framer_.stats();
  if (pending_) emit_pending();
  sink_ = nullptr;
  return Status::Ok;
}

Status Engine::discard_pending() {
  if (sink_ != nullptr) return Status::InvalidArgument;
  framer_.discard();
  pending_ = false;
  return Status::Ok;
}

void Engine::count_message(std::uint8_t msg_class, std::uint8_t msg_id) {
  for (MessageCount& m : stats_.messages) {
    if (m.msg_class == msg_class && m.msg_id == msg_id) {
      ++m.count;
      return;
    }
  }
  if (!stats_.messages.push_back(MessageCount{msg_class, msg_id, 1})) ++stats_.other_message_types;
}

void Engine::on_frame(const ubx::Frame& frame) {
  count_message(frame.msg_class, frame.msg_id);
  const std::uint8_t* p = frame.payload;
  const std::uint16_t n = frame.length;
  const std::uint16_t key = static_cast<std::uint16_t>((frame.msg_class << 8) | frame.msg_id);
  constexpr auto k = [](std::uint8_t c, std::uint8_t i) { return static_cast<std::uint16_t>((c << 8) | i); };
  Status s = Status::Ok;
  switch (key) {
    case k(ubx::kClassRxm, ubx::kIdRxmRawx):
      s = ubx::decode_rxm_rawx_header(p, n, rawx_);
      if (s == Status::Ok) on_rawx(p);
      break;
    case k(ubx::kClassRxm, ubx::kIdRxmSfrbx):
      s = ubx::decode_rxm_sfrbx(p, n, sfrbx_);
      if (s == Status::CapacityExceeded) ++stats_.dropped_sfrbx;
      if (s != Status::Ok) break;
      nav_decoder_.on_subframe(sfrbx_);
      if (subframe_sink_ != nullptr) subframe_sink_->on_subframe(sfrbx_);
      break;
    case k(ubx::kClassNav, ubx::kIdNavPvt):
      s = ubx::decode_nav_pvt(p, n, navpvt_);
      if (s != Status::Ok) break;
      have_navpvt_ = true;
      on_nav_time(navpvt_.iTOW);
      if (pending_ && matches_pending(navpvt_.iTOW)) result_.receiver = fix_from_navpvt(navpvt_);
      break;
    case k(ubx::kClassNav, ubx::kIdNavSol):
      s = ubx::decode_nav_sol(p, n, navsol_);
      if (s != Status::Ok) break;
      have_navsol_ = true;
      on_nav_time(navsol_.iTOW);
      // NAV-PVT is richer; NAV-SOL only fills an epoch that has no NAV-PVT.
      if (pending_ && matches_pending(navsol_.iTOW) &&
          result_.receiver.source != ReceiverFix::Source::NavPvt) {
        result_.receiver = fix_from_navsol(navsol_);
      }
      break;
    case k(ubx::kClassNav, ubx::kIdNavClock):
      s = ubx::decode_nav_clock(p, n, navclock_);
      if (s != Status::Ok) break;
      have_navclock_ = true;
      on_nav_time(navclock_.iTOW);
      if (pending_ && matches_pending(navclock_.iTOW)) {
        result_.receiver_clock = ReceiverClock{true, static_cast<double>(navclock_.clkB),
                                               static_cast<double>(navclock_.clkD)};
      }
      break;
    case k(ubx::kClassNav, ubx::kIdNavTimeGps):
      s = ubx::decode_nav_timegps(p, n, navtimegps_);
      if (s == Status::Ok) on_nav_time(navtimegps_.iTOW);
      break;
    case k(ubx::kClassNav, ubx::kIdNavSat):
      // The pending epoch may point at navsat_: a well-formed NAV-SAT of a later epoch first
      // completes it (on_nav_time), then overwrites the message.
      if (n >= 8 && n == 8 + 12 * ubx::u1(p + 5)) on_nav_time(ubx::u4(p));
      s = ubx::decode_nav_sat(p, n, navsat_);
      if (s == Status::BadLength) break;  // refused before anything was written: the old one stands
      if (s == Status::CapacityExceeded) stats_.dropped_navsat_svs += navsat_.dropped;
      // The message has been overwritten: the pending epoch keeps it only if it is its own (not
      // an earlier epoch's that came late).
      have_navsat_ = true;
      if (pending_) result_.sky_view = matches_pending(navsat_.iTOW) ? &navsat_ : nullptr;
      break;
    case k(ubx::kClassNav, ubx::kIdNavEoe):
      if (n != 4) {
        s = Status::BadLength;
        break;
      }
      if (pending_ && matches_pending(ubx::u4(p))) emit_pending();
      break;
    case k(ubx::kClassMon, ubx::kIdMonVer):
      s = ubx::decode_mon_ver(p, n, monver_);
      if (s == Status::CapacityExceeded) stats_.dropped_monver_extensions += monver_.dropped;
      if (s == Status::Ok || s == Status::CapacityExceeded) have_monver_ = true;
      break;
    default:
      ++stats_.undecoded_frames;
      return;
  }
  if (s == Status::BadLength) ++stats_.malformed_payloads;
}

bool Engine::matches_pending(std::uint32_t iTOW_ms) const {
  return std::fabs(tow_difference_s(iTOW_ms * 1e-3, result_.tow_s)) <= config_.epoch_match_tolerance_s;
}

void Engine::on_nav_time(std::uint32_t iTOW_ms) {
  // A navigation message of a later epoch means the pending epoch has all it will get.
  if (pending_ && tow_difference_s(iTOW_ms * 1e-3, result_.tow_s) > config_.epoch_match_tolerance_s) {
    emit_pending();
  }
}

void Engine::begin_epoch(std::uint16_t week, double tow_s) {
  // Field by field: a temporary EpochResult would put ~15 KB on the stack.
  result_.sequence = stats_.epochs;
  result_.week = week;
  result_.tow_s = tow_s;
  result_.leap_s = 0;
  result_.leap_s_valid = false;
  result_.clock_reset = false;
  result_.rawx_version = 0;
  result_.meas.clear();
  result_.dropped_measurements = 0;
  result_.receiver = ReceiverFix{};
  result_.receiver_clock = ReceiverClock{};
  result_.sky_view = nullptr;
  pending_ = true;
}

void Engine::on_rawx(const std::uint8_t* payload) {
  if (pending_) emit_pending();
  begin_epoch(rawx_.week, rawx_.rcvTow);
  result_.leap_s = rawx_.leapS;
  result_.leap_s_valid = (rawx_.recStat & 0x01) != 0;
  // GLONASS times are UTC(SU) + 3 h: the receiver's own leap second (when it has one) places
  // them in GPS time, not the decoder's fixed default.
  if (result_.leap_s_valid && rawx_.leapS >= 0 && rawx_.leapS <= 60) nav_decoder_.set_glonass_leap_seconds(rawx_.leapS);
  result_.clock_reset = (rawx_.recStat & 0x02) != 0;
  result_.rawx_version = rawx_.version;
  // Straight into the epoch's table (no RxmRawx copy in between).
  for (std::uint8_t i = 0; i < rawx_.numMeas; ++i) {
    if (result_.meas.size() == kMaxMeasurements) {
      result_.dropped_measurements = static_cast<std::uint16_t>(rawx_.numMeas - i);
      stats_.dropped_measurements += result_.dropped_measurements;
      break;
    }
    ubx::RawxMeas r;
    ubx::decode_rxm_rawx_meas(payload, i, r);
    (void)result_.meas.push_back(measurement_from_rawx(r));
  }
  attach_receiver_fix();
}

void Engine::attach_receiver_fix() {
  // NAV messages that arrived before the RAWX of their own epoch.
  if (have_navpvt_ && matches_pending(navpvt_.iTOW)) {
    result_.receiver = fix_from_navpvt(navpvt_);
  } else if (have_navsol_ && matches_pending(navsol_.iTOW)) {
    result_.receiver = fix_from_navsol(navsol_);
  }
  if (have_navclock_ && matches_pending(navclock_.iTOW)) {
    result_.receiver_clock = ReceiverClock{true, static_cast<double>(navclock_.clkB),
                                           static_cast<double>(navclock_.clkD)};
  }
  if (have_navsat_ && matches_pending(navsat_.iTOW)) result_.sky_view = &navsat_;
}

Status Engine::process_measurements(std::uint16_t week, double tow_s, Span<const Measurement> meas,
                                    EpochSink& sink) {
  if (!(tow_s >= 0.0 && tow_s <= kSecondsPerWeek) || sink_ != nullptr) return Status::InvalidArgument;
  sink_ = &sink;
  if (pending_) emit_pending();
  begin_epoch(week, tow_s);
  for (const Measurement& m : meas) {
    if (!result_.meas.push_back(m)) {
      ++result_.dropped_measurements;
    } else if (!plausible_pseudorange(m.pseudorange_m)) {  // as RAWX's (a cut or garbled RINEX line)
      result_.meas[result_.meas.size() - 1].pr_valid = false;
    }
  }
  stats_.dropped_measurements += result_.dropped_measurements;
  emit_pending();
  sink_ = nullptr;
  return Status::Ok;
}

void Engine::emit_pending() {
  pending_ = false;
  process_epoch();
  stats_.dropped_sky_satellites += result_.dropped_sky_satellites;
  stats_.dropped_solve_satellites += result_.solution.dropped_satellites;
  stats_.dropped_skymask_points = skymask_.accumulator().dropped_full();
  stats_.thinned_skymask_points = skymask_.accumulator().thinned_full();
  stats_.framer = framer_.stats();  // current for a sink that reads the counters per epoch
  stats_.skymask_motion_resets = skymask_.motion_resets();
  stats_.skymask_clock_resets = skymask_.clock_resets();
  stats_.skymask_time_resets = skymask_.time_resets();
  if (result_.solution.fix) ++stats_.epochs_with_fix;
  ++stats_.epochs;
  if (sink_ != nullptr) sink_->on_epoch(result_);
}

void Engine::process_epoch() {
  position_.process(ephemerides_, result_);  // first fix: residuals and az/el for the features
  if (result_.clock_reset) classify_.reset();
  classify_.classify(result_);
  result_.classify_status = classify_.config().method == classify::Method::Svm && !classify_.has_svm_model()
                                ? Status::InvalidArgument
                                : Status::Ok;
  const solve::PositionConfig& pc = position_.config();
  if (pc.mode == SolverMode::WlsNe && classify_.config().method != classify::Method::None &&
      result_.solution.fix) {
    std::uint16_t excluded = 0, kept = 0;
    std::uint8_t systems = 0;  // u-blox gnssIds of the LOS satellites the fix used
    std::uint8_t seen[kSatTableGnssIds][kSatTableSvIds] = {};  // count satellites, not signals
    for (std::size_t i = 0; i < result_.meas.size(); ++i) {
      const Measurement& m = result_.meas[i];
      include_[i] = m.label != static_cast<std::int8_t>(Label::Nlos);
      if (!m.used || m.gnss_id >= kSatTableGnssIds || m.sv_id >= kSatTableSvIds || seen[m.gnss_id][m.sv_id])
        continue;
      seen[m.gnss_id][m.sv_id] = 1;
      if (include_[i]) {
        ++kept;
        systems = static_cast<std::uint8_t>(systems | (1u << (m.gnss_id == 5 ? 0 : m.gnss_id)));  // QZSS: GPS clock
      } else {
        ++excluded;
      }
    }
    int clocks = 0;
    for (int b = 0; b < 8; ++b) clocks += (systems >> b) & 1;
    if (excluded > 0 && kept < 4 + clocks) {
      result_.solution.nlos_kept = true;  // no redundant LOS satellite for the unknowns: keep the fix
    } else if (excluded > 0) {
      position_.process(ephemerides_, result_, include_);
      const Solution& s = result_.solution;
      if (s.fix && s.dof >= 1 && s.pdop <= pc.wls_ne_max_pdop) {
        result_.solution.nlos_excluded = excluded;
      } else {  // the LOS satellites alone: no fix, or one that cannot be checked: keep them all
        position_.process(ephemerides_, result_);
        result_.solution.nlos_kept = true;
      }
    }
    result_.solution.mode = SolverMode::WlsNe;
  }
  classify_.label_satellites(result_);
  skymask_.process(result_);
}

}  // namespace skyvis
