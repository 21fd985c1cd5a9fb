# SPDX-License-Identifier: BSD-3-Clause
"""Labelled LOS/NLOS samples for training and evaluating the classifiers.

A sample is one tracked satellite in one epoch: the engine's features of its primary signal
(the columns of :data:`FEATURES`, computed by the C++ feature stage exactly as in a live run),
the engine's own label under the classifier it ran with, and the true label. Two sources:

* simulator output (``<name>.ubx`` + ``<name>.truth.jsonl``): truth state LOS or NLOS of each
  tracked satellite (:func:`from_simulation`);
* the SmartLoc Berlin RXM-RAWX rows with their 3D-model NLOS labels (:func:`from_smartloc`):
  run through :meth:`skyvis.Engine.process_measurements`; there is no ephemeris, so no fix,
  no elevation and no residual — C/N0, pseudorange-rate consistency and pseudorange σ remain.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional, Sequence

import numpy as np

from skyvis.engine import MEASUREMENT_DTYPE, Engine

#: Feature columns of a sample, in the engine's names (skyvis._core.CLASSIFIER_FEATURES), and
#: the measurement field each one reads.
FEATURES = {
    "cn0_dbhz": "cn0_dbhz",
    "elevation_deg": "elevation_deg",
    "residual_norm": "residual_norm",
    "pr_rate_consistency_m_s": "pr_rate_consistency_m_s",
    "pr_std_m": "pr_std_m",
}
#: The four features of paper 000 §SVM (Hsu 2017); the default model uses these.
PAPER_FEATURES = ("cn0_dbhz", "elevation_deg", "residual_norm", "pr_rate_consistency_m_s")

LOS, NLOS = 0, 1


@dataclass
class Samples:
    """Column arrays, one row per (epoch, tracked satellite)."""

    X: np.ndarray                 #: (n, len(FEATURES)) float32, NaN where the engine had none
    y: np.ndarray                 #: (n,) int8, 0 LOS / 1 NLOS (truth)
    predicted: np.ndarray         #: (n,) int8, the engine's label (-1 unknown)
    location: np.ndarray          #: (n,) str, receiver / dataset name
    epoch: np.ndarray             #: (n,) int, epoch index within the location
    sat: np.ndarray = field(default=None)  #: (n,) str, "G05" style

    def __len__(self) -> int:
        return int(self.y.size)

    def columns(self, names: Sequence[str]) -> np.ndarray:
        keys = list(FEATURES)
        return self.X[:, [keys.index(n) for n in names]]

    def subset(self, mask: np.ndarray) -> "Samples":
        return Samples(self.X[mask], self.y[mask], self.predicted[mask], self.location[mask], self.epoch[mask],
                       None if self.sat is None else self.sat[mask])

    @staticmethod
    def concat(parts: Iterable["Samples"]) -> "Samples":
        parts = [p for p in parts if len(p)]
        if not parts:
            return Samples(np.zeros((0, len(FEATURES)), np.float32), np.zeros(0, np.int8), np.zeros(0, np.int8),
                           np.zeros(0, str), np.zeros(0, int), np.zeros(0, str))
        return Samples(*(np.concatenate([getattr(p, f) for p in parts])
                         for f in ("X", "y", "predicted", "location", "epoch", "sat")))


def impute(X: np.ndarray, fill: np.ndarray) -> np.ndarray:
    """NaN features take `fill` (the engine fills them with the model's training mean)."""
    X = np.array(X, dtype=np.float32, copy=True)
    rows, cols = np.nonzero(~np.isfinite(X))
    X[rows, cols] = np.asarray(fill, np.float32)[cols]
    return X


_SYS_LETTER = {0: "G", 1: "S", 2: "E", 3: "C", 5: "J", 6: "R"}


def _sample_rows(epochs, truth_of_epoch, location: str) -> Samples:
    X, y, pred, loc, ep, sat = [], [], [], [], [], []
    for k, e in enumerate(epochs):
        truth = truth_of_epoch(e)
        if truth is None:
            continue
        for s in e.sats:
            if not s["tracked"] or s["meas_index"] < 0:
                continue
            key = (int(s["gnss_id"]), int(s["sv_id"]))
            state = truth.get(key)
            if state not in ("LOS", "NLOS"):
                continue
            m = e.meas[int(s["meas_index"])]
            X.append([float(m[f]) for f in FEATURES.values()])
            y.append(LOS if state == "LOS" else NLOS)
            pred.append(int(m["label"]))
            loc.append(location)
            ep.append(k)
            sat.append(f"{_SYS_LETTER.get(key[0], '?')}{key[1]:02d}")
    return Samples(np.asarray(X, np.float32).reshape(-1, len(FEATURES)), np.asarray(y, np.int8),
                   np.asarray(pred, np.int8), np.asarray(loc, dtype=object), np.asarray(ep, int),
                   np.asarray(sat, dtype=object))


def from_simulation(ubx_path, nav: Optional[Sequence] = None, location: Optional[str] = None,
                    **engine_options) -> Samples:
    """Samples of one simulated receiver: its UBX log replayed by an engine built with
    ``engine_options`` (e.g. ``classifier="svm"``), joined with ``<name>.truth.jsonl``."""
    from skyvis.replay import replay

    ubx_path = Path(ubx_path)
    truth_path = ubx_path.with_suffix(".truth.jsonl")
    truth = {}
    with open(truth_path, encoding="utf-8") as f:
        for line in f:
            t = json.loads(line)
            truth[round(t["tow"], 3)] = {(s["gnss"], s["sv"]): s["state"] for s in t["sats"]}
    epochs = replay(ubx_path, nav=nav or None, **engine_options)
    return _sample_rows(epochs, lambda e: truth.get(round(e.tow, 3)), location or ubx_path.stem)


def simulation_logs(directory) -> list[Path]:
    """Simulated receivers (``*.ubx`` with a truth file) in a simulator output directory."""
    return sorted(p for p in Path(directory).glob("*.ubx") if p.with_suffix(".truth.jsonl").exists())


# ---- SmartLoc ------------------------------------------------------------------------------

_SMARTLOC_GNSS = {"GPS": 0, "SBAS": 1, "Galileo": 2, "BeiDou": 3, "QZSS": 5, "Glonass": 6, "GLONASS": 6}


def _column(header: list[str], prefix: str) -> int:
    for i, h in enumerate(header):
        if h.startswith(prefix):
            return i
    raise ValueError(f"SmartLoc labels: no column starting with {prefix!r}")


def read_smartloc(path) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
    """Epochs of the SmartLoc CSV: (week, tow, measurement rows, NLOS label per row: 0, 1 or -1
    for "#", no information)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f, delimiter=";"))
    if not rows:
        raise ValueError(f"{path}: empty")
    h, rows = rows[0], rows[1:]
    col = {name: _column(h, prefix) for name, prefix in (
        ("week", "GPS week number (week)"), ("tow", "Measurement time of week (rcvTow)"),
        ("pr", "Pseudorange measurement"), ("cp", "Carrier phase measurement"), ("do", "Doppler measurement"),
        ("gnss", "GNSS identifier"), ("sv", "Satellite identifier"), ("freq", "Frequency slot"),
        ("lock", "Carrier phase locktime"), ("cno", "Carrier-to-noise"), ("prstd", "Estimated pseudorange"),
        ("cpstd", "Estimated carrier phase"), ("dostd", "Estimated Doppler"), ("trk", "Tracking status"),
        ("nlos", "NLOS"))}
    epochs: dict[tuple[int, float], list] = {}
    for r in rows:
        epochs.setdefault((int(r[col["week"]]), float(r[col["tow"]])), []).append(r)
    out = []
    for (week, tow), group in sorted(epochs.items()):
        meas = np.zeros(len(group), MEASUREMENT_DTYPE)
        labels = np.full(len(group), -1, np.int8)
        for i, r in enumerate(group):
            m = meas[i]
            trk = int(r[col["trk"]])
            m["pseudorange_m"] = float(r[col["pr"]])
            m["carrier_phase_cyc"] = float(r[col["cp"]])
            m["doppler_hz"] = float(r[col["do"]])
            m["cn0_dbhz"] = float(r[col["cno"]])
            m["locktime_s"] = float(r[col["lock"]]) / 1000.0
            m["pr_std_m"] = float(r[col["prstd"]])
            m["cp_std_cyc"] = float(r[col["cpstd"]])
            m["do_std_hz"] = float(r[col["dostd"]])
            m["gnss_id"] = _SMARTLOC_GNSS[r[col["gnss"]]]
            m["sv_id"] = int(r[col["sv"]])
            m["freq_id"] = int(r[col["freq"]])
            m["pr_valid"] = trk & 1
            m["cp_valid"] = (trk >> 1) & 1
            m["half_cyc"] = (trk >> 2) & 1
            m["tracked"] = 1
            for f in ("azimuth_deg", "elevation_deg", "residual_m", "weight", "residual_norm",
                      "pr_rate_consistency_m_s", "nlos_score"):
                m[f] = np.nan
            m["label"] = -1
            labels[i] = {"0": 0, "1": 1}.get(r[col["nlos"]].strip(), -1)
        out.append((week, tow, meas, labels))
    return out


def from_smartloc(path, **engine_options) -> Samples:
    """Samples of the SmartLoc labels: every labelled measurement (one signal per satellite,
    u-blox M8 L1), features and label from the engine (``engine_options``, e.g.
    ``classifier="cn0"``). Rows labelled "#" (no information) are left out."""
    engine = Engine(**{"positioning": False, **engine_options})
    X, y, pred, ep, sat = [], [], [], [], []
    for k, (week, tow, meas, labels) in enumerate(read_smartloc(path)):
        (epoch,) = engine.process_measurements(week, tow, meas)
        for m, lab in zip(epoch.meas, labels):
            if lab < 0:
                continue
            X.append([float(m[f]) for f in FEATURES.values()])
            y.append(lab)
            pred.append(int(m["label"]))
            ep.append(k)
            sat.append(f"{_SYS_LETTER.get(int(m['gnss_id']), '?')}{int(m['sv_id']):02d}")
    n = len(y)
    return Samples(np.asarray(X, np.float32).reshape(-1, len(FEATURES)), np.asarray(y, np.int8),
                   np.asarray(pred, np.int8), np.full(n, "SmartLoc Berlin", dtype=object), np.asarray(ep, int),
                   np.asarray(sat, dtype=object))


# ---- scores --------------------------------------------------------------------------------

@dataclass
class Confusion:
    """Counts with NLOS as the positive class."""

    tp: int = 0  #: NLOS called NLOS
    fp: int = 0  #: LOS called NLOS
    fn: int = 0  #: NLOS called LOS
    tn: int = 0  #: LOS called LOS
    unknown: int = 0  #: not classified (counted as wrong in accuracy)

    @classmethod
    def of(cls, truth: np.ndarray, predicted: np.ndarray) -> "Confusion":
        truth, predicted = np.asarray(truth), np.asarray(predicted)
        known = predicted >= 0
        return cls(tp=int(np.sum(known & (truth == NLOS) & (predicted == NLOS))),
                   fp=int(np.sum(known & (truth == LOS) & (predicted == NLOS))),
                   fn=int(np.sum(known & (truth == NLOS) & (predicted == LOS))),
                   tn=int(np.sum(known & (truth == LOS) & (predicted == LOS))),
                   unknown=int(np.sum(~known)))

    @property
    def n(self) -> int:
        return self.tp + self.fp + self.fn + self.tn + self.unknown

    @property
    def accuracy(self) -> float:
        return (self.tp + self.tn) / self.n if self.n else float("nan")

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else float("nan")

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else float("nan")
