// SPDX-License-Identifier: BSD-3-Clause
/// @brief Navigation-message decoders and the ephemeris store, checked field by field against
///        RTKLIB convbin's RINEX 3 navigation output of the same logs (run at test time).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "skyvis/engine.hpp"
#include "skyvis/nav/nav_decoder.hpp"
#include "test_support.hpp"

using skyvis::nav::GlonassEphemeris;
using skyvis::nav::KeplerEphemeris;
using skyvis::nav::NavSystem;
using skyvis::test::Bytes;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct NullEpochs final : skyvis::EpochSink {
  void on_epoch(const skyvis::EpochResult&) override {}
};

/// Forwards subframes to a NavDecoder and keeps a copy of every set the store accepts as new,
/// so the test sees the whole history, not just the two sets the store keeps per satellite.
struct Recorder final : skyvis::SubframeSink {
  explicit Recorder(skyvis::nav::NavDecoder& d) : dec(d) {}
  void on_subframe(const skyvis::ubx::RxmSfrbx& sf) override {
    NavSystem sys;
    const bool known = skyvis::nav::nav_system_of(sf.gnssId, sys);
    const std::uint32_t before = known ? dec.store().stats()[sys].ephemerides_stored : 0;
    (void)dec.decode(sf);
    if (!known || dec.store().stats()[sys].ephemerides_stored == before) return;
    if (sys == NavSystem::Glonass) {
      glo.push_back(*dec.store().latest_glonass(sf.svId));
    } else {
      kepler.push_back(*dec.store().latest(sf.gnssId, sf.svId));
    }
  }
  skyvis::nav::NavDecoder& dec;
  std::vector<KeplerEphemeris> kepler;
  std::vector<GlonassEphemeris> glo;
};

struct Run {
  std::unique_ptr<skyvis::nav::EphemerisStore> store = std::make_unique<skyvis::nav::EphemerisStore>();
  std::vector<KeplerEphemeris> kepler;
  std::vector<GlonassEphemeris> glo;
  const skyvis::nav::NavSystemCounters& count(NavSystem s) const { return store->stats()[s]; }
  std::size_t kepler_count(std::uint8_t gnss_id) const {
    std::size_t n = 0;
    for (const auto& e : kepler) n += e.gnss_id == gnss_id ? 1 : 0;
    return n;
  }
};

Run run_bytes(const Bytes& d) {
  Run r;
  auto decoder = std::make_unique<skyvis::nav::NavDecoder>(*r.store);
  Recorder rec(*decoder);
  auto engine = std::make_unique<skyvis::Engine>();
  engine->set_subframe_sink(&rec);
  NullEpochs sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  r.kepler = rec.kepler;
  r.glo = rec.glo;
  return r;
}

Run run_log(const std::string& path) {
  Bytes d;
  REQUIRE(skyvis::test::read_file(path, d));
  return run_bytes(d);
}

// ---------------------------------------------------------------- RINEX 3 navigation reader

struct RinexRecord {
  char sys = 0;
  int prn = 0;
  int ep[6] = {0, 0, 0, 0, 0, 0};  ///< epoch y m d h m s (toc; GLONASS: toe in UTC)
  std::vector<double> v;           ///< the broadcast orbit values, in file order after the epoch
};

double field(const std::string& line, std::size_t col) {
  if (line.size() <= col) return 0;
  std::string f = line.substr(col, 19);
  for (char& c : f) {
    if (c == 'D' || c == 'd') c = 'E';
  }
  return std::strtod(f.c_str(), nullptr);
}

std::vector<RinexRecord> read_rinex_nav(const std::string& path) {
  std::vector<RinexRecord> out;
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return out;
  std::vector<std::string> lines;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f) != nullptr) {
    std::string l(buf);
    while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
    lines.push_back(l);
  }
  std::fclose(f);
  std::size_t i = 0;
  while (i < lines.size() && lines[i].find("END OF HEADER") == std::string::npos) ++i;
  for (++i; i < lines.size();) {
    const std::string& l = lines[i];
    if (l.size() < 23 || l[0] == ' ') {
      ++i;
      continue;
    }
    RinexRecord r;
    r.sys = l[0];
    r.prn = std::atoi(l.substr(1, 2).c_str());
    std::istringstream ep(l.substr(4, 19));
    for (int& x : r.ep) ep >> x;
    const std::size_t n_lines = r.sys == 'R' ? 4 : 8;
    for (std::size_t k = 0; k < 3; ++k) r.v.push_back(field(l, 23 + 19 * k));
    for (std::size_t j = 1; j < n_lines && i + j < lines.size(); ++j) {
      for (std::size_t k = 0; k < 4; ++k) r.v.push_back(field(lines[i + j], 4 + 19 * k));
    }
    i += n_lines;
    out.push_back(r);
  }
  return out;
}

/// Days from 1970-01-01 of a civil date (Howard Hinnant's algorithm).
long days_from_civil(int y, int m, int d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

/// Epoch → (week, sow) of a scale whose week 0 began on the given civil date.
void epoch_to_week(const int ep[6], int y0, int m0, int d0, int& week, double& sow) {
  const double s = static_cast<double>(days_from_civil(ep[0], ep[1], ep[2]) - days_from_civil(y0, m0, d0)) * 86400.0 +
                   ep[3] * 3600.0 + ep[4] * 60.0 + ep[5];
  week = static_cast<int>(std::floor(s / 604800.0));
  sow = s - week * 604800.0;
}

/// Equal within RINEX's printed precision: the D19.12 mantissa 0.ddddddddddddD±ee holds 12
/// significant digits, so the printed value is within half a unit of the 12th digit.
bool close12(double ours, double rinex) {
  if (rinex == 0.0) return ours == 0.0;
  const double unit = std::pow(10.0, std::floor(std::log10(std::fabs(rinex))) + 1.0 - 12.0);
  // Ties print either way; the second term covers the rounding of the subtraction itself.
  return std::fabs(ours - rinex) <= 0.5 * unit * (1.0 + 1e-6) + 1e-15 * std::fabs(rinex);
}

std::string fmt17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

#define CHECK_FIELD(name, ours, rinex)                                  \
  do {                                                                  \
    INFO(name << ": ours " << fmt17(ours) << " rinex " << fmt17(rinex)); \
    CHECK(close12((ours), (rinex)));                                    \
  } while (0)

/// RTKLIB's RINEX "SV accuracy" for a GPS URA / BDS URAI index (IS-GPS-200 §20.3.3.3.1.3).
double ura_m(int index) {
  static const double table[16] = {2.0, 2.8, 4.0, 5.7, 8.0, 11.3, 16.0, 32.0,
                                   64.0, 128.0, 256.0, 512.0, 1024.0, 2048.0, 4096.0, 8192.0};
  return index >= 0 && index < 16 ? table[index] : 0.0;
}

void compare_kepler(const RinexRecord& r, const KeplerEphemeris& e) {
  INFO(r.sys << int(r.prn) << " toe " << e.toe_s << " iode " << e.iode);
  const std::vector<double>& v = r.v;
  REQUIRE(v.size() >= 31);
  int toc_week;
  double toc_sow;
  if (r.sys == 'C') {
    epoch_to_week(r.ep, 2006, 1, 1, toc_week, toc_sow);  // BDT
  } else {
    epoch_to_week(r.ep, 1980, 1, 6, toc_week, toc_sow);  // GPST
  }
  CHECK(e.toc_week == toc_week);
  CHECK(e.toc_s == toc_sow);
  CHECK_FIELD("af0", e.af0, v[0]);
  CHECK_FIELD("af1", e.af1, v[1]);
  CHECK_FIELD("af2", e.af2, v[2]);
  CHECK(e.iode == static_cast<int>(v[3]));
  CHECK_FIELD("Crs", e.Crs, v[4]);
  CHECK_FIELD("deltaN", e.deltaN, v[5]);
  CHECK_FIELD("M0", e.M0, v[6]);
  CHECK_FIELD("Cuc", e.Cuc, v[7]);
  CHECK_FIELD("e", e.e, v[8]);
  CHECK_FIELD("Cus", e.Cus, v[9]);
  CHECK_FIELD("sqrtA", e.sqrtA, v[10]);
  CHECK(e.toe_s == v[11]);
  CHECK_FIELD("Cic", e.Cic, v[12]);
  CHECK_FIELD("OMEGA0", e.OMEGA0, v[13]);
  CHECK_FIELD("Cis", e.Cis, v[14]);
  CHECK_FIELD("i0", e.i0, v[15]);
  CHECK_FIELD("Crc", e.Crc, v[16]);
  CHECK_FIELD("omega", e.omega, v[17]);
  CHECK_FIELD("OMEGADOT", e.OMEGADOT, v[18]);
  CHECK_FIELD("IDOT", e.IDOT, v[19]);
  CHECK(e.week == static_cast<int>(v[21]));
  CHECK(ura_m(e.accuracy_index) == v[23]);
  CHECK(e.health == static_cast<int>(v[24]));
  CHECK_FIELD("TGD", e.tgd_s[0], v[25]);
  if (r.sys == 'C') {
    CHECK_FIELD("TGD2", e.tgd_s[1], v[26]);
    CHECK(e.iodc == static_cast<int>(v[28]));  // AODC
  } else {
    CHECK(e.iodc == static_cast<int>(v[26]));
    // RTKLIB writes 4 for fit flag 0 and 0 for fit flag 1.
    CHECK(v[28] == (e.fit_interval_h == 4.0 ? 4.0 : 0.0));
  }
}

void compare_glonass(const RinexRecord& r, const GlonassEphemeris& e, int leap_s) {
  INFO("R" << r.prn << " tb " << e.tb);
  const std::vector<double>& v = r.v;
  REQUIRE(v.size() >= 15);
  CHECK_FIELD("-tau_n", -e.tau_n_s, v[0]);
  CHECK_FIELD("gamma_n", e.gamma_n, v[1]);
  // RINEX 3 message frame time: seconds of the UTC week.
  double tof_utc = e.tof_s - leap_s;
  if (tof_utc < 0) tof_utc += 604800.0;
  // convbin reports the frame in which RTKLIB first completed the set; we may have completed
  // it from an earlier, equally valid frame (30 s each).
  CHECK(tof_utc <= v[2]);
  CHECK(v[2] - tof_utc <= 60.0);
  CHECK(std::fmod(v[2] - tof_utc, 30.0) == 0.0);
  for (int k = 0; k < 3; ++k) {
    // Compared in the file's units (km, km/s, km/s^2), where the 12 digits were printed.
    CHECK_FIELD("pos", e.pos_m[k] / 1e3, v[3 + 4 * k]);
    CHECK_FIELD("vel", e.vel_m_s[k] / 1e3, v[4 + 4 * k]);
    CHECK_FIELD("acc", e.acc_m_s2[k] / 1e3, v[5 + 4 * k]);
  }
  CHECK(((e.Bn >> 2) & 1) == static_cast<int>(v[6]));  // RTKLIB writes the MSB of Bn (ICD: the only bit users judge)
  CHECK(e.freq_num == static_cast<int>(v[10]));
  CHECK(e.age_days == static_cast<int>(v[14]));
}

struct ConvbinOutput {
  bool ran = false;
  std::vector<RinexRecord> records;
};

/// Runs Debian's RTKLIB convbin on `log` into a fresh temp directory.
ConvbinOutput run_convbin(const std::string& log) {
  ConvbinOutput out;
  if (std::system("command -v convbin > /dev/null 2>&1") != 0) return out;
  char dir[] = "/tmp/skyvis_nav_XXXXXX";
  if (mkdtemp(dir) == nullptr) return out;
  const std::string nav = std::string(dir) + "/out.nav";
  const std::string cmd = "convbin -r ubx -v 3.04 -od -os -oi -ot -ol -d " + std::string(dir) + " -o " + dir +
                          "/out.obs -n " + nav + " '" + log + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return out;
  out.records = read_rinex_nav(nav);
  out.ran = true;
  std::system(("rm -rf '" + std::string(dir) + "'").c_str());
  return out;
}

/// Checks every convbin record against the decoded history; returns the per-system counts.
void check_against_convbin(const std::string& log, const Run& run, std::map<char, int>& convbin_counts) {
  const ConvbinOutput cb = run_convbin(log);
  REQUIRE(cb.ran);
  for (const RinexRecord& r : cb.records) {
    ++convbin_counts[r.sys];
    if (r.sys == 'G' || r.sys == 'C') {
      const std::uint8_t gnss = r.sys == 'G' ? 0 : 3;
      const KeplerEphemeris* match = nullptr;
      for (const auto& e : run.kepler) {
        if (e.gnss_id == gnss && e.sv_id == r.prn && e.iode == static_cast<int>(r.v[3]) && e.toe_s == r.v[11] &&
            e.week == static_cast<int>(r.v[21])) {
          match = &e;
        }
      }
      INFO(r.sys << int(r.prn) << " toe " << r.v[11]);
      REQUIRE(match != nullptr);
      compare_kepler(r, *match);
    } else if (r.sys == 'R') {
      int week;
      double sow;
      epoch_to_week(r.ep, 1980, 1, 6, week, sow);  // UTC epoch on the GPS week grid
      sow += 18;
      const GlonassEphemeris* match = nullptr;
      for (const auto& e : run.glo) {
        if (e.sv_id == r.prn && e.week == week && e.toe_s == sow) match = &e;
      }
      INFO("R" << r.prn << " toe " << sow);
      REQUIRE(match != nullptr);
      compare_glonass(r, *match, 18);
    }
  }
}

bool have_convbin_and_log(const std::string& path) {
  if (!skyvis::test::exists(path)) {
    MESSAGE("skipped: " << path << " absent");
    return false;
  }
  if (std::system("command -v convbin > /dev/null 2>&1") != 0) {
    MESSAGE("skipped: RTKLIB convbin not installed");
    return false;
  }
  return true;
}

}  // namespace

TEST_CASE("sfrbx_only_3h_matches_convbin_gps_bds") {
  const std::string log = skyvis::test::shared_ubx("f9p_sfrbx_only_3h.ubx");
  if (!have_convbin_and_log(log)) return;
  const Run run = run_log(log);
  std::map<char, int> cb;
  check_against_convbin(log, run, cb);
  MESSAGE("3h log: GPS ours " << run.kepler_count(0) << " / convbin " << cb['G'] << ", BDS ours "
                               << run.kepler_count(3) << " / convbin " << cb['C'] << ", Galileo ours "
                               << run.kepler_count(2));
  CHECK(cb['G'] == 19);
  CHECK(cb['C'] == 23);
  CHECK(run.count(NavSystem::Gps).parity_failures == 0);
  CHECK(run.count(NavSystem::BeiDou).parity_failures == 0);
  CHECK(run.count(NavSystem::Galileo).parity_failures == 0);
  CHECK(run.count(NavSystem::Gps).malformed == 0);
  CHECK(run.count(NavSystem::BeiDou).malformed == 0);
  // Ionosphere and UTC parameters against the convbin header (GPSA/GPSB/BDSA/BDSB lines).
  const auto& kg = run.store->klobuchar_gps();
  REQUIRE(kg.valid);
  CHECK(kg.alpha[0] == doctest::Approx(0.1583e-07).epsilon(1e-3));
  CHECK(kg.beta[2] == doctest::Approx(-0.1966e+06).epsilon(1e-3));
  const auto& kb = run.store->klobuchar_bds();
  REQUIRE(kb.valid);
  CHECK(kb.alpha[0] == doctest::Approx(0.2421e-07).epsilon(1e-3));
  CHECK(kb.beta[3] == doctest::Approx(-0.3801e+07).epsilon(1e-3));
  const auto& u = run.store->utc_gps();
  REQUIRE(u.valid);
  CHECK(u.A0 == doctest::Approx(-0.1862645149e-08).epsilon(1e-9));
  CHECK(u.tot == 147456);
  CHECK(u.dtLS == 18);
  CHECK(u.dtLSF == 18);
  CHECK(u.DN == 7);
}

TEST_CASE("multignss_75s_matches_convbin_gps_bds_glonass") {
  const std::string log = skyvis::test::bundled_log();
  if (!have_convbin_and_log(log)) return;
  const Run run = run_log(log);
  std::map<char, int> cb;
  check_against_convbin(log, run, cb);
  MESSAGE("75s log: GPS ours " << run.kepler_count(0) << " / convbin " << cb['G'] << ", BDS ours "
                                << run.kepler_count(3) << " / convbin " << cb['C'] << ", GLONASS ours "
                                << run.glo.size() << " / convbin " << cb['R'] << ", Galileo ours "
                                << run.kepler_count(2));
  for (NavSystem s : {NavSystem::Gps, NavSystem::Galileo, NavSystem::BeiDou, NavSystem::Glonass}) {
    CHECK(run.count(s).parity_failures == 0);
  }
  const auto& u = run.store->utc_gps();
  REQUIRE(u.valid);
  CHECK(u.tot == 319488);
  CHECK(u.WNt == 2414);
  // WNLSF is broadcast modulo 256 (here 137: the 2017-01-01 leap second, week 1929). Long after
  // the event it is ambiguous; convbin's 2295 is just as arbitrary. Ours is the latest past week.
  CHECK(u.WNLSF % 256 == 137);
  CHECK(u.WNLSF <= 2414);
  CHECK(u.WNLSF > 2414 - 256);
}

TEST_CASE("glonass_300s_matches_convbin") {
  const std::string log = skyvis::test::shared_ubx("spg510_glonass_navsat_300s.ubx");
  if (!have_convbin_and_log(log)) return;
  const Run run = run_log(log);
  std::map<char, int> cb;
  check_against_convbin(log, run, cb);
  MESSAGE("GLONASS 300s log: ours " << run.glo.size() << " / convbin " << cb['R']);
  CHECK(cb['R'] == 4);
  CHECK(run.count(NavSystem::Glonass).parity_failures == 0);
}

TEST_CASE("galileo_orbits_are_sane_on_3h_log") {
  // Debian's convbin does not decode this firmware's Galileo pages: check physics instead.
  const std::string log = skyvis::test::shared_ubx("f9p_sfrbx_only_3h.ubx");
  if (!skyvis::test::exists(log)) {
    MESSAGE("skipped: ../shared/data absent");
    return;
  }
  const Run run = run_log(log);
  std::set<int> sats;
  for (const auto& e : run.kepler) {
    if (e.gnss_id != 2) continue;
    INFO("E" << int(e.sv_id) << " IODnav " << e.iode);
    sats.insert(e.sv_id);
    const double a_m = e.sqrtA * e.sqrtA;
    CHECK(std::fabs(a_m - 29600e3) < 200e3);
    CHECK(e.e < 0.03);
    CHECK(std::fabs(e.i0 * 180.0 / kPi - 56.0) < 2.0);
    CHECK(std::fabs(e.tgd_s[0]) < 100e-9);
    CHECK(e.week > 1000);  // GST week (2026: ~1390)
  }
  MESSAGE("3h log: " << run.kepler_count(2) << " Galileo ephemerides from " << sats.size() << " satellites");
  CHECK(sats.size() >= 8);
  CHECK(run.count(NavSystem::Galileo).parity_failures == 0);
  CHECK(run.count(NavSystem::Galileo).malformed == 0);
  CHECK(run.store->nequick().valid);
  CHECK(run.store->nequick().ai[0] > 0.0);
  CHECK(run.store->utc_galileo().valid);
  CHECK(run.store->utc_galileo().dtLS == 18);
}

TEST_CASE("corrupted_words_are_rejected_counted_and_never_stored") {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  const Run clean = run_log(skyvis::test::bundled_log());
  REQUIRE(clean.count(NavSystem::Gps).parity_failures == 0);

  // Flip one data bit in every third SFRBX and re-frame it with a valid UBX checksum, so only
  // the navigation-message checks can catch it.
  const auto frames = skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload);
  Bytes bad;
  std::map<int, std::uint32_t> corrupted;  // gnssId → subframes damaged
  int n_sfrbx = 0;
  for (const auto& f : frames) {
    Bytes p = f.payload;
    if (f.cls == 0x02 && f.id == 0x13 && p.size() >= 8 + 16 && (n_sfrbx++ % 3) == 0) {
      const int gnss = p[0];
      const int sig = p[2];
      const bool decoded = (gnss == 0 && sig == 0) || (gnss == 2 && (sig == 1 || sig == 5)) || gnss == 3 ||
                           (gnss == 6 && p[1] != 255);
      // Word 1 (second dwrd), a data bit in every format: GPS HOW, BDS word 2 info, Galileo
      // even-part data, GLONASS string bits 53..22.
      p[8 + 4 * 1 + 2] ^= 0x04;
      if (decoded) ++corrupted[gnss];
    }
    const Bytes fr = skyvis::test::make_frame(f.cls, f.id, p);
    bad.insert(bad.end(), fr.begin(), fr.end());
  }
  const Run run = run_bytes(bad);
  CHECK(run.count(NavSystem::Gps).parity_failures == corrupted[0]);
  CHECK(run.count(NavSystem::Galileo).parity_failures == corrupted[2]);
  CHECK(run.count(NavSystem::BeiDou).parity_failures == corrupted[3]);
  CHECK(run.count(NavSystem::Glonass).parity_failures == corrupted[6]);
  CHECK(corrupted[0] > 0);
  CHECK(corrupted[6] > 0);
  // Whatever was still assembled from the intact subframes is identical to a clean-run set.
  for (const auto& e : run.kepler) {
    bool found = false;
    for (const auto& c : clean.kepler) {
      found = found || (c.gnss_id == e.gnss_id && c.sv_id == e.sv_id && c.iode == e.iode && c.toe_s == e.toe_s &&
                        c.sqrtA == e.sqrtA && c.M0 == e.M0 && c.af0 == e.af0 && c.OMEGA0 == e.OMEGA0 &&
                        c.omega == e.omega && c.i0 == e.i0 && c.e == e.e && c.health == e.health);
    }
    INFO("gnss " << int(e.gnss_id) << " sv " << int(e.sv_id));
    CHECK(found);
  }
  for (const auto& e : run.glo) {
    bool found = false;
    for (const auto& c : clean.glo) {
      found = found || (c.sv_id == e.sv_id && c.toe_s == e.toe_s && c.pos_m[0] == e.pos_m[0] &&
                        c.pos_m[1] == e.pos_m[1] && c.pos_m[2] == e.pos_m[2] && c.tau_n_s == e.tau_n_s &&
                        c.vel_m_s[2] == e.vel_m_s[2]);
    }
    INFO("R" << int(e.sv_id));
    CHECK(found);
  }
}

TEST_CASE("gps_parity_detects_every_single_bit_error") {
  Bytes d;
  REQUIRE(skyvis::test::read_file(skyvis::test::bundled_log(), d));
  int subframes = 0;
  for (const auto& f : skyvis::test::reference_scan(d, skyvis::kMaxUbxPayload)) {
    if (f.cls != 0x02 || f.id != 0x13 || f.payload[0] != 0 || f.payload[2] != 0) continue;
    std::uint32_t w[10];
    for (int i = 0; i < 10; ++i) {
      const std::uint8_t* q = f.payload.data() + 8 + 4 * i;
      w[i] = static_cast<std::uint32_t>(q[0] | (q[1] << 8) | (q[2] << 16)) | (static_cast<std::uint32_t>(q[3]) << 24);
    }
    REQUIRE(skyvis::nav::GpsLnavDecoder::parity_errors(w) == 0);
    for (int i = 0; i < 10; ++i) {
      for (int b = 0; b < 30; ++b) {
        w[i] ^= 1u << b;
        CHECK(skyvis::nav::GpsLnavDecoder::parity_errors(w) > 0);
        w[i] ^= 1u << b;
      }
    }
    ++subframes;
  }
  CHECK(subframes == 40);
}

TEST_CASE("hostile_subframes_are_counted_not_decoded") {
  auto store = std::make_unique<skyvis::nav::EphemerisStore>();
  auto dec = std::make_unique<skyvis::nav::NavDecoder>(*store);
  skyvis::ubx::RxmSfrbx sf;
  for (int g : {0, 2, 3, 5, 6}) {
    const auto gnss = static_cast<std::uint8_t>(g);
    sf.gnssId = gnss;
    sf.svId = 1;
    sf.sigId = static_cast<std::uint8_t>(gnss == 2 ? 1 : 0);
    sf.dwrd.clear();
    CHECK(dec->decode(sf) != skyvis::Status::BadChecksum);  // empty: a length problem, not parity
    for (int i = 0; i < 10; ++i) CHECK(sf.dwrd.push_back(0xFFFFFFFFu));
    (void)dec->decode(sf);
    sf.svId = 200;  // outside every table
    (void)dec->decode(sf);
  }
  sf.gnssId = 1;  // SBAS: ignored, not counted
  CHECK(dec->decode(sf) == skyvis::Status::Ok);
  for (std::size_t s = 0; s < skyvis::nav::kNumNavSystems; ++s) {
    CHECK(store->stats().system[s].ephemerides_stored == 0);
    CHECK(store->stats().system[s].subframes == 3);
  }
  CHECK(store->latest(0, 1) == nullptr);
}

TEST_CASE("store_keeps_issue_of_data_and_selects_by_time") {
  auto store = std::make_unique<skyvis::nav::EphemerisStore>();
  const KeplerEphemeris* out = nullptr;
  CHECK(store->select(0, 5, 2414, 100000.0, out) == skyvis::Status::NoEphemeris);
  CHECK(out == nullptr);
  CHECK(store->select(0, 0, 2414, 100000.0, out) == skyvis::Status::InvalidArgument);
  CHECK(store->select(6, 5, 2414, 100000.0, out) == skyvis::Status::InvalidArgument);

  KeplerEphemeris e;
  e.gnss_id = 0;
  e.sv_id = 5;
  e.week = 2414;
  e.toe_s = 93600.0;
  e.toc_s = 93600.0;
  e.iode = 41;
  e.iodc = 41;
  e.sqrtA = 5153.6;
  e.fit_interval_h = 4.0;
  e.valid = true;
  CHECK(store->update(e) == skyvis::nav::StoreResult::Stored);
  CHECK(store->update(e) == skyvis::nav::StoreResult::Duplicate);
  KeplerEphemeris older = e;
  older.iode = 40;
  older.iodc = 40;
  older.toe_s = 86400.0;
  older.toc_s = 86400.0;
  CHECK(store->update(older) == skyvis::nav::StoreResult::Older);
  // A set dated a week ahead (a wrong week) does not lock the satellite out: the next real
  // broadcast, a week "older", replaces it. From a file, order decides nothing: newer stays.
  KeplerEphemeris misdated = e;
  misdated.iode = 43;
  misdated.iodc = 43;
  misdated.week = 2415;
  REQUIRE(store->update(misdated) == skyvis::nav::StoreResult::Stored);
  CHECK(store->update(e) == skyvis::nav::StoreResult::Older);
  CHECK(store->update(e, skyvis::nav::EphemerisStore::Origin::Broadcast) == skyvis::nav::StoreResult::Stored);
  KeplerEphemeris next = e;
  next.iode = 42;
  next.iodc = 42;
  next.toe_s = 100800.0;
  next.toc_s = 100800.0;
  CHECK(store->update(next) == skyvis::nav::StoreResult::Stored);
  CHECK(store->stats()[NavSystem::Gps].ephemerides_stored == 4);

  CHECK(store->select(0, 5, 2414, 100000.0, out) == skyvis::Status::Ok);
  CHECK(out->iode == 42);
  CHECK(store->select(0, 5, 2414, 94000.0, out) == skyvis::Status::Ok);
  // With two sets per satellite the predecessor is still there for earlier times; with one
  // (the default) the newest set answers, and it is valid then too.
  CHECK(out->iode == (skyvis::kEphSetsPerSat >= 2 ? 41 : 42));
  CHECK(store->select(0, 5, 2414, 100800.0 + 7300.0, out) == skyvis::Status::EphemerisStale);
  REQUIRE(out != nullptr);
  CHECK(out->iode == 42);
  // Limits narrow, never widen (the satellite-state code keeps the default bounds).
  skyvis::nav::EphemerisLimits narrow;
  narrow.gps_min_half_fit_s = 3600.0;
  skyvis::nav::EphemerisLimits wide;
  wide.gps_min_half_fit_s = 14400.0;
  skyvis::nav::EphemerisLimits nan_limit;
  nan_limit.glonass_max_age_s = std::nan("");
  CHECK(store->set_limits(wide) == skyvis::Status::InvalidArgument);
  CHECK(store->set_limits(nan_limit) == skyvis::Status::InvalidArgument);
  CHECK(store->select(0, 5, 2414, 100800.0 + 5000.0, out) == skyvis::Status::Ok);
  REQUIRE(store->set_limits(narrow) == skyvis::Status::Ok);
  CHECK(store->select(0, 5, 2414, 100800.0 + 5000.0, out) == skyvis::Status::Ok);  // its 4 h fit: 2 h
  narrow.gps_min_half_fit_s = 0.0;
  e.fit_interval_h = 0.0;  // no fit interval broadcast: the minimum alone
  e.iode = e.iodc = 44;
  e.toe_s = e.toc_s = 108000.0;
  REQUIRE(store->update(e) == skyvis::nav::StoreResult::Stored);
  REQUIRE(store->set_limits(narrow) == skyvis::Status::Ok);
  CHECK(store->select(0, 5, 2414, 108000.0 + 60.0, out) == skyvis::Status::EphemerisStale);
  REQUIRE(store->set_limits(skyvis::nav::EphemerisLimits{}) == skyvis::Status::Ok);

  // BeiDou: the request is GPS time, the set is in BDT (14 s and 1356 weeks behind).
  KeplerEphemeris c = e;
  c.gnss_id = 3;
  c.sv_id = 30;
  c.week = 1058;
  c.toe_s = 136800.0;
  CHECK(store->update(c) == skyvis::nav::StoreResult::Stored);
  CHECK(store->select(3, 30, 1058 + 1356, 136800.0 + 14.0 + 21000.0, out) == skyvis::Status::Ok);
  CHECK(store->select(3, 30, 1058 + 1356, 136800.0 + 14.0 + 22000.0, out) == skyvis::Status::EphemerisStale);

  GlonassEphemeris g;
  g.sv_id = 3;
  g.week = 2268;
  g.toe_s = 312318.0;
  g.iode = 71;
  g.valid = true;
  const GlonassEphemeris* gout = nullptr;
  CHECK(store->select(6, 3, 2268, 312318.0, gout) == skyvis::Status::NoEphemeris);
  CHECK(store->update(g) == skyvis::nav::StoreResult::Stored);
  CHECK(store->select(6, 3, 2268, 312318.0 + 1700.0, gout) == skyvis::Status::Ok);
  CHECK(store->select(6, 3, 2268, 312318.0 + 1900.0, gout) == skyvis::Status::EphemerisStale);
}
