# SPDX-License-Identifier: BSD-3-Clause
"""Scenario files of the simulator (TOML) and their validation.

A scenario names the ephemeris source (a UBX log with RXM-SFRBX, or RINEX navigation files),
the city (a GeoPackage building model or a parametric canyon), the receiver points or the
trajectory, the time span and the signal-model parameters. Paths are relative to the scenario
file. Every error is a ScenarioError with one line that names the key.

    [scenario]
    name = "shibuya-p1"
    ephemeris = "../../shared/data/ubx/f9p_sfrbx_only_3h.ubx"   # or ["a.19n", "a.19b"],
                              # or { tle = "gnss.txt" }: broadcast data fitted to element sets
    start = "auto"            # or { week = 2414, tow = 3600.0 } or "2024-07-16T12:00:00Z" (UTC);
                              # auto: 30 min into a UBX source
    duration_s = 900
    rate_hz = 1
    systems = "GEC"
    seed = 1
    tle = ["../shared/data/tle/celestrak_2024-07-16/iridium-next.txt"]  # optional LEO truth
    tle_time = "2024-07-16T12:00:00Z"  # UTC of the LEO sky at the start; needed when the sets
                              # are more than 30 days from the scenario's own time

    [city]                    # either a model ...
    geopackage = "buildings.gpkg"
    bridges = "bridges.gpkg"  # optional: 3D bridge surfaces (in the skymask; no reflections)
    # ... or a canyon: street_width_m, height_left_m, height_right_m, street_azimuth_deg,
    #     length_m, lat, lon (the canyon centre)

    [[points]]                # static points (or [trajectory] waypoints = [[lat, lon], ...], speed_m_s)
    name = "P1"
    lat = 35.6580
    lon = 139.7016
    height_above_ground_m = 1.5

    [receiver]
    clock_bias_s = 1e-4       # initial receiver clock offset
    clock_drift_s_s = 2e-8    # (20 ns/s, a TCXO)

    [signal]                  # skyvis.sim.signal_model.SignalParams; all optional
    noise = true

    [output]
    nav_pvt = false
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

from skyvis.errors import SkyvisError
from skyvis.gpstime import parse_utc, utc_to_gps
from skyvis.sim.signal_model import SignalParams


class ScenarioError(SkyvisError):
    """A scenario file that cannot be run: missing or unknown key, bad value, bad place/time."""


@dataclass
class Point:
    name: str
    lat_deg: float
    lon_deg: float
    height_above_ground_m: float = 1.5


@dataclass
class Scenario:
    path: Path
    name: str
    ephemeris: list[Path]
    start: Union[str, tuple[int, float]]
    duration_s: float
    rate_hz: float
    systems: str
    seed: int
    city: dict
    points: list[Point]
    trajectory: Optional[dict]
    clock_bias_s: float
    clock_drift_s_s: float
    signal: SignalParams
    nav_pvt: bool
    tle: list = field(default_factory=list)
    #: GPS seconds (since the GPS epoch) at which the LEO sky is taken for the scenario's start:
    #: LEO time = tle_time + (t − start). None: the scenario's own time. Lets a 2019 broadcast
    #: ephemeris share a scenario with 2024 element sets (SGP4 is only valid near their epochs).
    tle_time_s: Optional[float] = None
    #: Element-set files the broadcast data are fitted to (ephemeris = { tle = ... }); the
    #: simulator writes the fitted records as RINEX into its output directory
    #: (simulator.navigation_files), and `ephemeris` is then empty.
    ephemeris_tle: list = field(default_factory=list)


#: GPS − UTC [s] for tle_time (since 2017-01-01; the simulator's LEAP_S).
LEAP_S_FOR_TLE = 18

_TOP = {"scenario", "city", "points", "trajectory", "receiver", "signal", "output"}
_SCENARIO = {"name", "ephemeris", "start", "duration_s", "rate_hz", "systems", "seed", "tle", "tle_time"}
_CITY = {"geopackage", "unknown_height_m", "bridges", "street_width_m", "height_left_m", "height_right_m",
         "street_azimuth_deg", "length_m", "lat", "lon"}
_POINT = {"name", "lat", "lon", "height_above_ground_m"}
_TRAJ = {"waypoints", "speed_m_s", "height_above_ground_m", "name"}
_RECEIVER = {"clock_bias_s", "clock_drift_s_s"}
_OUTPUT = {"nav_pvt"}


def _check_keys(table: dict, allowed: set, where: str) -> None:
    unknown = set(table) - allowed
    if unknown:
        raise ScenarioError(f"unknown key{'s' if len(unknown) > 1 else ''} in [{where}]: "
                            f"{', '.join(sorted(unknown))} (allowed: {', '.join(sorted(allowed))})")


def _need(table: dict, key: str, where: str, kind: Any = None) -> Any:
    if key not in table:
        raise ScenarioError(f"missing key [{where}] {key}")
    v = table[key]
    if kind is float and isinstance(v, int) and not isinstance(v, bool):
        v = float(v)
    if kind is not None and not isinstance(v, kind):
        raise ScenarioError(f"[{where}] {key} must be {kind.__name__}, not {type(v).__name__}")
    return v


def _num(table: dict, key: str, where: str, default: float, lo: float = None, hi: float = None) -> float:
    if default is None and key not in table:
        raise ScenarioError(f"missing key [{where}] {key}")
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(f"[{where}] {key} must be a number, not {v!r}")
    v = float(v)
    if v != v or v in (float("inf"), float("-inf")):  # TOML has nan and inf; no quantity here is either
        raise ScenarioError(f"[{where}] {key} must be a finite number, not {v!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ScenarioError(f"[{where}] {key} = {v:g} is outside [{'-inf' if lo is None else f'{lo:g}'}, "
                            f"{'inf' if hi is None else f'{hi:g}'}]")
    return v


def _int(table: dict, key: str, where: str, default: int, lo: int, hi: int) -> int:
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ScenarioError(f"[{where}] {key} must be an integer, not {v!r}")
    if not lo <= v <= hi:
        raise ScenarioError(f"[{where}] {key} = {v} is outside [{lo}, {hi}]")
    return v


def _table(doc: dict, key: str, where: str) -> dict:
    """An optional sub-table ({} when absent)."""
    v = doc.get(key, {})
    if not isinstance(v, dict):
        raise ScenarioError(f"{where} {key} must be a table ([{key}] with key = value lines), not {v!r}")
    return v


def _bool(table: dict, key: str, where: str, default: bool) -> bool:
    v = table.get(key, default)
    if not isinstance(v, bool):
        raise ScenarioError(f"[{where}] {key} must be true or false, not {v!r}")
    return v


def _name(value: Any, where: str) -> str:
    """A name that becomes part of output file names: no path separators, not hidden or empty."""
    if not isinstance(value, str):
        raise ScenarioError(f"{where} name must be a string, not {value!r}")
    if (not value.strip() or value.startswith(".")
            or any(c in value for c in "/\\") or not value.isprintable()):
        raise ScenarioError(f"{where} name {value!r}: it names the output files, so no '/', '\\', "
                            "leading '.' or control characters")
    return value


def _systems(value: Any, where: str) -> str:
    """RINEX system letters, upper case, checked as the engine checks them (systems_mask)."""
    from skyvis.engine import systems_mask

    try:
        if not isinstance(value, str):
            raise ValueError(f'RINEX system letters such as "GREC", not {value!r}')
        systems_mask(value)
    except ValueError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return value.upper()


def _utc_start(text: str, what: str) -> tuple[int, float]:
    """GPS (week, tow) of an ISO 8601 UTC start time; ScenarioError '<what> an ISO … time'."""
    try:
        return utc_to_gps(parse_utc(text), LEAP_S_FOR_TLE)
    except ValueError:
        raise ScenarioError(f'{what} an ISO 8601 UTC time such as "2024-07-16T12:00:00Z", not {text!r}') from None


def load(path: Union[str, Path]) -> Scenario:
    """Parse and validate a scenario file (does not open the ephemeris or city files)."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"no such scenario file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    _check_keys(doc, _TOP, "top level")
    sc = _need(doc, "scenario", "top level", dict)
    _check_keys(sc, _SCENARIO, "scenario")
    base = path.parent
    eph = _need(sc, "ephemeris", "scenario")
    ephemeris_tle = []
    if isinstance(eph, dict):  # { tle = ... }: broadcast data fitted to element sets (tle_nav.py)
        _check_keys(eph, {"tle"}, "scenario.ephemeris")
        eph_tle = _need(eph, "tle", "scenario.ephemeris")
        eph_tle = [eph_tle] if isinstance(eph_tle, str) else eph_tle
        if not isinstance(eph_tle, list) or not eph_tle or not all(isinstance(e, str) for e in eph_tle):
            raise ScenarioError("[scenario] ephemeris.tle must be a path or a list of paths")
        ephemeris_tle = [(base / e).resolve() for e in eph_tle]
        eph_list = []
    else:
        eph_list = [eph] if isinstance(eph, str) else eph
        if not isinstance(eph_list, list) or not eph_list or not all(isinstance(e, str) for e in eph_list):
            raise ScenarioError("[scenario] ephemeris must be a path, a list of paths or { tle = ... }")
    ephemeris = [(base / e).resolve() for e in eph_list]
    for e in ephemeris + ephemeris_tle:
        if not e.is_file():
            raise ScenarioError(f"[scenario] ephemeris: no such file: {e}")
    start = sc.get("start", "auto")
    if isinstance(start, dict):
        _check_keys(start, {"week", "tow"}, "scenario.start")
        _need(start, "tow", "scenario.start", float)
        _need(start, "week", "scenario.start", int)
        start = (_int(start, "week", "scenario.start", None, 0, 65535), _num(start, "tow", "scenario.start", None, 0.0, 604800.0))
    elif isinstance(start, _dt.datetime):  # an unquoted TOML date-time (naive: UTC)
        start = utc_to_gps(start, LEAP_S_FOR_TLE)
    elif isinstance(start, str) and start != "auto":
        start = _utc_start(start, '[scenario] start must be "auto", { week = ..., tow = ... } or')
    elif start != "auto":
        raise ScenarioError('[scenario] start must be "auto", { week = ..., tow = ... } or an ISO 8601 UTC time')
    if ephemeris_tle and start == "auto":
        raise ScenarioError("[scenario] ephemeris = { tle = ... } needs a start time (element sets have no "
                            "broadcast times to start from)")
    tle = sc.get("tle", [])
    tle = [tle] if isinstance(tle, str) else tle
    if not isinstance(tle, list) or not all(isinstance(t, str) for t in tle):
        raise ScenarioError("[scenario] tle must be a path or a list of paths")
    tle = [(base / t).resolve() for t in tle]
    for t in tle:
        if not t.is_file():
            raise ScenarioError(f"[scenario] tle: no such file: {t}")
    tle_time_s = None
    if "tle_time" in sc:
        tle_time = sc["tle_time"]
        week_l, tow_l = (utc_to_gps(tle_time, LEAP_S_FOR_TLE) if isinstance(tle_time, _dt.datetime)
                         else _utc_start(str(tle_time), "[scenario] tle_time must be"))
        if not tle:
            raise ScenarioError("[scenario] tle_time without tle")
        tle_time_s = week_l * 604800.0 + tow_l
    systems = _systems(sc.get("systems", "GEC"), "[scenario] systems")

    city = doc.get("city")
    if not isinstance(city, dict):
        raise ScenarioError("missing table [city] (a geopackage or a canyon)")
    _check_keys(city, _CITY, "city")
    canyon_keys = sorted(set(city) & (_CITY - {"geopackage", "unknown_height_m", "bridges"}))
    if "geopackage" in city:
        if canyon_keys:
            raise ScenarioError(f"[city] is a geopackage or a canyon, not both: {', '.join(canyon_keys)} "
                                "belong to a canyon")
        if not isinstance(city["geopackage"], str):
            raise ScenarioError(f"[city] geopackage must be a path, not {city['geopackage']!r}")
        height = city.get("unknown_height_m", "storeys")
        if not (height in ("storeys", "median", "drop") or (
                isinstance(height, (int, float)) and not isinstance(height, bool) and 0.0 < height <= 1000.0)):
            raise ScenarioError('[city] unknown_height_m must be "storeys", "median", "drop" or a height in '
                                f"(0, 1000] m, not {height!r}")
        gp = (base / city["geopackage"]).resolve()
        if not gp.is_file():
            raise ScenarioError(f"[city] geopackage: no such file: {gp}")
        city = dict(city, geopackage=gp)
        if "bridges" in city:  # a second GeoPackage of 3D bridge surfaces (PLATEAU brid)
            if not isinstance(city["bridges"], str):
                raise ScenarioError(f"[city] bridges must be a path, not {city['bridges']!r}")
            br = (base / city["bridges"]).resolve()
            if not br.is_file():
                raise ScenarioError(f"[city] bridges: no such file: {br}")
            city["bridges"] = br
    else:
        for k in ("unknown_height_m", "bridges"):
            if k in city:
                raise ScenarioError(f"[city] {k} belongs to a geopackage; a canyon has none")
        for k in ("street_width_m", "height_left_m", "height_right_m", "lat", "lon"):
            _need(city, k, "city (canyon)")
        _num(city, "street_azimuth_deg", "city", 0.0, -360.0, 360.0)
        _num(city, "length_m", "city", 2000.0, 10.0, 100000.0)
        _num(city, "street_width_m", "city", None, 1.0, 1000.0)
        _num(city, "height_left_m", "city", None, 0.0, 1000.0)
        _num(city, "height_right_m", "city", None, 0.0, 1000.0)
        _num(city, "lat", "city", None, -90, 90)
        _num(city, "lon", "city", None, -180, 180)

    points = []
    raw_points = doc.get("points", [])
    if not isinstance(raw_points, list) or not all(isinstance(p, dict) for p in raw_points):
        raise ScenarioError("points must be [[points]] tables (name, lat, lon, height_above_ground_m), "
                            f"not {raw_points!r}")
    for i, p in enumerate(raw_points):
        where = f"points #{i + 1}"
        _check_keys(p, _POINT, where)
        points.append(Point(_name(p.get("name", f"P{i + 1}"), f"[{where}]"), _num(p, "lat", where, None, -90, 90),
                            _num(p, "lon", where, None, -180, 180),
                            _num(p, "height_above_ground_m", where, 1.5, 0.0, 500.0)))
    names = [p.name for p in points]
    if len(set(names)) != len(names):
        raise ScenarioError(f"[[points]] names must differ (they name the output files): {names}")
    trajectory = doc.get("trajectory")
    if trajectory is not None:
        trajectory = _table(doc, "trajectory", "top level")
        _check_keys(trajectory, _TRAJ, "trajectory")
        wps = _need(trajectory, "waypoints", "trajectory", list)
        if len(wps) < 2 or not all(isinstance(w, list) and len(w) == 2 for w in wps):
            raise ScenarioError("[trajectory] waypoints must be at least two [lat, lon] pairs")
        for k, (lat, lon) in enumerate(wps):
            _num({"lat": lat, "lon": lon}, "lat", f"trajectory waypoint #{k + 1}", None, -90, 90)
            _num({"lat": lat, "lon": lon}, "lon", f"trajectory waypoint #{k + 1}", None, -180, 180)
        if "name" in trajectory:
            _name(trajectory["name"], "[trajectory]")
        _num(trajectory, "height_above_ground_m", "trajectory", 1.5, 0.0, 500.0)
        _num(trajectory, "speed_m_s", "trajectory", 5.0, 0.1, 60.0)
    if not points and trajectory is None:
        raise ScenarioError("no receiver: give [[points]] or a [trajectory]")
    name = _name(sc.get("name", path.stem), "[scenario]")
    # Every receiver's files are <scenario>_<receiver> with spaces as '_': names must differ there.
    stems = [f"{name}_{r}".replace(" ", "_") for r in names + ([trajectory.get("name", "drive")] if trajectory else [])]
    clash = sorted({s for s in stems if stems.count(s) > 1})
    if clash:
        raise ScenarioError(f"receiver names give the same output files {', '.join(clash)}.*: rename a point or "
                            "the trajectory (spaces count as '_'; the trajectory's default name is \"drive\")")

    receiver = _table(doc, "receiver", "top level")
    _check_keys(receiver, _RECEIVER, "receiver")
    output = _table(doc, "output", "top level")
    _check_keys(output, _OUTPUT, "output")
    try:
        signal = SignalParams.from_dict(_table(doc, "signal", "top level"))
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"[signal] {exc}") from None
    duration_s = _num(sc, "duration_s", "scenario", 60.0, 1.0, 86400.0)
    rate_hz = _num(sc, "rate_hz", "scenario", 1.0, 0.1, 20.0)
    if round(duration_s * rate_hz) < 1:  # the simulator's epoch count
        raise ScenarioError(f"[scenario] duration_s = {duration_s:g} at rate_hz = {rate_hz:g} gives no epoch "
                            f"(at least {1.0 / rate_hz:g} s at this rate)")
    return Scenario(
        path=path, name=name, ephemeris=ephemeris, start=start,
        duration_s=duration_s,
        rate_hz=rate_hz, systems=systems.upper(),
        seed=_int(sc, "seed", "scenario", 1, 0, 2**63 - 1), city=city, points=points, trajectory=trajectory,
        clock_bias_s=_num(receiver, "clock_bias_s", "receiver", 1e-4, -1e-3, 1e-3),
        clock_drift_s_s=_num(receiver, "clock_drift_s_s", "receiver", 2e-8, -1e-5, 1e-5),
        signal=signal, nav_pvt=_bool(output, "nav_pvt", "output", False), tle=tle,
        tle_time_s=tle_time_s, ephemeris_tle=ephemeris_tle)


def override(scenario: Scenario, ephemeris_tle: Optional[list] = None, start: Optional[str] = None,
             systems: Optional[str] = None) -> Scenario:
    """The scenario with command-line replacements: broadcast data fitted to element-set files
    (replacing its ephemeris; needs a start), a UTC start time, system letters. The same places
    at another time and sky, e.g. a 2019 scenario under the 2024 constellations."""
    changes: dict = {}
    if start is not None:
        changes["start"] = _utc_start(start, "start must be")
    if ephemeris_tle:
        if start is None:
            raise ScenarioError("element-set ephemerides need a start time (UTC, near the sets' epochs)")
        paths = [Path(p).resolve() for p in ephemeris_tle]
        for p in paths:
            if not p.is_file():
                raise ScenarioError(f"ephemeris element sets: no such file: {p}")
        changes.update(ephemeris=[], ephemeris_tle=paths)
    if systems is not None:
        changes["systems"] = _systems(systems, "systems")
    return dataclasses.replace(scenario, **changes)
