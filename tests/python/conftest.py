# SPDX-License-Identifier: BSD-3-Clause
"""Shared paths and helpers for the Python tests."""
from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BUNDLED_LOG = ROOT / "tests" / "data" / "f9p_multignss_rawx_sfrbx_75s.ubx"
SHARED = ROOT.parent / "shared" / "data"
SHARED_UBX = SHARED / "ubx"


def wrong_side(az, el, los, mask):
    """A skymask's LOS points below it and NLOS points above, counted with numpy's periodic
    interpolation: (how many, how many lie within 1e-3° of it, where float and double may
    disagree). az/el as numpy arrays [deg], los boolean."""
    b = np.interp(az % 360, np.arange(1, 361), mask, period=360)
    return int(np.sum(np.where(los, el < b, el > b))), int(np.sum(np.abs(el - b) < 1e-3))


def shared_ubx_files() -> list[Path]:
    """Every log in ../shared/data/ubx, or [] when the folder is absent (tests then skip)."""
    if not SHARED_UBX.is_dir():
        return []
    return sorted(p for p in SHARED_UBX.iterdir() if p.name.endswith((".ubx", ".ubx.gz")))


def all_logs() -> list[Path]:
    return [BUNDLED_LOG] + shared_ubx_files()


def log_params():
    """pytest params over every log; a placeholder that skips when shared data is absent."""
    params = [pytest.param(p, id=p.name) for p in all_logs()]
    if not shared_ubx_files():
        params.append(pytest.param(None, id="shared-data-absent",
                                   marks=pytest.mark.skip(reason="../shared/data/ubx absent")))
    return params


def read_bytes(path: Path) -> bytes:
    data = path.read_bytes()
    return gzip.decompress(data) if data[:2] == b"\x1f\x8b" else data


def reference_scan(data: bytes, max_payload: int) -> list[tuple[int, int, int, bytes]]:
    """The plain byte-by-byte scan: at each offset, a complete checksum-valid UBX frame is taken
    (resume right after it), else move on one byte. Returns (offset, class, id, payload)."""
    out = []
    i, n = 0, len(data)
    while i + 8 <= n:
        if data[i] == 0xB5 and data[i + 1] == 0x62:
            length = data[i + 4] | (data[i + 5] << 8)
            end = i + 8 + length
            if length <= max_payload and end <= n:
                a = b = 0
                for byte in data[i + 2 : i + 6 + length]:
                    a = (a + byte) & 0xFF
                    b = (b + a) & 0xFF
                if data[end - 2] == a and data[end - 1] == b:
                    out.append((i, data[i + 2], data[i + 3], data[i + 6 : i + 6 + length]))
                    i = end
                    continue
        i += 1
    return out


def make_frame(cls: int, mid: int, payload: bytes) -> bytes:
    body = bytes([cls, mid, len(payload) & 0xFF, len(payload) >> 8]) + payload
    a = b = 0
    for byte in body:
        a = (a + byte) & 0xFF
        b = (b + a) & 0xFF
    return b"\xb5\x62" + body + bytes([a, b])
