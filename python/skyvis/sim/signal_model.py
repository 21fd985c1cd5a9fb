# SPDX-License-Identifier: BSD-3-Clause
"""Per-satellite signal model of the simulator: line of sight, first-order wall reflection by the
image method, C/N0 and the pseudorange / Doppler / carrier errors.

Parameters and their published sources (all overridable in the scenario's [signal] table):

* C/N0 of a LOS signal: ``cn0_zenith_dbhz`` − (``cn0_zenith_dbhz`` − ``cn0_horizon_dbhz``)·(1 − sin el)
  with 49 and 32 dB-Hz: the elevation dependence of u-blox F9 C/N0 in open sky (paper 000
  Fig. 7: ~30–35 dB-Hz near the horizon to ~48–50 dB-Hz at zenith).
* Reflection loss 8 dB (Hsu 2018 and paper 000 Table 4: NLOS C/N0 5–10 dB below LOS at equal
  elevation); C/N0 noise σ 1.5 dB; tracking threshold 20 dB-Hz (u-blox F9 acquisition/tracking
  sensitivity ≈ −160 dBm ≈ 14 dB-Hz; 20 keeps a margin for the weakest reflections).
* Code noise σ = ``code_noise_m_at_45`` · 10^((45 − C/N0)/20) with 0.3 m at 45 dB-Hz (DLL
  thermal noise scales with 1/sqrt(C/N0)), white from epoch to epoch; multipath of LOS signals:
  zero-mean with σ = ``los_multipath_m`` / sin el, 0.5 m (Kaplan & Hegarty 2017 §6).
* The multipath is time-correlated for a static receiver: a first-order Gauss–Markov process
  per satellite with correlation time ``multipath_tau_s`` = 60 s. Why 60 s: a reflector at
  distance d changes the extra path at ~2·d·ω (ω ≈ 7e-5 rad/s, the sky motion of a MEO
  satellite), so the multipath phase turns once per λ / (2·d·ω), ~30–140 s for walls at
  10–50 m (ground reflections at 1.5 m: ~15 min). White multipath at 1 Hz would put metres per
  second into Δpseudorange/Δt, which real receivers do not show for LOS signals. A moving
  receiver decorrelates it within an epoch, so there it is white.
* NLOS extra path of a reflection off a vertical wall at perpendicular distance d:
  γ = 2·d·cos el·cos(az − az_wall_normal) (paper 003 eqs. 9–11 with θ1 = θ2 = el; DESIGN.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Optional

import numpy as np

#: Per-satellite outcome codes of the truth files.
LOS, NLOS, NOT_TRACKED, BLOCKED = "LOS", "NLOS", "not-tracked", "blocked"


@dataclass
class SignalParams:
    """Signal-model parameters; defaults from the sources in the module docstring."""

    cn0_zenith_dbhz: float = 49.0
    cn0_horizon_dbhz: float = 32.0
    cn0_noise_db: float = 1.5
    reflection_loss_db: float = 8.0
    tracking_threshold_dbhz: float = 20.0
    code_noise_m_at_45: float = 0.3
    los_multipath_m: float = 0.5
    multipath_tau_s: float = 60.0  #: correlation time of the multipath of a static receiver
    doppler_noise_hz: float = 0.05
    noise: bool = True  #: False: every random term is zero (exact measurements)

    @classmethod
    def from_dict(cls, d: dict) -> "SignalParams":
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown [signal] keys: {', '.join(sorted(unknown))} (known: {', '.join(sorted(known))})")
        for key, value in d.items():
            if key == "noise":
                if not isinstance(value, bool):
                    raise ValueError(f"noise must be true or false, not {value!r}")
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{key} must be a finite number, not {value!r}")
            elif value < 0 and key not in _SIGNED:
                raise ValueError(f"{key} must be >= 0, not {value!r}")
            elif key in _LEVELS and value > 100.0:  # UBX RXM-RAWX holds C/N0 as a byte: truth and log would part
                raise ValueError(f"{key} must be <= 100 dB-Hz, not {value!r}")
        params = cls(**{k: (v if k == "noise" else float(v)) for k, v in d.items()})
        if params.cn0_horizon_dbhz > params.cn0_zenith_dbhz:
            raise ValueError(f"cn0_horizon_dbhz ({params.cn0_horizon_dbhz:g}) must not exceed cn0_zenith_dbhz "
                             f"({params.cn0_zenith_dbhz:g})")
        if params.tracking_threshold_dbhz >= params.cn0_zenith_dbhz:
            raise ValueError(f"tracking_threshold_dbhz ({params.tracking_threshold_dbhz:g}) must be below "
                             f"cn0_zenith_dbhz ({params.cn0_zenith_dbhz:g}): no signal would be tracked")
        return params


#: C/N0 levels [dB-Hz].
_LEVELS: frozenset = frozenset({"cn0_zenith_dbhz", "cn0_horizon_dbhz", "tracking_threshold_dbhz"})

#: Parameters that may be negative (none yet: levels in dB-Hz, losses, noise and times are >= 0).
_SIGNED: frozenset = frozenset()


@dataclass
class Walls:
    """Vertical building walls in the local ENU frame: segment (x0, y0)–(x1, y1) from z_base to
    z_top, with the outward unit normal (pointing away from the building)."""

    p0: np.ndarray  # (N, 2)
    p1: np.ndarray  # (N, 2)
    z_base: np.ndarray  # (N,)
    z_top: np.ndarray  # (N,)
    normal: np.ndarray = field(init=False)  # (N, 2)

    def __post_init__(self) -> None:
        d = self.p1 - self.p0
        length = np.hypot(d[:, 0], d[:, 1])
        self.normal = np.stack([d[:, 1], -d[:, 0]], axis=1) / np.maximum(length, 1e-9)[:, None]

    @classmethod
    def from_prisms(cls, prisms) -> "Walls":
        """prisms: iterable of (polygon (M, 2) ENU metres, z_base, z_top). Normals point out of
        the polygon whatever its winding."""
        p0, p1, zb, zt = [], [], [], []
        for poly, base, top in prisms:
            poly = np.asarray(poly, dtype=float)
            if len(poly) > 1 and np.allclose(poly[0], poly[-1]):
                poly = poly[:-1]
            x, y = poly[:, 0], poly[:, 1]
            area2 = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
            if area2 > 0:  # counter-clockwise: reverse so (dy, -dx) points outward
                poly = poly[::-1]
            p0.append(poly)
            p1.append(np.roll(poly, -1, axis=0))
            zb.append(np.full(len(poly), base))
            zt.append(np.full(len(poly), top))
        if not p0:
            e = np.zeros((0, 2))
            return cls(e, e, np.zeros(0), np.zeros(0))
        return cls(np.concatenate(p0), np.concatenate(p1), np.concatenate(zb), np.concatenate(zt))


def _segment_hits(walls: Walls, origin: np.ndarray, direction_xy: np.ndarray, tan_el: float,
                  max_dist: float, skip: int = -1) -> bool:
    """True when the ray from `origin` (x, y, z) going horizontally along unit `direction_xy`
    and rising at tan_el crosses a wall below its top within max_dist (horizontal)."""
    d = direction_xy
    a = walls.p0 - origin[:2]
    e = walls.p1 - walls.p0
    denom = d[0] * e[:, 1] - d[1] * e[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[:, 0] * e[:, 1] - a[:, 1] * e[:, 0]) / denom  # distance along the ray
        u = (a[:, 0] * d[1] - a[:, 1] * d[0]) / denom  # position along the wall 0..1
    ok = np.isfinite(t) & (t > 1e-6) & (t < max_dist) & (u >= 0) & (u <= 1)
    if skip >= 0:
        ok[skip] = False
    if not ok.any():
        return False
    z = origin[2] + t[ok] * tan_el
    return bool(np.any((z < walls.z_top[ok]) & (z >= walls.z_base[ok])))


def reflection(walls: Walls, rx: np.ndarray, az_deg: float, el_deg: float,
               max_range_m: float = 300.0) -> Optional[tuple[float, float]]:
    """Shortest first-order reflection (image method) that brings a satellite at (az, el) to
    the receiver at `rx` (ENU) off a vertical wall, with both legs free of other walls.
    Returns (extra path γ [m], reflector horizontal distance [m]) or None."""
    if len(walls.z_top) == 0:
        return None
    az, el = np.radians(az_deg), np.radians(el_deg)
    s = np.array([np.sin(az), np.cos(az)])  # horizontal direction to the satellite
    n = walls.normal
    # Signed perpendicular distance of the receiver in front of each wall (outward side > 0).
    dist = np.einsum("ij,ij->i", rx[:2] - walls.p0, n)
    # The signal comes from the satellite side of the wall: s·n > 0 (satellite in front), and
    # after the mirror it travels towards the receiver, which must be in front too.
    sn = s @ n.T
    # Candidate reflection points of every wall at once (cheap), then the leg checks only for
    # the geometric survivors, nearest wall first (the nearest valid reflector is kept).
    with np.errstate(divide="ignore", invalid="ignore"):
        t = dist / sn  # horizontal distance from rx to the reflection point
    cand = (dist > 0.5) & (dist < max_range_m) & (sn > 1e-3)
    if not cand.any():
        return None
    s_ref = s[None, :] - 2.0 * sn[:, None] * n  # mirrored direction seen from the receiver
    q = rx[:2] + t[:, None] * s_ref
    e = walls.p1 - walls.p0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.einsum("ij,ij->i", q - walls.p0, e) / np.einsum("ij,ij->i", e, e)
    z = rx[2] + t * np.tan(el)
    cand &= (u >= 0.0) & (u <= 1.0) & (z >= walls.z_base) & (z <= walls.z_top)
    for i in np.where(cand)[0][np.argsort(dist[cand])]:
        # Leg 1: receiver → reflection point; leg 2: reflection point → satellite.
        if _segment_hits(walls, rx, s_ref[i], np.tan(el), t[i] - 1e-3, skip=i):
            continue
        q3 = np.array([q[i, 0], q[i, 1], z[i]]) + 1e-3 * np.append(n[i], 0.0)
        if _segment_hits(walls, q3, s, np.tan(el), max_range_m * 3, skip=i):
            continue
        return float(2.0 * dist[i] * np.cos(el) * sn[i]), float(t[i])
    return None


class ReflectionCache:
    """Reflections of one static receiver, reused while a satellite has moved less than
    `max_move_deg` on the sky (satellites move ~0.01°/s; 0.1° changes the extra path of a wall
    20 m away by < 0.1 m) — the ray checks are the simulator's dominant cost."""

    def __init__(self, walls: Walls, rx: np.ndarray, max_move_deg: float = 0.1) -> None:
        self.walls, self.rx, self.max_move_deg = walls, rx, max_move_deg
        self._cache: dict = {}

    def get(self, key, az_deg: float, el_deg: float, max_range_m: float):
        hit = self._cache.get(key)
        if hit is not None:
            az0, el0, result = hit
            daz = (az_deg - az0 + 180.0) % 360.0 - 180.0
            if abs(el_deg - el0) < self.max_move_deg and abs(daz) * np.cos(np.radians(el_deg)) < self.max_move_deg:
                return result
        result = reflection(self.walls, self.rx, az_deg, el_deg, max_range_m)
        self._cache[key] = (az_deg, el_deg, result)
        return result


def cn0_los(params: SignalParams, el_deg: np.ndarray) -> np.ndarray:
    s = np.sin(np.radians(np.clip(el_deg, 0.0, 90.0)))
    return params.cn0_zenith_dbhz - (params.cn0_zenith_dbhz - params.cn0_horizon_dbhz) * (1.0 - s)


def code_sigma(params: SignalParams, cn0: np.ndarray) -> np.ndarray:
    return params.code_noise_m_at_45 * 10.0 ** ((45.0 - cn0) / 20.0)


def multipath_sigma(params: SignalParams, el_deg: float) -> float:
    """Standard deviation [m] of the code multipath of a LOS signal at elevation el_deg."""
    return params.los_multipath_m / max(math.sin(math.radians(el_deg)), 0.1)


class MultipathProcess:
    """Unit-variance first-order Gauss–Markov state per satellite, u_k = φ·u_k−1 + √(1−φ²)·w_k
    with φ = exp(−Δt/τ); the multipath is σ(el)·u. τ = 0 (or a moving receiver) gives white
    noise. A satellite that stops being tracked starts afresh (a new draw from the stationary
    distribution) when it returns."""

    def __init__(self, tau_s: float, dt_s: float, rng: np.random.Generator) -> None:
        self.phi = math.exp(-dt_s / tau_s) if tau_s > 0.0 else 0.0
        self.rng = rng
        self.state: dict = {}

    def next(self, key) -> float:
        w = float(self.rng.normal())
        u = self.state.get(key)
        u = w if u is None else self.phi * u + math.sqrt(1.0 - self.phi * self.phi) * w
        self.state[key] = u
        return u

    def drop(self, key) -> None:
        self.state.pop(key, None)
