# SPDX-License-Identifier: BSD-3-Clause
"""The scenario simulator: real broadcast ephemerides, a real (or parametric) city, exact truth,
ordinary UBX out.

For every receiver (a static point or a trajectory) and epoch: the satellites come from the
engine's own forward model (:meth:`skyvis.Engine.predict_satellites`, the model the positioning
stage inverts), each is LOS when above the true skymask, otherwise NLOS through the shortest
first-order wall reflection (image method, both legs ray-checked) or blocked; tracked when its
C/N0 clears the threshold. The RAWX measurements (primary signal per satellite: GPS/QZSS
L1C/A, Galileo E1C, BeiDou B1I, GLONASS L1OF) carry the receiver clock (bias + drift), the
satellite clock and group delay, Klobuchar ionosphere, Saastamoinen troposphere, the NLOS extra
path and code noise/multipath; Doppler and carrier follow the same geometry. The ephemeris
source's own SFRBX frames are written between the epochs at their original times and fed to
the simulator's engine in the same order, so the replaying engine and the simulator hold the
same ephemerides at every epoch.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Optional

import numpy as np

from skyvis.engine import Engine
from skyvis.geodesy import geodetic_to_ecef
from skyvis.plot import SYSTEM_LETTERS
from skyvis.rinex_obs import GNSS_ID  # UBX gnssId of each RINEX system letter
from skyvis.sim.city import Horizon
from skyvis.sim.scenario import Point, Scenario, ScenarioError
from skyvis.sim.signal_model import (BLOCKED, LOS, NLOS, NOT_TRACKED, MultipathProcess, ReflectionCache,
                                     Walls, cn0_los, code_sigma, multipath_sigma, reflection)
from skyvis.sim.ubx_writer import UbxLogWriter, read_sfrbx_frames

C = 299792458.0
WEEK_S = 604800.0
#: Primary signal per u-blox gnssId: (sigId, carrier [Hz]); GLONASS FDMA adds k·0.5625 MHz.
PRIMARY = {0: (0, 1575.42e6), 2: (0, 1575.42e6), 3: (0, 1561.098e6), 5: (0, 1575.42e6), 6: (0, 1602.0e6)}
GEO_BDS = set(range(1, 6)) | set(range(59, 64))
#: Leap seconds GPS−UTC written into RAWX (valid since 2017).
LEAP_S = 18
#: Reflections are searched among walls within this horizontal distance of the receiver [m].
WALL_RANGE_M = 300.0


@dataclass
class EphemerisSource:
    """Feeds a simulator engine the navigation data of a UBX log (SFRBX in time order) or
    loads RINEX navigation files around the epoch."""

    engine: Engine
    frames: list  # SfrbxFrame for a UBX source
    rinex: list
    _next: int = 0
    _centre: Optional[float] = None

    @classmethod
    def open(cls, paths: list[Path]) -> "EphemerisSource":
        engine = Engine(positioning=False)
        if len(paths) == 1 and paths[0].suffix.lower() in (".ubx", ".gz"):
            frames = [f for f in read_sfrbx_frames(paths[0]) if math.isfinite(f.gps_time_s)]
            if not frames:
                raise ScenarioError(f"{paths[0]}: no RXM-SFRBX frames with a GPS time")
            return cls(engine, frames, [])
        for p in paths:  # validates the files early
            engine.load_rinex_nav(p)
        return cls(engine, [], list(paths))

    def span(self) -> tuple[float, float]:
        if self.frames:
            return self.frames[0].gps_time_s, self.frames[-1].gps_time_s
        return -math.inf, math.inf

    def advance(self, t_gps_s: float, writer: Optional[UbxLogWriter] = None) -> None:
        """Feed (and write) every SFRBX frame received up to t; or reload RINEX around t."""
        while self._next < len(self.frames) and self.frames[self._next].gps_time_s <= t_gps_s:
            raw = self.frames[self._next].raw
            self.engine.feed(raw)
            if writer is not None:
                writer.write_frame(raw)
            self._next += 1
        if self.rinex and (self._centre is None or abs(t_gps_s - self._centre) > 600.0):
            self._centre = t_gps_s + 300.0
            self.engine.clear_ephemerides()
            for p in self.rinex:
                self.engine.load_rinex_nav(p, centre=(int(self._centre // WEEK_S), self._centre % WEEK_S))


def start_time(scenario: Scenario, source: EphemerisSource) -> float:
    """Scenario start [s since the GPS epoch]; "auto": 30 min after the source's first frame
    (time for every system's ephemerides to be broadcast once)."""
    first, last = source.span()
    if scenario.start == "auto":
        if not math.isfinite(first):
            raise ScenarioError('[scenario] start = "auto" needs a UBX ephemeris source; give { week, tow }')
        t0 = first + 1800.0
    else:
        week, tow = scenario.start
        t0 = week * WEEK_S + tow
    t1 = t0 + scenario.duration_s
    if math.isfinite(first) and (t0 < first or t1 > last + 1800.0):
        def wt(t: float) -> str:
            return f"week {int(t // WEEK_S)} tow {t % WEEK_S:.0f}"

        raise ScenarioError(f"scenario time ({wt(t0)} to {wt(t1)} s) is outside the ephemeris source's "
                            f"({wt(first)} to {wt(last + 1800.0)} s, GPS time)")
    return t0


@dataclass
class Track:
    """A receiver: name and its ENU position at each epoch offset [s]."""

    name: str
    position: Callable[[float], np.ndarray]
    static: bool
    #: Epoch offset [s] at which a trajectory reaches its last waypoint (where it then stands).
    route_end_s: Optional[float] = None


def tracks(scenario: Scenario, city) -> list[Track]:
    out = []
    for p in scenario.points:
        enu = city.receiver_enu(p.lat_deg, p.lon_deg, p.height_above_ground_m, where=f"point {p.name}")
        out.append(Track(p.name, lambda t, e=enu: e, True))
    if scenario.trajectory is not None:
        tr = scenario.trajectory
        hag = float(tr.get("height_above_ground_m", 1.5))
        wps = np.array([city.receiver_enu(lat, lon, hag, where=f"trajectory waypoint {i + 1}", check_inside=False)
                        for i, (lat, lon) in enumerate(tr["waypoints"])])
        seg = np.hypot(*np.diff(wps[:, :2], axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        speed = float(tr.get("speed_m_s", 5.0))

        def position(t: float, wps=wps, cum=cum, speed=speed) -> np.ndarray:
            s = min(t * speed, cum[-1])
            return np.array([np.interp(s, cum, wps[:, k]) for k in range(3)])

        # The whole route, every metre, stays outside buildings (a receiver inside one has no sky).
        for s in np.append(np.arange(0.0, cum[-1], 1.0), cum[-1]):
            enu = position(s / speed)
            lat, lon, _ = city.to_geodetic(*enu)
            city.check_outside(enu, f"[trajectory] at {s:.0f} m along the route ({lat:.6f}, {lon:.6f})")

        out.append(Track(str(tr.get("name", "drive")), position, False, float(cum[-1]) / speed))
    return out


def _walls_near(walls: Walls, xy: np.ndarray, radius: float) -> Walls:
    mid = 0.5 * (walls.p0 + walls.p1)
    keep = np.hypot(*(mid - xy).T) < radius
    return Walls(walls.p0[keep], walls.p1[keep], walls.z_base[keep], walls.z_top[keep])


def output_paths(scenario: Scenario, receiver: str, out_dir: Path) -> tuple[Path, Path]:
    """The receiver's log and truth file: <scenario>_<receiver> with spaces as '_'."""
    stem = f"{scenario.name}_{receiver}".replace(" ", "_")
    return out_dir / f"{stem}.ubx", out_dir / f"{stem}.truth.jsonl"


def simulate_track(scenario: Scenario, city, track: Track, t0: float, out_dir: Path,
                   progress: Optional[Callable[[int, int], None]] = None) -> dict:
    """Writes <name>.ubx and <name>.truth.jsonl for one receiver; returns a summary."""
    source = EphemerisSource.open(ephemeris_files(scenario, out_dir))
    rng = np.random.default_rng(scenario.seed)
    params = scenario.signal
    noise = params.noise
    systems = scenario.systems
    dt = 1.0 / scenario.rate_hz
    n_epochs = int(round(scenario.duration_s * scenario.rate_hz))
    walls_all = city.walls()
    ubx_path, truth_path = output_paths(scenario, track.name, out_dir)
    ambiguity: dict = {}
    lock_start: dict = {}
    last_path: dict = {}  # (gnss, sv) → (state, extra path [m]) of the previous epoch
    multipath = MultipathProcess(params.multipath_tau_s if track.static else 0.0, dt, rng)
    counts = {LOS: 0, NLOS: 0, NOT_TRACKED: 0, BLOCKED: 0}
    static_cache = None
    leo = None
    if scenario.tle:
        from skyvis.sim.leo import LeoConstellation, load_tles, los_above_skymask

        from skyvis.leo_source import MAX_TLE_AGE_DAYS
        from skyvis.sim.leo import gps_to_utc_jd

        try:
            tles = load_tles(scenario.tle)
            leo = LeoConstellation(tles, leap_s=LEAP_S)
        except ValueError as exc:
            raise ScenarioError(f"[scenario] tle: {exc}") from None
        t_leo0 = t0 if scenario.tle_time_s is None else scenario.tle_time_s
        jd, fr = gps_to_utc_jd(int(t_leo0 // WEEK_S), t_leo0 % WEEK_S, LEAP_S)
        age = float(np.median([abs(t.epoch_jd + t.epoch_fr - (float(jd) + float(fr))) for t in tles]))
        if age > MAX_TLE_AGE_DAYS:  # SGP4 that far from the sets' epoch puts LEO satellites degrees off
            raise ScenarioError(f"[scenario] tle: the element sets are {age:.0f} days from the scenario's LEO time; "
                                "give tle_time (the UTC of their sky)")
    with UbxLogWriter(ubx_path) as writer, open(truth_path, "w", encoding="utf-8") as truth:
        # Frames broadcast before the start: a receiver that has been on for a while has them.
        source.advance(t0 - dt, writer)
        for k in range(n_epochs):
            t_tag = t0 + k * dt  # receiver time tag (the receiver's own clock ticks)
            clk = scenario.clock_bias_s + scenario.clock_drift_s_s * k * dt
            t_true = t_tag - clk
            source.advance(t_true, writer)
            enu = track.position(k * dt)
            if static_cache is None or not track.static:
                lat, lon, h = city.to_geodetic(*enu)
                try:
                    horizon = city.horizon_enu(*enu)
                except ValueError:  # a trajectory through a building (or under a slab): no sky
                    horizon = Horizon(None)
                mask = horizon.skymask()
                near = _walls_near(walls_all, enu[:2], WALL_RANGE_M)
                reflections = ReflectionCache(near, enu) if track.static else None
                static_cache = (lat, lon, h, horizon, mask, near, reflections)
            lat, lon, h, horizon, mask, near, reflections = static_cache
            rx = geodetic_to_ecef(lat, lon, h)
            week, tow = int(t_true // WEEK_S), t_true % WEEK_S
            pred = source.engine.predict_satellites(week, tow, rx, systems)
            if track.static:
                enu_around, rx_around = None, (rx, rx)
            else:  # the receiver's own motion is part of the carrier's rate
                enu_around = tuple(track.position(k * dt + d) for d in (DELAY_RATE_STEP_S, -DELAY_RATE_STEP_S))
                rx_around = tuple(geodetic_to_ecef(*city.to_geodetic(*e)) for e in enu_around)
            around = _predict_around(source.engine, t_true, rx_around, systems)
            if k == 0 and len(pred) == 0:
                raise ScenarioError(f"no satellite of {systems} has a valid ephemeris at the start "
                                    f"(GPS week {week}, tow {tow:.0f} s): outside the ephemeris source's validity")
            rows, sats = [], []
            # Each satellite against the skyline in its own direction: the 1° skymask sample
            # beside it can lie across a building's edge (a GEO at 179.5° read the 180° ray).
            skyline = horizon.skyline(pred["azimuth_deg"])
            for p, boundary in zip(pred, skyline.tolist()):
                el, az = float(p["elevation_deg"]), float(p["azimuth_deg"])
                if el <= 0.0:
                    continue
                gnss, sv = int(p["gnss_id"]), int(p["sv_id"])
                extra, reflector, state = 0.0, None, LOS
                cn0 = float(cn0_los(params, np.array([el]))[0])
                if el <= boundary:
                    hit = (reflections.get((gnss, sv), az, el, WALL_RANGE_M) if reflections is not None
                           else reflection(near, enu, az, el, WALL_RANGE_M))
                    if hit is None:
                        state = BLOCKED
                    else:
                        extra, reflector = hit
                        state = NLOS
                        cn0 -= params.reflection_loss_db
                if noise:
                    cn0 += rng.normal(0.0, params.cn0_noise_db)
                if state != BLOCKED and cn0 < params.tracking_threshold_dbhz:
                    state = NOT_TRACKED
                counts[state] += 1
                sats.append({"gnss": gnss, "sv": sv, "az": round(az, 3), "el": round(el, 3), "state": state,
                             "extra_delay_m": round(extra, 3), "reflector_distance_m":
                             None if reflector is None else round(reflector, 2), "cn0": round(cn0, 2)})
                if state not in (LOS, NLOS):
                    lock_start.pop((gnss, sv), None)
                    last_path.pop((gnss, sv), None)
                    multipath.drop((gnss, sv))
                    continue
                sides = around.get((gnss, sv))
                extra_rate = (_extra_path_rate(near, enu_around, sides, extra)
                              if state == NLOS and enu_around is not None else 0.0)
                # A path that changes at once (LOS ↔ NLOS, another reflector) moves the carrier by
                # the jump in extra path: the receiver re-locks, and its lock time says so.
                prev = last_path.get((gnss, sv))
                if prev is not None and (prev[0] != state or
                                         abs(extra - prev[1] - extra_rate * dt) > PATH_JUMP_M):
                    lock_start.pop((gnss, sv), None)
                last_path[(gnss, sv)] = (state, extra)
                rows.append(_measurement(p, gnss, sv, clk, scenario.clock_drift_s_s, extra, cn0, el, state,
                                         params, rng, ambiguity, lock_start, t_true, multipath,
                                         None if sides is None else _delay_rate(*sides), extra_rate))
            tag_week, tag_tow = int(t_tag // WEEK_S), t_tag % WEEK_S
            writer.write_rawx(tag_week, tag_tow, LEAP_S, rows)
            if scenario.nav_pvt:  # the receiver's own fix: here the truth, as a perfect receiver
                vel_ned = (0.0, 0.0, 0.0)
                if enu_around is not None:  # the track's velocity (the city's ENU ≈ the local frame)
                    v = (np.asarray(enu_around[0]) - np.asarray(enu_around[1])) / (2.0 * DELAY_RATE_STEP_S)
                    vel_ned = (float(v[1]), float(v[0]), float(-v[2]))
                writer.write_nav_pvt_from_gps(tag_week, tag_tow, LEAP_S, lat, lon, h, num_sv=len(rows),
                                              h_acc_m=0.01, v_acc_m=0.01, pdop=1.0, vel_ned_m_s=vel_ned)
            leo_rows, t_leo = [], None
            if leo is not None:
                t_leo = t_true if scenario.tle_time_s is None else scenario.tle_time_s + (t_true - t0)
                ids, az_l, el_l = leo.az_el(int(t_leo // WEEK_S), t_leo % WEEK_S, lat, lon, h)
                seen = los_above_skymask(mask, az_l, el_l)
                for i, a, e, v in zip(ids, az_l, el_l, seen):
                    if e > 0.0:
                        leo_rows.append({"norad": int(i), "az": round(float(a), 3), "el": round(float(e), 3),
                                         "state": LOS if v else BLOCKED})
            truth.write(json.dumps({
                "week": int(t_tag // WEEK_S), "tow": round(t_tag % WEEK_S, 7), "true_time_tow": tow,
                "lat": lat, "lon": lon, "height": h, "ecef": [float(v) for v in rx],
                "enu": [round(float(v), 3) for v in enu], "clock_bias_s": clk,
                "skymask": [round(float(v), 3) for v in mask], "sats": sats, "leo": leo_rows,
                **({"leo_time_s": round(t_leo, 3)} if t_leo is not None else {})}) + "\n")
            if progress is not None:
                progress(k + 1, n_epochs)
    return {"receiver": track.name, "ubx": str(ubx_path), "truth": str(truth_path), "epochs": n_epochs,
            "counts": counts, "frames": dict(writer.counts), "route_end_s": track.route_end_s}


#: Half step [s] of the central difference that gives the delay rates.
DELAY_RATE_STEP_S = 0.05
#: A change of extra path between epochs beyond what its rate gives, and beyond the reflection
#: cache's steps (< 0.1 m), that makes the receiver re-lock [m] (2.6 L1 cycles).
PATH_JUMP_M = 0.5


def _predict_around(engine, t_true, rx_around, systems) -> dict:
    """{(gnss, sv): (ahead, behind)}: [range, tropo, iono, satellite clock, az, el] of each
    satellite at t + h from rx_around[0] and at t − h from rx_around[1]."""
    h = DELAY_RATE_STEP_S
    ahead, behind = ({(int(p["gnss_id"]), int(p["sv_id"])): np.array(
        [float(p["range_m"]), float(p["tropo_m"]), float(p["iono_m"]), float(p["clock_bias_s"]),
         float(p["azimuth_deg"]), float(p["elevation_deg"])])
        for p in engine.predict_satellites(int(t // WEEK_S), t % WEEK_S, rx, systems)}
        for t, rx in ((t_true + h, rx_around[0]), (t_true - h, rx_around[1])))
    return {k: (a, behind[k]) for k, a in ahead.items() if k in behind}


def _delay_rate(ahead, behind) -> tuple:
    """(d range/dt [m/s] with the Sagnac term and the receiver's motion, d tropo/dt [m/s],
    d iono/dt [m/s] at the model's reference frequency, d satellite clock/dt [s/s] with its
    relativistic term): the carrier sees every delay change, so the Doppler must carry all their
    rates — near the horizon the troposphere alone changes by centimetres to metres per second."""
    return tuple((ahead[:4] - behind[:4]) / (2 * DELAY_RATE_STEP_S))


def _extra_path_rate(walls, enu_around, sides, extra_now: float) -> float:
    """Rate [m/s] of a moving receiver's NLOS extra path, from the reflection at t ± h (for a
    static receiver it is mm/s and left out). A change of reflector within the step is a jump of
    the path, not a rate (a receiver would slip there): 0."""
    if sides is None:
        return 0.0
    hits = [reflection(walls, e, float(s[4]), float(s[5]), WALL_RANGE_M) for e, s in zip(enu_around, sides)]
    if any(x is None or abs(x[0] - extra_now) > 1.0 for x in hits):
        return 0.0
    return (hits[0][0] - hits[1][0]) / (2 * DELAY_RATE_STEP_S)


def _measurement(p, gnss, sv, clk, drift, extra, cn0, el, state, params, rng, ambiguity, lock_start, t_true,
                 multipath, delay_rate, extra_rate=0.0):
    from skyvis.sim.ubx_writer import RawxMeasurement

    sig, f = PRIMARY[gnss]
    if gnss == 3 and sv in GEO_BDS:
        sig = 1  # B1I D2 on the GEO satellites
    k = int(p["glonass_channel"])
    if gnss == 6:
        f += k * 0.5625e6
    lam = C / f
    iono = float(p["iono_m"]) * (float(p["iono_ref_freq_hz"]) / f) ** 2
    # The satellite clock of this signal is bias − group delay (TGD/BGD), as the engine models it.
    gd = float(p["group_delay_primary_s"])
    sigma = float(code_sigma(params, np.array([cn0]))[0])
    key = (gnss, sv)
    n_code = 0.0
    if params.noise:
        # The multipath state runs while the satellite is tracked (LOS or NLOS: its environment
        # does not jump when the label changes); a LOS signal carries it.
        u = multipath.next(key)
        n_code = rng.normal(0.0, sigma) + (multipath_sigma(params, el) * u if state == LOS else 0.0)
    common = float(p["range_m"]) + C * (clk - (float(p["clock_bias_s"]) - gd)) + float(p["tropo_m"]) + extra
    pr = common + iono + n_code
    if key not in ambiguity:
        ambiguity[key] = float(rng.integers(-2 ** 20, 2 ** 20)) if params.noise else 0.0
    cp = (common - iono) / lam + ambiguity[key]
    # The carrier's rate: geometry, the clocks, the NLOS extra path, the troposphere's delay rate
    # and the ionosphere's with the sign of its phase advance.
    range_rate, tropo_rate, iono_rate_ref, clock_rate = delay_rate if delay_rate is not None else (
        float(p["range_rate_m_s"]), 0.0, 0.0, float(p["clock_drift_s_s"]))
    iono_rate = iono_rate_ref * (float(p["iono_ref_freq_hz"]) / f) ** 2
    rate = range_rate + C * (drift - clock_rate) + tropo_rate - iono_rate + extra_rate
    doppler = -rate / lam + (rng.normal(0.0, params.doppler_noise_hz) if params.noise else 0.0)
    lock_start.setdefault(key, t_true)
    return RawxMeasurement(gnss_id=gnss, sv_id=sv, sig_id=sig, freq_id=(k + 7) if gnss == 6 else 0, pr_m=pr,
                           cp_cyc=cp, doppler_hz=doppler, cn0_dbhz=max(cn0, 0.0),
                           locktime_ms=min((t_true - lock_start[key]) * 1000.0, 65535.0),
                           pr_std_m=max(sigma, 0.01), cp_std_cyc=0.004, do_std_hz=0.002 * 8,
                           pr_valid=True, cp_valid=True, half_cyc=True)


def navigation_files(scenario: Scenario, out_dir: Path) -> list[Path]:
    """The navigation data a scenario's logs are replayed with (skyvis-stream --nav): its
    RINEX files, or the file fitted to its element sets in out_dir (none for a UBX source,
    whose SFRBX frames are in the logs)."""
    return [p for p in ephemeris_files(scenario, out_dir) if p.suffix.lower() not in (".ubx", ".gz")]


def ephemeris_files(scenario: Scenario, out_dir: Path) -> list[Path]:
    """The scenario's ephemeris source: its files, or the RINEX file fitted to its element sets."""
    return [out_dir / f"{scenario.name}.nav.rnx"] if scenario.ephemeris_tle else list(scenario.ephemeris)


def write_tle_navigation(scenario: Scenario, out_dir: Path) -> Path:
    """Fit broadcast data to the scenario's element sets over its span (tle_nav.py)."""
    from skyvis.sim.leo import load_tles
    from skyvis.sim.tle_nav import TleNavError, write_rinex_nav

    week, tow = scenario.start
    t0 = week * WEEK_S + tow
    path = ephemeris_files(scenario, out_dir)[0]
    try:
        write_rinex_nav(path, load_tles(scenario.ephemeris_tle), t0, t0 + scenario.duration_s, scenario.systems,
                        LEAP_S, source=" ".join(p.name for p in scenario.ephemeris_tle))
    except (TleNavError, ValueError) as exc:
        raise ScenarioError(f"[scenario] ephemeris.tle: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"[scenario] ephemeris.tle: {exc.filename}: {exc.strerror}") from None
    return path


_SYSTEM_NAME = {letter: name for name, letter in SYSTEM_LETTERS.items()}  # RINEX system letter → name


def systems_without_ephemeris(scenario: Scenario, source: EphemerisSource, t0: float, rx_ecef) -> list[str]:
    """The scenario's systems of which no satellite has a valid ephemeris at the start."""
    source.advance(t0)
    pred = source.engine.predict_satellites(int(t0 // WEEK_S), t0 % WEEK_S, rx_ecef, scenario.systems)
    have = {int(g) for g in pred["gnss_id"]}
    return [_SYSTEM_NAME[c] for c in scenario.systems if GNSS_ID[c] not in have]


def run(scenario: Scenario, out_dir: Path, progress: Optional[Callable[[str, int, int], None]] = None,
        warn: Optional[Callable[[str], None]] = None) -> list[dict]:
    """Simulate every receiver of the scenario into out_dir. `warn(text)` hears what the run
    leaves out (default: warnings.warn)."""
    from skyvis.sim.city_source import open_city

    out_dir.mkdir(parents=True, exist_ok=True)
    city = open_city(scenario)
    if scenario.ephemeris_tle:
        write_tle_navigation(scenario, out_dir)
    source = EphemerisSource.open(ephemeris_files(scenario, out_dir))
    t0 = start_time(scenario, source)
    all_tracks = tracks(scenario, city)
    rx = geodetic_to_ecef(*city.to_geodetic(*all_tracks[0].position(0.0)))
    missing = systems_without_ephemeris(scenario, source, t0, rx)
    if missing and len(missing) < len(scenario.systems):  # none at all is an error, raised below
        text = (f"no {', '.join(missing)} satellite has a valid ephemeris at the start: the logs hold "
                f"{', '.join(_SYSTEM_NAME[c] for c in scenario.systems if _SYSTEM_NAME[c] not in missing)} only")
        if warn is None:
            import warnings

            warnings.warn(text, stacklevel=2)
        else:
            warn(text)
    results = []
    for track in all_tracks:
        cb = (lambda i, n, name=track.name: progress(name, i, n)) if progress else None
        try:
            results.append(simulate_track(scenario, city, track, t0, out_dir, cb))
        except BaseException:  # no half-written log or truth that looks like a result
            for p in output_paths(scenario, track.name, out_dir):
                p.unlink(missing_ok=True)
            raise
    return results


def iter_truth(path: Path) -> Iterator[dict]:
    with open(path, encoding="utf-8") as f:
        for line in f:
            yield json.loads(line)
