# SPDX-License-Identifier: BSD-3-Clause
"""Epoch writers: JSON lines (one object per epoch), CSV (one row per satellite or signal),
NMEA (skyvis.nmea), summary."""
from __future__ import annotations

import csv
import json
import math
from collections import Counter
from typing import IO, Optional

from skyvis import ubx
from skyvis.engine import EpochResult

_LABELS = {-1: None, 0: "LOS", 1: "NLOS"}


def _num(x: float, digits: Optional[int] = None) -> Optional[float]:
    """JSON-safe float: NaN (a stage has not filled the field) and ±inf (JSON has no such number;
    e.g. a rate from an absurd pseudorange) become null."""
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, digits) if digits is not None else x


def measurement_records(epoch: EpochResult) -> list[dict]:
    """Per-signal dicts (one per RAWX measurement) with the JSON-lines field names (README)."""
    out = []
    for m in epoch.meas:
        gnss_id, sig_id = int(m["gnss_id"]), int(m["sig_id"])
        out.append(
            {
                "gnss": ubx.gnss_name(gnss_id),
                "sv": int(m["sv_id"]),
                "sig": ubx.signal_name(gnss_id, sig_id),
                "freq_id": int(m["freq_id"]),
                "pr": _num(m["pseudorange_m"]),
                "cp": _num(m["carrier_phase_cyc"]),
                "doppler": _num(m["doppler_hz"]),
                "cn0": _num(m["cn0_dbhz"]),
                "lock_s": _num(m["locktime_s"], 3),
                "pr_std": _num(m["pr_std_m"], 4),
                "cp_std": _num(m["cp_std_cyc"], 4),
                "do_std": _num(m["do_std_hz"], 4),
                "pr_valid": bool(m["pr_valid"]),
                "cp_valid": bool(m["cp_valid"]),
                "half_cyc": bool(m["half_cyc"]),
                "az": _num(m["azimuth_deg"], 2),
                "el": _num(m["elevation_deg"], 2),
                "res": _num(m["residual_m"], 3),
                "w": _num(m["weight"], 4),
                "res_norm": _num(m["residual_norm"], 3),
                "rate_cons": _num(m["pr_rate_consistency_m_s"], 3),
                "label": _LABELS.get(int(m["label"])),
                "score": _num(m["nlos_score"], 3),
                "used": bool(m["used"]),
            }
        )
    return out


def satellite_records(epoch: EpochResult) -> list[dict]:
    """Per-satellite dicts: every tracked satellite (values of its primary signal) and every
    satellite with a valid ephemeris above the horizon that is not tracked."""
    out = []
    for s in epoch.sats:
        gnss_id = int(s["gnss_id"])
        k = int(s["meas_index"])
        sig = ubx.signal_name(gnss_id, int(epoch.meas[k]["sig_id"])) if k >= 0 else None
        out.append(
            {
                "gnss": ubx.gnss_name(gnss_id),
                "sv": int(s["sv_id"]),
                "sig": sig,
                "az": _num(s["azimuth_deg"], 2),
                "el": _num(s["elevation_deg"], 2),
                "cn0": _num(s["cn0_dbhz"]),
                "res": _num(s["residual_m"], 3),
                "w": _num(s["weight"], 4),
                "used": bool(s["used"]),
                "tracked": bool(s["tracked"]),
                "ephemeris": bool(s["has_ephemeris"]),
                "label": _LABELS.get(int(s["label"])),
                "score": _num(s["nlos_score"], 3),
                "skymask": bool(s["in_skymask"]),
            }
        )
    return out


def solution_fields(epoch: EpochResult) -> dict:
    """skyvis' own solution as flat JSON-lines fields (null when there is no fix)."""
    s = epoch.solution
    fix = bool(s["fix"])
    return {
        "fix": fix,
        "reason": s["reason"],
        "mode": s["mode"],
        "lat": round(s["lat_deg"], 9) if fix else None,
        "lon": round(s["lon_deg"], 9) if fix else None,
        "height": round(s["height_m"], 3) if fix else None,
        "ecef": [round(v, 3) for v in s["ecef_m"]] if fix else None,
        "clock_bias_m": {k: round(v, 3) for k, v in s["clock_bias_m"].items()} if fix else None,
        "nsat_used": int(s["nsat_used"]),
        "nlos_excluded": int(s["nlos_excluded"]),
        "nlos_kept": bool(s["nlos_kept"]),
        "approx_position": bool(s["approximate_position"]),
        "held_position": bool(s["held_position"]),
        "pdop": _num(s["pdop"], 2) if fix else None,
        "hdop": _num(s["hdop"], 2) if fix else None,
        "vdop": _num(s["vdop"], 2) if fix else None,
        "residual_rms": _num(s["residual_rms_m"], 3) if fix else None,
        "raim": {"tested": bool(s["raim_tested"]), "passed": bool(s["raim_passed"]) if s["raim_tested"] else None,
                 "excluded": int(s["raim_excluded"]), "chi2": _num(s["chi2"], 2), "dof": int(s["dof"])}
        if fix else None,
    }


#: Decimals of the receiver's own fix in the output: its messages' resolution (NAV-PVT 1e-7°,
#: mm; NAV-SOL cm; pDOP 0.01), not the binary noise of their float conversion.
_RECEIVER_DIGITS = {"lat_deg": 9, "lon_deg": 9, "height_m": 3, "h_acc_m": 3, "v_acc_m": 3, "pdop": 2}


def receiver_fields(receiver: Optional[dict]) -> Optional[dict]:
    """The receiver's own fix (EpochResult.receiver) as written out, its numbers rounded."""
    if receiver is None:
        return None
    out = dict(receiver)
    for key, digits in _RECEIVER_DIGITS.items():
        if key in out:
            out[key] = _num(out[key], digits)
    if "ecef_m" in out:
        out["ecef_m"] = [_num(v, 3) for v in out["ecef_m"]]
    return out


def epoch_record(epoch: EpochResult) -> dict:
    """One JSON-lines object (schema in the README)."""
    record = {
        "week": epoch.week,
        "tow": epoch.tow,
        "time_utc": epoch.time_utc,
        "leap_s": epoch.utc_leap_s,
    }
    record.update(solution_fields(epoch))
    record.update({
        "receiver": receiver_fields(epoch.receiver),
        "receiver_clock": epoch.receiver_clock,
        "dropped_measurements": epoch.dropped_measurements,
        "dropped_satellites": epoch.dropped_sky_satellites,
        "sky_visibility": _num(epoch.sky_visibility, 4) if epoch.sky_visibility is not None else None,
        "skymask": [round(float(v), 1) for v in epoch.skymask] if epoch.skymask is not None else None,
        "skymask_method": epoch.skymask_info["method"],
        "skymask_status": epoch.skymask_info["status"],
        "skymask_points": int(epoch.skymask_info["points"]),
        "skymask_los_points": int(epoch.skymask_info["los_points"]),
        "skymask_side_points": int(epoch.skymask_info["side_points"]),
        "skymask_uncertain": int(epoch.skymask_info["uncertain_labels"]),
        "skymask_dropped": int(epoch.skymask_info["dropped_points"]),
        "skymask_sky_default": bool(epoch.skymask_info["sky_default"]),
        "skymask_inconsistent": int(epoch.skymask_info["inconsistent_points"]),
        "skymask_window_reset": bool(epoch.skymask_info["window_reset"]),
        "sats": satellite_records(epoch),
        "meas": measurement_records(epoch),
    })
    return record


class JsonLinesWriter:
    def __init__(self, out: IO[str]) -> None:
        self.out = out

    def write(self, epoch: EpochResult) -> None:
        self.out.write(json.dumps(epoch_record(epoch), separators=(",", ":")) + "\n")

    def close(self) -> None:
        self.out.flush()


CSV_EPOCH_FIELDS = ["week", "tow", "time_utc", "fix", "reason", "lat", "lon", "height", "nsat_used", "pdop",
                    "rx_lat", "rx_lon", "rx_height"]
CSV_SAT_FIELDS = ["gnss", "sv", "sig", "az", "el", "cn0", "res", "w", "used", "tracked", "ephemeris", "label",
                  "score", "skymask"]
CSV_TAIL_FIELDS = ["sky_visibility"]  # per epoch, after the row's own fields
CSV_MEAS_FIELDS = [
    "gnss", "sv", "sig", "freq_id", "pr", "cp", "doppler", "cn0", "lock_s", "pr_std", "cp_std",
    "do_std", "pr_valid", "cp_valid", "half_cyc", "az", "el", "res", "w", "res_norm", "rate_cons", "label",
    "score", "used",
]


class CsvWriter:
    """Long format: one row per (epoch, satellite) — or per (epoch, signal) with
    ``rows="meas"`` — with the epoch columns repeated."""

    def __init__(self, out: IO[str], rows: str = "sats") -> None:
        if rows not in ("sats", "meas"):
            raise ValueError(f"rows must be 'sats' or 'meas', not {rows!r}")
        self.out = out
        self.rows = rows
        self.fields = CSV_SAT_FIELDS if rows == "sats" else CSV_MEAS_FIELDS
        self.writer = csv.writer(out, lineterminator="\n")
        # Columns added later go last, so those of existing readers keep their places.
        self.writer.writerow(CSV_EPOCH_FIELDS + self.fields + CSV_TAIL_FIELDS)

    def write(self, epoch: EpochResult) -> None:
        rx = receiver_fields(epoch.receiver) or {}
        sol = solution_fields(epoch)
        head = [epoch.week, f"{epoch.tow:.7f}", epoch.time_utc or "", int(sol["fix"]), sol["reason"] or "",
                _blank(sol["lat"]), _blank(sol["lon"]), _blank(sol["height"]), sol["nsat_used"], _blank(sol["pdop"]),
                rx.get("lat_deg", ""), rx.get("lon_deg", ""), rx.get("height_m", "")]
        tail = ["" if epoch.sky_visibility is None else _num(epoch.sky_visibility, 4)]
        records = satellite_records(epoch) if self.rows == "sats" else measurement_records(epoch)
        for s in records:
            self.writer.writerow(head + [_blank(s[k]) for k in self.fields] + tail)

    def close(self) -> None:
        self.out.flush()


def _blank(v):
    """CSV cell: empty for None, 1 / 0 for booleans (as the fix column)."""
    return "" if v is None else int(v) if isinstance(v, bool) else v


class NmeaEpochWriter:
    """NMEA 0183 sentences per epoch (skyvis.nmea) from the epoch's record."""

    def __init__(self, out: IO[str]) -> None:
        from skyvis.nmea import NmeaWriter

        self.nmea = NmeaWriter(out)

    def write(self, epoch: EpochResult) -> None:
        self.nmea.write(epoch_record(epoch))

    def close(self) -> None:
        self.nmea.close()


class SummaryWriter:
    """Collects epochs and prints a human-readable report at the end."""

    def __init__(self, out: IO[str]) -> None:
        self.out = out
        self.epochs = 0
        self.first: Optional[EpochResult] = None
        self.last: Optional[EpochResult] = None
        self.meas_counts: list[int] = []
        self.signals: Counter = Counter()
        self.with_fix = 0
        self.with_own_fix = 0
        self.reasons: Counter = Counter()
        self.fixes: list[tuple] = []
        self.visibility: list[float] = []
        self.sky_defaults = 0  # estimates on the spline's no-sky default (too few LOS satellites)
        self.skymask_points = 0  # points under each estimate (a windowed point once per epoch), and
        # those on their boundary's wrong side
        self.skymask_inconsistent = 0
        self.skymask_method = "off"

    def write(self, epoch: EpochResult) -> None:
        self.epochs += 1
        self.skymask_method = epoch.skymask_info["method"]
        if epoch.sky_visibility is not None:
            self.visibility.append(epoch.sky_visibility)
            self.sky_defaults += bool(epoch.skymask_info["sky_default"])
            self.skymask_points += int(epoch.skymask_info["points"])
            self.skymask_inconsistent += int(epoch.skymask_info["inconsistent_points"])
        self.first = self.first or epoch
        self.last = epoch
        self.meas_counts.append(len(epoch.meas))
        for m in epoch.meas:
            self.signals[(ubx.gnss_name(int(m["gnss_id"])), ubx.signal_name(int(m["gnss_id"]), int(m["sig_id"])))] += 1
        self.with_fix += epoch.receiver is not None
        self.with_own_fix += epoch.fix
        if epoch.fix:
            sol = epoch.solution
            self.fixes.append((sol["lat_deg"], sol["lon_deg"], sol["height_m"], sol["nsat_used"], sol["pdop"]))
        else:
            self.reasons[epoch.reason] += 1

    def close(self, source_name: str = "", stats: Optional[dict] = None, mon_ver: Optional[dict] = None) -> None:
        w = self.out.write
        w(f"source: {source_name}\n")
        if mon_ver:
            w(f"receiver: {mon_ver['swVersion']} / {mon_ver['hwVersion']}; {'; '.join(mon_ver['extension'])}\n")
        w(f"epochs: {self.epochs}\n")
        if self.first is not None and self.last is not None:
            w(f"first epoch: week {self.first.week} tow {self.first.tow:.3f} ({self.first.time_utc or 'UTC unknown'})\n")
            w(f"last epoch:  week {self.last.week} tow {self.last.tow:.3f} ({self.last.time_utc or 'UTC unknown'})\n")
            n = self.meas_counts
            w(f"measurements per epoch: min {min(n)} mean {sum(n) / len(n):.1f} max {max(n)}\n")
            w(f"epochs with receiver fix: {self.with_fix}\n")
            w(f"epochs with skyvis fix: {self.with_own_fix}\n")
            for reason, count in self.reasons.most_common():
                w(f"  no fix, {reason}: {count}\n")
            if self.fixes:
                w(_fix_summary(self.fixes))
            if self.visibility:
                v = self.visibility
                w(f"sky visibility ({self.skymask_method}): mean {100 * sum(v) / len(v):.1f} %, min "
                  f"{100 * min(v):.1f} %, max {100 * max(v):.1f} % over {len(v)} epochs")
                if self.sky_defaults:
                    half = "; the spline's half of the combined boundary" if self.skymask_method == "combined" else ""
                    w(f", {self.sky_defaults} of them with too few LOS satellites for a sky outline "
                      f"(90° default{half})")
                w("\n")
                # What the estimates contradict of their own labels: a few points where the
                # boundary is smoothed past them; most of one kind when a parameter flattens it.
                w(f"skymask points on the wrong side of their boundary (LOS below, NLOS above): "
                  f"{100 * self.skymask_inconsistent / max(self.skymask_points, 1):.1f} % of "
                  f"{self.skymask_points} point-epochs\n")
            w("signals (measurements):\n")
            for (gnss, sig), count in sorted(self.signals.items()):
                w(f"  {gnss:8s} {sig:7s} {count:8d}\n")
        if stats is not None:
            w(format_counters(stats))
        self.out.flush()


def _fix_summary(fixes: list[tuple]) -> str:
    """Mean position of skyvis' fixes and their horizontal scatter about it."""
    lat = [f[0] for f in fixes]
    lon = [f[1] for f in fixes]
    mlat, mlon = sum(lat) / len(lat), sum(lon) / len(lon)
    mh = sum(f[2] for f in fixes) / len(fixes)
    m_per_deg = 111_320.0  # spherical: enough for a scatter figure
    sq = [((a - mlat) * m_per_deg) ** 2 + ((b - mlon) * m_per_deg * math.cos(math.radians(mlat))) ** 2
          for a, b in zip(lat, lon)]
    nsat = sum(f[3] for f in fixes) / len(fixes)
    pdop = sum(f[4] for f in fixes) / len(fixes)
    return (f"skyvis mean position: {mlat:.7f} {mlon:.7f} {mh:.1f} m (ellipsoidal), horizontal RMS "
            f"about it {math.sqrt(sum(sq) / len(sq)):.2f} m, mean {nsat:.1f} satellites used, mean PDOP {pdop:.2f}\n")


def message_label(msg_class: int, msg_id: int, name: Optional[str]) -> str:
    return name or f"0x{msg_class:02X}-0x{msg_id:02X}"


def format_counters(stats: dict) -> str:
    """Per-message counters and every loss/drop counter, one per line."""
    lines = ["messages:"]
    for msg_class, msg_id, name, count in stats["messages"]:
        lines.append(f"  {message_label(msg_class, msg_id, name):14s} {count:8d}")
    if stats["other_message_types"]:
        lines.append(f"  {'(other types)':14s} {stats['other_message_types']:8d}")
    lines.append(f"bytes read: {stats['bytes_in']}")
    lines.append(
        f"bytes outside UBX frames: {stats['bytes_skipped']} "
        f"(NMEA sentences {stats['nmea_sentences']}, RTCM3 frames {stats['rtcm3_frames']})"
    )
    lines.append(
        f"damaged: bad checksum {stats['bad_checksum']}, oversize length {stats['oversize']}, "
        f"truncated at end {stats['truncated']}, malformed payload {stats['malformed_payloads']}"
    )
    lines.append(
        f"dropped over capacity: measurements {stats['dropped_measurements']}, "
        f"NAV-SAT entries {stats['dropped_navsat_svs']}, SFRBX {stats['dropped_sfrbx']}, "
        f"MON-VER extensions {stats['dropped_monver_extensions']}, "
        f"satellite-table rows {stats['dropped_sky_satellites']}, "
        f"satellites over the solver capacity {stats['dropped_solve_satellites']}, "
        f"skymask points {stats['dropped_skymask_points']} (and {stats['thinned_skymask_points']} thinned to the "
        "boundary's bounds)"
    )
    resets = stats["skymask_window_resets"]
    if any(resets.values()):
        lines.append(f"skymask window started anew: receiver moved {resets['motion']}, clock reset "
                     f"{resets['clock']}, time went back {resets['time']}")
    lines.append(f"epochs: {stats['epochs']}, with a skyvis fix: {stats['epochs_with_fix']}")
    for path, counts in stats.get("inputs", {}).items():
        lines.append(f"damaged in {path}: " + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in counts.items()))
    nav = stats.get("nav", {})
    decoded = [(name, c) for name, c in nav.items() if c["subframes"]]
    if decoded:
        lines.append("navigation data (SFRBX):")
        for name, c in decoded:
            lines.append(
                f"  {name:8s} subframes {c['subframes']:6d}, ephemerides {c['ephemerides_stored']:3d} stored, "
                f"parity/CRC failures {c['parity_failures']}, malformed {c['malformed']}, "
                f"not decoded {c['unsupported']}"
                + (f", over capacity {c['over_capacity']} (SKYVIS_MAX_*_SATS of this build)" if c.get("over_capacity") else "")
            )
    return "\n".join(lines) + "\n"
