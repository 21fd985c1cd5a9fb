# SPDX-License-Identifier: BSD-3-Clause
"""NMEA 0183 v4.10 sentences (RMC, GGA, GSA, GSV) from one skyvis epoch record.

Works on the JSON-lines record dict (README schema) and needs neither the engine nor any
third-party package, so it can convert recorded ``.jsonl`` files as well as live epochs.

Conventions (NMEA 0183 v4.10, QZSS and NavIC as in v4.11):

* Talkers: GGA, RMC and GSA use ``GN`` when satellites of several systems are used, else the
  system's own talker (GP, GL, GA, GB, GQ, GI). GSV is always per system.
* GSA system ID (last field): 1 GPS (and SBAS), 2 GLONASS, 3 Galileo, 4 BeiDou, 5 QZSS, 6 NavIC.
  At most 12 satellite ids fit one GSA; a system with more used satellites gets further GSA
  sentences with the same system ID.
* Satellite ids: GPS PRN 1–32, SBAS PRN − 87 (33–64, listed with GPS), GLONASS slot + 64
  (65–96), Galileo 1–36, BeiDou 1–63, QZSS 1–10, NavIC 1–14. A GLONASS satellite with an unknown
  slot has no NMEA id and is left out.
* GSV lists every satellite with elevation ≥ 0, tracked or not (SNR empty when not tracked), and
  the tracked ones whose position is not known yet with empty elevation and azimuth, as
  receivers do. The SNR is the record's per-satellite C/N0, that of its primary signal, and the
  satellite is listed in the GSV group of that signal's NMEA 4.11 signal ID (GPS L1 C/A 1,
  L2 CM 5, L2 CL 6, L5 I 7, L5 Q 8; Galileo E5a 1, E5b 2, E1 7; BeiDou B1I 1, B1C 3, B2a 5,
  B2I B; QZSS L1 C/A 1, L1S 4, L2 CM 5, L2 CL 6, L5 I 7, L5 Q 8; GLONASS L1 OF 1, L2 OF 3;
  NavIC L5 A 1). Satellites not tracked go in the group of the system's L1/E1/B1I signal.
* Altitude: GGA's altitude is above mean sea level, the ellipsoidal height less the EGM96 geoid
  undulation N (:mod:`skyvis.geoid`: EGM96 to 0.2 m on average, up to ~8 m in the Andes and
  Himalaya), and the geoid separation field is N, so altitude + separation is the WGS-84
  ellipsoidal height.
* Epochs without a fix: GGA with quality 0 and empty position fields, RMC status V, GSA with
  navigation mode 1 and no ids, as receivers do. Time fields are empty while UTC is unknown.
* RMC speed and course are empty: the record has no velocity.

Sentences are returned without the ``\\r\\n`` terminator; :class:`NmeaWriter` adds it.
"""
from __future__ import annotations

import datetime as _dt
from typing import IO, Iterable, Optional

from skyvis.geoid import undulation_m

#: skyvis system name → (NMEA talker, NMEA 4.10/4.11 system ID, GSV signal ID).
_SYSTEMS = {
    "GPS": ("GP", 1, 1),
    "SBAS": ("GP", 1, 1),
    "GLONASS": ("GL", 2, 1),
    "Galileo": ("GA", 3, 7),
    "BeiDou": ("GB", 4, 1),
    "QZSS": ("GQ", 5, 1),
    "NavIC": ("GI", 6, 1),
}
#: (skyvis system, u-blox signal name) → NMEA 4.11 GSV signal ID (absent: the system's default).
_SIGNAL_IDS = {
    ("GPS", "L1C/A"): 1, ("GPS", "L2CM"): 5, ("GPS", "L2CL"): 6, ("GPS", "L5I"): 7, ("GPS", "L5Q"): 8,
    ("SBAS", "L1C/A"): 1,
    ("Galileo", "E1C"): 7, ("Galileo", "E1B"): 7, ("Galileo", "E5aI"): 1, ("Galileo", "E5aQ"): 1,
    ("Galileo", "E5bI"): 2, ("Galileo", "E5bQ"): 2,
    ("BeiDou", "B1I D1"): 1, ("BeiDou", "B1I D2"): 1, ("BeiDou", "B2I D1"): 0xB, ("BeiDou", "B2I D2"): 0xB,
    ("BeiDou", "B1Cp"): 3, ("BeiDou", "B1Cd"): 3, ("BeiDou", "B2ap"): 5, ("BeiDou", "B2ad"): 5,
    ("QZSS", "L1C/A"): 1, ("QZSS", "L1S"): 4, ("QZSS", "L2CM"): 5, ("QZSS", "L2CL"): 6, ("QZSS", "L5I"): 7,
    ("QZSS", "L5Q"): 8,
    ("GLONASS", "L1OF"): 1, ("GLONASS", "L2OF"): 3,
    ("NavIC", "L5A"): 1,
}
#: System ID → talker, for the sentences that are grouped by NMEA system (SBAS folds into GPS).
_TALKER_OF_SYSTEM = {1: "GP", 2: "GL", 3: "GA", 4: "GB", 5: "GQ", 6: "GI"}
_TALKER_MODES = ("multi", "gps")
_MAX_GSA_IDS = 12
_SATS_PER_GSV = 4


def checksum(body: str) -> str:
    """NMEA 0183 checksum: XOR of every character between ``$`` and ``*``, two hex digits."""
    c = 0
    for ch in body:
        c ^= ord(ch)
    return f"{c:02X}"


def sentence(body: str) -> str:
    """``$body*CS`` (no line terminator)."""
    return f"${body}*{checksum(body)}"


def nmea_svid(gnss: str, sv: int) -> Optional[int]:
    """NMEA 4.10/4.11 satellite id of a skyvis (system, sv), or None when it has none."""
    if gnss == "GPS":
        return sv if 1 <= sv <= 32 else None
    if gnss == "SBAS":
        return sv - 87 if 120 <= sv <= 151 else None
    if gnss == "GLONASS":
        if 1 <= sv <= 32:
            return sv + 64
        return sv if 65 <= sv <= 96 else None
    if gnss == "Galileo":
        return sv if 1 <= sv <= 36 else None
    if gnss == "BeiDou":
        return sv if 1 <= sv <= 63 else None
    if gnss == "QZSS":
        if 193 <= sv <= 202:  # QZSS PRN rather than u-blox svId
            return sv - 192
        return sv if 1 <= sv <= 10 else None
    if gnss == "NavIC":
        return sv if 1 <= sv <= 14 else None
    return None


def format_lat(lat_deg: float) -> tuple[str, str]:
    """``ddmm.mmmmm`` and N/S. Minutes are rounded first, so 59.999996′ carries into the degree."""
    return _dmm(lat_deg, 2), "N" if lat_deg >= 0 else "S"


def format_lon(lon_deg: float) -> tuple[str, str]:
    """``dddmm.mmmmm`` and E/W."""
    return _dmm(lon_deg, 3), "E" if lon_deg >= 0 else "W"


def _dmm(angle_deg: float, deg_digits: int) -> str:
    units = round(abs(angle_deg) * 60.0 * 100000)  # 1e-5 arc minutes
    deg, rest = divmod(units, 60 * 100000)
    minutes, frac = divmod(rest, 100000)
    return f"{deg:0{deg_digits}d}{minutes:02d}.{frac:05d}"


def _utc(record: dict) -> Optional[_dt.datetime]:
    """UTC of the epoch rounded to 10 ms (the resolution of hhmmss.ss), or None."""
    s = record.get("time_utc")
    if not s:
        return None
    t = _dt.datetime.fromisoformat(s.replace("Z", "+00:00"))
    cs = round(t.microsecond / 10000)
    return t.replace(microsecond=0) + _dt.timedelta(milliseconds=10 * cs)


def _hhmmss(t: Optional[_dt.datetime]) -> str:
    return "" if t is None else f"{t:%H%M%S}.{t.microsecond // 10000:02d}"


def _f(x: Optional[float], fmt: str) -> str:
    return "" if x is None else format(x, fmt)


def _has_fix(record: dict) -> bool:
    return bool(record.get("fix")) and record.get("lat") is not None and record.get("lon") is not None


def _satellites(record: dict) -> list[dict]:
    """One entry per (system, NMEA id), merged if the record repeats a satellite per signal."""
    merged: dict[tuple[int, int], dict] = {}
    for s in record.get("sats") or []:
        gnss = s.get("gnss")
        if gnss not in _SYSTEMS or s.get("sv") is None:
            continue
        svid = nmea_svid(gnss, int(s["sv"]))
        if svid is None:
            continue
        key = (_SYSTEMS[gnss][1], svid)
        m = merged.setdefault(key, {"gnss": gnss, "system_id": key[0], "svid": svid, "az": None,
                                    "el": None, "cn0": None, "used": False, "tracked": False,
                                    "signal_id": _SYSTEMS[gnss][2]})
        m["used"] |= bool(s.get("used"))
        m["tracked"] |= bool(s.get("tracked"))
        if s.get("el") is not None and s.get("az") is not None:
            m["el"], m["az"] = float(s["el"]), float(s["az"])
        if s.get("cn0") is not None and (m["cn0"] is None or s["cn0"] > m["cn0"]):
            m["cn0"] = float(s["cn0"])  # the strongest signal's C/N0, under its signal ID
            m["signal_id"] = _SIGNAL_IDS.get((gnss, s.get("sig")), _SYSTEMS[gnss][2])
    return [merged[k] for k in sorted(merged)]


def _position_talker(system_ids: Iterable[int], talker_mode: str) -> str:
    ids = set(system_ids)
    if talker_mode == "gps":
        return "GP"
    if len(ids) == 1:
        return _TALKER_OF_SYSTEM[next(iter(ids))]
    return "GN" if ids else "GP"


def gga(record: dict, talker: str) -> str:
    """GGA: time, position, quality, satellites used, HDOP, altitude above mean sea level and
    geoid separation (see module)."""
    t = _hhmmss(_utc(record))
    if _has_fix(record):
        lat, ns = format_lat(record["lat"])
        lon, ew = format_lon(record["lon"])
        h = record.get("height")
        n = None if h is None else undulation_m(record["lat"], record["lon"])
        fields = [t, lat, ns, lon, ew, "1", f"{int(record.get('nsat_used') or 0):02d}",
                  _f(record.get("hdop"), ".2f"), _f(None if h is None else h - n, ".3f"), "" if h is None else "M",
                  _f(n, ".3f"), "" if h is None else "M", "", ""]
    else:
        fields = [t, "", "", "", "", "0", "00", "", "", "", "", "", "", ""]
    return sentence(f"{talker}GGA," + ",".join(fields))


def rmc(record: dict, talker: str) -> str:
    """RMC: time, status, position, date; speed and course empty (no velocity in the record)."""
    t = _utc(record)
    date = "" if t is None else f"{t:%d%m%y}"
    if _has_fix(record):
        lat, ns = format_lat(record["lat"])
        lon, ew = format_lon(record["lon"])
        fields = [_hhmmss(t), "A", lat, ns, lon, ew, "", "", date, "", "", "A", "V"]
    else:
        fields = [_hhmmss(t), "V", "", "", "", "", "", "", date, "", "", "N", "V"]
    return sentence(f"{talker}RMC," + ",".join(fields))


def gsa(record: dict, sats: list[dict], talker: str) -> list[str]:
    """GSA per system with used satellites (≤ 12 ids each, continued in further sentences)."""
    by_system: dict[int, list[int]] = {}
    if _has_fix(record):
        for s in sats:
            if s["used"]:
                by_system.setdefault(s["system_id"], []).append(s["svid"])
    if by_system:
        nav_mode = "3"
        dops = [_f(record.get(k), ".2f") for k in ("pdop", "hdop", "vdop")]
    else:
        # No fix: receivers still send one empty GSA per system they track.
        nav_mode = "1"
        dops = ["", "", ""]
        by_system = {sid: [] for sid in sorted({s["system_id"] for s in sats if s["tracked"]}) or [1]}
    out = []
    for sid in sorted(by_system):
        ids = by_system[sid]
        chunks = [ids[i:i + _MAX_GSA_IDS] for i in range(0, len(ids), _MAX_GSA_IDS)] or [[]]
        for chunk in chunks:
            slots = [f"{i:02d}" for i in chunk] + [""] * (_MAX_GSA_IDS - len(chunk))
            out.append(sentence(f"{talker}GSA,A,{nav_mode}," + ",".join(slots + dops) + f",{sid:X}"))
    return out


def gsv(sats: list[dict]) -> list[str]:
    """GSV per system and signal ID: every satellite with elevation ≥ 0, 4 per sentence."""
    by_group: dict[tuple[int, int], list[dict]] = {}
    for s in sats:
        in_view = s["el"] is not None and s["el"] >= 0
        if in_view or (s["tracked"] and s["el"] is None):
            by_group.setdefault((s["system_id"], s["signal_id"]), []).append(s)
    out = []
    for sid, signal_id in sorted(by_group):
        group = by_group[(sid, signal_id)]
        talker = _TALKER_OF_SYSTEM[sid]
        num_msg = (len(group) + _SATS_PER_GSV - 1) // _SATS_PER_GSV
        for k in range(num_msg):
            fields = [str(num_msg), str(k + 1), f"{len(group):02d}"]
            for s in group[k * _SATS_PER_GSV:(k + 1) * _SATS_PER_GSV]:
                el = "" if s["el"] is None else f"{round(s['el']):02d}"
                az = "" if s["az"] is None else f"{round(s['az']) % 360:03d}"
                snr = f"{min(99, max(0, round(s['cn0']))):02d}" if s["tracked"] and s["cn0"] is not None else ""
                fields += [f"{s['svid']:02d}", el, az, snr]
            fields.append(f"{signal_id:X}")
            out.append(sentence(f"{talker}GSV," + ",".join(fields)))
    return out


def epoch_sentences(record: dict, talker_mode: str = "multi", rmc_sentence: bool = True) -> list[str]:
    """RMC (optional), GGA, GSA…, GSV… for one epoch record, without line terminators.

    ``talker_mode``: ``"multi"`` (GN for multi-system solutions, NMEA 4.10) or ``"gps"`` (GP on
    RMC/GGA/GSA whatever the systems, for consumers that accept only ``$GP``).
    """
    if talker_mode not in _TALKER_MODES:
        raise ValueError(f"talker_mode must be one of {_TALKER_MODES}, not {talker_mode!r}")
    sats = _satellites(record)
    if _has_fix(record):
        systems = {s["system_id"] for s in sats if s["used"]}
    else:
        systems = {s["system_id"] for s in sats if s["tracked"]}
    talker = _position_talker(systems, talker_mode)
    out = [rmc(record, talker)] if rmc_sentence else []
    out.append(gga(record, talker))
    out += gsa(record, sats, talker)
    out += gsv(sats)
    return out


class NmeaWriter:
    """Writes each epoch's sentences to a text stream, each ended by ``\\r\\n``."""

    def __init__(self, out: IO[str], talker_mode: str = "multi", rmc_sentence: bool = True) -> None:
        if talker_mode not in _TALKER_MODES:
            raise ValueError(f"talker_mode must be one of {_TALKER_MODES}, not {talker_mode!r}")
        self.out = out
        self.talker_mode = talker_mode
        self.rmc_sentence = rmc_sentence

    def write(self, record: dict) -> None:
        lines = epoch_sentences(record, self.talker_mode, self.rmc_sentence)
        self.out.write("\r\n".join(lines) + "\r\n")

    def close(self) -> None:
        self.out.flush()
