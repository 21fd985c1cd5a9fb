# SPDX-License-Identifier: BSD-3-Clause
"""The Python API refuses what it cannot use with a TypeError / ValueError that names the
argument, instead of a deep numpy or binding error, a silent cast, or a wrong result."""
from __future__ import annotations

import io

import numpy as np
import pytest

import skyvis
import skyvis.skymask as sm
from conftest import BUNDLED_LOG, ROOT
from skyvis.engine import MEASUREMENT_DTYPE
from skyvis.errors import SkyPointSourceError


@pytest.mark.parametrize("kwargs, error, named", [
    (dict(elevation_mask_deg="10"), TypeError, "elevation_mask_deg"),
    (dict(elevation_mask_deg=float("nan")), ValueError, "elevation_mask_deg"),
    (dict(cn0_threshold=None), TypeError, "C/N0 threshold"),
    (dict(systems=None), TypeError, "systems"),
    (dict(max_exclusions=1.7), ValueError, "max_exclusions"),  # refused, not run as 1
    (dict(wls_ne_max_pdop="10"), TypeError, "wls_ne_max_pdop"),
    (dict(raim="yes"), TypeError, "raim"),
    (dict(cn0_thresholds=[(0, 0, 30.0)]), TypeError, "cn0_thresholds"),
    (dict(cn0_thresholds={(0, 0): float("nan")}), ValueError, "cn0_thresholds"),
    (dict(cn0_thresholds={(0, 0): 500.0}), ValueError, "cn0_thresholds"),
    (dict(cn0_thresholds={(99, 99): 30.0}), ValueError, "no signal"),  # it would apply to nothing
    (dict(skymask_window_s="600"), TypeError, "window_s"),
    (dict(skymask_label_margin="1"), TypeError, "label margin"),
    (dict(skymask_params=[1]), TypeError, "skymask_params"),
    (dict(skymask_params="p=3e-5"), TypeError, "skymask_params"),  # not read as the parameters -, 3, 5, =, e
    (dict(skymask_accumulate=[1]), TypeError, "skymask_accumulate"),
    (dict(skymask_window_s=10, skymask_accumulate={"window_s": 5}), ValueError, "skymask_window_s"),  # one window
    (dict(skymask_params={"min_selected": 2**31}), ValueError, "min_selected"),  # beyond a C++ int
])
def test_engine_options(kwargs, error, named):
    with pytest.raises(error, match=named):
        skyvis.Engine(**kwargs)


def test_a_per_signal_threshold_of_a_known_signal_is_taken():
    # GPS L1C/A at 0 dB-Hz: the bundled log's GPS L1 signals are all LOS, the rest unchanged.
    (e,) = [e for e in skyvis.replay(BUNDLED_LOG, cn0_thresholds={(0, 0): 0.0}) if e.fix][:1]
    gps_l1 = (e.meas["gnss_id"] == 0) & (e.meas["sig_id"] == 0)
    assert gps_l1.any() and np.all(e.meas["label"][gps_l1] == 0)


def test_process_measurements_takes_only_its_dtype():
    eng = skyvis.Engine()
    for bad in (np.zeros(3) + 7, np.zeros((2, 2), dtype=MEASUREMENT_DTYPE), [1, 2, 3]):
        with pytest.raises(TypeError, match="MEASUREMENT_DTYPE"):
            eng.process_measurements(2300, 10.0, bad)
    with pytest.raises(ValueError, match="week"):
        eng.process_measurements(-5, 10.0, np.zeros(0, dtype=MEASUREMENT_DTYPE))
    assert eng.stats()["epochs"] == 0


def test_an_epoch_from_elsewhere_has_no_leap_second_of_its_own():
    """Found in review: process_measurements gave leap_s 0 where EpochResult documents None for
    unknown; UTC then takes the IERS table's (18 s in 2026-04)."""
    first = next(iter(skyvis.replay(BUNDLED_LOG)))
    (e,) = skyvis.Engine().process_measurements(first.week, first.tow, first.meas)
    assert e.leap_s is None and not e.leap_s_valid
    assert e.utc_leap_s == 18 and e.time_utc == first.time_utc


@pytest.mark.parametrize("data", ["abc", None, [1, 2], np.zeros(4, np.int16)])
def test_feed_takes_bytes(data):
    with pytest.raises(TypeError, match="feed"):
        skyvis.Engine().feed(data)


@pytest.mark.parametrize("rx", [[1.0, 2.0], [float("nan"), 0.0, 0.0], "abc",
                                [0.0, 0.0, 0.0]])  # the Earth's centre: no horizon (found in review: [])
def test_predict_satellites_needs_a_finite_position(rx):
    with pytest.raises(ValueError, match="rx_ecef_m"):
        skyvis.Engine().predict_satellites(2300, 0.0, rx)


def test_predict_satellites_takes_any_array_of_three():
    eng = skyvis.Engine()
    assert len(eng.predict_satellites(2300, 0.0, np.zeros((1, 3)) + 6.4e6)) == 0  # no ephemerides yet


def test_a_sky_point_source_must_be_callable_and_return_booleans():
    with pytest.raises(TypeError, match="callable"):
        skyvis.Engine().set_sky_point_source(5)
    eng = skyvis.Engine()
    eng.set_sky_point_source(lambda week, tow, rx: ([10.0], [20.0], [0.5]))
    with pytest.raises(SkyPointSourceError, match="los must be boolean") as info:
        for _ in skyvis.replay(BUNDLED_LOG, engine=eng):
            pass
    assert str(info.value).count("sky point source") == 1


def test_replay_checks_its_arguments_at_the_call():
    with pytest.raises(ValueError, match="on_error"):
        skyvis.replay(BUNDLED_LOG, on_error="bogus")  # no next() needed
    with pytest.raises(TypeError, match="binary"):
        skyvis.replay(open(BUNDLED_LOG, encoding="latin-1"))
    with pytest.raises(TypeError, match="nav"):
        skyvis.replay(BUNDLED_LOG, nav=[3])
    # Found in review: these failed only at the first next(), in words that named nothing.
    for kwargs, error, named in ((dict(source=None), TypeError, "source must be a path"),
                                 (dict(source=5), TypeError, "source must be a path"),
                                 (dict(source=bytearray(b"x")), TypeError, "source must be a path"),
                                 (dict(source=BUNDLED_LOG.read_bytes()), TypeError, "the bytes of a log"),
                                 (dict(source=BUNDLED_LOG, engine=5), TypeError, "engine must be"),
                                 (dict(source=BUNDLED_LOG, nav=5), TypeError, "nav must be"),
                                 (dict(source=_Pipe(), prescan=True), ValueError, "prescan reads the input twice")):
        with pytest.raises(error, match=named):
            skyvis.replay(**kwargs)


class _Pipe(io.RawIOBase):
    """A stream that cannot be read twice."""

    def readable(self):
        return True

    def readinto(self, b):
        return 0


def test_navigation_window_centres_and_paths_are_checked():
    """Found in review: a NaN time of week loaded every set (each satellite the day's last)."""
    nav = ROOT.parent / "shared" / "data" / "rinex" / "hk_tst_2019_urban_drive" / "hksc1180.19n"
    if not nav.exists():
        pytest.skip("../shared/data absent")
    eng = skyvis.Engine()
    for centre, error, named in (((2051, float("nan")), ValueError, "time of week"), (("a", "b"), TypeError, "week"),
                                 (5, TypeError, "centre must be"), ((2051, 1e6), ValueError, "time of week"),
                                 ((0, 100.0), ValueError, "centre week")):  # week 0 loaded every set
        with pytest.raises(error, match=named):
            eng.load_rinex_nav(nav, centre=centre)
        with pytest.raises(error, match=named):
            eng.fill_from_rinex_nav(nav, centre)
    with pytest.raises(TypeError, match="is a path"):
        eng.load_rinex_nav(5)
    with pytest.raises(TypeError, match="another skyvis.Engine"):
        eng.copy_ephemerides_from(5)
    assert eng.load_rinex_nav(nav, centre=(2051, 46000.0))["GPS"] > 0


def test_replay_takes_one_navigation_file_as_a_path():
    nav = BUNDLED_LOG.with_suffix(".nav")
    one = [e.solution["lat_deg"] for e in skyvis.replay(BUNDLED_LOG, nav=str(nav), prescan=False) if e.fix]
    listed = [e.solution["lat_deg"] for e in skyvis.replay(BUNDLED_LOG, nav=[nav], prescan=False) if e.fix]
    assert len(one) > 0 and one == listed


def test_estimate_names_the_parameter_out_of_range():
    az, el, los = [10.0, 200.0], [30.0, 40.0], [True, False]
    for kw, named in ((dict(window_deg=float("nan")), "window_deg"), (dict(p=-1.0), "p=-1"),
                      (dict(min_selected=-3), "min_selected")):
        with pytest.raises(ValueError, match=named):
            sm.estimate(az, el, los, **kw)
    with pytest.raises(ValueError, match="together"):  # each alone is fine
        sm.estimate(az, el, los, middle_gap_deg=100.0, large_gap_deg=80.0)
    with pytest.raises(ValueError, match="C=nan"):
        sm.estimate(az, el, los, method="svm", C=float("nan"))


@pytest.mark.parametrize("args, kwargs, error, named", [
    ((None, [1.0], [True]), {}, TypeError, "az_deg"),        # numpy would make None a NaN
    ((["10"], [1.0], [True]), {}, TypeError, "az_deg"),      # ... and "10" a 10.0
    (([True], [1.0], [True]), {}, TypeError, "az_deg"),
    (([10.0], [[1.0], [2.0, 3.0]], [True]), {}, TypeError, "el_deg"),
    (([10.0], [1.0], [1 + 0j]), {}, ValueError, "los"),      # not a label
    (([10.0], [1.0], [True]), dict(info="yes"), TypeError, "info"),
    (([10.0], [1.0], [True]), dict(method="svm", readout=None), TypeError, "readout"),
    (([10.0], [1.0], [True]), dict(min_selected=2**31), ValueError, "min_selected"),
    (([10.0], [1.0], [True]), dict(rectify_iterations=1e20), ValueError, "rectify_iterations"),
    (([10.0], [1.0], [True]), dict(p="3e-5"), ValueError, "p must be a number"),  # not read as text
    (([10.0], [1.0], [True]), dict(min_selected=True), ValueError, "min_selected must be a number"),
])
def test_estimate_names_what_it_cannot_take(args, kwargs, error, named):
    with pytest.raises(error, match=named):
        sm.estimate(*args, **kwargs)


def test_skymask_shapes_and_positions():
    with pytest.raises(ValueError, match="shape"):
        sm.sky_visibility(np.zeros((18, 20)))  # 360 values, but not a skymask
    with pytest.raises(TypeError, match="skymask"):
        sm.sky_visibility(["a"] * 360)
    with pytest.raises(TypeError, match="skymask"):
        sm.sky_visibility(["10"] * 360)  # numpy would read the text as numbers
    acc = sm.Accumulator()
    with pytest.raises(ValueError, match="finite"):
        acc.update_position([float("nan"), 0.0, 0.0])
    with pytest.raises(TypeError, match="t_s"):
        acc.add("5", [1.0], [2.0], [True])
    with pytest.raises(ValueError, match="motion_confirm"):
        sm.Accumulator(motion_confirm=2**40)


def test_svm_refit_without_names_forgets_the_old_ones():
    from skyvis.svm import SVC

    rng = np.random.default_rng(3)
    X = rng.normal(size=(40, 5))
    y = (X[:, 0] > 0).astype(int)
    clf = SVC(C=3.0).fit(X, y, feature_names=["a", "b", "c", "d", "e"])
    clf.fit(X[:, :2], y)
    assert not hasattr(clf, "feature_names_in_")
    again = SVC.from_text(clf.to_text())
    assert np.array_equal(again.predict(X[:, :2]), clf.predict(X[:, :2]))
    with pytest.raises(TypeError, match="C"):
        SVC(C="3").fit(X, y)
    with pytest.raises(ValueError, match="NaN"):
        SVC().fit(X[:3], [0, float("nan"), 1])


def test_nan_geometry_is_refused_not_simulated_as_open_sky(tmp_path):
    from skyvis.sim import scenario as scenario_mod
    from skyvis.sim.city import City

    with pytest.raises(ValueError):
        City.canyon(float("nan"), 40.0, 35.0)
    with pytest.raises(ValueError):
        City.canyon(12.0, float("nan"), 35.0)
    city = City.canyon(12.0, 40.0, 35.0)
    for east, north, h in ((float("nan"), 0.0, 1.5), (0.0, 0.0, float("nan"))):
        with pytest.raises(ValueError, match="finite"):
            city.skymask_enu(east, north, h)
    text = (ROOT / "scenarios" / "deep_canyon.toml").read_text(encoding="utf-8")
    ephemeris = (ROOT / "scenarios" / "../../shared/data/ubx/f9p_sfrbx_only_3h.ubx").resolve()
    assert "../../shared/data/ubx/f9p_sfrbx_only_3h.ubx" in text and "street_width_m = 12" in text
    text = text.replace("../../shared/data/ubx/f9p_sfrbx_only_3h.ubx", str(ephemeris))
    bad = tmp_path / "nan.toml"
    bad.write_text(text.replace("street_width_m = 12", "street_width_m = nan"), encoding="utf-8")
    if not ephemeris.is_file():
        pytest.skip("../shared/data absent")
    with pytest.raises(scenario_mod.ScenarioError, match="street_width_m must be a finite number"):
        scenario_mod.load(bad)


def test_numpy_scalars_and_other_buffers_are_taken():
    # Found in review: the first checks refused what worked before.
    import array
    import mmap

    eng = skyvis.Engine(raim_alpha=np.float32(1e-3), raim=1, cn0_threshold=np.array(30.0),
                        elevation_mask_deg=np.float32(10.0), max_exclusions=np.int64(2))
    assert eng.options["raim_alpha"] == 1e-3
    data = BUNDLED_LOG.read_bytes()
    epochs = len(skyvis.Engine().feed(data))
    assert len(skyvis.Engine().feed(array.array("B", data))) == epochs
    with open(BUNDLED_LOG, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as m:
        assert len(skyvis.Engine().feed(m)) == epochs
    strided = np.zeros(2 * len(data), np.uint8)
    strided[::2] = np.frombuffer(data, np.uint8)
    with pytest.raises(TypeError, match="contiguous"):  # read as if packed, it lost the whole log
        skyvis.Engine().feed(strided[::2])
    for kw in (dict(max_exclusions=10**400), dict(cn0_threshold=10**400)):
        with pytest.raises(ValueError):
            skyvis.Engine(**kw)
    eng.process_measurements(2300, 604800.0, np.zeros(0, dtype=MEASUREMENT_DTYPE))  # the week's end, as the core


def test_a_rinex_replay_says_when_a_navigation_file_is_another_days(tmp_path):
    import subprocess
    import sys

    hk = ROOT.parent / "shared" / "data" / "rinex" / "hk_tst_2019_urban_drive" / "COM3_190428_124409.obs"
    if not hk.is_file():
        pytest.skip("../shared/data absent")
    lines = hk.read_text(encoding="ascii", errors="replace").splitlines(keepends=True)
    end = next(i for i, line in enumerate(lines) if "END OF HEADER" in line)
    starts = [i for i in range(end + 1, len(lines)) if lines[i].startswith(">")]
    cut = tmp_path / "ten.obs"
    cut.write_text("".join(lines[:starts[10]]), encoding="ascii")
    nav = ROOT / "tests" / "data" / "zed_f9p_sfrbx_navpvt_19s.nav"  # 2020, the observations 2019
    eng = skyvis.Engine()
    assert not any(e.fix for e in skyvis.replay(cut, engine=eng, nav=nav))
    assert eng.nav_same_day == {str(nav): False}
    proc = subprocess.run([sys.executable, "-m", "skyvis.cli.stream", str(cut), "--nav", str(nav), "-q"],
                          capture_output=True, timeout=120)
    assert b"holds no ephemeris within a day of the log" in proc.stderr
    assert b"nor in the --nav files" in proc.stderr


@pytest.mark.parametrize(
    "kwargs", [dict(classifier=9), dict(cn0_threshold=float("nan")), dict(cn0_thresholds=[(0, 0, 500.0)])]
)
def test_the_core_engine_refuses_what_its_stages_refuse(kwargs):
    # Straight to the binding, past skyvis.Engine's own checks: a classifier setting the C++
    # stage refuses must not leave an engine that labels with its defaults.
    from skyvis import _core

    _core.Engine()
    with pytest.raises(ValueError, match="refused"):
        _core.Engine(**kwargs)
