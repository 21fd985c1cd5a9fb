#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Instructions per epoch of each stage of the core, counted by valgrind's callgrind on a real
log (repeatable on a noisy machine), so a reader can budget an epoch on a microcontroller:
at ~1 instruction per cycle a 400 MHz Cortex-M7 runs 400 k instructions in ~1 ms.

    python tools/bench_stages.py [LOG] [--repeat N]

Stages (inclusive costs of the functions that implement them):
  framing + message decoding   Framer::feed minus everything below it
  navigation messages          NavDecoder::decode (SFRBX → ephemerides)
  satellite states             PositionStage: candidates, corrections, az/el, satellite table
  solve                        solve_position (LS/WLS, RAIM, DOP), both solves of WLS-NE
  classify                     ClassifyStage: features, the SVM of the packaged model, labels
  skymask                      SkymaskStage: points of the labelled table, the spline estimate
The engine runs the most expensive configuration: SVM classification and WLS-NE, and the
spline skymask every epoch (the default).
The host build (build/dev, -O2) is measured; the counts are those of x86-64, a guide for Thumb-2.
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_LOG = ROOT / "tests" / "data" / "f9p_multignss_rawx_sfrbx_75s.ubx"

STAGES = {
    "navigation messages": [r"skyvis::nav::NavDecoder::decode\("],
    "satellite states": [r"PositionStage::prepare_candidates\(", r"PositionStage::build_measurements\(",
                         r"PositionStage::write_measurements\(", r"PositionStage::list_sky\("],
    "solve": [r"skyvis::solve::solve_position\("],
    "classify": [r"ClassifyStage::classify\(", r"ClassifyStage::label_satellites\("],
    "skymask": [r"SkymaskStage::process\("],
}
SVM_MODEL = ROOT / "python" / "skyvis" / "data" / "los_nlos_svm.txt"


def find_replay() -> Path:
    for d in ("bench", "ci", "dev"):
        p = ROOT / "build" / d / "tools" / "skyvis_replay"
        if p.exists():
            return p
    raise SystemExit("skyvis_replay not built (cmake --build build/dev)")


def inclusive(out: Path) -> dict[str, int]:
    """function name → inclusive Ir, from callgrind_annotate."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                          check=True, capture_output=True, text=True).stdout
    costs = {}
    for line in text.splitlines():
        m = re.match(r"^\s*([\d,]+)\s+\([\s\d.]+%\)\s+\S+?:(.+?)\s+\[", line)
        if m:
            costs[m.group(2)] = costs.get(m.group(2), 0) + int(m.group(1).replace(",", ""))
    return costs


def stage_costs(binary: Path, log: Path, repeat: int, tmp: Path) -> tuple[dict[str, int], int]:
    out = tmp / f"cg.{repeat}.out"
    counters = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(binary), str(log),
                               "--repeat", str(repeat), "--svm-model", str(SVM_MODEL), "--wls-ne", "1"], check=True, capture_output=True, text=True).stdout
    epochs = int(re.search(r"^epochs (\d+)", counters, re.M).group(1)) * repeat
    costs = inclusive(out)

    def total(patterns):
        return sum(c for name, c in costs.items() if any(re.search(p, name) for p in patterns))

    feed = total([r"skyvis::ubx::Framer::feed\("])
    result = {k: total(v) for k, v in STAGES.items()}
    emit = total([r"skyvis::Engine::emit_pending\(\)"])
    result["framing + message decoding"] = feed - result["navigation messages"] - emit
    result["engine total (Framer::feed)"] = feed
    return result, epochs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", nargs="?", default=str(DEFAULT_LOG))
    ap.add_argument("--repeat", type=int, default=5, help="passes over the log (later ones have every ephemeris)")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("bench_stages: valgrind not found (apt-get install valgrind)", file=sys.stderr)
        return 2
    binary = find_replay()
    with tempfile.TemporaryDirectory() as tmp:
        costs, epochs = stage_costs(binary, Path(args.log), args.repeat, Path(tmp))
    print(f"{Path(args.log).name}: {epochs} epochs ({args.repeat} passes), {binary.relative_to(ROOT)}\n")
    print("| stage | instructions per epoch |")
    print("|---|---:|")
    order = ["framing + message decoding", "navigation messages", "satellite states", "solve", "classify", "skymask"]
    for k in order:
        print(f"| {k} | {costs[k] / epochs:,.0f} |")
    print(f"| **engine total** | **{costs['engine total (Framer::feed)'] / epochs:,.0f}** |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
