# SPDX-License-Identifier: BSD-3-Clause
"""LOS/NLOS classification end to end: the C/N0 rule against an independent count on the real
SmartLoc labels, the SVM beating it on held-out epochs there, the packaged SVM on simulated
points it was not trained on (truth), the engine's SVM scores equal to the Python model's, the
non-tracked rule against the truth, WLS-NE against the truth, and clean errors for bad models."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import skyvis
from skyvis.engine import DEFAULT_SVM_MODEL
from skyvis.labels import PAPER_FEATURES, Confusion, from_simulation, from_smartloc, impute
from skyvis.sim import scenario as scenario_mod
from skyvis.sim import simulator
from skyvis.svm import SVC

from conftest import BUNDLED_LOG, ROOT, SHARED

SMARTLOC = SHARED / "labels" / "smartloc_berlin_rawx_nlos_labels.csv"
HK_NAV = [SHARED / "rinex" / "hk_tst_2019_urban_drive" / n for n in ("hksc1180.19n", "hksc1180.19b")]
needs_smartloc = pytest.mark.skipif(not SMARTLOC.exists(), reason="../shared/data absent")
needs_city = pytest.mark.skipif(not HK_NAV[0].exists(), reason="../shared/data absent")


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "skyvis.cli.stream", *map(str, args)], capture_output=True,
                          timeout=300)


@needs_smartloc
def test_cn0_rule_on_smartloc_matches_an_independent_count():
    # Independent: the CSV's own cno and NLOS columns, counted with the csv module.
    with open(SMARTLOC, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f, delimiter=";"))
    h = rows[0]
    cno = next(i for i, c in enumerate(h) if c.startswith("Carrier-to-noise"))
    nlos = next(i for i, c in enumerate(h) if c.startswith("NLOS"))
    labelled = [r for r in rows[1:] if r[nlos] in ("0", "1")]
    right = sum((float(r[cno]) < 35) == (r[nlos] == "1") for r in labelled)
    expected = right / len(labelled)
    assert round(expected * 100, 1) == 80.3  # ../shared/data/README.md

    s = from_smartloc(SMARTLOC, classifier="cn0")
    assert len(s) == len(labelled) == 542
    assert Confusion.of(s.y, s.predicted).accuracy == pytest.approx(expected, abs=1e-12)


@needs_smartloc
def test_svm_beats_the_cn0_rule_on_held_out_smartloc_epochs():
    s = from_smartloc(SMARTLOC, classifier="cn0")
    features = ("cn0_dbhz", "pr_rate_consistency_m_s", "pr_std_m")
    X = s.columns(features)
    predicted = np.full(len(s), -1)
    for held in np.array_split(np.unique(s.epoch), 5):  # blocks of consecutive epochs
        test = np.isin(s.epoch, held)
        train = impute(X[~test], np.nanmean(X[~test], axis=0))
        clf = SVC(C=1.0).fit(train, s.y[~test])
        assert np.all(predicted[test] == -1)  # the blocks are disjoint: no row predicted twice
        predicted[test] = clf.predict(impute(X[test], clf.scale_mean_))
    assert np.all(predicted != -1)  # and together they cover every row
    svm = Confusion.of(s.y, predicted).accuracy
    rule = Confusion.of(s.y, s.predicted).accuracy
    assert svm > rule


def test_packaged_model_is_a_los_nlos_model_of_the_papers_features():
    clf = SVC.load(DEFAULT_SVM_MODEL)
    assert list(clf.feature_names_in_) == list(PAPER_FEATURES)
    assert list(clf.classes_) == ["LOS", "NLOS"]
    assert 0 < clf.dual_coef_.shape[1] <= skyvis._core.MAX_SUPPORT_VECTORS
    skyvis.Engine(classifier="svm")  # installs without error


def test_engine_svm_scores_equal_the_python_model():
    clf = SVC.load(DEFAULT_SVM_MODEL)
    n = 0
    for e in skyvis.replay(BUNDLED_LOG, classifier="svm"):
        for s in e.sats:
            if not s["tracked"]:
                continue
            m = e.meas[int(s["meas_index"])]
            x = np.array([[m[f] for f in ("cn0_dbhz", "elevation_deg", "residual_norm", "pr_rate_consistency_m_s")]],
                         np.float32)
            expected = clf.decision_function(impute(x, clf.scale_mean_))[0]
            assert s["nlos_score"] == pytest.approx(expected, abs=1e-5)
            assert s["label"] == (1 if expected > 0 else 0)
            n += 1
    assert n > 1500


def simulate_shibuya10(out: Path, names, duration_s: int) -> dict:
    """Some of the ten Shibuya evaluation points (not training sites) at the evaluation time
    window (the training scenarios run at other times of day)."""
    if not HK_NAV[0].exists():
        pytest.skip("../shared/data absent")
    text = (ROOT / "scenarios" / "shibuya10.toml").read_text()
    head, *points = text.split("[[points]]")
    keep = [p for p in points if any(f'name = "{n}"' in p for n in names)]
    head = head.replace("duration_s = 900", f"duration_s = {duration_s}")
    head = head.replace('"../../shared/data/', f'"{SHARED}/')  # the file moves to tmp
    path = out / "held_out.toml"
    path.write_text(head + "".join("[[points]]" + p for p in keep))
    sc = scenario_mod.load(path)
    results = simulator.run(sc, out)
    return {r["receiver"]: Path(r["ubx"]) for r in results}


@pytest.fixture(scope="module")
def held_out_sim(tmp_path_factory):
    """S13 and O10, 2 minutes."""
    return simulate_shibuya10(tmp_path_factory.mktemp("classify_sim"), ("S13", "O10"), 120)


@needs_city
def test_epochs_without_a_position_hold_the_last_one_for_az_el(tmp_path):
    """A01, the deepest alley: most epochs have < 4 satellites, so no fix and no approximate
    position. They take az/el from the last approximate position, and those agree with the
    simulator's truth, computed from the true point."""
    ubx = simulate_shibuya10(tmp_path, ("A01",), 900)["A01"]
    truth = {round(t["tow"], 3): {(s["gnss"], s["sv"]): s["el"] for s in t["sats"]}
             for t in simulator.iter_truth(ubx.with_suffix(".truth.jsonl"))}
    kinds = {"fix": 0, "approximate": 0, "held": 0, "none": 0}
    worst = {k: 0.0 for k in kinds}
    for e in skyvis.replay(ubx, nav=HK_NAV):
        s = e.solution
        kind = ("fix" if s["fix"] else "approximate" if s["approximate_position"] else
                "held" if s["held_position"] else "none")
        kinds[kind] += 1
        assert s["geometry_valid"] == (kind != "none")
        tracked = e.sats[e.sats["tracked"] == 1]
        if kind == "none":
            assert np.all(np.isnan(tracked["elevation_deg"]))
            continue
        true_el = truth[round(e.tow, 3)]
        for row in tracked:
            d = abs(float(row["elevation_deg"]) - true_el[(int(row["gnss_id"]), int(row["sv_id"]))])
            worst[kind] = max(worst[kind], d)
    print(f"A01, 900 epochs: {kinds}; worst |Δ elevation| against the truth [°]: {worst}")
    assert kinds["held"] > 100 and kinds["approximate"] > 100
    # Four satellites with NLOS delays can put the approximate position tens of km off (0.4°);
    # still a usable elevation for the classifier and the skymask.
    assert worst["held"] < 0.5 and worst["approximate"] < 0.5


@needs_city
def test_packaged_svm_on_points_it_was_not_trained_on(held_out_sim):
    for name, ubx in held_out_sim.items():
        svm = from_simulation(ubx, nav=HK_NAV, classifier="svm")
        cn0 = from_simulation(ubx, nav=HK_NAV, classifier="cn0")
        acc_svm = Confusion.of(svm.y, svm.predicted).accuracy
        acc_cn0 = Confusion.of(cn0.y, cn0.predicted).accuracy
        assert len(svm) > 500
        assert acc_svm >= 0.95, name
        assert acc_svm > acc_cn0, name


@needs_city
def test_non_tracked_satellites_above_the_mask_are_nlos_and_truly_not_received(held_out_sim):
    ubx = held_out_sim["S13"]
    truth = {round(t["tow"], 3): {(s["gnss"], s["sv"]): s["state"] for s in t["sats"]}
             for t in simulator.iter_truth(ubx.with_suffix(".truth.jsonl"))}
    n = 0
    for e in skyvis.replay(ubx, nav=HK_NAV, classifier="svm"):
        for s in e.sats:
            if s["tracked"]:
                continue
            state = truth[round(e.tow, 3)].get((int(s["gnss_id"]), int(s["sv_id"])))
            if s["elevation_deg"] >= 10.0:
                assert s["label"] == 1
                assert state in ("blocked", "not-tracked")
                n += 1
            else:
                assert s["label"] == -1
    assert n > 100


@needs_city
def test_wls_ne_with_the_svm_leaves_out_nlos_and_is_closer_to_the_truth(held_out_sim):
    ubx = held_out_sim["O10"]
    truth = {round(t["tow"], 3): t for t in simulator.iter_truth(ubx.with_suffix(".truth.jsonl"))}

    def errors(**opts):
        out, excluded = [], 0
        for e in skyvis.replay(ubx, nav=HK_NAV, **opts):
            t = truth[round(e.tow, 3)]
            if not e.fix:
                continue
            excluded += e.solution["nlos_excluded"]
            states = {(s["gnss"], s["sv"]): s["state"] for s in t["sats"]}
            used = [states[(int(s["gnss_id"]), int(s["sv_id"]))] for s in e.sats if s["used"]]
            if opts.get("mode") == "wls-ne" and not e.solution["nlos_kept"]:
                assert used.count("NLOS") <= 1  # at most a misclassified one
            dn = (e.solution["lat_deg"] - t["lat"]) * 111_320.0
            de = (e.solution["lon_deg"] - t["lon"]) * 111_320.0 * np.cos(np.radians(t["lat"]))
            out.append(np.hypot(dn, de))
        return np.asarray(out), excluded

    wls, _ = errors(mode="wls")
    ne, excluded = errors(mode="wls-ne", classifier="svm")
    assert ne.size == wls.size == 120
    assert excluded > 120  # NLOS satellites in every epoch
    assert ne.mean() < wls.mean()


def test_jsonl_and_csv_carry_label_and_score():
    proc = run_cli(BUNDLED_LOG, "--classifier", "cn0", "--cn0-threshold", "30", "--mode", "wls-ne", "-q")
    assert proc.returncode == 0, proc.stderr
    rec = json.loads(proc.stdout.decode().splitlines()[10])
    assert rec["mode"] == "wls-ne" and rec["nlos_excluded"] > 0 and rec["nlos_kept"] is False
    proc = run_cli(BUNDLED_LOG, "--classifier", "svm", "-q")
    assert proc.returncode == 0, proc.stderr
    rec = json.loads(proc.stdout.decode().splitlines()[10])
    tracked = [s for s in rec["sats"] if s["tracked"]]
    assert all(s["label"] in ("LOS", "NLOS") and isinstance(s["score"], float) for s in tracked)
    assert all((s["score"] > 0) == (s["label"] == "NLOS") for s in tracked)
    assert all("res_norm" in m and "rate_cons" in m for m in rec["meas"])
    proc = run_cli(BUNDLED_LOG, "--format", "csv", "-q")
    header = proc.stdout.decode().splitlines()[0].split(",")
    assert "label" in header and "score" in header


@pytest.mark.parametrize("args, message", [
    (["--classifier", "svm", "--svm-model", "/nonexistent/model.txt"], "cannot read the SVM model"),
    (["--svm-model", "@MODEL@"], "--svm-model needs --classifier svm"),
    (["--mode", "wls-ne", "--classifier", "none"], "needs a classifier"),
    (["--cn0-threshold-signal", "GPS:L9=30"], "no signal"),
    (["--cn0-threshold-signal", "GPS"], "expected GNSS:SIGNAL=DBHZ"),
    (["--cn0-threshold", "-3"], "C/N0 threshold"),
])
def test_bad_classifier_options_give_one_line_and_exit_2(args, message):
    args = [str(DEFAULT_SVM_MODEL) if a == "@MODEL@" else a for a in args]
    proc = run_cli(BUNDLED_LOG, *args)
    err = proc.stderr.decode()
    assert proc.returncode == 2
    assert err.count("\n") == 1 and err.startswith("skyvis-stream: error:") and message in err
    assert "Traceback" not in err


@pytest.mark.parametrize("text, message", [
    ("", "empty model file"),
    ("\x00\x01garbage", "not a skyvis SVM model"),
    ('{"format": "skyvis-svm-1"}', "not a skyvis SVM model"),
    (None, "line 8: expected 'gamma <positive number>'"),  # the packaged model with a bad gamma
    ("skyvis-svm 1\nfeatures cn0_dbhz\nclasses LOS NLOS\ngamma 1\nbias 0\nscale_mean 40\nscale_std 5\n"
     "support_vectors 1\n1 0\n", None),  # valid: no error
    ("skyvis-svm 1\nfeatures sky_colour\nclasses LOS NLOS\ngamma 1\nbias 0\nscale_mean 40\nscale_std 5\n"
     "support_vectors 1\n1 0\n", "a feature the engine does not compute"),
    ("skyvis-svm 1\nfeatures cn0_dbhz\nclasses cat dog\ngamma 1\nbias 0\nscale_mean 40\nscale_std 5\n"
     "support_vectors 1\n1 0\n", "classes must be LOS and NLOS"),
    # A second 'features' after the scaling would leave the new features without a scale.
    ("skyvis-svm 1\nfeatures cn0_dbhz\nclasses LOS NLOS\ngamma 1\nbias 0\nscale_mean 40\nscale_std 5\n"
     "features cn0_dbhz elevation_deg\nsupport_vectors 1\n1 0 0\n", "line 8: 'features' given twice"),
])
def test_malformed_model_files_give_one_line_and_exit_2(tmp_path, text, message):
    if text is None:
        lines = DEFAULT_SVM_MODEL.read_text().splitlines()
        k = next(i for i, line in enumerate(lines) if line.startswith("gamma"))
        lines[k] = "gamma zero"
        text = "\n".join(lines)
        message = f"line {k + 1}: expected 'gamma <positive number>'"
    path = tmp_path / "model.txt"
    path.write_text(text)
    proc = run_cli(BUNDLED_LOG, "--classifier", "svm", "--svm-model", path, "--format", "summary")
    err = proc.stderr.decode()
    if message is None:
        assert proc.returncode == 0, err
        return
    assert proc.returncode == 2
    assert err.count("\n") == 1 and err.startswith("skyvis-stream: error:") and message in err and str(path) in err


def test_wls_ne_keeps_the_nlos_satellites_unless_the_los_fix_can_be_checked():
    # The bundled log at 35 dB-Hz leaves 7–9 LOS satellites for 7 unknowns: every LOS-only fix
    # has no redundancy or a PDOP above 10, so each keeps the NLOS satellites; allowing any PDOP
    # still keeps those without a redundant measurement (RAIM could not test them).
    strict = list(skyvis.replay(BUNDLED_LOG, mode="wls-ne"))
    loose = list(skyvis.replay(BUNDLED_LOG, mode="wls-ne", wls_ne_max_pdop=1e6))
    assert all(e.solution["nlos_kept"] for e in strict)
    excluded = [e for e in loose if not e.solution["nlos_kept"]]
    assert 0 < len(excluded) < len(loose)
    assert all(e.solution["dof"] >= 1 for e in excluded)
    with pytest.raises(ValueError, match="wls_ne_max_pdop"):
        skyvis.Engine(wls_ne_max_pdop=0.0)


def test_residual_norm_is_the_residual_over_its_epochs_robust_spread():
    # features.hpp: residual_norm = |v| / max(1.4826 · median |v|, 0.5 m) over the epoch's
    # residuals, the median here numpy's (a mutation audit found the even-count median
    # unchecked). Both from the engine's own table, to its full float precision.
    evens = 0
    for e in skyvis.replay(BUNDLED_LOG):
        if not e.fix:
            continue
        res = e.meas["residual_m"].astype(float)
        have = np.isfinite(res)
        evens += have.sum() % 2 == 0
        scale = max(1.4826 * np.median(np.abs(res[have])), 0.5)
        np.testing.assert_allclose(e.meas["residual_norm"][have], np.abs(res[have]) / scale, rtol=1e-5)
    assert evens > 10
