# SPDX-License-Identifier: BSD-3-Clause
"""tools/eval_skymask.py, the script that prints the skymask acceptance tables: on a simulated
canyon whose true skymask is analytic, its true visibility and its baseline columns recomputed
here from the truth file by an independent implementation of the issue's naive rule."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, SHARED

TOOL = ROOT / "tools" / "eval_skymask.py"
pytestmark = pytest.mark.skipif(not (SHARED / "ubx" / "f9p_sfrbx_only_3h.ubx").exists(), reason="../shared/data absent")


def run_tool(*args):
    return subprocess.run([sys.executable, str(TOOL), *map(str, args)], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def canyon(tmp_path_factory):
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim import simulator

    out = tmp_path_factory.mktemp("eval_canyon")
    (result,) = simulator.run(scenario_mod.load(ROOT / "scenarios" / "deep_canyon.toml"), out)
    return out, result


def naive(az, el, los, window=15.0):
    """The issue's baseline, written afresh: per azimuth, the midpoint of the highest NLOS and
    the lowest LOS elevation within ±15° (none: 0° and 90°)."""
    out = np.empty(360)
    for i in range(360):
        near = np.abs((az - (i + 1) + 180.0) % 360.0 - 180.0) <= window
        hi = el[near & ~los].max(initial=0.0)
        lo = el[near & los].min(initial=90.0)
        out[i] = 0.5 * (hi + lo)
    return out


def test_tables_hold_the_true_visibility_and_the_baseline(canyon):
    out, result = canyon
    r = run_tool("--scenario", ROOT / "scenarios" / "deep_canyon.toml", "--sim", out, "--no-replay", "--runs", "0",
                 "--every", "100")
    assert r.returncode == 0, r.stderr
    tables = r.stdout.split("\n### ")
    rows = {t.splitlines()[0]: next(line for line in t.splitlines() if line.startswith("| deep |")) for t in tables[1:]
            if any(line.startswith("| deep |") for line in t.splitlines())}
    # single epoch and accumulated, GNSS alone and with LEO, under the simulated sky and under the
    # element sets' five-system sky
    assert len(rows) == 8
    # The canyon's skyline: walls 6 m either side, 40 m left and 35 m right of the street (20°).
    a = np.arange(1.0, 361.0)
    s = np.sin(np.radians(a - 20.0))
    mask = np.degrees(np.arctan((np.where(s > 0, 35.0, 40.0) - 1.5) * np.abs(s) / 6.0))
    true_vis = np.sum(90.0 - mask) / (90.0 * 360.0)
    for title, row in rows.items():
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert float(cells[1]) == pytest.approx(100 * true_vis, abs=0.06), title
        # Visibility is linear in the mask: the combined column's mean visibility is the mean of
        # the spline's and the SVM's (each printed to 0.1 %).
        spline_vis, svm_vis, combined_vis = (float(cells[i].split("/")[0]) for i in (2, 5, 8))
        assert combined_vis == pytest.approx((spline_vis + svm_vis) / 2, abs=0.11), title
    # Table 1's baseline columns from the truth file's satellites (every 100th epoch).
    epochs = [json.loads(line) for line in open(result["truth"], encoding="utf-8")][::100]
    vis, dels = [], []
    for e in epochs:
        sats = [x for x in e["sats"] if x["el"] > 0.0]
        est = naive(np.array([x["az"] for x in sats]), np.array([x["el"] for x in sats]),
                    np.array([x["state"] == "LOS" for x in sats]))
        vis.append(np.sum(90.0 - est) / (90.0 * 360.0))
        dels.append(np.abs(est - mask))
    (single,) = [row for title, row in rows.items() if title.startswith("1. GNSS only (simulated")]
    cells = [c.strip() for c in single.strip("|").split("|")]
    assert float(cells[12]) == pytest.approx(100 * np.mean(np.abs(np.array(vis) - true_vis)), abs=0.06)
    d = np.concatenate(dels)
    assert [float(x) for x in cells[13].split("/")] == pytest.approx([d.mean(), d.std(), d.max()], abs=0.06)
    assert re.search(r"\| \*\*mean\*\* \|", r.stdout)
    # The labels-leave-open row of table 1, from the same satellites by a loop written here.
    open_rows = r.stdout.split("### What the labels leave open")[1]
    row = next(line for line in open_rows.splitlines() if line.startswith("| GNSS (simulated"))
    cells = row.strip("|").split("|")[1:]
    printed = [[float(x) for x in c.split("/")] for c in cells[:2]]
    # the truth known at the satellites' azimuths: between the two nearest azimuths either side
    errs = []
    for e in epochs:
        azs = sorted({x["az"] % 360.0 for x in e["sats"] if x["el"] > 0.0})
        at = [np.interp(a, np.arange(1.0, 361.0), mask, period=360.0) for a in azs]
        for i in range(360):
            g = float(i + 1)
            k = sum(a <= g for a in azs)  # azs[k - 1] <= g < azs[k], around the circle
            before, vb = (azs[k - 1], at[k - 1]) if k > 0 else (azs[-1] - 360.0, at[-1])
            after, va = (azs[k], at[k]) if k < len(azs) else (azs[0] + 360.0, at[0])
            errs.append(abs(vb + (va - vb) * (g - before) / (after - before) - mask[i]))
    assert float(cells[2]) == pytest.approx(np.mean(errs), abs=0.06)
    for (width, outside), h in zip(printed, (5.0, 15.0)):
        widths, outs = [], []
        for e in epochs:
            sats = [x for x in e["sats"] if x["el"] > 0.0]
            for i in range(360):
                near = [x for x in sats if abs((x["az"] - (i + 1) + 180.0) % 360.0 - 180.0) <= h]
                lo = max([x["el"] for x in near if x["state"] != "LOS"], default=0.0)
                hi = min([x["el"] for x in near if x["state"] == "LOS"], default=90.0)
                widths.append(max(hi - lo, 0.0))
                outs.append(not lo <= mask[i] <= hi)
        assert width == pytest.approx(np.mean(widths), abs=0.06), h
        assert outside == pytest.approx(100 * np.mean(outs), abs=0.6), h
    # Every visible LEO satellite: a superset of the --tle-max ones, so its intervals can only be
    # narrower (a point added raises the NLOS floor or lowers the LOS ceiling, never widens).
    def open_row(words):
        (line,) = [x for x in open_rows.splitlines() if x.startswith("| GNSS (simulated") and words in x]
        return [[float(v) for v in c.split("/")] for c in line.strip("|").split("|")[1:3]]
    capped = open_row(") + LEO, single epoch")
    every = open_row(") + every visible LEO")
    assert re.search(r"\+ every visible LEO \((\d+) an epoch\)", open_rows)
    assert int(re.search(r"every visible LEO \((\d+) an epoch\)", open_rows)[1]) > 200  # more than --tle-max
    for (w_every, _), (w_capped, _) in zip(every, capped):
        assert w_every <= w_capped + 0.05


def test_classification_tables_count_the_labels_they_score(canyon):
    """Table 4 replays the log through the engine: its accuracy per location is the share of
    the engine's labels that match the truth, and says how many labels that is."""
    out, _ = canyon
    r = run_tool("--scenario", ROOT / "scenarios" / "deep_canyon.toml", "--sim", out, "--runs", "0", "--every", "100",
                 "--tle", "--gnss-tle")
    assert r.returncode == 0, r.stderr
    heads = [line for line in r.stdout.splitlines() if line.startswith("### 4.")]
    assert len(heads) == 2  # C/N0 and SVM labels
    for head in heads:
        share, count = re.search(r"deep (\d+\.\d) % of (\d+)", head).groups()
        assert 50.0 <= float(share) <= 100.0 and int(count) >= 20  # 3 epochs of ~23 satellites


def test_label_interval_on_a_hand_made_sky():
    sys.path.insert(0, str(ROOT / "tools"))
    import eval_skymask

    # LOS at 100° / 40°, NLOS at 103° / 20° and at 358° / 30° (wrapping to 2°)
    az, el, los = [100.0, 103.0, 358.0], [40.0, 20.0, 30.0], [True, False, False]
    low, high = eval_skymask.label_interval(az, el, los, 5.0)
    assert (low[99], high[99]) == (20.0, 40.0)    # 100°: both in reach
    assert (low[94], high[94]) == (0.0, 40.0)     # 95°: the LOS only
    assert (low[107], high[107]) == (20.0, 90.0)  # 108°: the NLOS only
    assert (low[1], high[1]) == (30.0, 90.0)      # 2°: across north
    assert (low[199], high[199]) == (0.0, 90.0)   # 200°: nothing


@pytest.mark.parametrize("bad", [["--every", "0"], ["--leo-every", "0"], ["--boundary-bin", "1"], ["--tle-max", "0"],
                                 ["--window", "nan"]])
def test_bad_arguments_are_one_line(bad, tmp_path):
    r = run_tool("--sim", tmp_path, *bad)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
