// SPDX-License-Identifier: BSD-3-Clause
/// @brief Bindings of skyvis::Engine: feed bytes, get epochs as dicts of numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <tuple>
#include <memory>
#include <vector>

#include "dtypes.hpp"
#include "skymask_params.hpp"
#include "skyvis/engine.hpp"
#include "skyvis/nav/rinex_nav.hpp"
#include "skyvis/nav/satellite_prediction.hpp"
#include "skyvis/ubx/signals.hpp"

namespace skyvis::bindings {

void register_dtypes() {
  PYBIND11_NUMPY_DTYPE(Measurement, pseudorange_m, carrier_phase_cyc, doppler_hz, cn0_dbhz, locktime_s,
                       pr_std_m, cp_std_cyc, do_std_hz, azimuth_deg, elevation_deg, residual_m, weight,
                       residual_norm, pr_rate_consistency_m_s, nlos_score, gnss_id, sv_id, sig_id, freq_id, pr_valid, cp_valid, half_cyc, sub_half_cyc, label,
                       used, tracked);
  PYBIND11_NUMPY_DTYPE(SatelliteRow, azimuth_deg, elevation_deg, cn0_dbhz, residual_m, weight, nlos_score, meas_index,
                       gnss_id, sv_id, label, tracked, used, has_ephemeris, in_skymask);
  PYBIND11_NUMPY_DTYPE(nav::SatellitePrediction, pos_m, vel_m_s, range_m, range_rate_m_s, clock_bias_s,
                       clock_drift_s_s, azimuth_deg, elevation_deg, iono_m, iono_ref_freq_hz, tropo_m,
                       group_delay_primary_s, gnss_id,
                       sv_id, glonass_channel);
  PYBIND11_NUMPY_DTYPE(ubx::NavSatSv, gnssId, svId, cno, elev, azim, prRes, flags);
  PYBIND11_NUMPY_DTYPE(ubx::RawxMeas, prMes, cpMes, doMes, gnssId, svId, sigId, freqId, locktime, cno,
                       prStdev, cpStdev, doStdev, trkStat);
}

py::dict receiver_fix_dict(const ReceiverFix& f) {
  py::dict d;
  d["source"] = f.source == ReceiverFix::Source::NavPvt ? "NAV-PVT" : "NAV-SOL";
  d["fix_type"] = f.fix_type;
  d["fix_ok"] = f.fix_ok;
  d["num_sv"] = f.num_sv;
  d["itow_ms"] = f.iTOW_ms;
  d["lat_deg"] = f.lat_deg;
  d["lon_deg"] = f.lon_deg;
  d["height_m"] = f.height_m;
  d["ecef_m"] = py::make_tuple(f.ecef_m[0], f.ecef_m[1], f.ecef_m[2]);
  d["h_acc_m"] = f.h_acc_m;
  d["v_acc_m"] = f.v_acc_m;
  d["pdop"] = f.pdop;
  return d;
}

py::dict nav_stats_dict(const nav::NavStats& n) {
  static constexpr const char* kNames[nav::kNumNavSystems] = {"GPS", "QZSS", "Galileo", "BeiDou", "GLONASS"};
  py::dict d;
  for (std::size_t i = 0; i < nav::kNumNavSystems; ++i) {
    const nav::NavSystemCounters& c = n.system[i];
    py::dict e;
    e["subframes"] = c.subframes;
    e["unsupported"] = c.unsupported;
    e["parity_failures"] = c.parity_failures;
    e["malformed"] = c.malformed;
    e["over_capacity"] = c.over_capacity;
    e["ephemerides_decoded"] = c.ephemerides_decoded;
    e["ephemerides_stored"] = c.ephemerides_stored;
    d[kNames[i]] = e;
  }
  return d;
}

py::dict stats_dict(const EngineStats& s) {
  py::dict d;
  d["bytes_in"] = s.framer.bytes_in;
  d["bytes_skipped"] = s.framer.bytes_skipped;
  d["frames"] = s.framer.frames;
  d["bad_checksum"] = s.framer.bad_checksum;
  d["oversize"] = s.framer.oversize;
  d["truncated"] = s.framer.truncated;
  d["nmea_sentences"] = s.framer.nmea_sentences;
  d["rtcm3_frames"] = s.framer.rtcm3_frames;
  d["undecoded_frames"] = s.undecoded_frames;
  d["malformed_payloads"] = s.malformed_payloads;
  d["other_message_types"] = s.other_message_types;
  d["epochs"] = s.epochs;
  d["dropped_measurements"] = s.dropped_measurements;
  d["dropped_navsat_svs"] = s.dropped_navsat_svs;
  d["dropped_monver_extensions"] = s.dropped_monver_extensions;
  d["dropped_sfrbx"] = s.dropped_sfrbx;
  d["dropped_sky_satellites"] = s.dropped_sky_satellites;
  d["dropped_solve_satellites"] = s.dropped_solve_satellites;
  d["dropped_skymask_points"] = s.dropped_skymask_points;
  d["thinned_skymask_points"] = s.thinned_skymask_points;
  py::dict resets;
  resets["motion"] = s.skymask_motion_resets;
  resets["clock"] = s.skymask_clock_resets;
  resets["time"] = s.skymask_time_resets;
  d["skymask_window_resets"] = resets;
  d["epochs_with_fix"] = s.epochs_with_fix;
  py::list messages;
  for (const MessageCount& m : s.messages) {
    const char* name = ubx::message_name(m.msg_class, m.msg_id);
    messages.append(py::make_tuple(m.msg_class, m.msg_id, name ? py::object(py::str(name)) : py::object(py::none()), m.count));
  }
  d["messages"] = messages;
  return d;
}

py::dict mon_ver_dict(const ubx::MonVer& v) {
  py::dict d;
  d["swVersion"] = v.swVersion;
  d["hwVersion"] = v.hwVersion;
  py::list ext;
  for (const auto& e : v.extension) ext.append(py::str(e.text));
  d["extension"] = ext;
  return d;
}

namespace {

// Collects epochs while the GIL is released; converted to Python afterwards.
/// Copies every epoch and its NAV-SAT (EpochResult::sky_view points into the engine and is
/// valid only during on_epoch).
struct CollectingSink final : EpochSink {
  struct Collected {
    std::unique_ptr<EpochResult> epoch;
    std::unique_ptr<ubx::NavSat> sky_view;
  };
  std::vector<Collected> epochs;
  void on_epoch(const EpochResult& e) override {
    Collected c{std::make_unique<EpochResult>(e), nullptr};
    if (e.sky_view != nullptr) c.sky_view = std::make_unique<ubx::NavSat>(*e.sky_view);
    c.epoch->sky_view = c.sky_view.get();
    epochs.push_back(std::move(c));
  }
};

py::dict solution_dict(const Solution& s) {
  py::dict d;
  d["fix"] = s.fix;
  d["status"] = static_cast<int>(s.status);
  d["reason"] = s.fix ? py::object(py::none()) : py::object(py::str(fix_status_text(s.status)));
  d["mode"] = s.mode == SolverMode::Ls ? "ls" : s.mode == SolverMode::WlsNe ? "wls-ne" : "wls";
  d["nlos_excluded"] = s.nlos_excluded;
  d["nlos_kept"] = s.nlos_kept;
  d["approximate_position"] = s.approximate_position;
  d["held_position"] = s.held_position;
  d["geometry_valid"] = s.geometry_valid;
  d["geometry_ecef_m"] = py::make_tuple(s.geometry_ecef_m[0], s.geometry_ecef_m[1], s.geometry_ecef_m[2]);
  d["lat_deg"] = s.lat_deg;
  d["lon_deg"] = s.lon_deg;
  d["height_m"] = s.height_m;
  d["ecef_m"] = py::make_tuple(s.ecef_m[0], s.ecef_m[1], s.ecef_m[2]);
  py::dict clocks;
  for (std::size_t i = 0; i < kMaxClockSystems; ++i) {
    if (s.clock_systems_used & (1u << i)) clocks[clock_system_name(static_cast<std::uint8_t>(i))] = s.clock_bias_m[i];
  }
  d["clock_bias_m"] = clocks;
  d["nsat_used"] = s.nsat_used;
  d["candidates"] = s.candidates;
  d["no_ephemeris"] = s.no_ephemeris;
  d["dropped_satellites"] = s.dropped_satellites;
  d["pdop"] = s.pdop;
  d["hdop"] = s.hdop;
  d["vdop"] = s.vdop;
  d["gdop"] = s.gdop;
  d["residual_rms_m"] = s.residual_rms_m;
  d["chi2"] = s.chi2;
  d["dof"] = s.dof;
  d["raim_tested"] = s.raim_tested;
  d["raim_passed"] = s.raim_passed;
  d["raim_excluded"] = s.raim_excluded;
  d["iterations"] = s.iterations;
  return d;
}

py::dict epoch_dict(const EpochResult& e) {
  py::dict d;
  d["sequence"] = e.sequence;
  d["week"] = e.week;
  d["tow"] = e.tow_s;
  d["leap_s"] = e.leap_s;
  d["leap_s_valid"] = e.leap_s_valid;
  d["clock_reset"] = e.clock_reset;
  d["rawx_version"] = e.rawx_version;
  d["meas"] = to_array(e.meas.data(), e.meas.size());
  d["dropped_measurements"] = e.dropped_measurements;
  d["solution"] = solution_dict(e.solution);
  d["sats"] = to_array(e.sats.data(), e.sats.size());
  d["dropped_sky_satellites"] = e.dropped_sky_satellites;
  d["receiver"] = e.receiver.source == ReceiverFix::Source::None ? py::object(py::none())
                                                                  : py::object(receiver_fix_dict(e.receiver));
  if (e.receiver_clock.valid) {
    py::dict c;
    c["bias_ns"] = e.receiver_clock.bias_ns;
    c["drift_ns_s"] = e.receiver_clock.drift_ns_s;
    d["receiver_clock"] = c;
  } else {
    d["receiver_clock"] = py::none();
  }
  const skymask::SkymaskOutput& sk = e.skymask;
  if (sk.valid) {
    py::array_t<float> mask(static_cast<py::ssize_t>(kSkymaskBins));
    std::copy(sk.mask_deg, sk.mask_deg + kSkymaskBins, mask.mutable_data());
    d["skymask"] = mask;
    d["sky_visibility"] = sk.sky_visibility;
  } else {
    d["skymask"] = py::none();
    d["sky_visibility"] = py::none();
  }
  py::dict info;
  info["method"] = skymask::method_name(sk.method);
  info["status"] = status_name(sk.status);
  info["points"] = sk.points;
  info["los_points"] = sk.los_points;
  info["epoch_points"] = sk.epoch_points;
  info["side_points"] = sk.side_points;
  info["uncertain_labels"] = sk.uncertain_labels;
  info["dropped_points"] = sk.dropped_points;
  info["sky_default"] = sk.sky_default;
  info["inconsistent_points"] = sk.inconsistent_points;
  info["window_reset"] = sk.window_reset;
  d["skymask_info"] = info;
  d["sky_view"] = e.sky_view != nullptr ? py::object(to_array(e.sky_view->svs.data(), e.sky_view->svs.size()))
                                        : py::object(py::none());
  return d;
}

/// Side input of the skymask stage backed by a Python callable
/// fn(week, tow, rx_ecef_m or None) -> (az_deg, el_deg, los) arrays or None. Called inside
/// feed(), which runs without the GIL, so it takes the GIL. The core is built without
/// exceptions: nothing may unwind through it, so a failure is kept (and the source stops) until
/// take_error() hands it to the caller after feed().
class PySkyPointSource final : public skymask::SkyPointSource {
 public:
  explicit PySkyPointSource(py::function fn) : fn_(std::move(fn)) {}
  void add_points(std::uint16_t week, double tow_s, const double* rx, skymask::Accumulator& into) override {
    py::gil_scoped_acquire gil;
    if (failed_) return;
    try {
      add(week, tow_s, rx, into);
    } catch (py::error_already_set& e) {
      error_ = e.value();  // the exception itself (KeyboardInterrupt too), re-raised after feed()
      failed_ = true;
    } catch (const std::exception& e) {
      error_ = py::str(e.what());
      failed_ = true;
    }
  }
  /// The first failure since the last call: the exception the callable raised, or a message;
  /// None when none.
  py::object take_error() {
    py::object e = error_;
    error_ = py::none();
    failed_ = false;
    return e;
  }

 private:
  void add(std::uint16_t week, double tow_s, const double* rx, skymask::Accumulator& into) {
    py::object pos = rx != nullptr ? py::object(py::make_tuple(rx[0], rx[1], rx[2])) : py::object(py::none());
    py::object got = fn_(week, tow_s, pos);
    if (got.is_none()) return;
    auto t = got.cast<py::tuple>();
    if (t.size() != 3) throw py::value_error("it must return (az_deg, el_deg, los) or None");
    auto az = py::array_t<float, py::array::forcecast>(t[0]);
    auto el = py::array_t<float, py::array::forcecast>(t[1]);
    // los as numbers, so that 0.5 or 7 is refused rather than cast to True (as estimate() does).
    auto los = py::array_t<double, py::array::forcecast>(t[2]);
    if (az.size() != el.size() || az.size() != los.size())
      throw py::value_error("az_deg, el_deg and los differ in length");
    for (py::ssize_t i = 0; i < az.size(); ++i) {
      const double v = los.data()[i];
      if (v != 0.0 && v != 1.0) throw py::value_error("los must be boolean (True = LOS, False = NLOS)");
      skymask::SkyPoint p{az.data()[i], el.data()[i], v == 1.0};
      if (skymask::normalise_points(&p, 1, &p, 1) != Status::Ok)
        throw py::value_error("non-finite or out-of-range azimuth/elevation");
      (void)into.add_point(p);
    }
  }

  py::function fn_;
  py::object error_ = py::none();
  bool failed_ = false;
};

py::list to_list(CollectingSink& sink) {
  py::list out;
  for (const auto& c : sink.epochs) out.append(epoch_dict(*c.epoch));
  return out;
}

}  // namespace

/// A stored ephemeris set for satellite `sv` of u-blox gnssId `gnss` (GLONASS by slot).
bool has_set(const nav::EphemerisStore& store, std::uint8_t gnss, int sv) {
  const auto s = static_cast<std::uint8_t>(sv);
  return gnss == 6 ? store.latest_glonass(s) != nullptr : store.latest(gnss, s) != nullptr;
}

/// True when `from` holds a set for a satellite `to` has none for.
bool adds_satellites(const nav::EphemerisStore& from, const nav::EphemerisStore& to) {
  for (const std::uint8_t gnss : {0, 2, 3, 5, 6})
    for (int sv = 1; sv < 64; ++sv)
      if (has_set(from, gnss, sv) && !has_set(to, gnss, sv)) return true;
  return false;
}

/// Satellites of u-blox gnssId `gnss` with a stored ephemeris set.
int stored_sets(const nav::EphemerisStore& store, std::uint8_t gnss) {
  int n = 0;
  for (int sv = 1; sv < 64; ++sv) n += has_set(store, gnss, sv) ? 1 : 0;
  return n;
}

/// The engine's answer to a call from inside its own epoch processing (a side input's callback).
constexpr const char* kBusy = "the engine is busy with an epoch: not from inside its side-input callback";

void bind_engine(py::module_& m) {
  py::class_<skymask::SvmEstimator>(m, "SkymaskSvmScratch").def(py::init<>());
  py::class_<PySkyPointSource>(m, "SkyPointSource").def("take_error", &PySkyPointSource::take_error);
  py::class_<Engine>(m, "Engine")
      .def(py::init([](bool enabled, int mode, int weighting, double elevation_mask_deg, int systems,
                       bool raim, double raim_alpha, int max_exclusions, bool ionosphere,
                       bool troposphere, int classifier, float cn0_threshold,
                       const std::vector<std::tuple<int, int, float>>& cn0_thresholds, double wls_ne_max_pdop) {
             EngineConfig c;
             if (cn0_thresholds.size() > kMaxCn0Thresholds)
               throw py::value_error("more per-signal C/N0 thresholds than SKYVIS_MAX_CN0_THRESHOLDS");
             c.classify.method = static_cast<classify::Method>(classifier);
             c.classify.cn0_threshold_dbhz = cn0_threshold;
             for (const auto& [g, sig, thr] : cn0_thresholds) {
               classify::Cn0Threshold& t = c.classify.per_signal[c.classify.per_signal_count++];
               t.gnss_id = static_cast<std::uint8_t>(g);
               t.sig_id = static_cast<std::uint8_t>(sig);
               t.threshold_dbhz = thr;
             }
             solve::PositionConfig& p = c.position;
             p.enabled = enabled;
             p.mode = static_cast<SolverMode>(mode);
             p.solver.weighting = weighting == 0 ? solve::Weighting::Elevation : solve::Weighting::Cn0Elevation;
             p.solver.elevation_mask_deg = elevation_mask_deg;
             p.systems = static_cast<std::uint8_t>(systems);
             p.solver.raim = raim;
             p.solver.raim_alpha = raim_alpha;
             p.solver.max_exclusions = max_exclusions;
             p.ionosphere = ionosphere;
             p.troposphere = troposphere;
             p.wls_ne_max_pdop = wls_ne_max_pdop;
             if (!solve::config_valid(p.solver) || !(wls_ne_max_pdop > 0.0))
               throw py::value_error("invalid positioning settings");
             auto engine = std::make_unique<Engine>(c);
             // The checks above are Python's own; the core's are the last word (a classifier
             // setting it refuses would otherwise run on its defaults without a word).
             if (engine->status() != Status::Ok)
               throw py::value_error("the engine refused a positioning or classification setting");
             return engine;
           }),
           py::arg("enabled") = true, py::arg("mode") = 1, py::arg("weighting") = 1,
           py::arg("elevation_mask_deg") = 10.0, py::arg("systems") = solve::kAllSystems,
           py::arg("raim") = true, py::arg("raim_alpha") = 1e-3, py::arg("max_exclusions") = 2,
           py::arg("ionosphere") = true, py::arg("troposphere") = true, py::arg("classifier") = 1,
           py::arg("cn0_threshold") = 35.0f,
           py::arg("cn0_thresholds") = std::vector<std::tuple<int, int, float>>{},
           py::arg("wls_ne_max_pdop") = 10.0)
      .def(
          "set_skymask",
          [](Engine& self, int method, const py::dict& spline, const py::dict& svm, const py::dict& accumulate,
             float label_margin) {
            skymask::SkymaskConfig c;
            c.method = static_cast<skymask::Method>(method);
            c.spline = spline_params(spline);
            c.svm = svm_params(svm);
            c.accumulate = accumulator_params(accumulate);
            c.label_margin = label_margin;
            if (self.set_skymask_config(c) != Status::Ok) {
              throw py::value_error("invalid skymask accumulator parameters or label margin");
            }
          },
          py::arg("method"), py::arg("spline"), py::arg("svm"), py::arg("accumulate"),
          py::arg("label_margin") = std::numeric_limits<float>::quiet_NaN(),
          "Skymask stage settings (method 0 off, 1 spline, 2 svm, 3 combined; parameter dicts as "
          "skyvis.skymask's defaults; label_margin NaN: the classifier's).")
      .def_property_readonly(
          "skymask_label_margin", [](const Engine& self) { return self.skymask_config().label_margin; },
          "The skymask stage's label margin in effect (the classifier's score units).")
      .def(
          "set_skymask_svm_scratch", [](Engine& self, skymask::SvmEstimator* est) { self.set_skymask_svm_estimator(est); },
          py::arg("scratch").none(true), py::keep_alive<1, 2>(),
          "Scratch of the SVM skymask method (SkymaskSvmScratch); the engine keeps it alive.")
      .def(
          "set_sky_point_source",
          [](Engine& self, py::object fn) {
            if (fn.is_none()) {
              self.set_sky_point_source(nullptr);
              return py::object(py::none());
            }
            auto src = std::make_unique<PySkyPointSource>(fn.cast<py::function>());
            self.set_sky_point_source(src.get());
            return py::cast(std::move(src));  // kept alive with the engine (keep_alive<1, 0>)
          },
          py::arg("fn").none(true), py::keep_alive<1, 0>(),
          "Side input of extra sky points per epoch (see PySkyPointSource).")
      .def(
          "set_svm_model",
          [](Engine& self, const std::string& text) {
            auto file = std::make_unique<classify::SvmModelFile>();
            classify::SvmParseError why;
            Status st = classify::parse_svm_model(text.data(), text.size(), *file, why);
            if (st == Status::Ok) st = self.set_svm_model(*file, why);
            if (st != Status::Ok) {
              const std::string where = why.line > 0 ? "line " + std::to_string(why.line) + ": " : "";
              throw py::value_error(where + why.message);
            }
          },
          py::arg("text"), "Install the SVM model (text of a skyvis-svm file); ValueError says what is wrong.")
      .def(
          "process_measurements",
          [](Engine& self, std::uint16_t week, double tow, py::array_t<Measurement, py::array::c_style> rows) {
            CollectingSink sink;
            if (!(tow >= 0.0 && tow <= 604800.0)) throw py::value_error("tow must be a time of week in [0, 604800] s");
            if (self.process_measurements(week, tow, Span<const Measurement>(rows.data(), static_cast<std::size_t>(rows.size())),
                                          sink) != Status::Ok)
              throw py::value_error(kBusy);
            return to_list(sink);
          },
          py::arg("week"), py::arg("tow"), py::arg("meas"),
          "Run one epoch of measurement rows (measurement dtype) through the stages.")
      .def(
          "copy_ephemerides_from",
          [](Engine& self, const Engine& other, bool missing_only) {
            if (missing_only) self.ephemerides().copy_missing_sets_from(other.ephemerides());
            else self.ephemerides().copy_sets_from(other.ephemerides());
          },
          py::arg("other"), py::arg("missing_only") = false,
          "Take the ephemerides and broadcast parameters another engine has decoded (missing_only: "
          "only for satellites and parameters this engine has none of).")
      .def(
          "load_rinex_nav",
          [](Engine& self, const std::string& path, int centre_week, double centre_tow, bool fallback) {
            static constexpr const char* kNames[nav::kNumNavSystems] = {"GPS", "QZSS", "Galileo", "BeiDou", "GLONASS"};
            const auto check = [&path](Status s, const nav::RinexNavStats& st) {
              if (s == Status::InvalidArgument && st.lines == 0) throw py::value_error("cannot open " + path);
              if (s == Status::UnsupportedVersion) throw py::value_error(path + ": not a RINEX 3 navigation file");
              if (s != Status::Ok) throw py::value_error(path + ": no END OF HEADER (not a RINEX navigation file?)");
            };
            nav::RinexNavStats st;
            nav::RinexNavOptions opt;
            opt.centre = nav::GpsTime{centre_week, centre_tow};
            py::dict d;
            if (!fallback) {
              check(nav::load_rinex_nav_file(path.c_str(), self.ephemerides(), &st, opt), st);
              for (std::size_t i = 0; i < nav::kNumNavSystems; ++i) d[kNames[i]] = st.system[i].stored;
              d["malformed"] = st.malformed;
              d["first_error_line"] = st.first_error_line;
              // Another day's file (nothing within kSameDay_s of the centre) gives nothing.
              d["same_day"] = centre_week == 0 || st.nearest_toe_s <= nav::kSameDay_s;
              return d;
            }
            // Fallback (after every file's own window): a satellite still without a set takes
            // one within its age limit, less the 10-min reload step, from the narrowest ring
            // that has one (twelfths of the limit: 29 min for BeiDou, 9 min for GPS), so the
            // nearest set to within a ring, not the newest (quarters had let a BeiDou set 3.9 h
            // away win over one 2.9 h away, where RTKLIB takes the nearest); a short log's
            // convbin file holds only the sets it heard.
            const nav::EphemerisLimits lim;
            const double limit[nav::kNumNavSystems] = {lim.gps_min_half_fit_s, lim.qzss_min_half_fit_s,
                                                       lim.galileo_max_age_s, lim.beidou_max_age_s,
                                                       lim.glonass_max_age_s};
            static constexpr std::uint8_t kGnss[nav::kNumNavSystems] = {0, 5, 2, 3, 6};  // NavSystem order
            const auto count = [](const nav::EphemerisStore& e, std::size_t sys) { return stored_sets(e, kGnss[sys]); };
            int before[nav::kNumNavSystems];
            for (std::size_t i = 0; i < nav::kNumNavSystems; ++i) before[i] = count(self.ephemerides(), i);
            auto widest = std::make_unique<nav::EphemerisStore>(), scratch = std::make_unique<nav::EphemerisStore>();
            constexpr int kRings = 12;
            const auto load_ring = [&](int k, nav::EphemerisStore& into) {
              nav::RinexNavOptions ring = opt;
              for (std::size_t i = 0; i < nav::kNumNavSystems; ++i)
                ring.half_width_s[i] = std::max(0.0, limit[i] - 600.0) * k / kRings;
              into.clear();
              check(nav::load_rinex_nav_file(path.c_str(), into, &st, ring), st);
            };
            load_ring(kRings, *widest);  // what the fallback could fill at all: often nothing
            for (int k = 1; k <= kRings && adds_satellites(*widest, self.ephemerides()); ++k) {
              load_ring(k, *scratch);
              self.ephemerides().copy_missing_sets_from(*scratch);
            }
            for (std::size_t i = 0; i < nav::kNumNavSystems; ++i) d[kNames[i]] = count(self.ephemerides(), i) - before[i];
            d["malformed"] = 0;  // counted by the window pass over the same file
            d["first_error_line"] = 0;
            d["same_day"] = st.nearest_toe_s <= nav::kSameDay_s;
            return d;
          },
          py::arg("path"), py::arg("centre_week") = 0, py::arg("centre_tow") = 0.0, py::arg("fallback") = false,
          "Load a RINEX 3 navigation file into the ephemeris store (with centre_week > 0 only the sets "
          "nearest that time; fallback: only for satellites still without a set, within their age "
          "limits); counts per system.")
      .def(
          "predict_satellites",
          [](const Engine& self, int week, double tow, std::array<double, 3> rx, int systems) {
            std::vector<nav::SatellitePrediction> rows;
            static constexpr std::pair<std::uint8_t, std::size_t> kSystems[] = {
                {0, kMaxGpsSats}, {2, kMaxGalileoSats}, {3, kMaxBeidouSats}, {5, kMaxQzssSats}, {6, kMaxGlonassSats}};
            const nav::GpsTime t{week, tow};
            for (const auto& [g, n] : kSystems) {
              if ((systems & (1 << g)) == 0) continue;
              for (std::size_t sv = 1; sv <= n; ++sv) {
                nav::SatellitePrediction p;
                if (nav::predict_satellite(self.ephemerides(), g, static_cast<std::uint8_t>(sv), t, rx.data(), p)) {
                  rows.push_back(p);
                }
              }
            }
            return to_array(rows.data(), rows.size());
          },
          py::arg("week"), py::arg("tow"), py::arg("rx_ecef_m"), py::arg("systems") = solve::kAllSystems,
          "Every satellite with a usable ephemeris seen from rx_ecef_m at true GPS time (week, tow): "
          "the forward measurement model of the positioning stage, as a structured array.")
      .def("clear_ephemerides", [](Engine& self) { self.ephemerides().clear(); })
      .def("ephemeris_count",
           [](const Engine& self) {
             py::dict d;
             const std::pair<const char*, std::uint8_t> systems[] = {
                 {"GPS", 0}, {"Galileo", 2}, {"BeiDou", 3}, {"QZSS", 5}, {"GLONASS", 6}};
             for (const auto& [name, g] : systems) d[name] = stored_sets(self.ephemerides(), g);
             return d;
           })
      .def(
          "feed",
          [](Engine& self, py::buffer data) {
            const py::buffer_info info = data.request();
            CollectingSink sink;
            Status st;
            {
              py::gil_scoped_release release;
              st = self.feed(static_cast<const std::uint8_t*>(info.ptr),
                             static_cast<std::size_t>(info.size * info.itemsize), sink);
            }
            if (st != Status::Ok) throw py::value_error(kBusy);
            return to_list(sink);
          },
          py::arg("data"), "Feed bytes; returns the epochs they complete (list of dicts).")
      .def(
          "flush",
          [](Engine& self) {
            CollectingSink sink;
            if (self.flush(sink) != Status::Ok) throw py::value_error(kBusy);
            return to_list(sink);
          },
          "End of stream: returns the pending epoch, if any.")
      .def(
          "discard_pending",
          [](Engine& self) {
            if (self.discard_pending() != Status::Ok) throw py::value_error(kBusy);
          },
          "Drops an unfinished frame's bytes and the epoch still waiting, uncounted (a stopped stream).")
      .def("stats",
           [](const Engine& self) {
             py::dict d = stats_dict(self.stats());
             d["nav"] = nav_stats_dict(self.ephemerides().stats());
             return d;
           })
      .def("sky_view",
           [](const Engine& self) -> py::object {
             const ubx::NavSat* s = self.sky_view();
             if (s == nullptr) return py::none();
             return to_array(s->svs.data(), s->svs.size());
           })
      .def("mon_ver", [](const Engine& self) -> py::object {
        const ubx::MonVer* v = self.mon_ver();
        if (v == nullptr) return py::none();
        return mon_ver_dict(*v);
      });

  m.def("measurement_dtype", [] { return py::dtype::of<Measurement>(); });
  m.def("prediction_dtype", [] { return py::dtype::of<nav::SatellitePrediction>(); });
  m.def("satellite_dtype", [] { return py::dtype::of<SatelliteRow>(); });
  m.def("navsat_dtype", [] { return py::dtype::of<ubx::NavSatSv>(); });
  m.def("rawx_dtype", [] { return py::dtype::of<ubx::RawxMeas>(); });
  m.def("signal_name", &ubx::signal_name, py::arg("gnss_id"), py::arg("sig_id"));
  m.def("gnss_name", &ubx::gnss_name, py::arg("gnss_id"));
  m.def("carrier_frequency_hz", &ubx::carrier_frequency_hz, py::arg("gnss_id"), py::arg("sig_id"),
        py::arg("freq_id"));
  m.def("message_name", [](std::uint8_t c, std::uint8_t i) -> py::object {
    const char* n = ubx::message_name(c, i);
    return n ? py::object(py::str(n)) : py::object(py::none());
  }, py::arg("msg_class"), py::arg("msg_id"));
}

}  // namespace skyvis::bindings
