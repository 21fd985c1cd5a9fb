# SPDX-License-Identifier: BSD-3-Clause
"""A simulator truth file (.truth.jsonl, one object per epoch) read for replay: the true skymask
and position of every epoch, found by the epoch's time, so a moving receiver's LEO visibility
comes from where it is at that epoch, and a log replayed against another scenario's truth is
caught instead of labelled with another place's sky."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional, Union

import numpy as np

WEEK_S = 604800.0
#: An epoch of the log matches a truth epoch this close in time [s] (both carry the receiver's
#: time tags, written to the microsecond).
MATCH_S = 0.01
#: The engine's position may be this far from the truth's before the file counts as another
#: place's [m]: far beyond any urban fix error, far below a wrong city.
MAX_OFFSET_M = 1000.0
#: ... and the median horizontal offset of its first MEDIAN_EPOCHS positions this far [m]: the
#: truth of another point of the same scenario (a few hundred metres away), which one epoch's
#: bad canyon fix cannot trigger (simulated canyons: 2D errors ~15 m mean, ~35 m p95).
MAX_MEDIAN_OFFSET_M = 150.0
MEDIAN_EPOCHS = 10


class SimTruth:
    """Times [GPS s], positions (ECEF [m]) and skymasks of a truth file's epochs. ValueError
    for a file that is not one (with the line)."""

    def __init__(self, path: Union[str, Path]) -> None:
        self.path = str(path)
        self.leo_time_s: Optional[float] = None
        self._offsets: list = []  # horizontal offsets of the first MEDIAN_EPOCHS positions checked [m]
        times, ecef, index, masks = [], [], [], []
        seen: dict = {}
        try:
            with open(path, encoding="utf-8") as f:
                for n, line in enumerate(f, 1):
                    if not line.strip():
                        continue
                    try:
                        rec = json.loads(line)
                        mask = tuple(float(v) for v in rec["skymask"])
                        if len(mask) != 360 or not all(np.isfinite(mask)):
                            raise ValueError(f"skymask has {len(mask)} values, not 360 finite ones")
                        t = float(rec["week"]) * WEEK_S + float(rec["tow"])
                        xyz = [float(v) for v in rec["ecef"]]
                        if len(xyz) != 3 or not (np.isfinite(t) and np.all(np.isfinite(xyz))):
                            raise ValueError("time or position is not finite")
                        if not times and rec.get("leo_time_s") is not None:
                            self.leo_time_s = float(rec["leo_time_s"])
                    except (ValueError, KeyError, TypeError) as exc:
                        raise ValueError(f"{path}:{n}: not a simulator truth record ({exc})") from None
                    if mask not in seen:  # a static receiver has one mask: keep each once
                        seen[mask] = len(masks)
                        masks.append(mask)
                    times.append(t)
                    ecef.append(xyz)
                    index.append(seen[mask])
        except UnicodeDecodeError:  # a log given for its truth
            raise ValueError(f"{path}: not a simulator truth file (JSON lines): it holds bytes that are not "
                             "UTF-8 text") from None
        if not times:
            raise ValueError(f"{path}: empty truth file")
        self.times_s = np.asarray(times)
        self.ecef_m = np.asarray(ecef)
        self._index = np.asarray(index)
        self._masks = np.asarray(masks)

    def epoch(self, week: int, tow: float) -> int:
        """Row of the truth epoch at this time; ValueError when the file has none there."""
        t = week * WEEK_S + tow
        i = int(np.argmin(np.abs(self.times_s - t)))
        if abs(self.times_s[i] - t) > MATCH_S:
            raise ValueError(f"{self.path} has no epoch at GPS week {week} tow {tow:.3f} s (it covers "
                             f"{self.times_s[0] % WEEK_S:.3f}–{self.times_s[-1] % WEEK_S:.3f} s): "
                             "not the truth of this log")
        return i

    def mask_at(self, week: int, tow: float, rx_ecef_m=None) -> np.ndarray:
        """The true skymask at this epoch; with the engine's position, ValueError when that lies
        more than MAX_OFFSET_M from the truth's (the truth of another place)."""
        i = self.epoch(week, tow)
        if rx_ecef_m is not None:
            self.check_position(i, rx_ecef_m)
        return self._masks[self._index[i]]

    def check_position(self, i: int, rx_ecef_m) -> None:
        """ValueError when the engine's position lies more than MAX_OFFSET_M from truth epoch i's,
        or the first MEDIAN_EPOCHS positions checked lie a median MAX_MEDIAN_OFFSET_M off it
        horizontally (the truth of another place, or another point of the scenario)."""
        d = np.asarray(rx_ecef_m, dtype=float) - self.ecef_m[i]
        offset = float(np.linalg.norm(d))
        if offset > MAX_OFFSET_M:
            raise ValueError(f"{self.path} is the truth of a receiver {offset / 1000.0:.1f} km from this "
                             "log's position: not the truth of this log")
        if len(self._offsets) < MEDIAN_EPOCHS:  # the median rests on the first ones only
            up = self.ecef_m[i] / np.linalg.norm(self.ecef_m[i])
            self._offsets.append(float(np.linalg.norm(d - up * d.dot(up))))
            if len(self._offsets) == MEDIAN_EPOCHS:
                self.check_median()

    @property
    def positions_checked(self) -> int:
        return len(self._offsets)

    def check_median(self) -> None:
        """ValueError when the positions checked so far (the first MEDIAN_EPOCHS at most) lie a
        median MAX_MEDIAN_OFFSET_M off the truth's horizontally. check_position calls it at the
        MEDIAN_EPOCHS-th position; call it at the end of a shorter log."""
        first = self._offsets
        if first and np.median(first) > MAX_MEDIAN_OFFSET_M:
            raise ValueError(f"{self.path}: this log's first {len(first)} positions lie a median "
                             f"{np.median(first):.0f} m from the truth's (horizontally): the truth of "
                             "another point, not of this log")

    def mask_for(self, records) -> np.ndarray:
        """The true skymask of the last of these JSON-lines records (the epoch whose estimate the
        skyplot draws), after checking the records' fixes against the truth's positions (as
        mask_at, the median check over however many fixes there are); ValueError as mask_at.
        positions_checked then says on how many fixes the check rests (0: unchecked)."""
        for r in records:
            if r.get("fix") and r.get("ecef") is not None:
                self.check_position(self.epoch(r["week"], r["tow"]), r["ecef"])
        self.check_median()
        return self._masks[self._index[self.epoch(records[-1]["week"], records[-1]["tow"])]]
