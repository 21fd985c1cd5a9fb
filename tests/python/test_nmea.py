# SPDX-License-Identifier: BSD-3-Clause
"""NMEA sentences from epoch records, parsed back by pynmeagps (an independent implementation)."""
from __future__ import annotations

import datetime as dt
import io
import re

import pytest
from pynmeagps import VALCKSUM, VALMSGID, NMEAReader
from pynmeagps.exceptions import NMEAParseError
from pynmeagps.nmeahelpers import calc_checksum

from skyvis.geoid import undulation_m
from skyvis.nmea import NmeaWriter, epoch_sentences

VALIDATE = VALCKSUM | VALMSGID  # bad checksums and unknown sentences raise


def sat(gnss, sv, az, el, cn0=40.0, used=True, tracked=True):
    return {"gnss": gnss, "sv": sv, "az": az, "el": el, "cn0": cn0, "res": 0.5, "w": 1.0,
            "used": used, "tracked": tracked, "label": "LOS"}


def record(**kw):
    r = {
        "week": 2312, "tow": 302418.0, "time_utc": "2024-05-01T12:00:00.000Z", "leap_s": 18,
        "fix": True, "reason": None, "mode": "wls",
        "lat": 22.30115538, "lon": 114.17900033, "height": 6.5958929,
        "ecef": [-2418000.0, 5386000.0, 2405000.0], "clock_bias_m": {"GPS": 1234.5},
        "nsat_used": 4, "pdop": 1.83, "hdop": 0.91, "vdop": 1.57, "receiver": None,
        "sats": [sat("GPS", 5, 41.3, 62.7), sat("GPS", 13, 211.6, 34.2, cn0=36.4),
                 sat("GPS", 20, 300.0, 15.5, cn0=28.9), sat("GPS", 29, 95.1, 8.0, cn0=31.2)],
        "meas": [],
    }
    r.update(kw)
    return r


def parse_all(sentences):
    out = []
    for s in sentences:
        assert s.startswith("$") and "\r" not in s and "\n" not in s
        assert len(s) + 2 <= 82, s  # NMEA 0183 maximum sentence length including CR LF
        out.append(NMEAReader.parse(s, validate=VALIDATE))
    return out


def of(parsed, msg_id):
    return [m for m in parsed if m.msgID == msg_id]


def gsv_groups(parsed):
    """{(talker, signal ID): {svid: (elv, az, cno)}} from all GSV sentences, checking each
    group's message sequence (a sequence per talker and signal ID, NMEA 4.10)."""
    groups = {}
    for key in sorted({(m.talker, str(m.signalID)) for m in of(parsed, "GSV")}):
        msgs = [m for m in of(parsed, "GSV") if (m.talker, str(m.signalID)) == key]
        assert [m.msgNum for m in msgs] == list(range(1, len(msgs) + 1))
        assert all(m.numMsg == len(msgs) for m in msgs)
        rows = {}
        for m in msgs:
            for i in range(1, 5):
                svid = getattr(m, f"svid_{i:02d}", None)
                if svid not in (None, ""):
                    rows[svid] = (getattr(m, f"elv_{i:02d}"), getattr(m, f"az_{i:02d}"), getattr(m, f"cno_{i:02d}"))
        assert all(m.numSV == len(rows) for m in msgs)
        groups[key] = rows
    return groups


def gsv_table(parsed):
    """{talker: {svid: (elv, az, cno)}} over every signal group (each satellite in one)."""
    table = {}
    for (talker, _), rows in gsv_groups(parsed).items():
        assert not set(rows) & set(table.get(talker, {}))
        table.setdefault(talker, {}).update(rows)
    return table


def test_every_sentence_has_a_valid_checksum_and_a_corrupted_one_is_refused():
    sentences = epoch_sentences(record())
    assert [s[3:6] for s in sentences] == ["RMC", "GGA", "GSA", "GSV"]
    for s in sentences:
        body, cs = s[1:].split("*")
        assert cs == calc_checksum(body)
    parse_all(sentences)
    bad = sentences[1][:-2] + ("00" if sentences[1][-2:] != "00" else "11")
    with pytest.raises(NMEAParseError):
        NMEAReader.parse(bad, validate=VALIDATE)


@pytest.mark.parametrize(
    "lat, lon",
    [
        pytest.param(22.30115538, 114.17900033, id="hong-kong-lon-over-100"),
        pytest.param(-33.85678912, -151.21529876, id="south-west"),
        pytest.param(-0.00012345, -0.00098765, id="near-zero-south-west"),
        pytest.param(51.47787000, -0.00147000, id="greenwich"),
        pytest.param(22.99999999999, 113.99999999999, id="minutes-round-up-to-60"),
        pytest.param(-45.999999995, -179.9999999999, id="round-up-to-180-west"),
        pytest.param(89.99999999999, 9.99999999999, id="round-up-to-90"),
    ],
)
def test_gga_and_rmc_position(lat, lon):
    r = record(lat=lat, lon=lon, height=-12.3456)
    parsed = parse_all(epoch_sentences(r))
    (gga,) = of(parsed, "GGA")
    (rmc,) = of(parsed, "RMC")
    for m in (gga, rmc):
        # 5 decimal arc minutes = 1.7e-7 deg resolution; half of that is the rounding error
        assert m.lat == pytest.approx(lat, abs=0.51e-5 / 60)
        assert m.lon == pytest.approx(lon, abs=0.51e-5 / 60)
        assert m.NS == ("N" if lat >= 0 else "S") and m.EW == ("E" if lon >= 0 else "W")
    fields = epoch_sentences(r)[1].split(",")
    assert re.fullmatch(r"\d{4}\.\d{5}", fields[2]) and re.fullmatch(r"\d{5}\.\d{5}", fields[4])
    assert float(fields[2][2:]) < 60 and float(fields[4][3:]) < 60  # never "2259.99999"→"2260.00000"
    assert gga.quality == 1 and rmc.status == "A"
    assert gga.numSV == r["nsat_used"]
    assert gga.HDOP == pytest.approx(r["hdop"], abs=0.005)
    # Above mean sea level, with the separation that gives the ellipsoidal height back.
    assert gga.sep == pytest.approx(undulation_m(lat, lon), abs=0.0005)
    assert gga.alt + gga.sep == pytest.approx(r["height"], abs=0.001) and gga.altUnit == "M" and gga.sepUnit == "M"


def test_time_and_date_from_time_utc_with_carry():
    r = record(time_utc="2024-12-31T23:59:59.996Z")
    parsed = parse_all(epoch_sentences(r))
    (gga,) = of(parsed, "GGA")
    (rmc,) = of(parsed, "RMC")
    assert gga.time == dt.time(0, 0, 0) and rmc.time == dt.time(0, 0, 0)
    assert rmc.date == dt.date(2025, 1, 1)
    (rmc,) = of(parse_all(epoch_sentences(record(time_utc="2024-05-13T10:00:00.000Z"))), "RMC")
    assert rmc.date == dt.date(2024, 5, 13)  # day and month apart: ddmmyy, not mmddyy
    r = record(time_utc="2024-05-01T08:07:06.120Z")
    (gga,) = of(parse_all(epoch_sentences(r)), "GGA")
    assert epoch_sentences(r)[1].split(",")[1] == "080706.12"
    assert gga.time.replace(microsecond=0) == dt.time(8, 7, 6)


def test_no_fix_epoch_has_quality_0_and_empty_position():
    r = record(fix=False, reason="not enough satellites", lat=None, lon=None, height=None,
               nsat_used=0, pdop=None, hdop=None, vdop=None,
               sats=[sat("GPS", 5, 41.3, 62.7, used=False), sat("Galileo", 11, 10.0, 20.0, used=False)])
    parsed = parse_all(epoch_sentences(r))
    (gga,) = of(parsed, "GGA")
    assert gga.quality == 0 and gga.numSV == 0
    assert gga.lat == "" and gga.lon == "" and gga.alt == "" and gga.HDOP == ""
    assert gga.time == dt.time(12, 0, 0)
    (rmc,) = of(parsed, "RMC")
    assert rmc.status == "V" and rmc.lat == "" and rmc.posMode == "N"
    for m in of(parsed, "GSA"):
        assert m.navMode == 1 and m.svid_01 == ""
    assert set(gsv_table(parsed)) == {"GP", "GA"}  # satellites are still in view


def test_unknown_utc_leaves_time_fields_empty():
    parsed = parse_all(epoch_sentences(record(time_utc=None)))
    assert of(parsed, "GGA")[0].time == "" and of(parsed, "RMC")[0].date == ""


def test_single_system_uses_its_own_talker():
    r = record(sats=[sat("Galileo", sv, 30.0 * sv, 40.0) for sv in (2, 7, 11, 30)])
    parsed = parse_all(epoch_sentences(r))
    assert {m.talker for m in parsed} == {"GA"}
    assert [int(m.systemId, 16) for m in of(parsed, "GSA")] == [3]


def test_more_than_12_used_satellites_and_mixed_systems():
    gps = [sat("GPS", sv, 17.0 * sv, 5.0 + 2.5 * sv) for sv in range(1, 15)]  # 14 used
    gal = [sat("Galileo", sv, 360.0 - 9 * sv, 20.0 + sv) for sv in (1, 3, 5, 36)]
    bds = [sat("BeiDou", sv, 120.0, 50.0) for sv in (23, 63)]
    glo = [sat("GLONASS", 7, 80.0, 25.0), sat("GLONASS", 24, 81.0, 26.0, used=False)]
    qzss = [sat("QZSS", 2, 170.0, 70.0)]
    sbas = [sat("SBAS", 131, 200.0, 40.0, used=False)]
    sats = gps + gal + bds + glo + qzss + sbas
    used = [s for s in sats if s["used"]]
    r = record(sats=sats, nsat_used=len(used), pdop=1.11, hdop=0.62, vdop=0.92)
    parsed = parse_all(epoch_sentences(r))
    assert {m.talker for m in of(parsed, "GGA") + of(parsed, "RMC") + of(parsed, "GSA")} == {"GN"}
    assert of(parsed, "GGA")[0].numSV == len(used) == 22

    gsa_ids = {}
    for m in of(parsed, "GSA"):
        ids = [getattr(m, f"svid_{i:02d}") for i in range(1, 13)]
        gsa_ids.setdefault(int(m.systemId, 16), []).append([i for i in ids if i != ""])
        assert (m.PDOP, m.HDOP, m.VDOP) == (1.11, 0.62, 0.92)
    assert [len(c) for c in gsa_ids[1]] == [12, 2]  # GPS split across two GSA
    expected = {1: list(range(1, 15)), 2: [71], 3: [1, 3, 5, 36], 4: [23, 63], 5: [2]}
    assert {k: sorted(sum(v, [])) for k, v in gsa_ids.items()} == expected

    table = gsv_table(parsed)
    assert set(table) == {"GP", "GL", "GA", "GB", "GQ"}
    assert set(table["GP"]) == set(range(1, 15)) | {131 - 87}  # SBAS listed with GPS as 33..64
    assert set(table["GL"]) == {71, 88}  # slot + 64
    assert set(table["GQ"]) == {2}


def test_gsv_lists_every_satellite_above_the_horizon_with_its_values():
    sats = [
        sat("GPS", 5, 41.3, 62.7, cn0=44.6),
        sat("GPS", 7, 359.6, 0.2, cn0=None, used=False, tracked=False),  # in view, not tracked
        sat("GPS", 9, 100.0, -2.0, cn0=None, used=False, tracked=False),  # below the horizon
        sat("GPS", 12, 0.4, 89.6, cn0=51.2),
        sat("GPS", 15, 180.0, 10.0, cn0=22.1, used=False),
        sat("GPS", 18, 270.5, 33.3, cn0=None, used=False, tracked=False),
        sat("GPS", 21, 12.0, 45.0, cn0=38.0),
        sat("Galileo", 11, 250.2, 17.8, cn0=35.5),
        sat("BeiDou", 23, 123.4, 56.7, cn0=40.4),
        sat("GLONASS", 7, 300.0, 12.0, cn0=None, used=False, tracked=False),
        sat("GLONASS", 9, 90.0, 0.0, cn0=None, used=False, tracked=False),  # on the horizon: in view (nmea.py)
    ]
    r = record(sats=sats, nsat_used=5)
    parsed = parse_all(epoch_sentences(r))
    table = gsv_table(parsed)
    talker = {"GPS": "GP", "Galileo": "GA", "BeiDou": "GB", "GLONASS": "GL"}
    in_view = [s for s in sats if s["el"] >= 0]
    assert sum(len(v) for v in table.values()) == len(in_view)
    assert 9 not in table["GP"]
    assert 73 in table["GL"]  # GLONASS 9 at 0.0°
    assert len(of(parsed, "GSV")) == 2 + 1 + 1 + 1  # 6 GPS in view -> 2 sentences
    for s in in_view:
        svid = s["sv"] + 64 if s["gnss"] == "GLONASS" else s["sv"]
        elv, az, cno = table[talker[s["gnss"]]][svid]
        assert abs(elv - s["el"]) <= 0.5
        assert 0 <= az <= 359 and abs((az - s["az"] + 180) % 360 - 180) <= 0.5
        if s["tracked"]:
            assert abs(cno - s["cn0"]) <= 0.5
        else:
            assert cno == ""


def test_duplicate_satellite_rows_are_merged():
    sats = [sat("GPS", 5, 41.3, 62.7, cn0=30.0, used=False), sat("GPS", 5, 41.3, 62.7, cn0=44.0, used=True)]
    parsed = parse_all(epoch_sentences(record(sats=sats, nsat_used=1)))
    assert gsv_table(parsed)["GP"] == {5: (63, 41, 44)}
    assert of(parsed, "GSA")[0].svid_01 == 5


def test_gps_talker_mode_and_bad_mode():
    r = record(sats=[sat("GPS", 5, 1.0, 50.0), sat("Galileo", 11, 2.0, 60.0)], nsat_used=2)
    parsed = parse_all(epoch_sentences(r, talker_mode="gps"))
    assert {m.talker for m in parsed if m.msgID != "GSV"} == {"GP"}
    assert sorted(int(m.systemId, 16) for m in of(parsed, "GSA")) == [1, 3]
    assert not of(parse_all(epoch_sentences(r, rmc_sentence=False)), "RMC")
    with pytest.raises(ValueError):
        epoch_sentences(r, talker_mode="GN")


def test_writer_output_reads_back_as_a_stream():
    records = [record(), record(tow=302419.0, time_utc="2024-05-01T12:00:01.000Z", fix=False, lat=None,
                                lon=None, height=None, nsat_used=0)]
    out = io.StringIO()
    w = NmeaWriter(out)
    for r in records:
        w.write(r)
    w.close()
    text = out.getvalue()
    assert text.endswith("\r\n") and "\n\n" not in text and text.count("$") == text.count("\r\n")
    stream = NMEAReader(io.BytesIO(text.encode("ascii")), validate=VALIDATE)
    got = [parsed for _, parsed in stream]
    expected = sum(len(epoch_sentences(r)) for r in records)
    assert len(got) == expected
    assert [m.quality for m in got if m.msgID == "GGA"] == [1, 0]


def test_gsv_signal_ids_name_each_satellites_primary_signal():
    # The bundled F9P log's last fix: satellites whose strongest signal is Galileo E5b or
    # GLONASS L2 beside the L1 ones — each listed under the signal ID that pynmeagps' table
    # names for its signal (before, every one was listed as L1 / E1).
    from pynmeagps.nmeatypes_decodes import SIGNALID

    from conftest import BUNDLED_LOG
    from skyvis import replay
    from skyvis.output import epoch_record

    names = {"GPS": "GPS", "Galileo": "Galileo", "BeiDou": "BeiDou", "QZSS": "QZSS", "GLONASS": "GLONASS"}
    # u-blox signal name -> the words pynmeagps' label has for that signal (written here, not
    # taken from skyvis' table; "L2 CL" is not in "L2 CM", "L5 I" not in "L5 Q")
    words = {"L1C/A": "L1C/A", "L2CL": "L2 CL", "L2CM": "L2 CM", "L5I": "L5 I", "L5Q": "L5 Q", "L1S": "L1S",
             "E1C": "E1", "E1B": "E1", "E5aI": "E5 a", "E5aQ": "E5 a", "E5bI": "E5 b", "E5bQ": "E5 b",
             "B1I D1": "B1I", "B1I D2": "B1I", "B2I D1": "B2I", "B2I D2": "B2I", "B1Cp": "B1 C", "B1Cd": "B1 C",
             "B2ap": "B2 a", "B2ad": "B2 a", "L1OF": "L1 OF", "L2OF": "L2 OF"}
    record = epoch_record([e for e in replay(BUNDLED_LOG) if e.fix][-1])
    groups = gsv_groups(parse_all(epoch_sentences(record)))
    system_of_talker = {"GP": "1", "GL": "2", "GA": "3", "GB": "4", "GQ": "5"}
    seen = set()
    for (talker, signal), rows in groups.items():
        label = SIGNALID[(system_of_talker[talker], signal)]
        for svid in rows:
            (s,) = [x for x in record["sats"] if names.get(x["gnss"]) and x["sv"] + (64 if x["gnss"] == "GLONASS" else 0)
                    == svid and {"GPS": "GP", "GLONASS": "GL", "Galileo": "GA", "BeiDou": "GB",
                                 "QZSS": "GQ"}[x["gnss"]] == talker]
            if s["sig"] is None:
                continue  # not tracked: the system's L1 group
            assert words[s["sig"]] in label, (s["sig"], label)
            seen.add((s["gnss"], signal))
    assert {("Galileo", "2"), ("GLONASS", "3")} <= seen  # E5b and L2 OF groups, beside the L1 ones
