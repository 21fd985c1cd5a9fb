# SPDX-License-Identifier: BSD-3-Clause
"""Sky plot and position/error plots from skyvis epoch records, and reference trajectories.

Works on the JSON-lines record dicts (README schema), not on the engine, so recorded ``.jsonl``
files can be plotted anywhere. matplotlib is imported only by the plotting functions, and they
draw on :class:`matplotlib.figure.Figure` (Agg canvas) rather than pyplot, so they need no
display and leave the caller's pyplot backend alone. Reference trajectories need numpy only.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence, Union

import numpy as np

from skyvis.geodesy import geodetic_to_enu

SECONDS_PER_WEEK = 604800.0
#: Largest spacing [s] of reference rows across which interpolate_reference interpolates.
MAX_REFERENCE_GAP_S = 2.0

SYSTEM_LETTERS = {"GPS": "G", "SBAS": "S", "Galileo": "E", "BeiDou": "C", "QZSS": "J",
                  "GLONASS": "R", "NavIC": "I"}
SYSTEM_COLORS = {"GPS": "tab:blue", "SBAS": "tab:cyan", "Galileo": "tab:green",
                 "BeiDou": "tab:red", "QZSS": "tab:purple", "GLONASS": "tab:orange",
                 "NavIC": "tab:brown"}
_NOT_TRACKED_COLOR = "0.6"

#: (week, tow) → (lat [deg], lon [deg], ellipsoidal height [m]), NaN or None when unknown.
ReferenceFn = Callable[[int, float], Optional[Sequence[float]]]
Reference = Union[None, str, Path, np.ndarray, Sequence[Sequence[float]], ReferenceFn]


def sat_label(gnss: str, sv: int) -> str:
    """RINEX-style satellite name: G05, E11, C23, R07, J02, S131."""
    return f"{SYSTEM_LETTERS.get(gnss, '?')}{int(sv):02d}"


# ---------------------------------------------------------------------------------------------
# Reference trajectories

_COLUMN_ALIASES = {
    "week": {"week", "gps_week", "gpsweek", "wn", "week_no"},
    "tow": {"tow", "gps_tow", "gpstow", "tow_s", "sow", "time_of_week", "seconds_of_week",
            "gps_seconds_of_week"},
    "lat": {"lat", "latitude", "lat_deg", "latitude_deg"},
    "lon": {"lon", "long", "lng", "longitude", "lon_deg", "longitude_deg"},
    "h": {"h", "height", "height_m", "h_m", "ellipsoidal_height", "ellipsoid_height", "hae"},
}


def _split(line: str) -> list[str]:
    sep = "," if "," in line else ";" if ";" in line else None
    return [f.strip() for f in line.split(sep)]


def _column_key(name: str) -> str:
    name = re.sub(r"[\(\[].*?[\)\]]", "", name).strip().lower()  # drop "(deg)", "[m]"
    return re.sub(r"[\s\-]+", "_", name)


def load_reference(path: Union[str, Path]) -> np.ndarray:
    """Reference trajectory as an (N, 5) array of (week, tow [s], lat [deg], lon [deg], h [m]).

    Accepts comma-, semicolon- or whitespace-separated text, ``#`` comments allowed:

    * no header, ``week,tow,lat,lon,h`` (the UrbanNav ``groundTruth_*.csv`` layout), or
      ``tow,lat,lon,h`` (week unknown: NaN);
    * a header naming the columns, case-insensitive, units in brackets ignored: ``tow`` /
      ``gps_tow`` / ``sow``, ``lat`` / ``latitude``, ``lon`` / ``longitude``, ``height`` / ``h`` /
      ``ellipsoidal_height``, optionally ``week`` / ``gps_week``. Heights are ellipsoidal
      (WGS-84); a file with only an "altitude" column is refused rather than guessed.

    Rows are returned sorted by time. Raises ValueError on a malformed file.
    """
    columns: Optional[list[int]] = None  # indexes of week, tow, lat, lon, h (week may be -1)
    rows: list[list[float]] = []
    with open(path, encoding="utf-8-sig") as f:
        for lineno, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = _split(line)
            try:
                values = [float(x) for x in fields]
            except ValueError:
                if rows or columns is not None:
                    raise ValueError(f"{path}:{lineno}: not a number in {line!r}") from None
                columns = _header_columns(fields, path)
                continue
            if columns is None:
                if len(values) >= 5:
                    columns = [0, 1, 2, 3, 4]
                elif len(values) == 4:
                    columns = [-1, 0, 1, 2, 3]
                else:
                    raise ValueError(f"{path}:{lineno}: expected week,tow,lat,lon,h, got {line!r}")
            if max(columns) >= len(values):
                raise ValueError(f"{path}:{lineno}: too few columns in {line!r}")
            rows.append([values[c] if c >= 0 else math.nan for c in columns])
    if not rows:
        raise ValueError(f"{path}: no reference rows")
    ref = np.array(rows, dtype=float).reshape(-1, 5)
    return ref[np.argsort(_reference_time(ref), kind="stable")]


def _header_columns(names: list[str], path) -> list[int]:
    keys = [_column_key(n) for n in names]
    out = []
    for col, aliases in _COLUMN_ALIASES.items():
        hits = [i for i, k in enumerate(keys) if k in aliases]
        if not hits and col != "week":
            raise ValueError(f"{path}: no {col} column in header {names} "
                             f"(accepted names: {sorted(aliases)})")
        out.append(hits[0] if hits else -1)
    return out


def _reference_time(ref: np.ndarray) -> np.ndarray:
    """Seconds since GPS week 0 (or tow alone when the reference has no week)."""
    if np.isnan(ref[:, 0]).all():
        return ref[:, 1].copy()
    return ref[:, 0] * SECONDS_PER_WEEK + ref[:, 1]


def interpolate_reference(ref: np.ndarray, week, tow, max_gap_s: float = MAX_REFERENCE_GAP_S) -> np.ndarray:
    """(lat [deg], lon [deg], h [m]) of the reference at GPS week/tow, shape (..., 3).

    Linear in time between the two neighbouring rows; NaN outside the reference's span and
    between rows more than ``max_gap_s`` apart. A query at a row's own time returns that row.
    A reference without week (NaN) is matched on tow alone.
    """
    ref = np.asarray(ref, dtype=float)
    t_ref = _reference_time(ref)
    week_a, tow_a = np.broadcast_arrays(np.asarray(week, dtype=float), np.asarray(tow, dtype=float))
    t = tow_a if np.isnan(ref[:, 0]).all() else week_a * SECONDS_PER_WEEK + tow_a
    out = np.full(t.shape + (3,), np.nan)
    if len(ref) == 0:
        return out
    if len(ref) == 1:
        out[t == t_ref[0]] = ref[0, 2:]
        return out
    lo = np.clip(np.searchsorted(t_ref, t, side="right") - 1, 0, len(ref) - 2)
    hi = lo + 1
    dt = t_ref[hi] - t_ref[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (t - t_ref[lo]) / dt
    a, b = ref[lo, 2:], ref[hi, 2:]
    delta = b - a
    delta[..., 1] = (delta[..., 1] + 180.0) % 360.0 - 180.0  # across the antimeridian
    inside = (t >= t_ref[0]) & (t <= t_ref[-1]) & (dt <= max_gap_s)
    out[inside] = (a + frac[..., None] * delta)[inside]
    at_lo, at_hi = t == t_ref[lo], t == t_ref[hi]
    out[at_lo] = a[at_lo]
    out[at_hi] = b[at_hi]
    lon = out[..., 1]
    wrapped = (lon < -180.0) | (lon >= 180.0)  # only there: the modulo costs an ulp elsewhere
    lon[wrapped] = (lon[wrapped] + 180.0) % 360.0 - 180.0
    return out


def _reference_llh(reference: Reference, weeks: np.ndarray, tows: np.ndarray) -> Optional[np.ndarray]:
    if reference is None:
        return None
    if isinstance(reference, (str, Path)):
        reference = load_reference(reference)
    if callable(reference):
        out = np.full((len(tows), 3), np.nan)
        for i, (w, t) in enumerate(zip(weeks, tows)):
            v = reference(int(w), float(t))
            if v is not None:
                out[i] = [math.nan if x is None else float(x) for x in v]
        return out
    ref = np.asarray(reference, dtype=float)
    if ref.ndim != 2 or ref.shape[1] not in (4, 5):
        raise ValueError("reference array must have rows (tow, lat, lon, h) or (week, tow, lat, lon, h)")
    if ref.shape[1] == 4:
        ref = np.column_stack([np.full(len(ref), np.nan), ref])
        ref = ref[np.argsort(ref[:, 1], kind="stable")]
    return interpolate_reference(ref, weeks, tows)


def reference_coverage(records: Sequence[dict], reference: Reference) -> int:
    """How many of the epochs the reference covers (0: its error panels would be empty)."""
    ep = _epoch_arrays(list(records))
    ref = _reference_llh(reference, ep["week"], ep["tow"])
    return 0 if ref is None else int(np.isfinite(ref).all(axis=1).sum())


# ---------------------------------------------------------------------------------------------
# Records → arrays, errors

def _num(x) -> float:
    return math.nan if x is None else float(x)


def _receiver_llh(rx: Optional[dict]) -> tuple[float, float, float]:
    """The receiver's own fix, or NaNs when it has none (no fix, time-only fix, fix_ok false)."""
    if not rx or rx.get("lat_deg") is None or rx.get("lon_deg") is None:
        return (math.nan,) * 3
    if rx.get("fix_ok") is False or rx.get("fix_type", 3) not in (2, 3, 4):
        return (math.nan,) * 3
    return _num(rx["lat_deg"]), _num(rx["lon_deg"]), _num(rx.get("height_m"))


def _epoch_arrays(records: Sequence[dict]) -> dict:
    n = len(records)
    weeks = np.array([int(r.get("week") or 0) for r in records], dtype=float)
    tows = np.array([_num(r.get("tow")) for r in records], dtype=float)
    sol = np.full((n, 3), np.nan)
    rx = np.full((n, 3), np.nan)
    fix = np.zeros(n, dtype=bool)
    for i, r in enumerate(records):
        if r.get("fix") and r.get("lat") is not None and r.get("lon") is not None:
            fix[i] = True
            sol[i] = _num(r["lat"]), _num(r["lon"]), _num(r.get("height"))
        rx[i] = _receiver_llh(r.get("receiver"))
    t = (weeks - weeks[0]) * SECONDS_PER_WEEK + (tows - tows[0]) if n else np.zeros(0)
    return {"week": weeks, "tow": tows, "t": t, "sol": sol, "rx": rx, "fix": fix}


def enu_errors(records: Iterable[dict], reference: Reference, source: str = "skyvis") -> np.ndarray:
    """(N, 3) east/north/up [m] of each epoch's position minus the reference, in the reference's
    local frame; NaN where either is missing. ``source``: "skyvis" or "receiver" (its own fix)."""
    records = list(records)
    ep = _epoch_arrays(records)
    ref = _reference_llh(reference, ep["week"], ep["tow"])
    if ref is None:
        raise ValueError("enu_errors needs a reference")
    pos = {"skyvis": ep["sol"], "receiver": ep["rx"]}[source]
    return geodetic_to_enu(pos[:, 0], pos[:, 1], pos[:, 2], ref[:, 0], ref[:, 1], ref[:, 2]).reshape(-1, 3)


def horizontal_errors(records: Iterable[dict], reference: Reference, source: str = "skyvis") -> np.ndarray:
    """Per-epoch 2D error [m] against the reference, NaN where unavailable."""
    enu = enu_errors(records, reference, source)
    return np.hypot(enu[:, 0], enu[:, 1])


def error_stats(errors_m) -> dict:
    """Mean, RMS and 95th percentile (linear interpolation) [m] of the finite errors, and n."""
    e = np.asarray(errors_m, dtype=float)
    e = e[np.isfinite(e)]
    if e.size == 0:
        return {"n": 0, "mean": math.nan, "rms": math.nan, "p95": math.nan}
    return {"n": int(e.size), "mean": float(np.mean(e)), "rms": float(np.sqrt(np.mean(e ** 2))),
            "p95": float(np.percentile(e, 95))}


# ---------------------------------------------------------------------------------------------
# Plots

def skyplot(records: Iterable[dict], path: Union[str, Path], title: Optional[str] = None,
            skymask: Optional[Sequence[float]] = None, estimated: Optional[Sequence[float]] = None) -> Path:
    """Polar sky plot PNG: north up, azimuth clockwise, zenith at the centre.

    Each satellite's track over the records; filled markers in the system's colour where
    tracked (circles when used in the solution, small diamonds when not), hollow grey where not
    tracked; the last position is labelled (G05, E11, ...) and crossed when the classifier labels
    it NLOS there (non-tracked satellites count as NLOS in the skymask). ``skymask``: 360 boundary elevations
    [deg], element i for azimuth i+1 deg, drawn as a filled silhouette down to the horizon (the
    true skymask of a simulation); ``estimated``: the engine's estimate, drawn as a red line.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    records = list(records)
    tracks: dict[tuple[str, int], list[tuple[float, float, bool, bool]]] = {}
    nlos_last: dict[tuple[str, int], bool] = {}  # labelled NLOS at its last position
    for r in records:
        for s in r.get("sats") or []:
            if s.get("az") is None or s.get("el") is None or s["el"] < 0 or s.get("gnss") is None:
                continue
            tracks.setdefault((s["gnss"], int(s["sv"])), []).append(
                (math.radians(s["az"]), 90.0 - s["el"], bool(s.get("tracked")), bool(s.get("used"))))
            nlos_last[(s["gnss"], int(s["sv"]))] = s.get("label") == "NLOS"

    fig = Figure(figsize=(8, 9), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_rlim(0, 90)
    ax.set_yticks([30, 60, 90])
    ax.set_yticklabels(["60°", "30°", "0°"])
    ax.set_rlabel_position(22.5)
    ax.set_xticks(np.radians(np.arange(0, 360, 45)))
    ax.set_xticklabels(["N", "NE", "E", "SE", "S", "SW", "W", "NW"])

    if skymask is not None:
        el = np.nan_to_num(np.clip(np.asarray(skymask, dtype=float).reshape(360), 0.0, 90.0))
        theta = np.radians(np.arange(0, 361))
        boundary = np.concatenate([[el[359]], el])  # element i is azimuth i+1; 360 == 0
        ax.fill_between(theta, 90.0 - boundary, 90.0, color="0.35", alpha=0.35, lw=0, zorder=1)
        ax.plot(theta, 90.0 - boundary, color="0.25", lw=0.8, zorder=1)

    if estimated is not None:
        el = np.nan_to_num(np.clip(np.asarray(estimated, dtype=float).reshape(360), 0.0, 90.0))
        boundary = np.concatenate([[el[359]], el])
        ax.plot(np.radians(np.arange(0, 361)), 90.0 - boundary, color="tab:red", lw=1.4, zorder=3)

    for (gnss, sv), pts in sorted(tracks.items()):
        color = SYSTEM_COLORS.get(gnss, "black")
        az, r, tracked, used = (np.array(x) for x in zip(*pts))
        ax.plot(az, r, color=color, lw=0.6, alpha=0.4, zorder=2)
        _sky_markers(ax, az, r, tracked, used, color, size=9)
        _sky_markers(ax, az[-1:], r[-1:], tracked[-1:], used[-1:], color, size=60)
        if nlos_last[(gnss, sv)]:
            ax.scatter(az[-1:], r[-1:], marker="x", s=45, color="k", linewidths=1.2, zorder=6)
        ax.annotate(sat_label(gnss, sv), (az[-1], r[-1]), xytext=(5, 4), textcoords="offset points",
                    fontsize=8, color=color if tracked[-1] else _NOT_TRACKED_COLOR, zorder=5)

    order = list(SYSTEM_LETTERS)
    systems = sorted({g for g, _ in tracks}, key=lambda g: order.index(g) if g in order else len(order))
    handles = [Line2D([], [], ls="", marker="o", color=SYSTEM_COLORS.get(g, "black"), label=g) for g in systems]
    handles += [
        Line2D([], [], ls="", marker="o", color="k", label="used"),
        Line2D([], [], ls="", marker="D", color="k", markersize=4, label="tracked, not used"),
        Line2D([], [], ls="", marker="o", mfc="none", mec=_NOT_TRACKED_COLOR, label="not tracked"),
    ]
    # Always listed, so the legend (and the plot above it) keeps its layout whatever the labels.
    handles.append(Line2D([], [], ls="", marker="x", color="k", label="labelled NLOS"))
    if skymask is not None:
        handles.append(Line2D([], [], color="0.35", lw=6, alpha=0.35,
                              label=f"true skymask{', last epoch' if estimated is not None else ''} ({_visibility(skymask):.0%} sky)"))
    if estimated is not None:
        handles.append(Line2D([], [], color="tab:red", lw=1.4,
                              label=f"estimated skymask, last epoch ({_visibility(estimated):.0%} sky)"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.05), ncol=4, fontsize=8,
              frameon=False)
    ax.set_title(title or _default_title("sky plot", records), pad=24)
    return _save(fig, path)


def _visibility(mask) -> float:
    m = np.clip(np.nan_to_num(np.asarray(mask, dtype=float)), 0.0, 90.0)
    return float(np.sum(90.0 - m) / (90.0 * m.size))


def _sky_markers(ax, az, r, tracked, used, color, size) -> None:
    used_m = tracked & used
    unused_m = tracked & ~used
    ax.scatter(az[used_m], r[used_m], s=size, marker="o", color=color, zorder=4, linewidths=0)
    ax.scatter(az[unused_m], r[unused_m], s=size * 0.6, marker="D", color=color, zorder=4, linewidths=0)
    ax.scatter(az[~tracked], r[~tracked], s=size, marker="o", facecolors="none",
               edgecolors=_NOT_TRACKED_COLOR, zorder=3, linewidths=0.8)


def position_plot(records: Iterable[dict], path: Union[str, Path], reference: Reference = None,
                  title: Optional[str] = None) -> Path:
    """East/north/up [m] of the skyvis solution (and the receiver's own fix) versus time.

    Without ``reference`` relative to the mean skyvis position; with it (a path, an array of
    (tow, lat, lon, h) or (week, tow, lat, lon, h) rows, or a callable (week, tow) → (lat, lon,
    h)) as errors against it, plus a horizontal-error panel and the error CDF with mean, RMS and
    95th percentile. Epochs without a skyvis fix are gaps, ticked at the bottom of each panel.
    """
    from matplotlib.figure import Figure

    records = list(records)
    ep = _epoch_arrays(records)
    ref = _reference_llh(reference, ep["week"], ep["tow"])
    if ref is None:
        origin = _mean_llh(ep["sol"]) or _mean_llh(ep["rx"]) or (0.0, 0.0, 0.0)
        ref = np.broadcast_to(np.array(origin), ep["sol"].shape)
    enu = {name: geodetic_to_enu(p[:, 0], p[:, 1], p[:, 2], ref[:, 0], ref[:, 1], ref[:, 2]).reshape(-1, 3)
           for name, p in (("skyvis", ep["sol"]), ("receiver", ep["rx"]))}
    has_rx = bool(np.isfinite(enu["receiver"]).any())
    with_ref = reference is not None
    t, fix = ep["t"], ep["fix"]

    n_time = 4 if with_ref else 3
    fig = Figure(figsize=(10, 2.2 * n_time + (3.2 if with_ref else 0) + 0.8), layout="constrained")
    grid = fig.add_gridspec(n_time + with_ref, 1, height_ratios=[1] * n_time + ([1.5] if with_ref else []))
    axes = [fig.add_subplot(grid[0])]
    axes += [fig.add_subplot(grid[i], sharex=axes[0]) for i in range(1, n_time)]
    what = "error" if with_ref else "(rel. mean)"
    styles = {"skyvis": dict(color="tab:blue", lw=1.0), "receiver": dict(color="tab:orange", lw=0.8, alpha=0.8)}
    sources = ["skyvis"] + (["receiver"] if has_rx else [])
    for k, (ax, axis) in enumerate(zip(axes, ("east", "north", "up"))):
        for name in sources:
            ax.plot(t, enu[name][:, k], label=name if name == "skyvis" else "receiver fix", **styles[name])
        ax.set_ylabel(f"{axis} {what} [m]")
    if with_ref:
        errs = {name: np.hypot(enu[name][:, 0], enu[name][:, 1]) for name in sources}
        for name in sources:
            axes[3].plot(t, errs[name], **styles[name])
        axes[3].set_ylabel("horizontal error [m]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if (~fix).any():
            ax.plot(t[~fix], np.full((~fix).sum(), 0.02), "|", color="tab:red", ms=6,
                    transform=ax.get_xaxis_transform(), label="no skyvis fix")
    axes[0].legend(loc="upper right", fontsize=8)
    t0 = f"week {int(ep['week'][0])} TOW {ep['tow'][0]:.1f}" if len(t) else "first epoch"
    axes[-1].set_xlabel(f"time since {t0} [s]")
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)

    if with_ref:
        cdf = fig.add_subplot(grid[n_time])
        for name in sources:
            e = np.sort(errs[name][np.isfinite(errs[name])])
            st = error_stats(e)
            if e.size:
                cdf.step(e, np.arange(1, e.size + 1) / e.size, where="post", color=styles[name]["color"],
                         label=f"{'skyvis' if name == 'skyvis' else 'receiver fix'}: mean {st['mean']:.2f} m, "
                               f"RMS {st['rms']:.2f} m, 95% {st['p95']:.2f} m (n={st['n']})")
        cdf.set_xlabel("horizontal error [m]")
        cdf.set_ylabel("fraction of epochs")
        cdf.set_ylim(0, 1.02)
        cdf.grid(True, alpha=0.3)
        if cdf.get_legend_handles_labels()[0]:
            cdf.legend(loc="lower right", fontsize=8)
    fig.suptitle(title or _default_title("position", records))
    return _save(fig, path)


def _mean_llh(llh: np.ndarray) -> Optional[tuple[float, float, float]]:
    ok = np.isfinite(llh).all(axis=1)
    if not ok.any():
        return None
    return tuple(float(x) for x in llh[ok].mean(axis=0))


def _default_title(what: str, records: Sequence[dict]) -> str:
    if not records:
        return f"skyvis {what} (no epochs)"
    first, last = records[0], records[-1]
    end = (f"{_num(last.get('tow')):.0f} s" if last.get("week") == first.get("week")
           else f"week {last.get('week')} TOW {_num(last.get('tow')):.0f} s")  # across a week's end
    return f"skyvis {what}: week {first.get('week')} TOW {_num(first.get('tow')):.0f}–{end} ({len(records)} epochs)"


def _save(fig, path: Union[str, Path]) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


#: What :func:`write_plots` writes into its directory.
PLOT_FILES = ("skyplot.png", "position.png")


def write_plots(records: Iterable, out_dir: Union[str, Path], reference: Reference = None,
                true_skymask: Optional[Sequence[float]] = None) -> list[Path]:
    """Write ``skyplot.png`` (with the last estimated skymask of the records and
    ``true_skymask`` when given) and ``position.png`` into ``out_dir`` (created); returns the
    paths. ``records``: JSON-lines records (dicts) or the EpochResults of a replay."""
    from skyvis.output import epoch_record

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = [r if isinstance(r, dict) else epoch_record(r) for r in records]
    if isinstance(reference, (str, Path)):
        reference = load_reference(reference)
    estimated = next((r["skymask"] for r in reversed(records) if r.get("skymask") is not None), None)
    sky_png, position_png = (out / name for name in PLOT_FILES)
    return [skyplot(records, sky_png, skymask=true_skymask, estimated=estimated),
            position_plot(records, position_png, reference)]
