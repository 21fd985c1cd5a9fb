# SPDX-License-Identifier: BSD-3-Clause
"""The simulator's UBX encoder: every frame decoded by pyubx2 and by skyvis' own engine, NAV-PVT
times against known instants and Python's datetime, SFRBX copies against pyubx2's scan of a real
log, hostile inputs."""
from __future__ import annotations

import datetime as dt
import gzip
import io
import math
import struct

import numpy as np
import pytest
from pyubx2 import UBX_PROTOCOL, VALCKSUM, UBXReader

import skyvis
from skyvis import gpstime
from skyvis.gpstime import gps_to_utc
from skyvis.sim.ubx_writer import (RawxMeasurement, UbxLogWriter, frame, gps_to_utc_fields,
                                   nav_pvt, nav_pvt_from_gps, read_sfrbx_frames, rxm_rawx)

from conftest import SHARED_UBX, make_frame

SFRBX_3H = SHARED_UBX / "f9p_sfrbx_only_3h.ubx"
needs_3h = pytest.mark.skipif(not SFRBX_3H.is_file(), reason="../shared/data/ubx absent")

WEEK, TOW, LEAP = 2414, 138488.0, 18


def meas(gnss_id=0, sv_id=12, sig_id=0, freq_id=0, pr_m=21_456_789.123456789,
         cp_cyc=112_754_322.7890625, doppler_hz=-1234.567, cn0_dbhz=44.0, locktime_ms=12_345,
         pr_std_m=0.32, cp_std_cyc=0.004, do_std_hz=0.064, pr_valid=True, cp_valid=True,
         half_cyc=True, sub_half_cyc=False) -> RawxMeasurement:
    return RawxMeasurement(gnss_id, sv_id, sig_id, freq_id, pr_m, cp_cyc, doppler_hz, cn0_dbhz,
                           locktime_ms, pr_std_m, cp_std_cyc, do_std_hz, pr_valid, cp_valid,
                           half_cyc, sub_half_cyc)


def multi_gnss() -> list[RawxMeasurement]:
    """GPS L1/L2, SBAS, Galileo E1/E5b, BDS B1I, QZSS, GLONASS at both ends of the slot range."""
    return [
        meas(0, 5, 0, 0, 20_123_456.789, 105_749_012.25, 1520.125, 47.0, 64_500, 0.32, 0.004, 0.064),
        meas(0, 5, 3, 0, 20_123_460.011, 82_401_234.5, 1184.5, 38.0, 30_000, 0.64, 0.008, 0.128),
        meas(1, 131, 0, 0, 38_000_123.5, 199_700_000.0, -3.25, 40.0, 1000, 2.56, 0.02, 0.256,
             cp_valid=False, half_cyc=False),
        meas(2, 11, 0, 0, 24_111_222.333, 126_705_000.125, -2100.75, 43.0, 50_000, 0.16, 0.012, 0.032),
        meas(2, 11, 5, 0, 24_111_225.0, 97_100_000.5, -1610.0, 41.0, 50_000, 0.16, 0.016, 0.032),
        meas(3, 23, 0, 0, 22_000_000.25, 114_560_000.0, 800.0, 36.0, 5_000, 1.28, 0.024, 0.512),
        meas(5, 2, 0, 0, 37_500_000.5, 197_000_000.75, 12.5, 39.0, 64_000, 0.64, 0.004, 0.064),
        meas(6, 1, 0, 0, 19_500_000.125, 104_000_000.5, 2000.0, 45.0, 20_000, 0.64, 0.008, 0.064),
        meas(6, 24, 0, 13, 21_700_000.875, 116_000_000.25, -900.0, 42.0, 20_000, 0.32, 0.008, 0.064,
             half_cyc=False, sub_half_cyc=True),
    ]


def parse(data: bytes):
    return UBXReader.parse(data, validate=VALCKSUM)


def engine_epoch(data: bytes):
    eng = skyvis.Engine(positioning=False)
    epochs = eng.feed(data) + eng.flush()
    assert len(epochs) == 1
    return epochs[0]


# Expected stdev codes worked out by hand from the interface description's scalings:
# prStdev 0.01·2^n m, cpStdev 0.004·n cycles, doStdev 0.002·2^n Hz; σ rounds up to a step.
PR_CODES = [(0.0, 0), (0.005, 0), (0.01, 0), (0.011, 1), (0.02, 1), (0.05, 3), (0.32, 5),
            (0.33, 6), (float(np.float32(0.04)), 2), (327.68, 15), (400.0, 15), (math.nan, 15)]
CP_CODES = [(0.0, 0), (0.001, 1), (0.004, 1), (0.0041, 2), (0.012, 3), (0.056, 14), (0.0561, 15),
            (0.06, 15), (1.0, 15), (float(np.float32(0.012)), 3), (math.nan, 15)]
DO_CODES = [(0.0, 0), (0.002, 0), (0.003, 1), (0.5, 8), (0.512, 8), (65.536, 15), (99.0, 15),
            (math.nan, 15)]


# -- 1. pyubx2 decodes every RAWX frame to the inputs ------------------------------------

def check_rawx_against_pyubx2(data: bytes, week, tow, leap, ms, leap_valid=True, clk_reset=False):
    msg = parse(data)
    assert msg.identity == "RXM-RAWX"
    assert (msg.rcvTow, msg.week, msg.leapS, msg.numMeas) == (tow, week, leap, len(ms))
    assert (msg.leapSec, msg.clkReset) == (int(leap_valid), int(clk_reset))
    assert data[6 + 13] == 1, "RAWX version 1"
    for i, m in enumerate(ms, start=1):
        g = lambda name: getattr(msg, f"{name}_{i:02d}")  # noqa: E731
        assert g("prMes") == m.pr_m                      # R8: exact
        assert g("cpMes") == m.cp_cyc
        assert g("doMes") == float(np.float32(m.doppler_hz))
        assert (g("gnssId"), g("svId"), g("sigId"), g("freqId")) == (m.gnss_id, m.sv_id, m.sig_id, m.freq_id)
        assert g("cno") == round(m.cn0_dbhz)
        assert g("locktime") == m.locktime_ms
        assert 0.01 * 2 ** g("prStd") == pytest.approx(m.pr_std_m)
        assert 0.004 * g("cpStd") == pytest.approx(m.cp_std_cyc)
        assert 0.002 * 2 ** g("doStd") == pytest.approx(m.do_std_hz)
        assert (g("prValid"), g("cpValid"), g("halfCyc"), g("subHalfCyc")) == \
            (m.pr_valid, m.cp_valid, m.half_cyc, m.sub_half_cyc)


def test_frame_matches_an_independent_framer():
    payload = bytes(range(40))
    assert frame(0x02, 0x13, payload) == make_frame(0x02, 0x13, payload)
    assert frame(0x0A, 0x04, b"") == b"\xb5\x62\x0a\x04\x00\x00\x0e\x34"  # MON-VER poll


def test_rawx_multi_gnss_decodes_in_pyubx2():
    ms = multi_gnss()
    check_rawx_against_pyubx2(rxm_rawx(WEEK, TOW, LEAP, ms), WEEK, TOW, LEAP, ms)


def test_rawx_glonass_freq_id_is_the_raw_slot_plus_7():
    ms = [meas(6, 1, 0, 0), meas(6, 2, 2, 7), meas(6, 24, 0, 13)]
    msg = parse(rxm_rawx(WEEK, TOW, LEAP, ms))
    assert [msg.freqId_01, msg.freqId_02, msg.freqId_03] == [0, 7, 13]


@pytest.mark.parametrize("n", [0, 1, 60, 255])
def test_rawx_measurement_counts(n):
    ms = [meas(sv_id=i % 32 + 1, pr_m=2.0e7 + 1000.0 * i + 0.001 * i) for i in range(n)]
    data = rxm_rawx(WEEK, 0.0, 18, ms, rec_stat_leap_valid=False, clk_reset=True)
    assert len(data) == 8 + 16 + 32 * n
    check_rawx_against_pyubx2(data, WEEK, 0.0, 18, ms, leap_valid=False, clk_reset=True)


@pytest.mark.parametrize("table,field,scale", [(PR_CODES, "pr_std_m", "prStd"),
                                               (CP_CODES, "cp_std_cyc", "cpStd"),
                                               (DO_CODES, "do_std_hz", "doStd")])
def test_stdev_fields_round_up_and_clamp(table, field, scale):
    ms = [meas(**{field: sigma}) for sigma, _code in table]
    msg = parse(rxm_rawx(WEEK, TOW, LEAP, ms))
    got = [getattr(msg, f"{scale}_{i:02d}") for i in range(1, len(ms) + 1)]
    assert got == [code for _sigma, code in table]


def test_cn0_and_locktime_round_and_clamp():
    cases = [  # (cn0 in, cno out, locktime in, locktime out)
        (45.49, 45, 123.4, 123), (45.5, 46, 123.5, 124), (0.4, 0, 0.0, 0), (-5.0, 0, 65_535, 65_535),
        (255.4, 255, 65_535.6, 65_535), (300.0, 255, 1.0e9, 65_535)]
    ms = [meas(cn0_dbhz=c, locktime_ms=lt) for c, _, lt, _ in cases]
    msg = parse(rxm_rawx(WEEK, TOW, LEAP, ms))
    assert [msg.cno_01, msg.cno_02, msg.cno_03, msg.cno_04, msg.cno_05, msg.cno_06] == [c[1] for c in cases]
    assert [getattr(msg, f"locktime_{i:02d}") for i in range(1, 7)] == [c[3] for c in cases]


def test_extreme_observables_are_written_exactly():
    ms = [meas(pr_m=0.0, cp_cyc=-1.0e9, doppler_hz=-50_000.0),
          meas(pr_m=1.0e9 + 2.0 ** -20, cp_cyc=1.0e12, doppler_hz=50_000.0),
          meas(pr_m=3.0e7, cp_cyc=math.nan, cp_valid=False, half_cyc=False)]
    msg = parse(rxm_rawx(WEEK, 604799.999, LEAP, ms))
    assert msg.rcvTow == 604799.999
    assert (msg.prMes_01, msg.cpMes_01, msg.doMes_01) == (0.0, -1.0e9, -50_000.0)
    assert (msg.prMes_02, msg.cpMes_02, msg.doMes_02) == (1.0e9 + 2.0 ** -20, 1.0e12, 50_000.0)
    assert (msg.cpMes_03, msg.cpValid_03) == (0.0, 0)  # invalid phase without a value → 0.0


# -- 2. skyvis' own engine decodes the same bytes -----------------------------------------

def test_a_leap_second_the_receiver_flags_invalid_is_not_taken_for_utc():
    """After a cold start RAWX carries the firmware's default leap second with recStat bit 0
    clear: UTC then takes GPS − UTC = 18 s (IERS, since 2017) for an epoch the table covers,
    and is unknown beyond it; a valid flag is the receiver's word."""
    from skyvis.output import epoch_record

    ms = multi_gnss()
    for week, leap, valid, expected in ((WEEK, 15, False, 18), (WEEK, 15, True, 15), (2450, 15, False, None)):
        ep = engine_epoch(rxm_rawx(week, TOW, leap, ms, rec_stat_leap_valid=valid))
        assert (ep.leap_s, ep.leap_s_valid) == (leap, valid)
        record = epoch_record(ep)
        assert record["leap_s"] == ep.utc_leap_s == expected
        if expected is None:
            assert ep.time_utc is None and record["time_utc"] is None
        else:
            assert ep.time_utc == record["time_utc"] == gpstime.format_utc(gpstime.gps_to_utc(week, TOW, expected))
    # 2026-04-13 14:28:08 − 18 s (the bundled log's time of week).
    assert engine_epoch(rxm_rawx(WEEK, TOW, 15, ms, rec_stat_leap_valid=False)).time_utc.startswith("2026-04-13T14:27:50")


def test_rawx_round_trips_through_the_engine():
    ms = multi_gnss()
    data = rxm_rawx(WEEK, TOW, LEAP, ms)
    ep = engine_epoch(data)
    assert (ep.week, ep.tow, ep.leap_s, ep.leap_s_valid, ep.clock_reset, ep.rawx_version) == \
        (WEEK, TOW, LEAP, True, False, 1)
    assert ep.dropped_measurements == 0
    assert len(ep.meas) == len(ms)
    f32 = np.float32
    for row, m in zip(ep.meas, ms):
        assert row["pseudorange_m"] == m.pr_m and row["carrier_phase_cyc"] == m.cp_cyc
        assert row["doppler_hz"] == f32(m.doppler_hz)
        assert row["cn0_dbhz"] == f32(m.cn0_dbhz)
        # The engine scales ms to s in float32 (3000 ms → 3.0000002 s): equal to 1 ppm.
        assert row["locktime_s"] == pytest.approx(m.locktime_ms * 1e-3, rel=1e-6)
        assert row["pr_std_m"] == pytest.approx(m.pr_std_m, rel=1e-6)
        assert row["cp_std_cyc"] == pytest.approx(m.cp_std_cyc, rel=1e-6)
        assert row["do_std_hz"] == pytest.approx(m.do_std_hz, rel=1e-6)
        assert (row["gnss_id"], row["sv_id"], row["sig_id"], row["freq_id"]) == \
            (m.gnss_id, m.sv_id, m.sig_id, m.freq_id)
        assert (row["pr_valid"], row["cp_valid"], row["half_cyc"], row["sub_half_cyc"]) == \
            (m.pr_valid, m.cp_valid, m.half_cyc, m.sub_half_cyc)
    # The engine's own table (MEASUREMENT_DTYPE, float32 σ and lock time) encodes to the same bytes.
    assert rxm_rawx(WEEK, TOW, LEAP, ep.meas) == data


def test_sixty_measurements_round_trip_through_the_engine():
    ms = [meas(gnss_id=(0, 2, 3, 6)[i % 4], sv_id=i + 1, freq_id=(i % 14) if i % 4 == 3 else 0,
               pr_m=2.0e7 + 12_345.678 * i, cn0_dbhz=20 + i % 30, locktime_ms=1000 * i)
          for i in range(60)]
    data = rxm_rawx(WEEK, TOW, LEAP, ms)
    ep = engine_epoch(data)
    assert len(ep.meas) == 60
    np.testing.assert_array_equal(ep.meas["pseudorange_m"], [m.pr_m for m in ms])
    np.testing.assert_array_equal(ep.meas["cn0_dbhz"], [m.cn0_dbhz for m in ms])
    np.testing.assert_allclose(ep.meas["locktime_s"], [m.locktime_ms * 1e-3 for m in ms], rtol=1e-6)
    assert rxm_rawx(WEEK, TOW, LEAP, ep.meas) == data


def test_empty_epoch_reaches_the_engine():
    ep = engine_epoch(rxm_rawx(WEEK, TOW, LEAP, []))
    assert (ep.week, ep.tow, len(ep.meas)) == (WEEK, TOW, 0)


# -- 3. NAV-PVT ----------------------------------------------------------------------------

def test_gps_to_utc_at_known_instants():
    # The bundled log's first epoch (tests/python/test_cli.py): 2026-04-13T14:27:49.999Z.
    assert gps_to_utc_fields(2414, 138487.999, 18) == (2026, 4, 13, 14, 27, 49, 999_000_000)
    # The GPS epoch itself, before any leap second (IS-GPS-200 §3.3.4).
    assert gps_to_utc_fields(0, 0.0, 0) == (1980, 1, 6, 0, 0, 0, 0)
    # A fraction that rounds up to the next whole second carries into the seconds.
    assert gps_to_utc_fields(2414, 18.9999999999, 18) == (2026, 4, 12, 0, 0, 1, 0)


@pytest.mark.parametrize("week,tow,leap", [(1042, 0.0, 13), (1877, 345_600.25, 17),  # 2016 leap day
                                           (2086, 518_399.5, 18), (2414, 604_799.999, 18),
                                           (3071, 86_400.0, 18), (5000, 1.0, 37)])
def test_gps_to_utc_agrees_with_datetime(week, tow, leap):
    t = gps_to_utc(week, tow, leap)
    assert gps_to_utc_fields(week, tow, leap) == (t.year, t.month, t.day, t.hour, t.minute,
                                                  t.second, t.microsecond * 1000)


def test_nav_pvt_decodes_in_pyubx2():
    data = nav_pvt(138_487_999, 2026, 4, 13, 14, 27, 49, 999_000_000, 3, 0x01, 23,
                   139.7016385, 35.6580992, 84.123, 47.456, 1.234, 2.345,
                   vel_ned_m_s=(1.5, -2.25, 0.125), pdop=1.37, t_acc_ns=25, s_acc_m_s=0.21,
                   head_acc_deg=12.5, head_veh_deg=271.5, mag_dec_deg=-7.25, mag_acc_deg=0.5)
    assert len(data) == 8 + 92
    m = parse(data)
    assert m.identity == "NAV-PVT"
    assert (m.iTOW, m.year, m.month, m.day, m.hour, m.min, m.second, m.nano) == \
        (138_487_999, 2026, 4, 13, 14, 27, 49, 999_000_000)
    assert (m.validDate, m.validTime, m.fullyResolved, m.tAcc) == (1, 1, 1, 25)
    assert (m.fixType, m.gnssFixOk, m.numSV) == (3, 1, 23)
    assert m.lon == pytest.approx(139.7016385, abs=0.5e-7)
    assert m.lat == pytest.approx(35.6580992, abs=0.5e-7)
    assert (m.height, m.hMSL, m.hAcc, m.vAcc) == (84_123, 47_456, 1_234, 2_345)   # mm
    assert (m.velN, m.velE, m.velD, m.gSpeed, m.sAcc) == (1_500, -2_250, 125, 2_704, 210)
    assert m.headMot == pytest.approx(math.degrees(math.atan2(-2.25, 1.5)) % 360, abs=1e-5)
    assert (m.headAcc, m.pDOP) == (pytest.approx(12.5), pytest.approx(1.37))
    assert (m.headVeh, m.magDec, m.magAcc) == (pytest.approx(271.5), pytest.approx(-7.25), pytest.approx(0.5))


def test_nav_pvt_from_gps_decodes_in_pyubx2_and_the_engine():
    pvt = nav_pvt_from_gps(WEEK, TOW, LEAP, -33.8688197, 151.2092955, 58.2, num_sv=17,
                           geoid_sep_m=22.1, h_acc_m=3.2, v_acc_m=5.1, pdop=2.5)
    m = parse(pvt)
    assert (m.iTOW, m.year, m.month, m.day, m.hour, m.min, m.second, m.nano) == \
        (138_488_000, 2026, 4, 13, 14, 27, 50, 0)
    assert (m.fixType, m.numSV, m.height, m.hMSL) == (3, 17, 58_200, 36_100)
    # The engine attaches the NAV-PVT of the same iTOW to the RAWX epoch.
    ep = engine_epoch(rxm_rawx(WEEK, TOW, LEAP, multi_gnss()) + pvt)
    assert ep.receiver["lat_deg"] == pytest.approx(-33.8688197, abs=1e-7)
    assert ep.receiver["lon_deg"] == pytest.approx(151.2092955, abs=1e-7)
    assert ep.receiver["height_m"] == pytest.approx(58.2, abs=1e-3)
    assert ep.time_utc == "2026-04-13T14:27:50.000Z"


def test_nav_pvt_clamps_unsigned_accuracies_and_rejects_bad_values():
    m = parse(nav_pvt_from_gps(WEEK, TOW, LEAP, 0.0, 0.0, 0.0, h_acc_m=1e10, pdop=1e6))
    assert (m.hAcc, m.pDOP) == (2**32 - 1, pytest.approx(655.35))
    with pytest.raises(ValueError, match="lat_deg"):
        nav_pvt_from_gps(WEEK, TOW, LEAP, 91.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="height_m"):
        nav_pvt_from_gps(WEEK, TOW, LEAP, 0.0, 0.0, math.nan)
    with pytest.raises(ValueError, match="h_acc_m"):
        nav_pvt_from_gps(WEEK, TOW, LEAP, 0.0, 0.0, 0.0, h_acc_m=-1.0)


# -- the log writer -------------------------------------------------------------------------

def pyubx2_frames(data: bytes):
    reader = UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL, validate=VALCKSUM, quitonerror=2)
    return [(raw, parsed) for raw, parsed in reader]


@pytest.mark.parametrize("name", ["sim.ubx", "sim.ubx.gz"])
def test_log_writer_writes_and_counts(tmp_path, name):
    path = tmp_path / name
    sfrbx = make_frame(0x02, 0x13, bytes([0, 5, 0, 0, 10, 1, 2, 0]) + bytes(40))
    with UbxLogWriter(path) as log:
        for k in range(3):
            log.write_rawx(WEEK, TOW + k, LEAP, multi_gnss())
            log.write_nav_pvt_from_gps(WEEK, TOW + k, LEAP, 35.0, 139.0, 40.0, num_sv=9)
        log.write_frame(sfrbx)
    assert log.counts == {"RXM-RAWX": 3, "NAV-PVT": 3, "RXM-SFRBX": 1}
    data = path.read_bytes()
    data = gzip.decompress(data) if name.endswith(".gz") else data
    assert len(data) == log.bytes_written
    frames = pyubx2_frames(data)
    assert [p.identity for _, p in frames] == ["RXM-RAWX", "NAV-PVT"] * 3 + ["RXM-SFRBX"]
    assert frames[-1][0] == sfrbx
    assert len(engine_epochs(data)) == 3


def engine_epochs(data: bytes):
    eng = skyvis.Engine(positioning=False)
    return eng.feed(data) + eng.flush()


def test_log_writer_leaves_a_given_file_open_and_rejects_broken_frames():
    buf = io.BytesIO()
    good = rxm_rawx(WEEK, TOW, LEAP, [meas()])
    with UbxLogWriter(buf) as log:
        log.write_frame(good)
        with pytest.raises(ValueError, match="checksum"):
            log.write_frame(good[:-1] + bytes([good[-1] ^ 1]))
        with pytest.raises(ValueError, match="length"):
            log.write_frame(good[:-3] + good[-2:])
        with pytest.raises(ValueError, match="0xB5 0x62"):
            log.write_frame(b"\x00" + good[1:])
    assert not buf.closed and buf.getvalue() == good and log.counts == {"RXM-RAWX": 1}
    with pytest.raises(ValueError, match="closed"):
        log.write_frame(good)


# -- 4. SFRBX frames of a real log and their times -----------------------------------------

def bds_d1_end_gps_s(msg) -> float | None:
    """GPS time of week at the end of a BeiDou D1 subframe: SOW (BDS ICD §5.2.4.6, words 1-2,
    start of the subframe) + 6 s subframe + 14 s BDT→GPST. None for other frames."""
    if msg.gnssId != 3 or msg.numWords != 10 or not 6 <= msg.svId <= 58:  # GEO sats send D2
        return None
    w1, w2 = msg.dwrd_01 & 0x3FFFFFFF, msg.dwrd_02 & 0x3FFFFFFF
    if w1 >> 19 != 0x712:
        return None
    return float((((w1 >> 4) & 0xFF) << 12 | (w2 >> 18) & 0xFFF) + 6 + 14)


@needs_3h
def test_read_sfrbx_frames_matches_pyubx2_on_the_long_log():
    frames = read_sfrbx_frames(SFRBX_3H)
    reference = [(raw, p) for raw, p in pyubx2_frames(SFRBX_3H.read_bytes()) if p.identity == "RXM-SFRBX"]
    assert len(frames) == len(reference) == 49_773
    assert all(f.raw == raw for f, (raw, _) in zip(frames, reference))
    times = np.array([f.gps_time_s for f in frames])
    assert np.all(np.diff(times) >= 0)
    # Cross-check against a different constellation's clock: BeiDou D1 SOW, decoded from
    # pyubx2's words. Frames are timed by GPS subframes, which end on the same 6 s grid.
    bds = [(i, t) for i, (_, p) in enumerate(reference) if (t := bds_d1_end_gps_s(p)) is not None]
    assert len(bds) > 1000
    for i, t in (bds[0], bds[len(bds) // 2], bds[-1]):
        assert abs(frames[i].tow_s - t) <= 12.0
    # The whole log is one GPS week (2414, WN 366 of era 2) and lasts 82 min, not the 3 h its
    # name suggests: GPS 595320 s → 600234 s of week, i.e. 21:21:42 → 22:43:36 UTC on 2026-04-18.
    assert {f.week for f in frames} == {2414}
    assert times[-1] - times[0] == pytest.approx(bds[-1][1] - bds[0][1], abs=12.0)
    assert 4800 <= times[-1] - times[0] <= 5000
    start = gps_to_utc(frames[0].week, frames[0].tow_s, 18)
    assert start.date() == dt.date(2026, 4, 18)


def gps_subframe(sv: int, tow_count: int, subframe_id: int, wn10: int = 0) -> bytes:
    """An RXM-SFRBX frame holding a GPS L1 C/A subframe: TLM preamble, HOW TOW count and id,
    and in subframe 1 the 10-bit week number (IS-GPS-200 Figure 20-1; ICD bit 1 = bit 29)."""
    words = [0x8B << 22, (tow_count << 13) | (subframe_id << 8),
             (wn10 << 20) if subframe_id == 1 else 0] + [0] * 7
    return make_frame(0x02, 0x13, bytes([0, sv, 0, 0, 10, 3, 2, 0]) + struct.pack("<10I", *words))


def galileo_page(sv: int) -> bytes:
    return make_frame(0x02, 0x13, bytes([2, sv, 1, 0, 8, 4, 2, 0]) + bytes(32))


@pytest.mark.parametrize("gz", [False, True])
def test_sfrbx_times_across_a_week_rollover(tmp_path, gz):
    stream = [galileo_page(7),                    # before any GPS time → first GPS time
              gps_subframe(3, 100_798, 3),       # ends 604788 s of week 2414
              b"junk\xb5\x62\x02",               # damaged bytes between frames are skipped
              gps_subframe(3, 100_799, 4),       # ends 604794
              gps_subframe(9, 100_798, 3),       # a late frame: time does not go back
              gps_subframe(3, 0, 5),             # ends at the week boundary (HOW TOW wraps to 0)
              galileo_page(7),
              gps_subframe(3, 1, 1, wn10=367),   # subframe 1 of week 2415 (= 2048 + 367)
              gps_subframe(3, 2, 2)]
    data = b"".join(stream)
    path = tmp_path / ("log.ubx.gz" if gz else "log.ubx")
    path.write_bytes(gzip.compress(data) if gz else data)
    frames = read_sfrbx_frames(path)
    w = 2415 * 604800
    assert [f.gps_time_s for f in frames] == [w - 12, w - 12, w - 6, w - 6, w, w, w + 6, w + 12]
    assert [f.raw for f in frames] == [s for s in stream if s[:2] == b"\xb5\x62" and len(s) > 8]
    assert (frames[-1].week, frames[-1].tow_s) == (2415, 12.0)
    # week_hint picks the 1024-week era: WN 367 near week 1300 is week 1391.
    assert read_sfrbx_frames(path, week_hint=1300)[0].gps_time_s == 1391 * 604800 - 12


def test_sfrbx_times_without_gps_subframes_are_nan(tmp_path):
    path = tmp_path / "gal.ubx"
    path.write_bytes(galileo_page(1) + galileo_page(2))
    frames = read_sfrbx_frames(path)
    assert len(frames) == 2 and all(math.isnan(f.gps_time_s) for f in frames)


# -- 5. hostile inputs -----------------------------------------------------------------------

def test_too_many_measurements():
    with pytest.raises(ValueError, match="at most 255"):
        rxm_rawx(WEEK, TOW, LEAP, [meas(sv_id=1)] * 256)


def test_nan_pseudorange():
    with pytest.raises(ValueError, match=r"measurement 1 \(gnssId 2 svId 7 sigId 0\): pseudorange"):
        rxm_rawx(WEEK, TOW, LEAP, [meas(), meas(gnss_id=2, sv_id=7, pr_m=math.nan)])


def test_nan_pseudorange_in_an_engine_table():
    rows = engine_epoch(rxm_rawx(WEEK, TOW, LEAP, multi_gnss())).meas.copy()
    rows["pseudorange_m"][3] = np.nan
    with pytest.raises(ValueError, match="pseudorange"):
        rxm_rawx(WEEK, TOW, LEAP, rows)


@pytest.mark.parametrize("kwargs,match", [
    (dict(cp_cyc=math.nan), "cp_valid is set"), (dict(doppler_hz=math.inf), "Doppler"),
    (dict(cn0_dbhz=math.nan), "C/N0"), (dict(locktime_ms=-1.0), "locktime_ms"),
    (dict(pr_std_m=-0.1), "pr_std_m"), (dict(sv_id=256), "sv_id"), (dict(freq_id=-1), "freq_id")])
def test_bad_measurement_fields(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rxm_rawx(WEEK, TOW, LEAP, [meas(**kwargs)])


@pytest.mark.parametrize("week,tow,leap,match", [(WEEK, 604800.0, LEAP, "rcv_tow_s"),
                                                 (WEEK, math.nan, LEAP, "rcv_tow_s"),
                                                 (70000, TOW, LEAP, "week"), (WEEK, TOW, 200, "leap_s")])
def test_bad_rawx_header(week, tow, leap, match):
    with pytest.raises(ValueError, match=match):
        rxm_rawx(week, tow, leap, [])
