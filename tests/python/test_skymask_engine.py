# SPDX-License-Identifier: BSD-3-Clause
"""The engine's skymask stage: the points it takes are the labelled satellites of the epoch's own
table (checked by assembling them independently from ``sats``), accumulation equals the Python
Accumulator fed the same epochs, a side input adds points, and the CLI writes and plots it."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import skyvis.skymask as sm
from skyvis.engine import Engine
from skyvis.errors import SkyPointSourceError

from conftest import BUNDLED_LOG, ROOT, SHARED, wrong_side


def epochs(**kw):
    eng = Engine(**kw)
    data = BUNDLED_LOG.read_bytes()
    return eng, eng.feed(data) + eng.flush()


def labelled_points(epoch, margin=5.0):
    """The satellites with a label and an elevation, but not those the C/N0 rule labelled
    within `margin` dB of its threshold (score = threshold − C/N0; not tracked: no score)."""
    s = epoch.sats
    keep = (s["label"] >= 0) & np.isfinite(s["elevation_deg"]) & (s["elevation_deg"] >= 0)
    sure = ~(np.abs(s["nlos_score"]) < margin)  # NaN scores compare False: kept
    return s["azimuth_deg"][keep & sure], s["elevation_deg"][keep & sure], s["label"][keep & sure] == 0


def test_engine_mask_is_the_estimate_of_the_labelled_satellites():
    _, eps = epochs()
    with_mask = [e for e in eps if e.skymask is not None]
    assert len(with_mask) > 50
    contradicted = 0
    for e in with_mask:
        az, el, los = labelled_points(e)
        assert e.skymask_info["epoch_points"] == len(az) and e.skymask_info["method"] == "spline"
        assert e.skymask_info["uncertain_labels"] == len(labelled_points(e, 0.0)[0]) - len(az)
        np.testing.assert_allclose(e.skymask, sm.estimate(az, el, los, method="spline"), atol=1e-3)
        assert e.sky_visibility == pytest.approx(sm.sky_visibility(e.skymask), abs=1e-6)
        # What the estimate rests on: the satellites taken are flagged, LOS counted, and the
        # spline's no-sky default reported as the estimator itself reports it.
        s = e.sats
        keep = (s["label"] >= 0) & np.isfinite(s["elevation_deg"]) & (s["elevation_deg"] >= 0)
        keep &= ~(np.abs(s["nlos_score"]) < 5.0)
        assert np.array_equal(s["in_skymask"].astype(bool), keep)
        assert e.skymask_info["los_points"] == int(np.sum(los))
        _, info = sm.estimate(az, el, los, method="spline", info=True)
        assert e.skymask_info["sky_default"] == info["sky_default"]
        assert not e.skymask_info["window_reset"]  # no window
        # The points the estimate contradicts, counted here against the epoch's own mask.
        wrong, near = wrong_side(az, el, los, e.skymask)
        assert abs(e.skymask_info["inconsistent_points"] - wrong) <= near, e.tow
        contradicted += wrong
    assert contradicted > 0  # the spline smooths past a few of its satellites on this log
    assert {e.skymask_info["sky_default"] for e in with_mask} == {True, False}  # the log has both
    # Epochs without a labelled satellite (ephemerides not yet decoded) have none.
    for e in eps:
        if e.skymask is None:
            assert len(labelled_points(e)[0]) == 0
            assert e.skymask_info["inconsistent_points"] == 0
    # An SVM flattened by a small C contradicts many: each epoch's count is still the recount.
    _, flat = epochs(skymask="svm", skymask_params={"C": 0.05})
    total = 0
    for e in flat:
        if e.skymask is None:
            continue
        az, el, los = labelled_points(e)
        wrong, near = wrong_side(az, el, los, e.skymask)
        assert abs(e.skymask_info["inconsistent_points"] - wrong) <= near, e.tow
        total += wrong
    assert total > 100
    # Switched off mid-stream, no epoch keeps the last estimate's count.
    eng = Engine()
    data = BUNDLED_LOG.read_bytes()
    first = eng.feed(data[: len(data) // 2])
    assert any(e.skymask_info["inconsistent_points"] > 0 for e in first)
    eng.set_skymask("off")
    rest = eng.feed(data[len(data) // 2:]) + eng.flush()
    assert rest and all(e.skymask is None and e.skymask_info["inconsistent_points"] == 0 for e in rest)


def test_engine_accumulation_equals_the_python_accumulator():
    _, eps = epochs(skymask_window_s=60)
    acc = sm.Accumulator(window_s=60)
    for e in eps:
        az, el, los = labelled_points(e)
        if e.solution["fix"]:
            x = np.asarray(e.solution["ecef_m"])
            acc.update_position(x, up=x)  # the engine counts horizontal motion
        acc.add(e.week * 604800 + e.tow, az, el, los)
        if e.skymask is not None:
            assert e.skymask_info["points"] == len(acc)
            np.testing.assert_allclose(e.skymask, acc.estimate(method="spline"), atol=1e-3)


def test_a_window_that_starts_anew_says_so():
    # The log fed twice: the second copy's times go back, so the window is cleared on its first
    # epoch and counted as a time reset.
    eng = Engine(skymask_window_s=60)
    data = BUNDLED_LOG.read_bytes()
    first = eng.feed(data) + eng.flush()
    # Within the first copy the early fixes move as ephemerides arrive: each confirmed move
    # restarts the window, flagged on its epoch.
    moved = eng.stats()["skymask_window_resets"]
    assert moved["clock"] == moved["time"] == 0
    assert sum(e.skymask_info["window_reset"] for e in first) == moved["motion"]
    second = eng.feed(data) + eng.flush()
    resets = [i for i, e in enumerate(second) if e.skymask_info["window_reset"]]
    after = eng.stats()["skymask_window_resets"]
    assert after["time"] == 1 and resets[0] == 0 and len(resets) == 1 + after["motion"] - moved["motion"]
    # Without a window every epoch starts afresh: no restart is flagged or counted.
    eng = Engine()
    eps = eng.feed(data) + eng.flush() + eng.feed(data) + eng.flush()
    assert not any(e.skymask_info["window_reset"] for e in eps)
    assert eng.stats()["skymask_window_resets"] == {"motion": 0, "clock": 0, "time": 0}
    # The Python accumulator says it too.
    acc = sm.Accumulator(window_s=60)
    assert not acc.add(10.0, [10.0], [20.0], [True]) and not acc.add(11.0, [20.0], [20.0], [True])
    assert acc.add(5.0, [30.0], [20.0], [True]) and acc.time_resets == 1 and len(acc) == 1


def test_label_margin_by_classifier_and_explicit():
    """C/N0 rule: satellites within 5 dB of the threshold are left out (and counted); the SVM's
    labels all count; an explicit margin replaces the classifier's; a negative one is refused."""
    cn0, eps = epochs()
    assert cn0.options["skymask_label_margin"] == 5.0
    assert sum(e.skymask_info["uncertain_labels"] for e in eps) > 100  # the log has many 30–40 dB-Hz signals
    svm, eps = epochs(classifier="svm")
    assert svm.options["skymask_label_margin"] == 0.0
    assert all(e.skymask_info["uncertain_labels"] == 0 for e in eps)
    none, eps = epochs(skymask_label_margin=0.0)
    for e in eps:
        assert e.skymask_info["uncertain_labels"] == 0
        if e.skymask is not None:
            az, el, los = labelled_points(e, 0.0)
            np.testing.assert_allclose(e.skymask, sm.estimate(az, el, los, method="spline"), atol=1e-3)
    with pytest.raises(ValueError, match="label margin"):
        Engine(skymask_label_margin=-1.0)


def test_svm_and_off_and_parameters():
    _, eps = epochs(skymask="svm", skymask_params=dict(sigma_deg=12.0))
    n = 0
    for e in eps:
        if e.skymask is None:
            continue
        assert e.skymask_info["method"] == "svm"
        az, el, los = labelled_points(e)
        np.testing.assert_allclose(e.skymask, sm.estimate(az, el, los, method="svm", sigma_deg=12.0), atol=0.05)
        n += 1
    assert n > 50
    _, eps = epochs(skymask="off")
    assert all(e.skymask is None and e.sky_visibility is None for e in eps)
    # Without a classifier nothing is labelled: the skymask is off unless asked for, then refused.
    eng, eps = epochs(classifier="none")
    assert eng.options["skymask"] == "off" and all(e.skymask is None for e in eps)
    with pytest.raises(ValueError, match="needs LOS/NLOS labels"):
        Engine(classifier="none", skymask="spline")
    with pytest.raises(ValueError, match="settings need LOS/NLOS labels"):
        Engine(classifier="none", skymask_window_s=60)
    with pytest.raises(ValueError, match="unknown spline parameters"):
        Engine(skymask_params=dict(sigma_deg=3))
    with pytest.raises(ValueError, match="unknown svm parameters"):
        Engine(skymask="svm", skymask_params=dict(q=1))
    with pytest.raises(ValueError, match="svm readout must be one of"):
        Engine(skymask="svm", skymask_params=dict(readout="bogus"))
    # 2° anchors and a full store exceed the SVM's point capacity: refused before any epoch
    with pytest.raises(ValueError, match="out of range or over the core's capacity"):
        Engine(skymask="svm", skymask_params=dict(anchor_step_deg=2))
    with pytest.raises(ValueError):  # 360 / 1e-30 anchors: refused, not cast to a size
        Engine(skymask="svm", skymask_params=dict(anchor_step_deg=1e-30))
    Engine(skymask_params=dict(dense_directions=0, dense_p=2.0))  # dense values unused: accepted
    with pytest.raises(ValueError, match="skymask must be one of"):
        Engine(skymask="cnn")


def test_combined_is_the_mean_of_the_spline_and_svm_engines():
    # The same log through three engines: every epoch's combined mask is the mean of the other
    # two, each parameter reaching the estimator that has it.
    # (C = 0.05 flattens the SVM, so the mean contradicts some of its points: a count to check.)
    runs = {m: epochs(skymask=m, skymask_params=kw)[1] for m, kw in
            (("spline", {"p": 3e-5}), ("svm", {"C": 0.05}), ("combined", {"p": 3e-5, "C": 0.05}))}
    n = contradicted = 0
    for a, b, c in zip(runs["spline"], runs["svm"], runs["combined"]):
        assert (a.skymask is None) == (b.skymask is None) == (c.skymask is None)
        if c.skymask is None:
            continue
        assert c.skymask_info["method"] == "combined"
        np.testing.assert_allclose(c.skymask, (a.skymask + b.skymask) / 2, atol=1e-3)
        assert c.skymask_info["sky_default"] == a.skymask_info["sky_default"]
        az, el, los = labelled_points(c)
        wrong, near = wrong_side(az, el, los, c.skymask)
        assert abs(c.skymask_info["inconsistent_points"] - wrong) <= near, c.tow
        contradicted += wrong
        n += 1
    assert n > 50 and contradicted > 0
    with pytest.raises(ValueError, match="unknown combined parameters"):
        Engine(skymask="combined", skymask_params=dict(q=1))


def test_side_input_points_join_the_estimate():
    calls = []

    def leo(week, tow, rx):
        calls.append((week, tow, rx))
        return np.array([45.0, 135.0]), np.array([80.0, 85.0]), np.array([True, False])

    eng = Engine()
    eng.set_sky_point_source(leo)
    eps = eng.feed(BUNDLED_LOG.read_bytes()) + eng.flush()
    e = next(e for e in reversed(eps) if e.skymask is not None)
    assert e.skymask_info["side_points"] == 2 and calls[-1][2] is not None
    az, el, los = labelled_points(e)
    ref = sm.estimate(np.r_[az, 45.0, 135.0], np.r_[el, 80.0, 85.0], np.r_[los, True, False])
    np.testing.assert_allclose(e.skymask, ref, atol=1e-3)

    def broken(week, tow, rx):
        return [1.0], [float("nan")], [True]

    eng = Engine()
    eng.set_sky_point_source(broken)
    with pytest.raises(ValueError, match="sky point source"):
        eng.feed(BUNDLED_LOG.read_bytes())
    # Whatever the callable raises comes out of feed(): Ctrl-C as itself, an error without a
    # message under its type's name (found in review: both were swallowed, the source kept going).
    for exc, expected in ((KeyboardInterrupt, KeyboardInterrupt), (RuntimeError(), SkyPointSourceError)):
        calls = []

        def failing(week, tow, rx, exc=exc):
            calls.append(tow)
            if len(calls) == 3:
                raise exc
            return None

        eng = Engine()
        eng.set_sky_point_source(failing)
        with pytest.raises(expected) as info:
            eng.feed(BUNDLED_LOG.read_bytes())
        assert len(calls) == 3  # not called again after it failed
        if expected is SkyPointSourceError:
            assert str(info.value) == "sky point source: RuntimeError" and isinstance(info.value, ValueError)


def test_a_satellite_a_full_store_does_not_keep_is_not_flagged():
    # A side input that fills the store with the tightest possible bounds of every 3° bin (LOS
    # at 2°, NLOS at 88°) and 80 more points: the satellites that bound nothing are not kept, so
    # they must not be flagged as in the skymask (found in review).
    def bounds(week, tow, rx):
        az = np.r_[np.arange(120) * 3 + 1.5, np.arange(120) * 3 + 1.5, np.linspace(0.5, 359.5, 80)]
        el = np.r_[np.full(120, 2.0), np.full(120, 88.0), np.full(80, 45.0)]
        return az, el, np.r_[np.ones(120, bool), np.zeros(120, bool), np.ones(80, bool)]

    eng = Engine(skymask_window_s=900)
    eng.set_sky_point_source(bounds)
    eps = eng.feed(BUNDLED_LOG.read_bytes()) + eng.flush()
    labelled = [e for e in eps if len(labelled_points(e)[0])]
    assert labelled and eng.stats()["thinned_skymask_points"] > 0
    src_az, src_el, src_los = bounds(0, 0, None)
    taken = offered_n = 0
    for e in labelled[:1]:  # the store holds the side input's points only (later, kept satellites too)
        assert e.skymask_info["points"] == sm._core.MAX_SKYMASK_POINTS
        s = e.sats
        offered = (s["label"] >= 0) & np.isfinite(s["elevation_deg"]) & ~(np.abs(s["nlos_score"]) < 5.0)
        for row, flagged in zip(s[offered], s["in_skymask"][offered]):
            los = row["label"] == 0
            tighter = row["elevation_deg"] < 2.0 if los else row["elevation_deg"] > 88.0
            daz = np.abs((src_az - row["azimuth_deg"] + 180.0) % 360.0 - 180.0) * np.cos(np.radians(row["elevation_deg"]))
            # within 1° of a stored point: refreshes it (same label) or replaces it (the other)
            on_stored = np.any(np.hypot(daz, src_el - row["elevation_deg"]) <= 1.0)
            assert bool(flagged) == bool(tighter or on_stored), (e.tow, row)
            taken += bool(flagged)
            offered_n += 1
    assert taken < offered_n  # some were turned away


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)], capture_output=True,
                          text=True, timeout=300)


def test_cli_jsonl_carries_the_skymask_and_bad_parameters_are_one_line(tmp_path):
    r = run_cli(BUNDLED_LOG, "--skymask-window", "30", "-q")
    assert r.returncode == 0, r.stderr
    records = [json.loads(line) for line in r.stdout.splitlines()]
    rec = records[-1]
    assert len(rec["skymask"]) == 360 and 0 <= rec["sky_visibility"] <= 1 and rec["skymask_points"] > 0
    assert rec["sky_visibility"] == pytest.approx(sm.sky_visibility(rec["skymask"]), abs=2e-4)
    # Left out of each epoch's skymask: the labelled satellites above the horizon whose C/N0 is
    # within 5 dB of the rule's 35 dB-Hz, counted here from the record's satellite table.
    for rec in records:
        near = sum(1 for s in rec["sats"] if s["label"] in ("LOS", "NLOS") and s["el"] is not None
                   and s["el"] >= 0 and abs(s["cn0"] - 35.0) < 5.0)
        assert rec["skymask_uncertain"] == near, rec["tow"]
    assert sum(rec["skymask_uncertain"] for rec in records) > 100
    # The count of the points each estimate contradicts is the engine's (checked above).
    from skyvis.replay import replay
    counts = [e.skymask_info["inconsistent_points"] for e in replay(BUNDLED_LOG, skymask_window_s=30)]
    assert [rec["skymask_inconsistent"] for rec in records] == counts and sum(counts) > 0
    for bad in (["--skymask-param", "q=1"], ["--skymask-param", "p"], ["--skymask-window", "-1"],
                ["--truth", tmp_path / "missing.jsonl", "--plot", tmp_path / "plots"],
                ["--skymask-label-margin", "-2"],
                ["--skymask-label-margin", "nan"], ["--skymask-param", "p=-1"],
                ["--skymask-param", "envelope_passes=-1"], ["--skymask-param", "dense_p=2"],
                ["--skymask", "svm", "--skymask-param", "C=0"],
                ["--skymask", "svm", "--skymask-param", "anchor_step_deg=2"],
                ["--skymask", "svm", "--skymask-param", "p_min=0.99"],  # no effect with the default read-out
                ["--skymask", "svm", "--skymask-param", "readout=sideways"],
                ["--skymask-param", "min_selected=2.5"],
                ["--classifier", "none", "--skymask", "svm"],  # nothing labelled: it would stay null
                ["--classifier", "none", "--skymask-window", "60"]):
        r = run_cli(BUNDLED_LOG, *bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, bad
        assert r.stdout == "", bad  # rejected before any epoch
    # The p-band read-out (paper 001 eqs. 10–11) is reachable from the command line.
    r = run_cli(BUNDLED_LOG, "--skymask", "svm", "--skymask-param", "readout=p-band", "--skymask-param", "p_min=0.8",
                "-q")
    assert r.returncode == 0, r.stderr
    band = json.loads(r.stdout.splitlines()[-1])
    assert band["skymask"] != json.loads(run_cli(BUNDLED_LOG, "--skymask", "svm", "-q").stdout.splitlines()[-1])["skymask"]


def _truth_of_the_bundled_log(path, mask_deg=20.0, shift_m=0.0):
    """A truth file at the bundled log's epochs and fixes (moved `shift_m` east-ish), its skymask
    `mask_deg` all round."""
    from skyvis.replay import replay

    with open(path, "w", encoding="utf-8") as f:
        for e in replay(BUNDLED_LOG):
            xyz = np.array(e.solution["ecef_m"], float) + np.array([0.0, shift_m, 0.0])
            f.write(json.dumps({"week": e.week, "tow": e.tow, "ecef": xyz.tolist(), "skymask": [mask_deg] * 360}) + "\n")
    return path


def test_cli_plot_draws_estimated_and_true_skymask(tmp_path):
    truth = _truth_of_the_bundled_log(tmp_path / "t.truth.jsonl")
    r = run_cli(BUNDLED_LOG, "--plot", tmp_path / "plots", "--truth", truth, "-q", "-o", tmp_path / "out.jsonl")
    assert r.returncode == 0, r.stderr
    assert "warning" not in r.stderr
    r = run_cli(BUNDLED_LOG, "--plot", tmp_path / "plain", "-q", "-o", tmp_path / "plain.jsonl")
    assert r.returncode == 0, r.stderr
    from matplotlib.image import imread

    with_truth, plain = (imread(tmp_path / d / "skyplot.png")[..., :3] for d in ("plots", "plain"))
    assert with_truth.shape == plain.shape
    # The estimate is drawn in red in both; the true skymask (20° all round) adds a grey band at
    # the rim, so only where the two images differ are the pixels grey and darker.
    red = lambda img: np.sum((img[..., 0] > 0.6) & (img[..., 1] < 0.45) & (img[..., 2] < 0.4))  # noqa: E731
    assert red(with_truth) > 200 and red(plain) > 200
    changed = np.any(np.abs(with_truth - plain) > 0.05, axis=-1)
    assert changed.mean() > 0.02
    assert with_truth[changed].mean() < plain[changed].mean() - 0.1
    grey = np.ptp(with_truth[changed], axis=-1) < 0.1
    assert grey.mean() > 0.5


def test_cli_plot_leaves_out_the_truth_of_another_point(tmp_path):
    """Found in review: --truth for the skyplot was taken unchecked (another place's mask drawn as
    the true one). The truth of a point 400 m away, and of another time: a warning, no band."""
    far = _truth_of_the_bundled_log(tmp_path / "far.truth.jsonl", shift_m=400.0)
    r = run_cli(BUNDLED_LOG, "--plot", tmp_path / "p1", "--truth", far, "-q", "-o", tmp_path / "o1.jsonl")
    assert r.returncode == 0, r.stderr
    assert "positions lie a median 400 m from the truth's" in r.stderr and "drawn without a true skymask" in r.stderr
    late = tmp_path / "late.truth.jsonl"
    late.write_text(json.dumps({"week": 2300, "tow": 1.0, "ecef": [6378137.0, 0.0, 0.0], "skymask": [20.0] * 360}) + "\n")
    r = run_cli(BUNDLED_LOG, "--plot", tmp_path / "p2", "--truth", late, "-q", "-o", tmp_path / "o2.jsonl")
    assert r.returncode == 0 and "has no epoch at GPS week" in r.stderr and "drawn without" in r.stderr, r.stderr


def test_a_short_log_checks_the_truth_on_the_fixes_it_has(tmp_path):
    """Found in review: the median check waited for 10 fixes, so a shorter log drew another
    point's truth without a word. Five fixes 400 m off: refused; the right place: taken."""
    from skyvis.sim.truth import SimTruth

    r = run_cli(BUNDLED_LOG, "-q", "-o", tmp_path / "o.jsonl")
    records = [json.loads(line) for line in open(tmp_path / "o.jsonl", encoding="utf-8")][:5]
    assert all(rec["fix"] for rec in records)
    far = SimTruth(_truth_of_the_bundled_log(tmp_path / "far.jsonl", shift_m=400.0))
    with pytest.raises(ValueError, match="first 5 positions lie a median 400 m"):
        far.mask_for(records)
    near = SimTruth(_truth_of_the_bundled_log(tmp_path / "near.jsonl"))
    assert list(near.mask_for(records)) == [20.0] * 360 and near.positions_checked == 5
    assert r.returncode == 0
    # No fix at all (QZSS only: none in this log): the truth is drawn, and said to be unchecked.
    r = run_cli(BUNDLED_LOG, "--systems", "J", "--plot", tmp_path / "p", "--truth", tmp_path / "far.jsonl", "-q",
                "-o", tmp_path / "j.jsonl")
    assert r.returncode == 0 and "no epoch has a fix to check" in r.stderr and "drawn unchecked" in r.stderr, r.stderr


def test_cli_summary_reports_the_sky_visibility():
    from skyvis.replay import replay

    r = run_cli(BUNDLED_LOG, "--format", "summary", "-q")
    assert r.returncode == 0, r.stderr
    line = next(s for s in r.stdout.splitlines() if s.startswith("sky visibility (spline): mean"))
    eps = [e for e in replay(BUNDLED_LOG) if e.sky_visibility is not None]  # as the CLI: prescan
    vis = [e.sky_visibility for e in eps]
    assert f"mean {100 * sum(vis) / len(vis):.1f} %" in line and f"over {len(vis)} epochs" in line, line
    defaults = sum(e.skymask_info["sky_default"] for e in eps)
    assert defaults > 0 and f", {defaults} of them with too few LOS satellites" in line, line
    # The share of the estimates' points on their boundary's wrong side, recounted from the masks.
    points = wrong = 0
    for e in eps:
        az, el, los = labelled_points(e)
        points += len(az)
        wrong += wrong_side(az, el, los, e.skymask)[0]
    line = next(s for s in r.stdout.splitlines() if s.startswith("skymask points on the wrong side"))
    assert wrong > 0 and line.endswith(f": {100 * wrong / points:.1f} % of {points} point-epochs"), line
    # In a window a point counts once per epoch it stays: the share is over the estimates' points.
    r = run_cli(BUNDLED_LOG, "--format", "summary", "-q", "--skymask-window", "30", "--skymask", "svm",
                "--skymask-param", "C=0.05")
    assert r.returncode == 0, r.stderr
    eps = [e for e in replay(BUNDLED_LOG, skymask_window_s=30, skymask="svm", skymask_params={"C": 0.05})
           if e.sky_visibility is not None]
    points = sum(int(e.skymask_info["points"]) for e in eps)
    wrong = sum(int(e.skymask_info["inconsistent_points"]) for e in eps)
    assert points > sum(int(e.skymask_info["epoch_points"]) for e in eps) and wrong > 0.1 * points
    line = next(s for s in r.stdout.splitlines() if s.startswith("skymask points on the wrong side"))
    assert line.endswith(f": {100 * wrong / points:.1f} % of {points} point-epochs"), line
    # The combined estimate's sky defaults are its spline half's, and the line says so.
    r = run_cli(BUNDLED_LOG, "--format", "summary", "-q", "--skymask", "combined", "--skymask-param", "C=5")
    assert r.returncode == 0, r.stderr
    eps = [e for e in replay(BUNDLED_LOG, skymask="combined", skymask_params={"C": 5.0}) if e.sky_visibility is not None]
    vis = [e.sky_visibility for e in eps]
    defaults = sum(e.skymask_info["sky_default"] for e in eps)
    line = next(s for s in r.stdout.splitlines() if s.startswith("sky visibility (combined): mean"))
    assert f"mean {100 * sum(vis) / len(vis):.1f} %" in line and defaults > 0, line
    assert f", {defaults} of them with too few LOS satellites for a sky outline (90° default; the spline's half" in line


def test_skymask_capacity_overflow_is_counted_and_reported():
    from skyvis import _core

    def many(week, tow, rx):  # more distinct points a second than the skymask holds
        n = _core.MAX_SKYMASK_POINTS + 50
        return np.linspace(0, 359, n), np.full(n, 45.0) + (tow % 10), np.ones(n, bool)

    eng = Engine(skymask_window_s=900)
    eng.set_sky_point_source(many)
    eps = eng.feed(BUNDLED_LOG.read_bytes()) + eng.flush()
    assert max(e.skymask_info["points"] for e in eps) == _core.MAX_SKYMASK_POINTS
    st = eng.stats()
    assert st["dropped_skymask_points"] + st["thinned_skymask_points"] > 0


needs_sfrbx = pytest.mark.skipif(not (SHARED / "ubx" / "f9p_sfrbx_only_3h.ubx").exists(),
                                 reason="../shared/data absent")


@pytest.fixture(scope="module")
def canyon(tmp_path_factory):
    """deep_canyon.toml simulated: 300 s in a 12 m street between 40 m and 35 m walls."""
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim import simulator

    (result,) = simulator.run(scenario_mod.load(ROOT / "scenarios" / "deep_canyon.toml"),
                              tmp_path_factory.mktemp("canyon"))
    return result


@needs_sfrbx
def test_engine_skymask_in_a_simulated_canyon_is_as_close_to_the_truth_as_the_papers(canyon):
    """End to end against ground truth: the deep canyon (40 m and 35 m walls 6 m either side, so
    its true skymask is atan(h·|sin(az − 20°)|/6), test_sim.py) simulated, replayed through the
    engine with its own classifiers. Bounds from the papers, not from this code: paper 001 Table 4
    has 8.8–13.0° mean |Δel| for GNSS single epochs, paper 000 puts sky visibility within 5 pp at
    most points with correct labels and up to 25 pp off with the C/N0 rule (Table 7)."""
    from skyvis.replay import replay

    truth = json.loads(open(canyon["truth"], encoding="utf-8").readline())
    mask = np.asarray(truth["skymask"])
    true_vis = sm.sky_visibility(mask)
    for classifier, max_del, max_vis in (("svm", 13.0, 0.05), ("cn0", None, 0.25)):
        for window in (0.0, 300.0):
            eps = [e for e in replay(canyon["ubx"], classifier=classifier, skymask_window_s=window)
                   if e.skymask is not None]
            assert len(eps) == 300
            d_el = np.mean([np.mean(np.abs(e.skymask - mask)) for e in eps])
            d_vis = np.mean([abs(e.sky_visibility - true_vis) for e in eps])
            # measured: SVM 8.8° / 0.3 pp, C/N0 16–18° / 10–13 pp
            if max_del is not None:
                assert d_el < max_del, (classifier, window, d_el)
            assert d_vis < max_vis, (classifier, window, d_vis)


@needs_sfrbx
def test_the_solvers_elevation_mask_leaves_the_skymask_alone(canyon):
    # Found in review: non-tracked satellites were labelled NLOS only above the solver's mask, so
    # raising --elevation-mask dropped blocked low satellites and opened the estimated sky.
    from skyvis.replay import replay

    base = list(replay(canyon["ubx"], classifier="svm"))
    for mask in (0.0, 30.0):
        eps = list(replay(canyon["ubx"], classifier="svm", elevation_mask_deg=mask))
        n = 0
        for a, b in zip(base, eps):
            assert (a.skymask is None) == (b.skymask is None)
            if a.skymask is None:
                continue
            assert a.skymask_info["points"] == b.skymask_info["points"]
            np.testing.assert_allclose(a.skymask, b.skymask, atol=1e-3)
            n += 1
        assert n == len(base) == 300
