#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Cross-compile skyvis_core into the bare-metal Cortex-M7 image (tools/firmware/) and report
its footprint: flash (text + rodata + data initialisers), RAM (data + bss + the stack budget),
a per-module breakdown from the linker map, the worst-case stack depth from GCC's call-graph
files, and whether anything pulled in malloc, exceptions, RTTI or stdio.

    python tools/footprint.py                   # default config.hpp capacities
    python tools/footprint.py --config small    # GPS + Galileo only, 32 channels
    python tools/footprint.py --check           # exit 1 when over tools/firmware/budget.json
    python tools/footprint.py --update-readme   # rewrite the README's footprint section

Needs Debian's gcc-arm-none-eabi and libstdc++-arm-none-eabi-newlib.
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "tools" / "firmware"
TOOLCHAIN = ROOT / "cmake" / "toolchains" / "arm-cortex-m7.cmake"
BUDGET = FIRMWARE / "budget.json"
README = ROOT / "README.md"
README_BEGIN = "<!-- footprint:begin (tools/footprint.py --update-readme) -->"
README_END = "<!-- footprint:end -->"

#: Capacity overrides of each configuration (config.hpp names, without SKYVIS_).
CONFIGS = {
    "default": {},
    "small": {  # GPS + Galileo receiver, 32 channels
        "MAX_MEASUREMENTS": 32, "MAX_NAVSAT_SVS": 64, "MAX_SKY_SATELLITES": 48,
        "MAX_BEIDOU_SATS": 1, "MAX_GLONASS_SATS": 1, "MAX_QZSS_SATS": 1,
        "MAX_CLOCK_SYSTEMS": 3, "MAX_SOLVE_SATELLITES": 32,
    },
}

#: Symbols that must not be in the image: heap, C++ exceptions and RTTI, stdio/iostream.
FORBIDDEN = re.compile(
    r"^(malloc|free|calloc|realloc|_malloc_r|_free_r|__cxa_throw|__cxa_allocate_exception|"
    r"__gxx_personality_v0|_Unwind_\w+|_ZTI\w+|_ZTS\w+|_ZNSt8ios_base\w*|printf|fprintf|vfprintf|"
    r"puts|__cxa_guard_acquire)$")

#: Stack allowance for a library leaf (libm, libgcc, memcpy) without call-graph info [bytes].
LIBRARY_LEAF_STACK = 256


def run(cmd: list[str]) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-4000:] + proc.stderr[-4000:])
        raise SystemExit(f"footprint: {' '.join(cmd[:3])} ... failed (exit {proc.returncode})")
    return proc.stdout


def build(build_dir: Path, config: str) -> Path:
    defines = ";".join(f"SKYVIS_{k}={v}" for k, v in CONFIGS[config].items())
    run(["cmake", "-S", str(FIRMWARE), "-B", str(build_dir), "-G", "Ninja",
         f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}", "-DCMAKE_BUILD_TYPE=MinSizeRel",
         f"-DSKYVIS_CAPACITIES={defines}"])
    run(["cmake", "--build", str(build_dir)])
    return build_dir / "skyvis_fw.elf"


def section_sizes(elf: Path) -> dict[str, int]:
    sizes = {}
    for line in run(["arm-none-eabi-size", "-A", str(elf)]).splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def totals(s: dict[str, int]) -> dict[str, int]:
    text = s.get(".isr_vector", 0) + s.get(".text", 0)
    rodata = s.get(".rodata", 0) + s.get(".ARM.exidx", 0) + s.get(".init_array", 0)
    data = s.get(".data", 0) + s.get(".got", 0) + s.get(".got.plt", 0)
    bss, stack = s.get(".bss", 0), s.get(".stack", 0)
    return {"text": text, "rodata": rodata, "data": data, "bss": bss, "stack_budget": stack,
            "flash": text + rodata + data, "ram": data + bss + stack}


def module_breakdown(map_file: Path) -> dict[str, dict[str, int]]:
    """Bytes per module (object file of the core, or library of the toolchain) and section kind,
    from the input sections of the linker map."""
    out: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    lines = map_file.read_text().splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("Linker script and memory map"))
    one_line = re.compile(r"^ (\.(?:text|rodata|data|bss|isr_vector)|COMMON)\S*\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S+)$")
    name_only = re.compile(r"^ (\.(?:text|rodata|data|bss|isr_vector)|COMMON)\S*$")
    continuation = re.compile(r"^\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S+)$")
    kind = None
    for line in lines[start:]:
        m = one_line.match(line)
        if m:
            k, size, obj = m.group(1), int(m.group(3), 16), m.group(4)
        elif (m := name_only.match(line)):
            kind = m.group(1)
            continue
        elif kind and (m := continuation.match(line)):
            k, size, obj = kind, int(m.group(2), 16), m.group(3)
        else:
            kind = None
            continue
        kind = None
        lib = re.match(r".*?(lib[\w+-]+\.a)\((.+)\)$", obj)
        if lib and "skyvis_core" in lib.group(1):
            name = lib.group(2).replace(".obj", "")
        elif lib:
            name = lib.group(1)
        else:
            name = Path(obj).name.replace(".obj", "")
        section = {".isr_vector": "text", "COMMON": "bss"}.get(k, k.lstrip("."))
        out[name][section] += size
    return out


def forbidden_symbols(elf: Path) -> list[str]:
    names = []
    for line in run(["arm-none-eabi-nm", str(elf)]).splitlines():
        parts = line.split()
        if len(parts) >= 3 and FORBIDDEN.match(parts[2]):
            names.append(parts[2])
    return sorted(set(names))


def worst_stack(build_dir: Path) -> tuple[int, list[str], list[str]]:
    """Deepest call chain from Reset_Handler by GCC's -fcallgraph-info=su files. Indirect calls
    resolve to the deepest virtual override or static constructor (the engine's handlers and
    sinks); library leaves count LIBRARY_LEAF_STACK. Returns bytes, the chain, and warnings
    (dynamic frames, recursion)."""
    frame: dict[str, int] = {}
    label: dict[str, str] = {}
    edges: dict[str, set[str]] = defaultdict(set)
    warnings = []
    node_re = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge_re = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for ci in build_dir.rglob("*.ci"):
        for line in ci.read_text().splitlines():
            if m := node_re.match(line):
                title, text = m.groups()
                b = re.search(r"(\d+) bytes \(([^)]*)\)", text)
                if b:
                    frame[title] = int(b.group(1))
                    label[title] = text.split("\\n")[0]
                    if "dynamic" in b.group(2) and "bounded" not in b.group(2):
                        warnings.append(f"dynamic stack frame: {label[title]}")
            elif m := edge_re.match(line):
                edges[m.group(1)].add(m.group(2))
    # A call to an external name resolves to the defining file's node ("file:name" for statics).
    by_name = {t.rsplit(":", 1)[-1] if t.startswith("/") else t: t for t in frame}
    targets_of_indirect = [t for t in frame if label[t].startswith("virtual ") or "_GLOBAL__sub_I" in t]

    memo: dict[str, tuple[int, list[str]]] = {}
    visiting: set[str] = set()

    def depth(t: str) -> tuple[int, list[str]]:
        if t == "__indirect_call":  # handlers on the current chain cannot be re-entered: skip them
            best = max((depth(v) for v in targets_of_indirect if v not in visiting), default=(0, []))
            return best[0], ["(indirect)"] + best[1]
        t = t if t in frame else by_name.get(t, t)
        if t not in frame:
            return LIBRARY_LEAF_STACK, [t]
        if t in memo:
            return memo[t]
        if t in visiting:
            warnings.append(f"recursion through {label.get(t, t)}")
            return 0, []
        visiting.add(t)
        best = max((depth(c) for c in edges.get(t, ())), default=(0, []))
        visiting.discard(t)
        memo[t] = (frame[t] + best[0], [label[t]] + best[1])
        return memo[t]

    total, chain = depth("Reset_Handler")
    return total, chain, sorted(set(warnings))


def report(config: str, build_dir: Path) -> dict:
    elf = build(build_dir, config)
    print(run(["arm-none-eabi-size", str(elf)]).rstrip())
    t = totals(section_sizes(elf))
    stack, chain, warnings = worst_stack(build_dir)
    return {"config": config, "capacities": CONFIGS[config], **t,
            "modules": module_breakdown(build_dir / "skyvis_fw.map"),
            "forbidden": forbidden_symbols(elf), "worst_stack": stack, "stack_chain": chain,
            "stack_warnings": warnings}


def kib(n: int) -> str:
    return f"{n / 1024:.1f} KiB"


def config_defaults() -> dict[str, str]:
    """The capacities of include/skyvis/config.hpp (`#define SKYVIS_NAME value`)."""
    text = (ROOT / "include" / "skyvis" / "config.hpp").read_text()
    return {m.group(1): m.group(2).strip() for m in re.finditer(r"#define SKYVIS_(\w+) ([^\n]+)", text)}


def markdown(r: dict, budget: dict, table: bool = True) -> str:
    caps = ", ".join(f"{k}={v}" for k, v in r["capacities"].items()) or \
        "config.hpp: " + ", ".join(f"{k}={v}" for k, v in config_defaults().items() if v.isdigit())
    lines = [f"**{r['config']}** ({caps}): flash **{kib(r['flash'])}** (text {kib(r['text'])}, rodata "
             f"{kib(r['rodata'])}, data {kib(r['data'])}), RAM **{kib(r['ram'])}** (data {kib(r['data'])}, "
             f"bss {kib(r['bss'])}, stack budget {kib(r['stack_budget'])}; worst call chain "
             f"{r['worst_stack']} B). Budget: flash {kib(budget['flash_max'])}, RAM {kib(budget['ram_max'])}.",
             ]
    if not table:
        return "\n".join(lines)
    lines += ["", "| module | text+rodata [B] | data+bss [B] |", "|---|---:|---:|"]
    mods = sorted(r["modules"].items(), key=lambda kv: -(kv[1].get("text", 0) + kv[1].get("rodata", 0)
                                                          + kv[1].get("bss", 0) + kv[1].get("data", 0)))
    for name, k in mods:
        flash = k.get("text", 0) + k.get("rodata", 0)
        ram = k.get("data", 0) + k.get("bss", 0)
        if flash + ram >= 256:
            shown = name + (" (the static Engine)" if name == "main.cpp" else "")
            lines.append(f"| {shown} | {flash} | {ram} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", choices=sorted(CONFIGS), action="append",
                    help="configuration(s) to build (default: default)")
    ap.add_argument("--check", action="store_true", help="exit 1 when over budget or a forbidden symbol is linked")
    ap.add_argument("--update-readme", action="store_true", help="rewrite the README footprint section")
    ap.add_argument("--json", help="write the numbers to FILE")
    ap.add_argument("--build-dir", default=str(ROOT / "build"),
                    help="where the fw-<config> build trees go (default: build/ of the source tree)")
    args = ap.parse_args()
    if shutil.which("arm-none-eabi-g++") is None:
        print("footprint: arm-none-eabi-g++ not found (apt-get install gcc-arm-none-eabi "
              "libstdc++-arm-none-eabi-newlib)", file=sys.stderr)
        return 2
    budget = json.loads(BUDGET.read_text())
    configs = args.config or (["default", "small"] if args.update_readme else ["default"])
    failures, sections, reports = [], [], []
    for config in configs:
        r = report(config, Path(args.build_dir) / f"fw-{config}")
        reports.append(r)
        print(f"== {config}")
        print(f"flash {r['flash']} B ({kib(r['flash'])}): text {r['text']}, rodata {r['rodata']}, data {r['data']}")
        print(f"RAM   {r['ram']} B ({kib(r['ram'])}): data {r['data']}, bss {r['bss']}, stack budget {r['stack_budget']}")
        print(f"worst stack {r['worst_stack']} B: {' → '.join(r['stack_chain'][:12])}")
        for w in r["stack_warnings"]:
            print(f"warning: {w}")
        print(f"forbidden symbols: {', '.join(r['forbidden']) or 'none'}")
        print(markdown(r, budget))
        sections.append(markdown(r, budget, table=config == "default"))
        if config == "default":
            if r["flash"] > budget["flash_max"]:
                failures.append(f"flash {r['flash']} B over the budget of {budget['flash_max']} B")
            if r["ram"] > budget["ram_max"]:
                failures.append(f"RAM {r['ram']} B over the budget of {budget['ram_max']} B")
        if r["worst_stack"] > r["stack_budget"]:
            failures.append(f"{config}: worst call chain {r['worst_stack']} B over the stack budget {r['stack_budget']} B")
        if r["forbidden"]:
            failures.append(f"{config}: linked {', '.join(r['forbidden'])}")
    if args.update_readme:
        text = README.read_text()
        a, b = text.index(README_BEGIN) + len(README_BEGIN), text.index(README_END)
        README.write_text(text[:a] + "\n" + "\n\n".join(sections) + "\n" + text[b:])
    if args.json:
        Path(args.json).write_text(json.dumps(reports, indent=2) + "\n")
    for f in failures:
        print(f"footprint: FAIL: {f}", file=sys.stderr)
    return 1 if (args.check and failures) else 0


if __name__ == "__main__":
    sys.exit(main())
