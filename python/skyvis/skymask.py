# SPDX-License-Identifier: BSD-3-Clause
"""Skymask and sky visibility from satellite visibility alone (papers 000 and 001).

    import skyvis.skymask as sm
    mask = sm.estimate(az_deg, el_deg, los, method="spline")   # (360,) boundary elevations [deg]
    sm.sky_visibility(mask)                                     # fraction of the sky that is open

Element i of a mask is the boundary elevation at azimuth i+1° (paper 000: az = 1°, …, 360°).
``los`` is boolean: False for NLOS and for non-tracked satellites. Azimuths may be any value
(wrapped); elevations must be finite and within [-90, 90] (below 0 counts as 0). Estimators run
in the C++ core (include/skyvis/skymask/); parameters default to the papers' values where the
papers give one, and to values chosen on the training sites where they do not or where DESIGN.md
(Skymask) says why not (the spline's p and blend weight, its envelope refits and gap scaling,
the SVM's σ rule and read-out).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from skyvis import _args, _core

#: "combined" is the mean of the spline's and the SVM's boundaries (beyond both papers;
#: skymask/combined_estimator.hpp).
METHODS = ("spline", "svm", "combined", "naive")

#: Paper 000 parameters (skymask/spline_estimator.hpp).
SPLINE_DEFAULTS = dict(window_deg=10.0, min_selected=5, middle_gap_deg=60.0, large_gap_deg=120.0,
                       gap_reference_coverage=0.4,
                       sky_default_deg=85.0, no_sky_deg=90.0, building_default_deg=5.0, k=100.0, p=1e-5, scene_weight=1.0,
                       ele_bias_deg=3.0, adjusted_weight=3.0, rectify_iterations=5, envelope_passes=3,
                       # From dense_directions distinct directions on (GNSS + LEO), these replace the values above.
                       dense_directions=180, dense_window_deg=5.0, dense_p=1e-4, dense_scene_weight=0.0,
                       dense_ele_bias_deg=6.0, dense_adjusted_weight=10.0, dense_rectify_iterations=50)
#: Paper 001 parameters (skymask/svm_estimator.hpp).
#: sigma_deg 0: adapted to the N distinct directions (5° cells) of the points, clamp(20°·(40/N)^⅓,
#: 12°, 20°); anchor_step_deg 0: 15° below 150 directions, 30° from 150.
SVM_DEFAULTS = dict(sigma_deg=0.0, C=10.0, anchor_step_deg=0.0, p_min=0.7, readout="crossing")
#: SVM boundary read-outs: the decision's sign change (ours), or eqs. 10–12's p band (the paper's;
#: C++ SvmReadout order).
SVM_READOUTS = ("crossing", "p-band")
#: The naive baseline: midpoint of the highest NLOS and lowest LOS within ±window_deg.
NAIVE_DEFAULTS = dict(window_deg=15.0)


def _numbers(name: str, values: Any) -> np.ndarray:
    """values as a flat float64 array; TypeError naming `name` for None, text, booleans or other
    things that are not numbers (numpy would turn None into NaN and "10" into 10.0)."""
    bad = TypeError(f"{name} must be numbers, not {type(values).__name__} {_args._show(values)}")
    if values is None or isinstance(values, (str, bytes)):
        raise bad
    try:
        raw = np.asarray(values)
    except (TypeError, ValueError):  # ragged nesting
        raise bad from None
    if raw.size and raw.dtype.kind not in "iuf" and not (
            raw.dtype.kind == "O" and not any(v is None or isinstance(v, (str, bytes, bool, np.bool_, complex))
                                              for v in raw.ravel())):
        raise bad
    try:
        return np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError, OverflowError):
        raise bad from None


def _points(az_deg: Any, el_deg: Any, los: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    az = _numbers("az_deg", az_deg)
    el = _numbers("el_deg", el_deg)
    lo = np.asarray(los).ravel()
    if not (az.size == el.size == lo.size):
        raise ValueError(f"az_deg, el_deg and los differ in length ({az.size}, {el.size}, {lo.size})")
    if lo.dtype != bool:
        if lo.dtype.kind == "c" or not np.all(np.isin(lo, (0, 1))):  # 1+0j is not a label
            raise ValueError("los must be boolean (True = LOS, False = NLOS or not tracked)")
        lo = lo.astype(bool)
    if not np.all(np.isfinite(az)):
        raise ValueError("azimuth contains NaN or infinite values")
    if not np.all(np.isfinite(el)):
        raise ValueError("elevation contains NaN or infinite values")
    if np.any(np.abs(el) > 90.0):
        raise ValueError(f"elevation outside [-90, 90] degrees: {el[np.abs(el) > 90.0][:3].tolist()}")
    return np.mod(az, 360.0).astype(np.float32), el.astype(np.float32), lo


def _params(defaults: dict, given: dict, method: str) -> dict:
    unknown = set(given) - set(defaults)
    if unknown:
        raise ValueError(f"unknown {method} parameters: {', '.join(sorted(unknown))} "
                         f"(known: {', '.join(defaults)})")
    out = dict(defaults)
    for key, value in given.items():
        kind = type(defaults[key])
        if kind is str:  # a name (the SVM's read-out)
            out[key] = _args.text(f"{method} parameter {key}", value)
            continue
        if isinstance(value, (str, bytes, bool, np.bool_)):  # float() would take "3e-5" and True
            raise ValueError(f"{method} parameter {key} must be a number, not {value!r}")
        try:  # the core takes the defaults' types (int counts, float angles)
            number = float(value) if kind is int else None
            out[key] = kind(value) if kind is not int else int(number)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"{method} parameter {key} must be a number, not {value!r}") from None
        if kind is int and out[key] != number:  # 2.7 satellites: refused, not truncated
            raise ValueError(f"{method} parameter {key} must be a whole number, not {value!r}")
        if kind is int and method != "accumulator" and not -2**31 <= out[key] < 2**31:  # a C++ int
            raise ValueError(f"{method} parameters out of range ({key}={value!r})")
    return out


#: The spline parameters that the dense_* values replace from dense_directions distinct directions on.
DENSE_REPLACED = ("window_deg", "p", "scene_weight", "ele_bias_deg", "adjusted_weight", "rectify_iterations")


def _spline_params(given: dict) -> dict:
    """The spline's parameters with the defaults filled in. A value given for one of
    :data:`DENSE_REPLACED` holds for dense point sets too unless its dense_* value is given as
    well: a parameter the user set is never replaced behind their back."""
    p = _params(SPLINE_DEFAULTS, given, "spline")
    for key in DENSE_REPLACED:
        if key in given and f"dense_{key}" not in given:
            p[f"dense_{key}"] = p[key]
    return p


def _svm_params(given: dict) -> dict:
    """The SVM estimator's parameters with the defaults filled in; ValueError as :func:`_params`
    and for an unknown read-out."""
    p = _params(SVM_DEFAULTS, given, "svm")
    if p["readout"] not in SVM_READOUTS:
        raise ValueError(f"svm readout must be one of {', '.join(SVM_READOUTS)}, not {p['readout']!r}")
    if "p_min" in given and p["readout"] != "p-band":
        raise ValueError("svm parameter p_min applies to readout='p-band' only (eqs. 10–11)")
    return p


def _split_combined(given: dict) -> tuple[dict, dict]:
    """A combined estimate's parameters as (spline's, SVM's): each name belongs to one of the two
    (their names differ); ValueError for a name of neither."""
    unknown = set(given) - set(SPLINE_DEFAULTS) - set(SVM_DEFAULTS)
    if unknown:
        raise ValueError(f"unknown combined parameters: {', '.join(sorted(unknown))} (known: those of "
                         f"spline, {', '.join(SPLINE_DEFAULTS)}, and of svm, {', '.join(SVM_DEFAULTS)})")
    return ({k: v for k, v in given.items() if k in SPLINE_DEFAULTS},
            {k: v for k, v in given.items() if k in SVM_DEFAULTS})


def _combined_params(given: dict) -> tuple[dict, dict]:
    spline, svm = _split_combined(given)
    return _spline_params(spline), _svm_params(svm)


def _naive_params(given: dict) -> dict:
    p = _params(NAIVE_DEFAULTS, given, "naive")
    if not (np.isfinite(p["window_deg"]) and 0.0 < p["window_deg"] <= 180.0):
        raise ValueError(f"naive window_deg must be in (0, 180], not {p['window_deg']!r}")
    return p


def check_params(method: str, params: dict) -> None:
    """ValueError for parameters of `method` ("spline", "svm" or "combined") that the core would
    reject in some epoch: unknown names and non-numbers as :func:`estimate` reports them, then
    values out of range (the ranges live in the C++ estimators), tried on no points and on as
    many as the engine passes (the spline's dense_* values, the SVM's point capacity)."""
    _CHECKS[method](params)
    n = _core.MAX_SKYMASK_POINTS
    k = np.arange(n)
    el = 5.0 + 80.0 * ((k * 0.6180339887) % 1.0)  # spread over the sky, both classes
    for az, el_deg, los in (([], [], []), (360.0 * k / n, el, el > 45.0)):
        try:
            estimate(az, el_deg, los, method=method, **params)
        except ValueError:
            given = ", ".join(f"{key}={value}" for key, value in params.items()) or "the defaults"
            raise ValueError(f"{method} skymask parameters out of range or over the core's capacity ({given})") from None


def estimate(az_deg: Any, el_deg: Any, los: Any, method: str = "spline", info: bool = False,
             **params: Any):
    """Skymask (360 boundary elevations [deg]) from satellite directions and visibility.

    method "spline" (paper 000; parameters :data:`SPLINE_DEFAULTS`), "svm" (paper 001;
    :data:`SVM_DEFAULTS`), "combined" (the mean of the two boundaries, beyond both papers; the
    parameters of either, its details theirs under "spline" and "svm") or "naive" (the
    baseline). With ``info=True`` returns
    ``(mask, details)``. Defined for every input up to :data:`skyvis._core.MAX_SKYMASK_POINTS`
    points (the core's fixed capacity; an :class:`Accumulator` thins more to the bounds of
    every azimuth bin). Without points or without LOS points the estimators fall back to what
    they assume of unseen sky: the spline 90° everywhere (paper 000: no sky outline; ``info``
    says ``sky_default``), the SVM and the baseline 45° where nothing lies near (the SVM's
    decision between its LOS anchors at 90° and NLOS anchors at 0°; the baseline's midpoint
    of 0° and 90°), the combined estimate the mean of the two. With LOS points but no NLOS point
    the spline's building outline is its 5° default everywhere, and so is its boundary (paper
    000: no NLOS, no building outline)."""
    info = _args.flag("info", info)
    az, el, lo = _points(az_deg, el_deg, los)
    if az.size > _core.MAX_SKYMASK_POINTS:
        raise ValueError(f"{az.size} points: an estimate takes at most {_core.MAX_SKYMASK_POINTS} (the core's "
                         "fixed capacity, SKYVIS_MAX_SKYMASK_POINTS); thin them, or add them to an Accumulator, "
                         "which keeps each azimuth bin's bounds")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    _CHECKS[method](params)  # names and types, with their own messages
    try:
        mask, details = _run(method, az, el, lo, params)
    except ValueError:
        # The points were checked above, so the core refused a parameter: name it.
        if not params:
            raise
        empty = np.zeros(0, np.float32), np.zeros(0, np.float32), np.zeros(0, bool)
        bad = []
        for key, value in params.items():
            alone = {key: value}
            if key in _NEEDS and _NEEDS[key] in params:  # p_min is checked only with its read-out
                alone[_NEEDS[key]] = params[_NEEDS[key]]
            try:
                _run(method, *empty, alone)
            except ValueError:
                bad.append(f"{key}={value!r}")
        what = ", ".join(bad) if bad else "together: " + ", ".join(f"{k}={v!r}" for k, v in params.items())
        raise ValueError(f"{method} parameters out of range ({what})") from None
    mask = np.asarray(mask, dtype=np.float64)
    return (mask, details) if info else mask


#: Parameters that are accepted only beside another one (_svm_params), tried with it when
#: estimate() names the parameter the core refused.
_NEEDS = {"p_min": "readout"}

_CHECKS = {"spline": _spline_params, "svm": _svm_params, "combined": _combined_params, "naive": _naive_params}


def _run(method: str, az: np.ndarray, el: np.ndarray, lo: np.ndarray, params: dict):
    """The core's estimate of checked points: (mask, details)."""
    if method == "spline":
        return _core.skymask_spline(az, el, lo, _spline_params(params))
    if method == "svm":
        return _core.skymask_svm(az, el, lo, _svm_params(params))
    if method == "combined":
        return _core.skymask_combined(az, el, lo, *_combined_params(params))
    return _core.skymask_naive(az, el, lo, **_naive_params(params)), {}


#: Temporal accumulation (skymask/accumulator.hpp).
ACCUMULATOR_DEFAULTS = dict(window_s=900.0, min_separation_deg=1.0, motion_reset_m=30.0, motion_confirm=3,
                            boundary_bin_deg=3.0)


class Accumulator:
    """Sky points of the last ``window_s`` seconds for a static or slowly moving receiver
    (beyond papers 000/001, which estimate epoch by epoch)::

        acc = Accumulator(window_s=900)
        acc.add(t_s, az_deg, el_deg, los)      # every epoch
        acc.update_position(xyz_m)             # optional: motion detection clears the window
        mask = acc.estimate(method="spline")

    A point within ``min_separation_deg`` of a stored one with the same label refreshes it; with
    the other label it replaces it. When ``motion_confirm`` consecutive positions lie farther
    than ``motion_reset_m`` from the window's anchor, the window is cleared. Runs in the C++ core
    (capacity :data:`skyvis._core.MAX_SKYMASK_POINTS`). When full (LEO points fill it within two
    epochs), each ``boundary_bin_deg`` azimuth bin keeps its lowest LOS and highest NLOS point —
    what bounds the skymask; points that bound nothing make room and new ones that would not
    bound their bin are not kept (:attr:`thinned_full`); only when every point is a bound does
    the oldest go (:attr:`dropped_full`). ``boundary_bin_deg=0``: the oldest always goes."""

    def __init__(self, **params: Any) -> None:
        p = _params(ACCUMULATOR_DEFAULTS, params, "accumulator")
        for key in ("window_s", "min_separation_deg", "motion_reset_m", "boundary_bin_deg"):
            _args.real(f"accumulator {key}", p[key], 0.0, 1e30, hi_open=True)  # the core holds them as floats
        if 0 < p["boundary_bin_deg"] < 360.0 / _core.BOUNDARY_BINS:
            raise ValueError(f"accumulator boundary_bin_deg must be 0 or >= {360.0 / _core.BOUNDARY_BINS:g}, "
                             f"not {p['boundary_bin_deg']!r}")
        _args.whole("accumulator motion_confirm", p["motion_confirm"], 1, 2**31 - 1)  # a C++ int
        self.params = p
        self._acc = _core.SkymaskAccumulator(p)

    def add(self, t_s: float, az_deg: Any, el_deg: Any, los: Any) -> bool:
        """Adds one epoch's points at time ``t_s`` [s]. A time earlier than the last starts the
        window over (a new recording); returns True when that cleared stored points (counted in
        :attr:`time_resets`)."""
        t_s = _args.real("t_s", t_s)
        az, el, lo = _points(az_deg, el_deg, los)
        before = self._acc.time_resets
        self._acc.add(float(t_s), az, el, lo)
        return bool(self._acc.time_resets != before)

    def update_position(self, xyz_m: Any, up: Any = None) -> bool:
        """Motion detection from a receiver position [m, any Cartesian frame]; True when it
        cleared stored points. ``up``: the local vertical (normalised here), whose component of
        the distance is left out — the engine passes the geocentric radius, so a fix's height
        swings do not count as motion; None: 3D distance. A non-finite position is a
        ValueError here (the C++ Accumulator ignores it: the engine skips epochs without a
        fix)."""
        x = _numbers("xyz_m", xyz_m)
        if x.size != 3 or not np.all(np.isfinite(x)):
            raise ValueError(f"a position has 3 finite coordinates [m], not {xyz_m!r}")
        if up is None:
            return bool(self._acc.update_position(*x))
        u = _numbers("up", up)
        norm = float(np.linalg.norm(u)) if u.size == 3 and np.all(np.isfinite(u)) else 0.0
        if norm == 0.0:
            raise ValueError(f"up is a nonzero vector of 3 finite numbers, not {up!r}")
        return bool(self._acc.update_position(*x, up=(u / norm).tolist()))

    def clear(self) -> None:
        self._acc.clear()

    def points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The stored points (az_deg, el_deg, los)."""
        return self._acc.points()

    def __len__(self) -> int:
        return int(self._acc.size)

    @property
    def dropped_full(self) -> int:
        return int(self._acc.dropped_full)

    @property
    def thinned_full(self) -> int:
        return int(self._acc.thinned_full)

    @property
    def motion_resets(self) -> int:
        """Windows with points cleared because the receiver moved (:meth:`update_position`)."""
        return int(self._acc.motion_resets)

    @property
    def time_resets(self) -> int:
        """Windows with points cleared because :meth:`add` was given an earlier time than the last."""
        return int(self._acc.time_resets)

    def estimate(self, method: str = "spline", info: bool = False, **params: Any):
        """:func:`estimate` on the stored points."""
        az, el, lo = self.points()
        return estimate(az, el, lo, method=method, info=info, **params)


def sky_visibility(mask: Any) -> float:
    """Fraction of the sky above the boundary: Σ (90° − b) / (90°·360°) (paper 000 eq. 8 as
    DESIGN.md corrects it)."""
    _numbers("skymask", mask)  # TypeError for what is not numbers ("10" included)
    m = np.asarray(mask, dtype=np.float64)
    if m.shape != (360,):
        raise ValueError(f"a skymask has shape (360,), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("skymask contains NaN or infinite values")
    if np.any((m < 0.0) | (m > 90.0)):
        raise ValueError(f"skymask elevations outside [0, 90] degrees: {m[(m < 0.0) | (m > 90.0)][:3].tolist()}")
    return float(np.sum(90.0 - m) / (90.0 * 360.0))


def elevation_errors(estimated: Any, true: Any) -> np.ndarray:
    """|Δelevation| per azimuth [deg] (paper 001 Tables 4–5)."""
    return np.abs(np.asarray(estimated, dtype=np.float64) - np.asarray(true, dtype=np.float64))
