# SPDX-License-Identifier: BSD-3-Clause
"""skyvis's framer and decoders against pyubx2's decode of the same bytes, frame by frame.

Field definitions (names, bitfield layouts, scalings) are read from pyubx2's own message tables,
so every field pyubx2 knows is compared, not a hand-picked subset.
"""
from __future__ import annotations

import collections
import io
import math
import re
import subprocess
import sys

import pytest
from pyubx2 import UBX_PROTOCOL, UBXReader
from pyubx2.ubxhelpers import attsiz
from pyubx2.ubxtypes_get import UBX_PAYLOADS_GET

from conftest import log_params, read_bytes
from skyvis import ubx

COMPARED = ("RXM-RAWX", "NAV-PVT", "NAV-SAT", "NAV-SOL", "NAV-TIMEGPS", "NAV-CLOCK", "RXM-SFRBX")


def pyubx2_messages(data: bytes):
    reader = UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL, validate=1, quitonerror=0)
    return [parsed for _raw, parsed in reader if parsed is not None]


def _check_scalar(name, defn, expected_obj, ours, where):
    if name.startswith("reserved"):
        return
    if isinstance(defn, tuple) and isinstance(defn[1], dict):  # bitfield
        base = name[: -len("_bit")]
        raw = int(ours[base])
        offset = 0
        for sub, sub_def in defn[1].items():
            width = attsiz(sub_def[0] if isinstance(sub_def, tuple) else sub_def)
            value = (raw >> offset) & ((1 << width) - 1)
            offset += width
            if not sub.startswith("reserved"):
                assert getattr(expected_obj, sub) == value, f"{where} {sub}"
        return
    scale = defn[1] if isinstance(defn, tuple) else 1
    expected = getattr(expected_obj, name)
    value = ours[name] * scale if scale != 1 else ours[name]
    if isinstance(expected, float):
        assert math.isclose(float(value), expected, rel_tol=1e-12, abs_tol=1e-12), f"{where} {name}"
    else:
        assert int(value) == expected, f"{where} {name}"


class _Indexed:
    """pyubx2 names repeated-group fields name_01, name_02, ...: view one block as plain names."""

    def __init__(self, msg, index: int) -> None:
        self._msg, self._suffix = msg, f"_{index:02d}"

    def __getattr__(self, name):
        return getattr(self._msg, name + self._suffix)


def compare_message(identity: str, expected, ours: dict, where: str) -> None:
    defn = UBX_PAYLOADS_GET[identity]
    for name, field_def in defn.items():
        if name.endswith("_grp"):
            count_field, block_def = field_def
            rows = ours["meas"] if identity == "RXM-RAWX" else ours["svs"] if identity == "NAV-SAT" else None
            if identity == "RXM-SFRBX":
                assert ours["dwrd"] == [getattr(expected, f"dwrd_{k + 1:02d}") for k in range(ours["numWords"])], where
                continue
            assert len(rows) == getattr(expected, count_field), where
            for k, row in enumerate(rows):
                fields = {n: row[n].item() for n in row.dtype.names}
                for sub_name, sub_def in block_def.items():
                    _check_scalar(sub_name, sub_def, _Indexed(expected, k + 1), fields, f"{where}[{k}]")
        elif identity == "NAV-PVT" and name == "second":
            assert ours["second"] == expected.second, where
        else:
            _check_scalar(name, field_def, expected, ours, where)


@pytest.mark.parametrize("path", log_params())
def test_every_field_matches_pyubx2(path):
    data = read_bytes(path)
    ours = [f for f in ubx.decode_frames(data) if f["name"] in COMPARED]
    theirs = [m for m in pyubx2_messages(data) if m.identity in COMPARED]
    assert [f["name"] for f in ours] == [m.identity for m in theirs]
    for k, (mine, expected) in enumerate(zip(ours, theirs)):
        assert mine["status"] == "ok", (k, mine["name"], mine["status"])
        compare_message(expected.identity, expected, mine["fields"], f"{path.name} #{k} {expected.identity}")


def _summary_counts(text: str) -> dict:
    counts = {}
    in_messages = False
    for line in text.splitlines():
        if line == "messages:":
            in_messages = True
            continue
        if in_messages:
            m = re.match(r"^\s+(\S+)\s+(\d+)$", line)
            if not m:
                break
            counts[m.group(1)] = int(m.group(2))
    return counts


@pytest.mark.parametrize("path", log_params())
def test_cli_summary_counts_match_pyubx2(path):
    proc = subprocess.run(
        [sys.executable, "-m", "skyvis.cli.stream", str(path), "--format", "summary"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    counts = _summary_counts(proc.stdout)
    expected = collections.Counter(m.identity for m in pyubx2_messages(read_bytes(path)))
    for identity in ("RXM-RAWX", "RXM-SFRBX", "NAV-PVT", "NAV-SAT"):
        assert counts.get(identity, 0) == expected.get(identity, 0), identity
    assert f"epochs: {expected.get('RXM-RAWX', 0)}" in proc.stdout


def test_comparison_detects_a_wrong_field():
    """The comparer itself must fail on a one-unit difference (guards against a vacuous test)."""
    from conftest import BUNDLED_LOG

    data = read_bytes(BUNDLED_LOG)
    mine = next(f for f in ubx.decode_frames(data) if f["name"] == "RXM-RAWX")
    expected = next(m for m in pyubx2_messages(data) if m.identity == "RXM-RAWX")
    compare_message("RXM-RAWX", expected, mine["fields"], "unchanged")
    mine["fields"]["meas"]["cno"][3] += 1
    with pytest.raises(AssertionError):
        compare_message("RXM-RAWX", expected, mine["fields"], "changed")
    mine["fields"]["meas"]["cno"][3] -= 1
    mine["fields"]["recStat"] ^= 0x02  # clkReset bit
    with pytest.raises(AssertionError):
        compare_message("RXM-RAWX", expected, mine["fields"], "changed")


def test_tracked_sbas_satellites_have_rows_as_pyubx2_reads_them():
    # Found in review: SBAS PRNs (120–158) lie beyond the gnssId × svId tables and were in
    # `meas` only, so sats, csv and GSV lost them. Every epoch's SBAS rows are now the SBAS
    # svIds pyubx2 reads in that epoch's RXM-RAWX, tracked and without az/el.
    import skyvis
    from conftest import SHARED_UBX

    path = SHARED_UBX / "neo_m8t_rawx_39s.ubx"
    if not path.exists():
        pytest.skip("../shared/data absent")
    expected = []
    for msg in pyubx2_messages(read_bytes(path)):
        if msg.identity == "RXM-RAWX":
            expected.append(sorted({getattr(msg, f"svId_{k:02d}") for k in range(1, msg.numMeas + 1)
                                    if getattr(msg, f"gnssId_{k:02d}") == 1}))
    got = []
    for e in skyvis.replay(path):
        rows = e.sats[e.sats["gnss_id"] == 1]
        assert all(rows["tracked"] == 1) and not rows["has_ephemeris"].any()
        assert all(not math.isfinite(v) for v in rows["elevation_deg"])
        got.append(sorted(int(v) for v in rows["sv_id"]))
    assert got == expected and sum(map(len, got)) > 50
