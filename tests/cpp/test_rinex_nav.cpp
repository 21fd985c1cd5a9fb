// SPDX-License-Identifier: BSD-3-Clause
/// @brief RINEX 3 navigation reader: RINEX-loaded sets equal the SFRBX-decoded ones of the same
///        log (RTKLIB convbin output, tests/data/*.nav), Hong Kong reference-station files
///        against independent record counts, their header text and RTKLIB satellite positions
///        (tests/data/rinex_satpos_rtklib.csv), hand-made records, and hostile input.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "skyvis/engine.hpp"
#include "skyvis/nav/rinex_nav.hpp"
#include "skyvis/nav/sat_state.hpp"
#include "test_support.hpp"

using namespace skyvis;
using namespace skyvis::nav;

namespace {

using Store = std::unique_ptr<EphemerisStore>;
Store new_store() { return std::make_unique<EphemerisStore>(); }

struct NullEpochs final : EpochSink {
  void on_epoch(const EpochResult&) override {}
};

/// The engine's own store after the whole log (its SFRBX decoders).
std::unique_ptr<Engine> run_engine(const std::string& path) {
  test::Bytes d;
  REQUIRE(test::read_file(path, d));
  auto engine = std::make_unique<Engine>();
  NullEpochs sink;
  engine->feed(d.data(), d.size(), sink);
  engine->flush(sink);
  return engine;
}

std::string data_path(const char* name) { return std::string(SKYVIS_TEST_DATA_DIR) + "/" + name; }
std::string hk_path(const char* name) {
  return std::string(SKYVIS_SHARED_DATA_DIR) + "/rinex/hk_tst_2019_urban_drive/" + name;
}

std::vector<std::string> file_lines(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  std::string l;
  while (std::getline(in, l)) out.push_back(l);
  return out;
}

/// "grep -c '^X'" over the body: records of system X, counted without the reader.
int count_records(const std::string& path, char sys) {
  int n = 0;
  bool body = false;
  for (const std::string& l : file_lines(path)) {
    if (body && !l.empty() && l[0] == sys) ++n;
    if (l.find("END OF HEADER") != std::string::npos) body = true;
  }
  return n;
}

/// Same value within the file's printed precision: a mantissa of `digits` significant digits
/// (D19.12 → 12) is within half a unit of its last digit of the true value.
bool close_digits(double ours, double exact, int digits) {
  if (exact == 0.0) return std::fabs(ours) < 1e-300 || ours == 0.0;
  const double unit = std::pow(10.0, std::floor(std::log10(std::fabs(exact))) + 1.0 - digits);
  return std::fabs(ours - exact) <= 0.5 * unit * (1.0 + 1e-6) + 1e-15 * std::fabs(exact);
}

#define CHECK_D12(name, rinex, sfrbx)                                                       \
  do {                                                                                      \
    INFO(name << ": rinex " << (rinex) << " sfrbx " << (sfrbx));                            \
    CHECK(close_digits((rinex), (sfrbx), 12));                                              \
  } while (0)

void compare_kepler(const KeplerEphemeris& r, const KeplerEphemeris& s) {
  INFO("gnss " << int(s.gnss_id) << " sv " << int(s.sv_id) << " toe " << s.toe_s);
  CHECK(r.valid);
  CHECK(r.week == s.week);
  CHECK(r.toe_s == s.toe_s);
  CHECK(r.toc_week == s.toc_week);
  CHECK(r.toc_s == s.toc_s);
  CHECK(r.iode == s.iode);
  CHECK(r.iodc == s.iodc);
  CHECK(r.health == s.health);
  CHECK(r.accuracy_index == s.accuracy_index);
  CHECK(r.fit_interval_h == s.fit_interval_h);
  if (s.gnss_id == 2) {
    // Galileo data sources say which signals the receiver took the set from (the engine ORs
    // E1-B and E5b pages of one batch, convbin's u-blox decoder reports E1-B only): compare
    // the message kind, I/NAV or F/NAV.
    CHECK(((r.data_source & 0x5) != 0) == ((s.data_source & 0x5) != 0));
    CHECK((r.data_source & 0x2) == (s.data_source & 0x2));
  } else {
    CHECK(r.data_source == s.data_source);
  }
  CHECK_D12("sqrtA", r.sqrtA, s.sqrtA);
  CHECK_D12("e", r.e, s.e);
  CHECK_D12("i0", r.i0, s.i0);
  CHECK_D12("OMEGA0", r.OMEGA0, s.OMEGA0);
  CHECK_D12("omega", r.omega, s.omega);
  CHECK_D12("M0", r.M0, s.M0);
  CHECK_D12("deltaN", r.deltaN, s.deltaN);
  CHECK_D12("IDOT", r.IDOT, s.IDOT);
  CHECK_D12("OMEGADOT", r.OMEGADOT, s.OMEGADOT);
  CHECK_D12("Cuc", r.Cuc, s.Cuc);
  CHECK_D12("Cus", r.Cus, s.Cus);
  CHECK_D12("Crc", r.Crc, s.Crc);
  CHECK_D12("Crs", r.Crs, s.Crs);
  CHECK_D12("Cic", r.Cic, s.Cic);
  CHECK_D12("Cis", r.Cis, s.Cis);
  CHECK_D12("af0", r.af0, s.af0);
  CHECK_D12("af1", r.af1, s.af1);
  CHECK_D12("af2", r.af2, s.af2);
  CHECK_D12("tgd0", r.tgd_s[0], s.tgd_s[0]);
  CHECK_D12("tgd1", r.tgd_s[1], s.tgd_s[1]);
  // RINEX "transmission time" is when the set started to be sent; the decoders keep when its
  // last subframe ended. Same set: within one 30 s frame (+ the 6 s subframe) of each other.
  CHECK(std::fabs(static_cast<double>(r.tow_received_s) - static_cast<double>(s.tow_received_s)) <= 36.0);
}

void compare_glonass(const GlonassEphemeris& r, const GlonassEphemeris& s) {
  INFO("R" << int(s.sv_id) << " tb " << s.tb);
  CHECK(r.valid);
  CHECK(r.week == s.week);
  CHECK(r.toe_s == s.toe_s);
  CHECK(r.tb == s.tb);
  CHECK(r.iode == s.iode);
  CHECK(r.freq_num == s.freq_num);
  CHECK(r.age_days == s.age_days);
  CHECK(r.NT == s.NT);
  CHECK(r.N4 == s.N4);
  CHECK((r.health & 1) == (s.health & 1));  // l_n (bit 1) is not in RINEX 3.04
  CHECK((r.Bn >> 2) == (s.Bn >> 2));        // only the MSB of Bn is in RINEX
  CHECK_D12("tau_n", r.tau_n_s, s.tau_n_s);
  CHECK_D12("gamma_n", r.gamma_n, s.gamma_n);
  for (int k = 0; k < 3; ++k) {  // printed in km, km/s, km/s^2
    CHECK_D12("pos", r.pos_m[k] / 1e3, s.pos_m[k] / 1e3);
    CHECK_D12("vel", r.vel_m_s[k] / 1e3, s.vel_m_s[k] / 1e3);
    CHECK_D12("acc", r.acc_m_s2[k] / 1e3, s.acc_m_s2[k] / 1e3);
  }
  // convbin gives the frame in which RTKLIB completed the set, the decoder the first frame
  // that completed it: the same or a later 30 s frame.
  CHECK(r.tof_s >= s.tof_s);
  CHECK(r.tof_s - s.tof_s <= 60.0);
  CHECK(std::fmod(r.tof_s - s.tof_s, 30.0) == 0.0);
}

struct Compared {
  int kepler[kNumNavSystems] = {};
  int glonass = 0;
};

/// Every set of the RINEX-loaded store against the engine's; both ways for the systems listed.
Compared compare_stores(const EphemerisStore& rinex, const EphemerisStore& sfrbx, std::initializer_list<std::uint8_t> both_ways) {
  Compared n;
  const struct { std::uint8_t gnss; NavSystem sys; std::size_t max_sv; } systems[] = {
      {0, NavSystem::Gps, kMaxGpsSats},
      {2, NavSystem::Galileo, kMaxGalileoSats},
      {3, NavSystem::BeiDou, kMaxBeidouSats},
      {5, NavSystem::Qzss, kMaxQzssSats}};
  for (const auto& sys : systems) {
    bool two_way = false;
    for (std::uint8_t g : both_ways) two_way = two_way || g == sys.gnss;
    for (std::size_t sv = 1; sv <= sys.max_sv; ++sv) {
      const auto* r = rinex.latest(sys.gnss, static_cast<std::uint8_t>(sv));
      const auto* s = sfrbx.latest(sys.gnss, static_cast<std::uint8_t>(sv));
      INFO("gnss " << int(sys.gnss) << " sv " << sv);
      if (r == nullptr) {
        if (two_way) CHECK(s == nullptr);
        continue;
      }
      REQUIRE(s != nullptr);
      compare_kepler(*r, *s);
      ++n.kepler[static_cast<std::size_t>(sys.sys)];
    }
  }
  for (std::size_t sv = 1; sv <= kMaxGlonassSats; ++sv) {
    const auto* r = rinex.latest_glonass(static_cast<std::uint8_t>(sv));
    const auto* s = sfrbx.latest_glonass(static_cast<std::uint8_t>(sv));
    INFO("R" << sv);
    if (r == nullptr) {
      CHECK(s == nullptr);
      continue;
    }
    REQUIRE(s != nullptr);
    compare_glonass(*r, *s);
    ++n.glonass;
  }
  return n;
}

// ------------------------------------------------------------- hand-made records

/// One RINEX 3 nav record line: `head` (the SV/epoch part, or 4 blanks) + D19.12 fields.
std::string rline(const std::string& head, std::initializer_list<double> v) {
  std::string s = head;
  for (double x : v) {
    char b[32];
    std::snprintf(b, sizeof b, "%19.12E", x);
    std::string f(b);
    f[15] = 'D';  // Fortran exponent, as most writers
    s += f;
  }
  return s;
}

const char* const kHeader304[] = {
    "     3.04           N: GNSS NAV DATA    M: Mixed            RINEX VERSION / TYPE",
    "    18    18  1929     7                                    LEAP SECONDS",
    "                                                            END OF HEADER"};

/// The G01 record of hksc1180.19n (LgsRinex), verbatim.
const char* const kG01[] = {
    "G01 2019 04 27 12 00 00-3.328546881676D-06-8.526512829121D-12 0.000000000000D+00",
    "     1.100000000000D+02-4.709375000000D+01 4.164458999867D-09 2.214944693794D+00",
    "    -2.458691596985D-06 8.707020082511D-03 4.800036549568D-06 5.153657373428D+03",
    "     5.616000000000D+05-9.685754776001D-08-2.355786246810D+00-8.568167686462D-08",
    "     9.752761803733D-01 2.955312500000D+02 6.931059621197D-01-8.031048714940D-09",
    "     1.025042689617D-10 1.000000000000D+00 2.050000000000D+03 0.000000000000D+00",
    "     2.000000000000D+00 0.000000000000D+00 5.587935447693D-09 1.100000000000D+02",
    "     5.543400000000D+05                   "};

/// The first C01 (GEO) record of hksc1180.19b, verbatim.
const char* const kC01[] = {
    "C01 2019 04 27 23 00 00 5.142397712916D-04 4.822720001130D-11 0.000000000000D+00",
    "     1.000000000000D+00 3.683125000000D+02-2.525105236018D-09-2.795258832287D+00",
    "     1.201452687383D-05 2.179638249800D-04-4.153698682785D-07 6.493313154221D+03",
    "     6.012000000000D+05-9.546056389809D-08 2.896024146824D+00 1.001171767712D-07",
    "     1.099186642221D-01 1.714062500000D+01 2.199281951138D+00 3.538718873486D-09",
    "    -9.214669305369D-11                    6.940000000000D+02                   ",
    "     2.000000000000D+00 0.000000000000D+00 1.420000028673D-08-1.039999997232D-08",
    "     6.012004000000D+05 0.000000000000D+00                                      "};

struct Feed {
  Store store = new_store();
  RinexNavReader reader;
  std::vector<Status> status;
  explicit Feed(const RinexNavOptions& o = RinexNavOptions{}) : reader(o) {}
  Feed& line(const std::string& l) {
    status.push_back(reader.feed_line(l.c_str(), l.size(), *store));
    return *this;
  }
  Feed& lines(const char* const* ls, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) line(ls[i]);
    return *this;
  }
  template <std::size_t N>
  Feed& lines(const char* const (&ls)[N]) {
    return lines(&ls[0], N);
  }
  Feed& header() { return lines(kHeader304); }
  Status finish() { return reader.finish(*store); }
  const RinexNavStats& stats() const { return reader.stats(); }
};

}  // namespace

// ------------------------------------------------------------- convbin output vs SFRBX decoders

TEST_CASE("convbin_75s_nav_equals_engine_sfrbx_sets") {
  // tests/data/f9p_multignss_rawx_sfrbx_75s.nav: RTKLIB convbin's RINEX 3.04 of the same log
  // (tests/data/NOTICE). Every set it holds must be the one the engine decoded itself.
  const std::string nav = data_path("f9p_multignss_rawx_sfrbx_75s.nav");
  auto rinex = new_store();
  RinexNavStats st;
  REQUIRE(load_rinex_nav_file(nav.c_str(), *rinex, &st) == Status::Ok);
  CHECK(st.malformed == 0);
  CHECK(st.first_error_line == 0);
  CHECK(st[NavSystem::Gps].records == count_records(nav, 'G'));
  CHECK(st[NavSystem::BeiDou].records == count_records(nav, 'C'));
  CHECK(st[NavSystem::Glonass].records == count_records(nav, 'R'));
  CHECK(st[NavSystem::Galileo].records == 0);  // convbin decodes no Galileo page of this log

  const auto engine = run_engine(test::bundled_log());
  const EphemerisStore& sfrbx = engine->ephemerides();
  const Compared n = compare_stores(*rinex, sfrbx, {0, 3});
  CHECK(n.kepler[static_cast<std::size_t>(NavSystem::Gps)] == count_records(nav, 'G'));
  CHECK(n.kepler[static_cast<std::size_t>(NavSystem::BeiDou)] == count_records(nav, 'C'));
  CHECK(n.glonass == count_records(nav, 'R'));
  int engine_gal = 0;
  for (std::uint8_t sv = 1; sv <= kMaxGalileoSats; ++sv) engine_gal += sfrbx.latest(2, sv) != nullptr ? 1 : 0;
  MESSAGE("75s log: " << n.kepler[0] << " GPS, " << n.kepler[3] << " BDS, " << n.glonass
                      << " GLONASS sets equal; Galileo: engine " << engine_gal << ", convbin 0");

  // Header (D12.4 ionosphere, D17.10/D16.9 GPUT) against the broadcast values.
  for (int i = 0; i < 4; ++i) {
    CHECK(close_digits(rinex->klobuchar_gps().alpha[i], sfrbx.klobuchar_gps().alpha[i], 4));
    CHECK(close_digits(rinex->klobuchar_gps().beta[i], sfrbx.klobuchar_gps().beta[i], 4));
    CHECK(close_digits(rinex->klobuchar_bds().alpha[i], sfrbx.klobuchar_bds().alpha[i], 4));
    CHECK(close_digits(rinex->klobuchar_bds().beta[i], sfrbx.klobuchar_bds().beta[i], 4));
  }
  const UtcParams& ur = rinex->utc_gps();
  const UtcParams& us = sfrbx.utc_gps();
  REQUIRE(ur.valid);
  CHECK(close_digits(ur.A0, us.A0, 10));
  CHECK(close_digits(ur.A1, us.A1, 9));
  CHECK(ur.tot == us.tot);
  CHECK(ur.WNt == us.WNt);
  CHECK(ur.dtLS == us.dtLS);
  CHECK(ur.dtLSF == us.dtLSF);
  CHECK(ur.DN == us.DN);
  // WNLSF: broadcast modulo 256 and ambiguous years after the event; convbin's and the
  // decoder's full weeks differ (see test_nav), so it is not compared.
}

TEST_CASE("convbin_19s_nav_galileo_inav_equals_engine") {
  // The one log whose Galileo I/NAV RTKLIB decodes (E21), with a GLONASS and a BDS set.
  const std::string log = test::shared_ubx("zed_f9p_sfrbx_navpvt_19s.ubx");
  if (!test::exists(log)) {
    MESSAGE("skipped: " << log << " absent");
    return;
  }
  const std::string nav = data_path("zed_f9p_sfrbx_navpvt_19s.nav");
  auto rinex = new_store();
  RinexNavStats st;
  REQUIRE(load_rinex_nav_file(nav.c_str(), *rinex, &st) == Status::Ok);
  CHECK(st.malformed == 0);
  REQUIRE(st[NavSystem::Galileo].stored == 1);
  const auto engine = run_engine(log);
  const Compared n = compare_stores(*rinex, engine->ephemerides(), {});
  CHECK(n.kepler[static_cast<std::size_t>(NavSystem::Galileo)] == 1);
  CHECK(n.glonass == 1);
  const KeplerEphemeris* e21 = rinex->latest(2, 21);
  REQUIRE(e21 != nullptr);
  CHECK(e21->week == 2109 - 1024);  // RINEX week field 2109 is GPS-aligned; ours is GST
  CHECK(e21->data_source == 0x1);   // data sources 513 = I/NAV E1-B, clock for E5b/E1
  const NequickParams& nq = rinex->nequick();
  REQUIRE(nq.valid);
  for (int i = 0; i < 3; ++i) CHECK(close_digits(nq.ai[i], engine->ephemerides().nequick().ai[i], 4));
  // GAUT is there but no LEAP SECONDS line: without dtLS a GST-UTC set would be 18 s off.
  CHECK(!rinex->utc_galileo().valid);
}

// ------------------------------------------------------------- Hong Kong reference station

namespace {

using Row = std::vector<std::string>;

std::vector<Row> golden_rows() {
  std::vector<Row> rows;
  for (const std::string& l : file_lines(data_path("rinex_satpos_rtklib.csv"))) {
    if (l.empty() || l[0] == '#') continue;
    Row r;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(cell);
    rows.push_back(r);
  }
  return rows;
}

double num(const Row& r, std::size_t i) { return std::strtod(r.at(i).c_str(), nullptr); }

bool have_hk() {
  if (test::exists(hk_path("hksc1180.19n")) && test::exists(hk_path("hksc1180.19b"))) return true;
  MESSAGE("skipped: ../shared/data/rinex/hk_tst_2019_urban_drive absent");
  return false;
}

}  // namespace

TEST_CASE("hk_station_files_counts_and_header") {
  if (!have_hk()) return;
  std::map<std::string, int> rtklib_count;
  std::map<std::string, Row> rtklib_ion;
  for (const Row& r : golden_rows()) {
    if (r[0] == "COUNT") rtklib_count[r[1]] = std::atoi(r[2].c_str());
    if (r[0] == "ION") rtklib_ion[r[1]] = r;
  }
  {
    const std::string path = hk_path("hksc1180.19n");
    auto store = new_store();
    RinexNavStats st;
    REQUIRE(load_rinex_nav_file(path.c_str(), *store, &st) == Status::Ok);
    const RinexNavSystemStats& g = st[NavSystem::Gps];
    const int n = count_records(path, 'G');
    CHECK(n == rtklib_count["hksc1180.19n"]);
    CHECK(g.records == n);
    CHECK(g.stored + g.duplicates + g.older == g.records);
    CHECK(st.malformed == 0);
    CHECK(st.header_errors == 0);
    MESSAGE("hksc1180.19n: " << g.records << " records, " << g.stored << " stored, " << g.duplicates
                             << " duplicates, " << g.older << " older");
    // Header text: GPSA 9.3132D-09 1.4901D-08 -5.9605D-08 -1.1921D-07,
    //              GPSB 8.8064D+04 4.9152D+04 -1.3107D+05 -3.2768D+05
    const KlobucharParams& k = store->klobuchar_gps();
    REQUIRE(k.valid);
    const double a[4] = {9.3132e-09, 1.4901e-08, -5.9605e-08, -1.1921e-07};
    const double b[4] = {8.8064e+04, 4.9152e+04, -1.3107e+05, -3.2768e+05};
    for (int i = 0; i < 4; ++i) {
      CHECK(k.alpha[i] == a[i]);
      CHECK(k.beta[i] == b[i]);
      CHECK(k.alpha[i] == num(rtklib_ion["hksc1180.19n"], 3 + i));
      CHECK(k.beta[i] == num(rtklib_ion["hksc1180.19n"], 7 + i));
    }
    // GPUT 9.3132257462D-10 8.881784197D-15 233472 2051; LEAP SECONDS 18 18 1929 7.
    const UtcParams& u = store->utc_gps();
    REQUIRE(u.valid);
    CHECK(u.A0 == 9.3132257462e-10);
    CHECK(u.A1 == 8.881784197e-15);
    CHECK(u.tot == 233472);
    CHECK(u.WNt == 2051);
    CHECK(u.dtLS == 18);
    CHECK(u.WNLSF == 1929);
    CHECK(u.DN == 7);
  }
  {
    const std::string path = hk_path("hksc1180.19b");
    auto store = new_store();
    RinexNavStats st;
    REQUIRE(load_rinex_nav_file(path.c_str(), *store, &st) == Status::Ok);
    const RinexNavSystemStats& c = st[NavSystem::BeiDou];
    const int n = count_records(path, 'C');
    CHECK(n == rtklib_count["hksc1180.19b"]);
    CHECK(c.records == n);
    CHECK(c.stored + c.duplicates + c.older == c.records);
    CHECK(st.malformed == 0);
    MESSAGE("hksc1180.19b: " << c.records << " records, " << c.stored << " stored, " << c.duplicates
                             << " duplicates, " << c.older << " older");
    // BDSA 9.3132D-09 8.9407D-08 -1.0133D-06 2.0862D-06, BDSB 1.2493D+05 -6.8813D+05 6.8813D+06 -7.4056D+06
    const KlobucharParams& k = store->klobuchar_bds();
    REQUIRE(k.valid);
    const double a[4] = {9.3132e-09, 8.9407e-08, -1.0133e-06, 2.0862e-06};
    const double b[4] = {1.2493e+05, -6.8813e+05, 6.8813e+06, -7.4056e+06};
    for (int i = 0; i < 4; ++i) {
      CHECK(k.alpha[i] == a[i]);
      CHECK(k.beta[i] == b[i]);
      CHECK(k.alpha[i] == num(rtklib_ion["hksc1180.19b"], 3 + i));
      CHECK(k.beta[i] == num(rtklib_ion["hksc1180.19b"], 7 + i));
    }
    CHECK(!store->klobuchar_gps().valid);
    CHECK(!store->utc_gps().valid);  // no GPUT in a BeiDou file
    // The C01 (GEO) and C06 (IGSO) sets carry their message type: D2 for GEOs.
    REQUIRE(store->latest(3, 1) != nullptr);
    REQUIRE(store->latest(3, 6) != nullptr);
    CHECK(store->latest(3, 1)->data_source == 2);
    CHECK(store->latest(3, 6)->data_source == 1);
  }
}

TEST_CASE("hk_station_positions_match_rtklib") {
  if (!have_hk()) return;
  const std::vector<Row> rows = golden_rows();
  REQUIRE_MESSAGE(!rows.empty(), "rinex_satpos_rtklib.csv missing in " << SKYVIS_TEST_DATA_DIR);
  double max_pos[2] = {0, 0}, max_clk[2] = {0, 0};
  int n_pos[2] = {0, 0};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& k = rows[i];
    if (k[0] != "KEPH") continue;
    // Only this record's toe: a day-long file would otherwise leave just the last sets.
    const GpsTime toe{std::atoi(k[6].c_str()), num(k, 7)};
    RinexNavOptions opt;
    opt.window_start = toe;
    opt.window_end = toe;
    auto store = new_store();
    RinexNavStats st;
    REQUIRE(load_rinex_nav_file(hk_path(k[2].c_str()).c_str(), *store, &st, opt) == Status::Ok);
    const auto gnss = static_cast<std::uint8_t>(std::atoi(k[4].c_str()));
    const auto sv = static_cast<std::uint8_t>(std::atoi(k[5].c_str()));
    const KeplerEphemeris* e = store->latest(gnss, sv);
    INFO(k[3] << " toe " << k[7]);
    REQUIRE(e != nullptr);
    CHECK(e->iode == std::atoi(k[8].c_str()));
    const std::size_t s = gnss == 0 ? 0 : 1;
    for (std::size_t j = i + 1; j < rows.size() && rows[j][0] == "POS" && rows[j][1] == k[1]; ++j) {
      const Row& p = rows[j];
      SatState out;
      REQUIRE(compute_sat_state(*e, GpsTime{std::atoi(p[2].c_str()), num(p, 3)}, out) == Status::Ok);
      const double d = std::sqrt(std::pow(out.pos_m[0] - num(p, 4), 2) + std::pow(out.pos_m[1] - num(p, 5), 2) +
                                 std::pow(out.pos_m[2] - num(p, 6), 2));
      const double dc = std::fabs(out.clock_bias_s - num(p, 7));
      CHECK_MESSAGE(d < 0.01, k[3] << " @ " << p[3] << ": position differs by " << d << " m");
      CHECK_MESSAGE(dc < 1e-12, k[3] << " @ " << p[3] << ": clock differs by " << dc << " s");
      max_pos[s] = std::fmax(max_pos[s], d);
      max_clk[s] = std::fmax(max_clk[s], dc);
      ++n_pos[s];
    }
  }
  MESSAGE("GPS: " << n_pos[0] << " states, max |dpos| " << max_pos[0] << " m, |dclk| " << max_clk[0]
                  << " s; BDS: " << n_pos[1] << " states, max |dpos| " << max_pos[1] << " m, |dclk| "
                  << max_clk[1] << " s");
  CHECK(n_pos[0] >= 100);
  CHECK(n_pos[1] >= 100);
}

// ------------------------------------------------------------- conventions on hand-made records

TEST_CASE("gps_record_fields_and_units") {
  Feed f;
  f.header().lines(kG01);
  REQUIRE(f.finish() == Status::Ok);
  const KeplerEphemeris* e = f.store->latest(0, 1);
  REQUIRE(e != nullptr);
  // 2019-04-27 12:00:00 is Saturday of GPS week 2050: 6 × 86400 + 43200 = 561600.
  CHECK(e->toc_week == 2050);
  CHECK(e->toc_s == 561600.0);
  CHECK(e->week == 2050);
  CHECK(e->toe_s == 561600.0);
  CHECK(e->iode == 110);
  CHECK(e->iodc == 110);
  CHECK(e->accuracy_index == 0);  // 2.0 m
  CHECK(e->fit_interval_h == 4.0);
  CHECK(e->tgd_s[0] == 5.587935447693e-09);
  CHECK(e->sqrtA == 5.153657373428e+03);
  CHECK(e->af0 == -3.328546881676e-06);
  CHECK(e->tow_received_s == 554340);
}

TEST_CASE("beidou_record_stays_in_bdt") {
  Feed f;
  f.header().lines(kC01);
  REQUIRE(f.finish() == Status::Ok);
  const KeplerEphemeris* e = f.store->latest(3, 1);
  REQUIRE(e != nullptr);
  // Epoch 2019-04-27 23:00:00 BDT: BDT week 694 (= GPS week 2050 - 1356), Saturday 23:00.
  CHECK(e->toc_week == 694);
  CHECK(e->week == 694);
  CHECK(e->toe_s == 601200.0);
  CHECK(e->toc_s == 601200.0);
  CHECK(e->iode == 1);   // AODE
  CHECK(e->iodc == 0);   // AODC
  CHECK(e->tgd_s[0] == 1.420000028673e-08);
  CHECK(e->tgd_s[1] == -1.039999997232e-08);
  CHECK(e->data_source == 2);  // GEO: D2
  CHECK(e->fit_interval_h == 1.0);
}

TEST_CASE("galileo_inav_fnav_selection_and_gst_week") {
  // The same E11 batch as I/NAV (data sources 517 = E1-B + E5b, clock E5b/E1) and F/NAV
  // (258 = E5a, clock E5a/E1), week field 2051 (GPS-aligned, RINEX 3.05 Table A10).
  auto rec = [](double af0, double ds, double sisa) {
    return std::vector<std::string>{
        rline("E11 2019 04 28 10 10 00", {af0, -1.2e-12, 0.0}),
        rline("    ", {77.0, -1.1875e+02, 2.9e-09, 1.2}),
        rline("    ", {-5.5e-06, 2.3e-04, 6.9e-06, 5.440612e+03}),
        rline("    ", {36600.0, 1.2e-08, -2.1, -3.7e-08}),
        rline("    ", {0.96, 2.6e+02, -0.8, -5.6e-09}),
        rline("    ", {-1.2e-10, ds, 2051.0, 0.0}),
        rline("    ", {sisa, 0.0, -1.6e-09, -1.9e-09}),
        rline("    ", {37265.0, 0.0})};
  };
  for (const GalileoNavMessage which : {GalileoNavMessage::Inav, GalileoNavMessage::Fnav}) {
    RinexNavOptions o;
    o.galileo = which;
    Feed f(o);
    f.header();
    for (const auto& l : rec(-6.0e-04, 517.0, 3.12)) f.line(l);
    for (const auto& l : rec(-6.1e-04, 258.0, -1.0)) f.line(l);
    REQUIRE(f.finish() == Status::Ok);
    const KeplerEphemeris* e = f.store->latest(2, 11);
    REQUIRE(e != nullptr);
    CHECK(f.stats()[NavSystem::Galileo].stored == 1);
    CHECK(f.stats()[NavSystem::Galileo].skipped == 1);
    CHECK(e->week == 2051 - 1024);
    CHECK(e->toc_week == 2051 - 1024);
    CHECK(e->toc_s == 36600.0);  // Sunday 10:10
    CHECK(e->iode == 77);
    CHECK(e->iodc == 77);
    if (which == GalileoNavMessage::Inav) {
      CHECK(e->af0 == -6.0e-04);
      CHECK(e->data_source == 0x5);
      CHECK(e->accuracy_index == 107);  // 3.12 m = 2 m + 7 × 16 cm (OS SIS ICD Table 89)
    } else {
      CHECK(e->af0 == -6.1e-04);
      CHECK(e->data_source == 0x2);
      CHECK(e->accuracy_index == 255);  // -1: no accuracy prediction available
    }
    CHECK(e->tgd_s[0] == -1.6e-09);
    CHECK(e->tgd_s[1] == -1.9e-09);
  }
}

TEST_CASE("qzss_j01_is_svid_1_with_fit_flag") {
  Feed f;
  f.header();
  std::vector<std::string> rec = {rline("J01 2019 04 28 01 00 00", {-1.0e-06, 0.0, 0.0}),
                                  rline("    ", {25.0, -3.0e+02, 2.4e-09, 0.5}),
                                  rline("    ", {-9.9e-06, 7.5e-02, 3.0e-06, 6.493e+03}),
                                  rline("    ", {3600.0, -1.1e-06, -1.8, 1.9e-06}),
                                  rline("    ", {0.72, -7.2e+02, -1.6, -2.1e-09}),
                                  rline("    ", {-4.0e-10, 2.0, 2051.0, 0.0}),
                                  rline("    ", {2.8, 1.0, -4.6e-09, 25.0}),
                                  rline("    ", {0.0, 0.0})};
  for (const auto& l : rec) f.line(l);
  REQUIRE(f.finish() == Status::Ok);
  const KeplerEphemeris* e = f.store->latest(5, 1);  // PRN 193 = u-blox QZSS svId 1
  REQUIRE(e != nullptr);
  CHECK(e->fit_interval_h == 2.0);  // fit flag 0: 2 h (IS-QZSS-PNT)
  CHECK(e->accuracy_index == 1);    // 2.8 m
  CHECK(e->health == 1);
  CHECK(f.stats()[NavSystem::Qzss].stored == 1);
  CHECK(f.store->latest(0, 1) == nullptr);
}

TEST_CASE("glonass_305_record_utc_to_gps_and_sign_of_tau") {
  Feed f;
  f.line("     3.05           N: GNSS NAV DATA    R: GLONASS          RINEX VERSION / TYPE");
  f.line("    18                                                      LEAP SECONDS");
  f.line("                                                            END OF HEADER");
  f.line(rline("R07 2019 04 28 00 15 00", {-1.5e-05, 9.1e-13, 900.0 - 60.0}));
  f.line(rline("    ", {1.23e+04, -1.5, 0.0, 0.0}));
  f.line(rline("    ", {-1.1e+04, 2.4, 9.3e-10, 5.0}));
  f.line(rline("    ", {1.9e+04, 1.3, -2.8e-09, 2.0}));
  f.line(rline("    ", {0.0, 2.8e-09, 3.0, 1.0}));  // status, Δτn, F_T, health flags (l_n)
  REQUIRE(f.finish() == Status::Ok);
  const GlonassEphemeris* e = f.store->latest_glonass(7);
  REQUIRE(e != nullptr);
  // 2019-04-28 is the Sunday starting GPS week 2051; 00:15 UTC = 900 s + 18 s GPS-UTC.
  CHECK(e->week == 2051);
  CHECK(e->toe_s == 918.0);
  CHECK(e->tof_s == 858.0);  // frame time 00:14 UTC
  CHECK(e->tb == 13);        // 03:15 Moscow time = 13 × 15 min
  CHECK(e->iode == 13);
  CHECK(e->tau_n_s == 1.5e-05);  // RINEX holds -TauN
  CHECK(e->gamma_n == 9.1e-13);
  CHECK(e->pos_m[0] == 1.23e+07);
  CHECK(e->freq_num == 5);
  CHECK(e->age_days == 2);
  CHECK(e->delta_tau_n_s == 2.8e-09);
  CHECK(e->FT == 3);
  CHECK(e->ln == 1);
  CHECK(e->health == 2);  // bit 1: l_n; Bn MSB clear
  // Moscow date 2019-04-28: interval N4 = 6 (2016-2019), day 366 + 365 + 365 + 31 + 28 + 31 + 28.
  CHECK(e->N4 == 6);
  CHECK(e->NT == 366 + 365 + 365 + 31 + 28 + 31 + 28);
}

TEST_CASE("glonass_record_before_1980_is_malformed") {
  // Its GPS week would be negative (and not fit the week field): refused, not wrapped.
  Feed f;
  f.line("     3.05           N: GNSS NAV DATA    R: GLONASS          RINEX VERSION / TYPE");
  f.line("                                                            END OF HEADER");
  f.line(rline("R07 1970 01 01 00 15 00", {-1.5e-05, 9.1e-13, 840.0}));
  f.line(rline("    ", {1.23e+04, -1.5, 0.0, 0.0}));
  f.line(rline("    ", {-1.1e+04, 2.4, 9.3e-10, 5.0}));
  f.line(rline("    ", {1.9e+04, 1.3, -2.8e-09, 2.0}));
  f.line(rline("    ", {0.0, 2.8e-09, 3.0, 1.0}));
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats()[NavSystem::Glonass].malformed == 1);
  CHECK(f.store->latest_glonass(7) == nullptr);
}

TEST_CASE("time_window_keeps_only_matching_toes") {
  RinexNavOptions o;
  o.window_start = GpsTime{2050, 561600.0};
  o.window_end = GpsTime{2050, 561600.0};
  Feed f(o);
  f.header().lines(kG01).lines(kC01);  // C01 toe = BDT 601200 = GPS 601214: outside
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats()[NavSystem::Gps].stored == 1);
  CHECK(f.stats()[NavSystem::BeiDou].skipped == 1);
  CHECK(f.store->latest(3, 1) == nullptr);
}

// ------------------------------------------------------------- hostile input

TEST_CASE("test_truncated_record") {
  Feed f;
  f.header().lines(kG01, 6).lines(kC01);  // G01 loses its last two lines
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats()[NavSystem::Gps].malformed == 1);
  CHECK(f.stats().malformed == 1);
  CHECK(f.stats().first_error_line == 4);  // G01's epoch line: header is lines 1-3
  CHECK(f.status[9] == Status::InvalidArgument);  // C01's first line revealed it
  CHECK(f.store->latest(0, 1) == nullptr);
  CHECK(f.store->latest(3, 1) != nullptr);
}

TEST_CASE("test_truncated_at_end_of_file") {
  Feed f;
  f.header().lines(kC01).lines(kG01, 3);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats()[NavSystem::Gps].malformed == 1);
  CHECK(f.stats()[NavSystem::BeiDou].stored == 1);
}

TEST_CASE("test_garbage_numbers") {
  const char* const bad_lines[] = {
      "     1.100000000000D+02-4.70937500000XD+01 4.164458999867D-09 2.214944693794D+00",  // letter
      "     1.100000000000D+02-4.709375000000D+01 4.164458999867D-09 nan               ",  // nan
      "     1.10000000000.D+02-4.709375000000D+01 4.164458999867D-09 2.214944693794D+00",  // two dots
      "     1.100000000000D+02--4.70937500000D+01 4.164458999867D-09 2.214944693794D+00",  // two signs
      "     1.105000000000D+02-4.709375000000D+01 4.164458999867D-09 2.214944693794D+00",  // IODE 110.5
      "     1.100000000000D+02-4.709375000000D+01 4.16445899986D+300 2.214944693794D+00",  // beyond float
  };
  for (const char* bad : bad_lines) {
    INFO(bad);
    Feed f;
    f.header();
    f.line(kG01[0]).line(bad);
    for (std::size_t i = 2; i < 8; ++i) f.line(kG01[i]);
    f.lines(kC01);
    REQUIRE(f.finish() == Status::Ok);
    CHECK(f.stats()[NavSystem::Gps].malformed == 1);
    CHECK(f.stats().first_error_line == 5);
    CHECK(f.stats().first_error == Status::InvalidArgument);
    CHECK(f.store->latest(0, 1) == nullptr);
    CHECK(f.store->latest(3, 1) != nullptr);
  }
  // Out-of-range values in well-formed numbers: eccentricity 1.7, month 13, GLONASS channel 9.
  Feed f;
  f.header();
  f.line(kG01[0]).line(kG01[1]);
  f.line("    -2.458691596985D-06 1.707020082511D+00 4.800036549568D-06 5.153657373428D+03");
  for (std::size_t i = 3; i < 8; ++i) f.line(kG01[i]);
  f.line("G02 2019 13 27 12 00 00-3.328546881676D-06-8.526512829121D-12 0.000000000000D+00");
  for (std::size_t i = 1; i < 8; ++i) f.line(kG01[i]);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats()[NavSystem::Gps].malformed == 2);
  CHECK(f.stats().first_error_line == 6);
}

TEST_CASE("test_unknown_system_letter") {
  Feed f;
  f.header();
  f.line(std::string("X01") + (kG01[0] + 3));
  for (std::size_t i = 1; i < 8; ++i) f.line(kG01[i]);  // its continuation lines are dropped
  f.lines(kC01);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.status[3] == Status::InvalidArgument);
  CHECK(f.stats().unknown_system == 1);
  CHECK(f.stats().malformed == 1);
  CHECK(f.stats().stray_lines == 0);
  CHECK(f.stats().first_error_line == 4);
  CHECK(f.stats()[NavSystem::BeiDou].stored == 1);
}

TEST_CASE("test_sbas_and_navic_records_are_skipped") {
  Feed f;
  f.header();
  f.line("S27 2019 04 28 00 01 04 0.000000000000D+00 0.000000000000D+00 4.320000000000D+04");
  f.line("     4.046839200000D+04 0.000000000000D+00 0.000000000000D+00 0.000000000000D+00");
  f.line("    -1.114752000000D+04 0.000000000000D+00 0.000000000000D+00 3.276700000000D+04");
  f.line("     0.000000000000D+00 0.000000000000D+00 0.000000000000D+00 2.000000000000D+00");
  f.line(std::string("I02") + (kG01[0] + 3));
  for (std::size_t i = 1; i < 8; ++i) f.line(kG01[i]);
  f.lines(kG01);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats().skipped_sbas == 1);
  CHECK(f.stats().skipped_navic == 1);
  CHECK(f.stats().malformed == 0);
  CHECK(f.stats()[NavSystem::Gps].stored == 1);
}

TEST_CASE("test_stray_and_too_long_lines") {
  Feed f;
  f.header();
  f.line(kG01[1]);  // continuation line with no record
  f.lines(kC01, 3);
  f.line(std::string(kC01[3]) + "1.0D+00");  // 87 columns
  for (std::size_t i = 4; i < 8; ++i) f.line(kC01[i]);
  f.lines(kG01);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.status[3] == Status::InvalidArgument);
  CHECK(f.status[7] == Status::BadLength);
  CHECK(f.stats().stray_lines == 1);
  CHECK(f.stats()[NavSystem::BeiDou].malformed == 1);
  CHECK(f.stats().malformed == 2);
  CHECK(f.stats().first_error_line == 4);
  CHECK(f.store->latest(0, 1) != nullptr);
}

TEST_CASE("test_crlf_and_blank_lines") {
  Feed f;
  for (const char* l : kHeader304) f.line(std::string(l) + "\r\n");
  for (const char* l : kG01) f.line(std::string(l) + "\r\n");
  f.line("\r\n");
  f.line("");
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.stats().malformed == 0);
  CHECK(f.store->latest(0, 1) != nullptr);
}

TEST_CASE("test_empty_and_header_only") {
  {
    Feed f;
    CHECK(f.finish() == Status::NeedMoreData);
  }
  {
    Feed f;
    f.lines(kHeader304, 2);
    CHECK(f.finish() == Status::NeedMoreData);
  }
  {
    Feed f;
    f.header();
    CHECK(f.finish() == Status::Ok);
    CHECK(f.stats().header_complete);
  }
}

TEST_CASE("test_wrong_version_or_type") {
  const char* const first[] = {
      "     2.11           N: GPS NAV DATA                         RINEX VERSION / TYPE",
      "     4.00           N: GNSS NAV DATA    M: MIXED            RINEX VERSION / TYPE",
      "     3.04           OBSERVATION DATA    M: Mixed            RINEX VERSION / TYPE",
      "G01 2019 04 27 12 00 00-3.328546881676D-06-8.526512829121D-12 0.000000000000D+00"};
  for (const char* l : first) {
    INFO(l);
    Feed f;
    f.line(l).lines(kHeader304 + 1, 2);
    f.lines(kG01);
    CHECK(f.status[0] == Status::UnsupportedVersion);
    CHECK(f.status.back() == Status::UnsupportedVersion);
    CHECK(f.finish() == Status::UnsupportedVersion);
    CHECK(f.store->latest(0, 1) == nullptr);
  }
}

TEST_CASE("test_bad_header_numbers") {
  Feed f;
  f.line(kHeader304[0]);
  f.line("GPSA   9.3132D-09  1.49X1D-08 -5.9605D-08 -1.1921D-07       IONOSPHERIC CORR");
  f.line("GPSB   8.8064D+04  4.9152D+04 -1.3107D+05 -3.2768D+05       IONOSPHERIC CORR");
  f.line("GPUT  9.3132257462D-10 8.881784197D-15 abcdef 2051          TIME SYSTEM CORR");
  f.lines(kHeader304 + 1, 2);
  f.lines(kG01);
  REQUIRE(f.finish() == Status::Ok);
  CHECK(f.status[1] == Status::InvalidArgument);
  CHECK(f.stats().header_errors == 2);
  CHECK(f.stats().first_error_line == 2);
  CHECK(!f.store->klobuchar_gps().valid);  // alpha never arrived
  CHECK(!f.store->utc_gps().valid);
  CHECK(f.store->latest(0, 1) != nullptr);
}

TEST_CASE("test_random_lines_never_crash") {
  // Deterministic garbage after a valid header: every line is counted, nothing is trusted.
  std::uint32_t x = 12345;
  auto next = [&] {
    x = x * 1664525u + 1013904223u;
    return x >> 8;
  };
  const char alphabet[] = " 0123456789.-+DEGRCJSIX\t";
  Feed f;
  f.header();
  for (int n = 0; n < 3000; ++n) {
    std::string l;
    if (n % 7 == 0) l = kG01[next() % 8];  // real lines out of order
    const std::size_t len = next() % 100;
    for (std::size_t i = 0; i < len && l.empty(); ++i) l.push_back(alphabet[next() % (sizeof alphabet - 1)]);
    if (next() % 5 == 0 && !l.empty()) l[next() % l.size()] = static_cast<char>(next() % 256);
    f.line(l);
  }
  f.lines(kC01);
  CHECK(f.finish() == Status::Ok);
  CHECK(f.stats().lines == 3000 + 3 + 8);
  CHECK(f.store->latest(3, 1) != nullptr);
}

TEST_CASE("test_missing_file") {
  auto store = new_store();
  RinexNavStats st;
  st.lines = 7;
  CHECK(load_rinex_nav_file("/nonexistent/skyvis.nav", *store, &st) == Status::InvalidArgument);
  CHECK(st.lines == 0);
  CHECK(load_rinex_nav_file(nullptr, *store, nullptr) == Status::InvalidArgument);
}
