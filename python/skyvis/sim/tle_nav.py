# SPDX-License-Identifier: BSD-3-Clause
"""Broadcast navigation data for every GNSS of a CelesTrak element-set file, as RINEX 3.04.

The only broadcast files we have (HKSC, 2019) carry GPS and BeiDou, so a simulated receiver
would see ~24 satellites where an F9-class receiver sees ~60. This module makes the other
systems' ephemerides from the 2024 element sets the way a control segment makes its own: it
fits the broadcast model to an orbit prediction (here SGP4) over the fit interval.

- GPS, Galileo, BeiDou and QZSS: the 15 orbit parameters of IS-GPS-200 Table 20-III, fitted by
  Levenberg–Marquardt to SGP4's ECEF positions every 5 min over toe ± fit_half_s, through the
  user algorithm of IS-GPS-200 Table 20-IV (BeiDou GEOs: the GEO variant of BDS-SIS-ICD-2.1
  §5.2.4.12, a frame inclined 5° and rotated back by ω_e·t_k). Clock terms and group delays
  are zero, health is 0.
- GLONASS: the state vector at tb every 30 min (GLONASS ICD 5.1 §A.3.1.2): SGP4's position,
  velocity and acceleration as derivatives of its positions, the acceleration beyond the ICD's
  central + J2 + rotation model as the "lunisolar" term, so the receiver's integration follows
  SGP4 to metres over ± 15 min.

CelesTrak names give the PRN of GPS "(PRN nn)", Galileo "(PRN Exx)", BeiDou "(Cxx)" and QZSS
"(QZSS/PRN 19x)"; GLONASS names ("COSMOS 2433 (720)") carry no slot, so slots are given by
orbital plane and position in it (_glonass_slots), and frequency channels follow the ICD's
antipodal pairs (slots 1-24; a spare gets one of the two channels that table leaves free).
Satellites without a PRN (e.g. "BEIDOU-3 M25") are left out.

The fitted orbits follow SGP4 to a few metres; SGP4 itself is ~km from the true 2024 orbits,
which moves a satellite by ~0.003° as seen from the ground: the sky is 2024's sky.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Optional, Sequence

import numpy as np
from sgp4.api import WGS72, Satrec

from skyvis.engine import systems_mask
from skyvis.gpstime import GPS_EPOCH, parse_utc, utc_to_gps
from skyvis.sim.leo import DEFAULT_LEAP_S, GPS_EPOCH_JD, Tle, gps_to_utc_jd, load_tles, teme_to_ecef

WEEK_S = 604800.0
#: BDT = GPST − 14 s; BDT week 0 = GPS week 1356 (BDS-SIS-ICD-2.1 §5.2.1).
BDT_MINUS_GPST_S = -14.0
BDT_WEEK_OFFSET = 1356

#: (µ [m³/s²], ω_e [rad/s]) of each system's ICD: IS-GPS-200 §20.3.3.4.3 (GPS, QZSS),
#: Galileo OS SIS ICD §5.1.1, BDS-SIS-ICD-2.1 §5.2.4.12 (CGCS2000).
CONSTANTS = {"G": (3.986005e14, 7.2921151467e-5), "J": (3.986005e14, 7.2921151467e-5),
             "E": (3.986004418e14, 7.2921151467e-5), "C": (3.986004418e14, 7.292115e-5)}
#: GLONASS ICD 5.1 §A.3.1.2 (PZ-90): µ [km³/s²], equatorial radius [km], C20 = −J2, ω_e [rad/s].
GLO_MU_KM, GLO_AE_KM, GLO_J2, GLO_OMEGA = 398600.4418, 6378.136, 1.0826257e-3, 7.292115e-5

#: Time between toes [s] and half the fit interval [s] per system: GPS every 2 h with a 4 h
#: fit, QZSS hourly with 2 h (its fit flag 0), Galileo and BeiDou hourly with 4 h, so a set
#: stays close to SGP4 well beyond the half hour a loader may pick it before or after its toe.
TOE_STEP_S = {"G": 7200.0, "J": 3600.0, "E": 3600.0, "C": 3600.0}
FIT_HALF_S = {"G": 7200.0, "J": 3600.0, "E": 7200.0, "C": 7200.0}
GLO_STEP_S = 1800.0
#: GLONASS ICD 5.1 Table 3.1 (status of 2005 onwards): frequency channel of slots 1-24.
GLO_CHANNELS = (1, -4, 5, 6, 1, -4, 5, 6, -2, -7, 0, -1, -2, -7, 0, -1, 4, -3, 3, 2, 4, -3, 3, 2)
GLO_SPARE_CHANNELS = (-5, -6)
#: A fit whose RMS position residual exceeds this is an error [m] (SGP4 is smooth: ~1-5 m).
MAX_FIT_RMS_M = 50.0
#: Element sets further than this from the requested time are refused [days]: SGP4 keeps
#: propagating, but its error grows by ~km a day, and years away the sky is a different one.
MAX_TLE_AGE_DAYS = 30.0

_PRN = [("G", re.compile(r"^GPS .*\(PRN (\d+)\)")), ("E", re.compile(r"\(PRN E(\d+)\)")),
        ("C", re.compile(r"^BEIDOU.*\(C(\d+)\)")), ("J", re.compile(r"\(QZSS/PRN (\d+)\)"))]


class TleNavError(ValueError):
    """Element sets that cannot give broadcast data: none of the systems asked for, too far
    from the requested time, a PRN named twice, or a fit that does not converge."""


def system_and_prn(name: str) -> Optional[tuple[str, int]]:
    """(RINEX system letter, PRN) of a CelesTrak GNSS name; GLONASS ('R', 0); None otherwise.
    QZSS PRN 193-202 are J01-J10 (RINEX 3.04 §3.5)."""
    if name.startswith("COSMOS "):
        return "R", 0
    for letter, pattern in _PRN:
        m = pattern.search(name)
        if m:
            prn = int(m.group(1))
            return (letter, prn - 192) if letter == "J" else (letter, prn)
    return None


def is_bds_geo(prn: int) -> bool:
    """BeiDou GEO PRNs (BDS-SIS-ICD-2.1 §3.1; as the engine's sat_state.hpp)."""
    return 1 <= prn <= 5 or 59 <= prn <= 63


@dataclass
class KeplerRecord:
    system: str
    prn: int
    toe_gps_s: float        # toe on the continuous GPS time line [s since the GPS epoch]
    params: np.ndarray      # sqrtA, e, i0, Ω0, ω, M0, Δn, Ω̇, IDOT, Cuc, Cus, Crc, Crs, Cic, Cis
    fit_rms_m: float


@dataclass
class GlonassRecord:
    slot: int
    channel: int
    tb_utc_s: float         # tb on the continuous UTC line [s since the GPS epoch, no leaps]
    pos_km: np.ndarray
    vel_km_s: np.ndarray
    acc_km_s2: np.ndarray


def _sgp4_ecef(sat: Satrec, t_gps_s: np.ndarray, leap_s: int) -> tuple[np.ndarray, np.ndarray]:
    """ECEF position [m] and velocity [m/s] (rows) of one satellite at continuous GPS times."""
    t = np.atleast_1d(np.asarray(t_gps_s, dtype=float))
    week = np.floor(t / WEEK_S)
    jd, fr = gps_to_utc_jd(0, t, leap_s)
    err, r_km, v_km_s = sat.sgp4_array(jd, fr)
    if np.any(err != 0):
        raise TleNavError(f"SGP4 fails for catalogue number {sat.satnum} near GPS week {int(week[0])}")
    return teme_to_ecef(r_km * 1e3, v_km_s * 1e3, jd, fr)


def kepler_positions(p: np.ndarray, tk: np.ndarray, toe_sow: float, mu: float, omega_e: float,
                     geo: bool = False) -> np.ndarray:
    """ECEF positions [m], shape (..., len(tk), 3), at t_k = t − toe [s] of the broadcast orbits
    p (15, ...) (IS-GPS-200 Table 20-IV; geo: the GEO variant of BDS-SIS-ICD-2.1 §5.2.4.12).
    toe_sow: toe as seconds of week [s]. Extra axes of p evaluate several orbits at once."""
    sqrt_a, e, i0, omega0, w, m0, dn, omega_dot, idot, cuc, cus, crc, crs, cic, cis = (
        np.asarray(x, dtype=float)[..., None] for x in p)
    a = sqrt_a * sqrt_a
    n = np.sqrt(mu / a ** 3) + dn
    m = m0 + n * tk
    ecc = m.copy()
    for _ in range(12):  # Kepler's equation by Newton; e < 0.2 converges in a few steps
        ecc = ecc - (ecc - e * np.sin(ecc) - m) / (1.0 - e * np.cos(ecc))
    nu = np.arctan2(np.sqrt(1.0 - e * e) * np.sin(ecc), np.cos(ecc) - e)
    phi = nu + w
    s2, c2 = np.sin(2 * phi), np.cos(2 * phi)
    u = phi + cus * s2 + cuc * c2
    r = a * (1.0 - e * np.cos(ecc)) + crs * s2 + crc * c2
    inc = i0 + idot * tk + cis * s2 + cic * c2
    xp, yp = r * np.cos(u), r * np.sin(u)
    node = omega0 + (omega_dot if geo else omega_dot - omega_e) * tk - omega_e * toe_sow
    cn, sn, ci, si = np.cos(node), np.sin(node), np.cos(inc), np.sin(inc)
    x, y, z = xp * cn - yp * ci * sn, xp * sn + yp * ci * cn, yp * si
    if geo:  # X = Rz(ω_e t_k) Rx(−5°) X_GK
        f = math.radians(-5.0)
        y, z = math.cos(f) * y + math.sin(f) * z, -math.sin(f) * y + math.cos(f) * z
        c, s = np.cos(omega_e * tk), np.sin(omega_e * tk)
        x, y = c * x + s * y, -s * x + c * y
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def _orbit_plane(r: np.ndarray, vi: np.ndarray):
    """Angular momentum h, node longitude [rad], the plane's unit vectors towards the ascending
    node (n̂) and 90° on in the direction of motion (ŵ), and the argument of latitude [rad] of
    position r with inertial velocity vi."""
    h = np.cross(r, vi)
    n_hat = np.array([-h[1], h[0], 0.0]) / math.hypot(h[0], h[1])
    w_hat = np.cross(h / np.linalg.norm(h), n_hat)
    return h, math.atan2(n_hat[1], n_hat[0]), n_hat, w_hat, math.atan2(r @ w_hat, r @ n_hat)


def osculating_elements(r: np.ndarray, v: np.ndarray, mu: float, omega_e: float, toe_sow: float,
                        geo: bool) -> np.ndarray:
    """Broadcast parameters of the Kepler orbit through ECEF state (r [m], v [m/s]) at toe, no
    perturbation terms: the fit's starting point. The inertial velocity is v + ω_e × r; a GEO
    state is first taken into the GEO frame (X_GK = Rx(5°) X at t_k = 0)."""
    w_vec = np.array([0.0, 0.0, omega_e])
    vi = v + np.cross(w_vec, r)
    if geo:
        f = math.radians(5.0)
        rot = np.array([[1, 0, 0], [0, math.cos(f), math.sin(f)], [0, -math.sin(f), math.cos(f)]])
        r, vi = rot @ r, rot @ vi
    h, node, n_hat, w_hat, u = _orbit_plane(r, vi)
    inc = math.acos(h[2] / np.linalg.norm(h))
    rn = np.linalg.norm(r)
    e_vec = np.cross(vi, h) / mu - r / rn
    e = float(np.linalg.norm(e_vec))
    a = 1.0 / (2.0 / rn - vi @ vi / mu)
    omega = math.atan2(e_vec @ w_hat, e_vec @ n_hat) if e > 1e-9 else 0.0
    nu = u - omega
    ecc = 2.0 * math.atan(math.sqrt((1 - e) / (1 + e)) * math.tan(nu / 2.0))
    m0 = ecc - e * math.sin(ecc)
    # J2 secular node rate as the starting Ω̇ (Vallado 4th ed. eq. 9-41).
    j2, re_m = 1.08263e-3, 6378137.0
    p_semi = a * (1 - e * e)
    omega_dot = -1.5 * math.sqrt(mu / a ** 3) * j2 * (re_m / p_semi) ** 2 * math.cos(inc)
    omega0 = math.remainder(node + omega_e * toe_sow, 2.0 * math.pi)
    return np.array([math.sqrt(a), e, inc, omega0, omega, m0, 0.0, omega_dot, 0.0,
                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


#: Finite-difference steps of the fit's Jacobian, per parameter (units of the parameter).
_STEPS = np.array([1e-4, 1e-9, 1e-9, 1e-9, 1e-9, 1e-9, 1e-13, 1e-13, 1e-13,
                   1e-9, 1e-9, 1e-3, 1e-3, 1e-9, 1e-9])


def fit_kepler(p0: np.ndarray, tk: np.ndarray, target: np.ndarray, toe_sow: float, mu: float,
               omega_e: float, geo: bool, iterations: int = 300) -> tuple[np.ndarray, float]:
    """Levenberg–Marquardt least squares of the broadcast parameters to ECEF positions
    target [m] at t_k [s]. Returns (parameters, RMS 3-D residual [m]). Near-circular orbits
    converge slowly (ω and M0 all but degenerate): after 30 iterations Galileo's fits of
    2024-07-16 03:00–05:00 left E15 at 12 m RMS, after 300 at 0.03 m; most stop far sooner."""
    p = p0.astype(float).copy()

    def residual(q):  # q (15, k) → residuals (k, 3·len(tk))
        d = kepler_positions(q, tk, toe_sow, mu, omega_e, geo) - target
        return d.reshape(d.shape[:-2] + (-1,))

    res = residual(p)
    cost = res @ res
    lam = 1e-3
    for _ in range(iterations):
        # One call for all 15 forward differences: column j perturbs parameter j.
        perturbed = p[:, None] + np.diag(_STEPS)
        jac = ((residual(perturbed) - res) / _STEPS[:, None]).T
        jtj, jtr = jac.T @ jac, jac.T @ res
        scale = np.sqrt(np.diag(jtj)) + 1e-30
        a_n = jtj / np.outer(scale, scale)
        g_n = jtr / scale
        improved = False
        for _ in range(10):
            step = -np.linalg.solve(a_n + lam * np.eye(p.size), g_n) / scale
            trial = residual(p + step)
            if trial @ trial < cost:
                p, res, cost = p + step, trial, trial @ trial
                lam = max(lam / 10.0, 1e-12)
                improved = True
                break
            lam *= 10.0
        if not improved or np.max(np.abs(step) / _STEPS) < 1e-3:
            break
    return positive_eccentricity(p), math.sqrt(cost / tk.size)


def positive_eccentricity(p: np.ndarray) -> np.ndarray:
    """The same orbit with e ≥ 0. The fit is unconstrained, and for a nearly circular orbit it
    can land at e < 0, which no reader takes (RINEX and the ICDs: 0 ≤ e < 1). With e → −e,
    E → E + π solves Kepler's equation for M + π, and the true anomaly moves by π, so
    M0 → M0 + π and ω → ω − π keep every position (and the 2φ harmonics) as they were."""
    if p[1] >= 0.0:
        return p
    q = p.copy()
    q[1] = -q[1]
    q[5] = math.remainder(q[5] + math.pi, 2.0 * math.pi)
    q[4] = math.remainder(q[4] - math.pi, 2.0 * math.pi)
    return q


def _glonass_model_acc(r_km: np.ndarray, v_km_s: np.ndarray) -> np.ndarray:
    """ICD 5.1 §A.3.1.2 right-hand side without the lunisolar term, PZ-90 rotating frame
    [km/s²]: central field, J2 (C20), centrifugal and Coriolis accelerations."""
    x, y, z = r_km
    r = math.sqrt(x * x + y * y + z * z)
    mu_r3 = GLO_MU_KM / r ** 3
    k = 1.5 * GLO_J2 * GLO_MU_KM * GLO_AE_KM ** 2 / r ** 5
    zz = 5.0 * z * z / (r * r)
    w2 = GLO_OMEGA ** 2
    return np.array([-mu_r3 * x - k * x * (1 - zz) + w2 * x + 2 * GLO_OMEGA * v_km_s[1],
                     -mu_r3 * y - k * y * (1 - zz) + w2 * y - 2 * GLO_OMEGA * v_km_s[0],
                     -mu_r3 * z - k * z * (3 - zz)])


def _glonass_slots(sats: list[tuple[Tle, Satrec]], leap_s: int) -> list[int]:
    """Slots as the ICD lays them out: three planes (by node longitude, 120° apart) of eight
    positions 45° apart in argument of latitude, slots 8·plane + position + 1, counted in each
    plane from its lowest catalogue number, so slots n and n + 4 are antipodal. A satellite at a
    position already taken (a spare beside an active one) gets 25, 26, … Taken at the element
    sets' median epoch, so a satellite keeps its slot whatever time is asked for."""
    epochs = [(t.epoch_jd + t.epoch_fr - GPS_EPOCH_JD) * 86400.0 + leap_s for t, _ in sats]
    t_ref = float(np.median(epochs))
    nodes, lats = [], []
    for _, sat in sats:
        r, v = _sgp4_ecef(sat, np.array([t_ref]), leap_s)
        _, node, _, _, u = _orbit_plane(r[0], v[0] + np.cross([0.0, 0.0, GLO_OMEGA], r[0]))
        nodes.append(math.degrees(node) % 360.0)
        lats.append(math.degrees(u))
    ref = min(nodes)
    plane = [int(((nd - ref + 60.0) % 360.0) // 120.0) for nd in nodes]
    by_catalogue = sorted(range(len(sats)), key=lambda i: sats[i][0].catalog_number)
    slots, spares, first_u, taken = [0] * len(sats), [], {}, set()
    for i in by_catalogue:
        u0 = first_u.setdefault(plane[i], lats[i])
        position = int(round(((lats[i] - u0) % 360.0) / 45.0)) % 8
        slot = 8 * plane[i] + position + 1
        if slot in taken:
            spares.append(i)
        else:
            taken.add(slot)
            slots[i] = slot
    for k, i in enumerate(spares):
        slots[i] = len(GLO_CHANNELS) + 1 + k
    return slots


def build_records(tles: Iterable[Tle], t0_gps_s: float, t1_gps_s: float, systems: str = "GRECJ",
                  leap_s: int = DEFAULT_LEAP_S):
    """Kepler and GLONASS records whose validity covers [t0, t1] (continuous GPS seconds) for
    every satellite of the named systems found among the element sets."""
    kepler: list[KeplerRecord] = []
    glonass: list[GlonassRecord] = []
    glo_sats = []
    seen: dict = {}
    for tle in tles:
        sp = system_and_prn(tle.name)
        if sp is None or sp[0] not in systems:
            continue
        if sp[0] != "R" and sp in seen:
            raise TleNavError(f"{seen[sp]} and {tle.name.strip()} both name {sp[0]}{sp[1]:02d}")
        seen[sp] = tle.name.strip()
        epoch_gps_s = (tle.epoch_jd + tle.epoch_fr - GPS_EPOCH_JD) * 86400.0 + leap_s
        age_days = abs(0.5 * (t0_gps_s + t1_gps_s) - epoch_gps_s) / 86400.0
        if age_days > MAX_TLE_AGE_DAYS:
            raise TleNavError(f"{tle.name.strip()}: its element set is {age_days:.0f} days from the requested time "
                              f"(at most {MAX_TLE_AGE_DAYS:.0f}; SGP4's error grows by ~km a day)")
        sat = Satrec.twoline2rv(tle.line1, tle.line2, WGS72)
        if sp[0] == "R":
            glo_sats.append((tle, sat))
            continue
        letter, prn = sp
        mu, omega_e = CONSTANTS[letter]
        step, half = TOE_STEP_S[letter], FIT_HALF_S[letter]
        geo = letter == "C" and is_bds_geo(prn)
        # Every toe whose fit interval overlaps [t0, t1], on the system's own time line.
        offset = BDT_MINUS_GPST_S if letter == "C" else 0.0
        first = math.floor((t0_gps_s + offset - half) / step) + 1
        last = math.ceil((t1_gps_s + offset + half) / step) - 1
        for k in range(first, last + 1):
            toe_sys = k * step
            toe_gps = toe_sys - offset
            toe_sow = toe_sys % WEEK_S
            tk = np.arange(-half, half + 1.0, 300.0)
            target, _ = _sgp4_ecef(sat, toe_gps + tk, leap_s)
            r0, v0 = _sgp4_ecef(sat, np.array([toe_gps]), leap_s)
            p0 = osculating_elements(r0[0], v0[0], mu, omega_e, toe_sow, geo)
            p, rms = fit_kepler(p0, tk, target, toe_sow, mu, omega_e, geo)
            if not rms <= MAX_FIT_RMS_M:
                raise TleNavError(f"{tle.name}: the broadcast orbit fits SGP4 only to {rms:.0f} m "
                                  f"(limit {MAX_FIT_RMS_M:.0f} m)")
            kepler.append(KeplerRecord(letter, prn, toe_gps, p, rms))
    if glo_sats:
        slots = _glonass_slots(glo_sats, leap_s)
        # One step beyond each end: a loader picks the set nearest a centre up to ~15 min past
        # the last epoch (rinex_nav.hpp half widths, the replays' reload schedule).
        first = math.floor((t0_gps_s - leap_s) / GLO_STEP_S) - 1
        last = math.ceil((t1_gps_s - leap_s) / GLO_STEP_S) + 1
        h = 10.0
        offsets = h * np.arange(-2.0, 3.0)
        for (tle, sat), slot in zip(glo_sats, slots):
            channel = (GLO_CHANNELS[slot - 1] if slot <= len(GLO_CHANNELS)
                       else GLO_SPARE_CHANNELS[(slot - 1 - len(GLO_CHANNELS)) % 2])
            for k in range(first, last + 1):
                tb_utc = k * GLO_STEP_S
                # Velocity and acceleration as derivatives of SGP4's positions (five-point
                # stencils): SGP4's own velocity differs from the rate of its positions by up to
                # 4 cm/s (deep-space terms), 36 m after 15 min of integration.
                r, _ = _sgp4_ecef(sat, tb_utc + leap_s + offsets, leap_s)
                vel = (r[0] - 8 * r[1] + 8 * r[3] - r[4]) / (12 * h)
                acc = (-r[0] + 16 * r[1] - 30 * r[2] + 16 * r[3] - r[4]) / (12 * h * h)
                r_km, v_km = r[2] / 1e3, vel / 1e3
                glonass.append(GlonassRecord(slot, channel, tb_utc, r_km, v_km,
                                             acc / 1e3 - _glonass_model_acc(r_km, v_km)))
    return kepler, glonass


def _d(x: float) -> str:
    return f"{x:19.12E}"


def _epoch(letter: str, prn: int, t: _dt.datetime) -> str:
    return f"{letter}{prn:02d} {t:%Y %m %d %H %M %S}"


def _calendar(seconds: float) -> _dt.datetime:
    """Calendar date of a time on a GPS-epoch-based line (GPST, GST, BDT grid or UTC)."""
    return GPS_EPOCH.replace(tzinfo=None) + _dt.timedelta(seconds=round(seconds))


def format_rinex(kepler: Sequence[KeplerRecord], glonass: Sequence[GlonassRecord],
                 leap_s: int = DEFAULT_LEAP_S, comment: str = "") -> str:
    """RINEX 3.04 mixed navigation file, one record per satellite and toe, sorted by time. The
    record layouts are those of RINEX 3.05 Tables A6 (GPS), A8 (QZSS), A10 (Galileo), A12
    (BeiDou) and A11 (GLONASS, without 3.05's fifth line), as the engine's reader cites them."""
    out = [f"{'3.04':>9}{'':11}{'N: GNSS NAV DATA':<20}{'M: MIXED':<20}RINEX VERSION / TYPE",
           f"{'skyvis tle_nav':<20}{'skyvis':<20}{_dt.datetime.now(_dt.timezone.utc):%Y%m%d %H%M%S} UTC "
           f"PGM / RUN BY / DATE"]
    for line in (comment or "").splitlines():
        out.append(f"{line[:60]:<60}COMMENT")
    out.append(f"{leap_s:6d}{'':54}LEAP SECONDS")
    out.append(f"{'':60}END OF HEADER")
    rows = []
    for rec in kepler:
        bds, gal = rec.system == "C", rec.system == "E"
        toe_sys = rec.toe_gps_s + (BDT_MINUS_GPST_S if bds else 0.0)
        toe_sow = toe_sys % WEEK_S
        week = int(toe_sys // WEEK_S) - (BDT_WEEK_OFFSET if bds else 0)
        sqrt_a, e, i0, om0, w, m0, dn, omd, idot, cuc, cus, crc, crs, cic, cis = rec.params
        iode = 0 if bds else int(round(toe_sys / TOE_STEP_S[rec.system])) % (1024 if gal else 256)
        t_tm = toe_sow - FIT_HALF_S[rec.system]  # first transmission: start of the fit interval
        if gal:
            extra = (517.0, week, 0.0)     # data sources: I/NAV E1-B + E5b, clock E5b/E1
            health = (3.12, 0.0, 0.0, 0.0)  # SISA [m], health, BGD E5a/E1, BGD E5b/E1
            last = (t_tm, 0.0, 0.0, 0.0)
        elif bds:
            extra = (0.0, week, 0.0)
            health = (2.0, 0.0, 0.0, 0.0)   # URA [m], SatH1, TGD1, TGD2
            last = (t_tm, 0.0, 0.0, 0.0)    # transmission time, AODC
        else:
            qzss = rec.system == "J"
            extra = (2.0, week, 1.0) if qzss else (1.0, week, 0.0)  # codes on L2, week, L2 P flag
            health = (2.0, 0.0, 0.0, float(iode))  # URA [m], health, TGD, IODC = IODE
            last = (t_tm, 0.0 if qzss else 4.0, 0.0, 0.0)  # fit: QZSS flag 0 = 2 h, GPS 4 h
        values = [(iode, crs, dn, m0), (cuc, e, cus, sqrt_a), (toe_sow, cic, om0, cis),
                  (i0, crc, w, omd), (idot,) + extra, health, last]
        lines = [_epoch(rec.system, rec.prn, _calendar(toe_sys)) + _d(0.0) + _d(0.0) + _d(0.0)]
        lines += ["    " + "".join(_d(x) for x in vals) for vals in values]
        rows.append((rec.toe_gps_s, rec.system, rec.prn, lines))
    for rec in glonass:
        tb_week = math.floor(rec.tb_utc_s / WEEK_S) * WEEK_S
        frame_time = rec.tb_utc_s - 30.0 - tb_week  # message frame time: seconds of the UTC week
        age = 0.0
        lines = [_epoch("R", rec.slot, _calendar(rec.tb_utc_s)) + _d(0.0) + _d(0.0) + _d(frame_time)]
        for i, tail in enumerate((0.0, float(rec.channel), age)):
            lines.append("    " + _d(rec.pos_km[i]) + _d(rec.vel_km_s[i]) + _d(rec.acc_km_s2[i]) + _d(tail))
        rows.append((rec.tb_utc_s + leap_s, "R", rec.slot, lines))
    rows.sort(key=lambda r: (r[0], r[1], r[2]))
    for row in rows:
        out.extend(row[3])
    return "\n".join(out) + "\n"


def write_rinex_nav(path, tles: Iterable[Tle], t0_gps_s: float, t1_gps_s: float, systems: str = "GRECJ",
                    leap_s: int = DEFAULT_LEAP_S, source: str = "") -> tuple[int, int, float]:
    """Fit and write the navigation file for [t0, t1]. Returns (Kepler records, GLONASS records,
    worst Kepler fit RMS [m])."""
    kepler, glonass = build_records(tles, t0_gps_s, t1_gps_s, systems, leap_s)
    if not kepler and not glonass:
        raise TleNavError(f"no GPS, GLONASS, Galileo, BeiDou or QZSS satellite of {systems!r} among the element sets")
    comment = (f"Fitted to SGP4 of the element sets {source}\n" if source else "Fitted to SGP4 of element sets\n")
    comment += "by skyvis.sim.tle_nav: simulated broadcast data, not real"
    Path(path).write_text(format_rinex(kepler, glonass, leap_s, comment), encoding="ascii")
    worst = max((r.fit_rms_m for r in kepler), default=0.0)
    return len(kepler), len(glonass), worst


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (as the other tools)
        sys.stderr.write(f"{self.prog}: error: {message} (see --help)\n")
        sys.exit(2)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = _Parser(prog="python -m skyvis.sim.tle_nav", description=__doc__.split("\n")[0])
    ap.add_argument("tle", nargs="+", help="CelesTrak element-set files (e.g. gnss.txt)")
    ap.add_argument("--start", required=True, help='UTC start, e.g. "2024-07-16T12:00:00Z"')
    ap.add_argument("--hours", type=float, default=1.0, help="span to cover [h] (default 1)")
    ap.add_argument("--systems", default="GRECJ", help="RINEX letters (default GRECJ)")
    ap.add_argument("-o", "--output", required=True, help="RINEX 3.04 navigation file to write")
    args = ap.parse_args(argv)
    try:
        week, tow = utc_to_gps(parse_utc(args.start), DEFAULT_LEAP_S)
        if not 0 < args.hours <= 48:
            raise TleNavError("--hours must be in (0, 48]")
        try:
            systems_mask(args.systems)  # the engine's own check of the letters
        except ValueError as exc:
            raise TleNavError(f"--systems: {exc}") from None
        t0 = week * WEEK_S + tow
        n_k, n_g, worst = write_rinex_nav(args.output, load_tles(args.tle), t0, t0 + args.hours * 3600.0,
                                          args.systems.upper(), source=" ".join(Path(p).name for p in args.tle))
    except OSError as exc:
        print(f"skyvis.sim.tle_nav: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2
    except (TleNavError, ValueError) as exc:
        print(f"skyvis.sim.tle_nav: {exc}", file=sys.stderr)
        return 2
    print(f"{args.output}: {n_k} Kepler and {n_g} GLONASS records, worst fit {worst:.2f} m RMS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
