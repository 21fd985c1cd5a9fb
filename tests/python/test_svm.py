# SPDX-License-Identifier: BSD-3-Clause
"""skyvis.svm.SVC (C++ SMO) against scikit-learn's SVC(kernel="rbf") on the same data and gamma."""
from __future__ import annotations

import numpy as np
import pytest

from skyvis import _core
from skyvis.svm import SVC

sklearn = pytest.importorskip("sklearn")
from sklearn import datasets  # noqa: E402
from sklearn.svm import SVC as SkSVC  # noqa: E402


def _cn0_elevation(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """LOS at higher C/N0 [dBHz] and elevation [deg] than NLOS, overlapping."""
    rng = np.random.default_rng(seed)
    los = rng.random(n) < 0.6
    elevation_deg = np.where(los, rng.uniform(15, 85, n), rng.uniform(5, 60, n))
    cn0_dbhz = np.where(los, 30 + 0.2 * elevation_deg, 24 + 0.1 * elevation_deg) + rng.normal(0, 3, n)
    return np.column_stack([cn0_dbhz, elevation_deg]), np.where(los, "LOS", "NLOS")


def _blobs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    X, c = datasets.make_blobs(n_samples=n, centers=4, n_features=3, cluster_std=1.5, random_state=seed)
    return X, (c % 2)  # two blobs per class


DATASETS = {
    "moons": lambda: datasets.make_moons(n_samples=200, noise=0.2, random_state=0),
    "circles": lambda: datasets.make_circles(n_samples=300, noise=0.1, factor=0.5, random_state=1),
    "blobs": lambda: _blobs(400, 2),
    "cn0_elevation": lambda: _cn0_elevation(300, 3),
}


def _standardised(X: np.ndarray) -> np.ndarray:
    X = X.astype(np.float32).astype(np.float64)
    return (X - X.mean(axis=0)) / X.std(axis=0)


@pytest.mark.parametrize("name", sorted(DATASETS))
@pytest.mark.parametrize("C", [1.0, 10.0])
def test_matches_sklearn(name: str, C: float) -> None:
    X, y = DATASETS[name]()
    Xs = _standardised(X)
    ours = SVC(C=C, gamma="scale", standardize=False).fit(Xs, y)
    ref = SkSVC(kernel="rbf", C=C, gamma="scale").fit(Xs.astype(np.float32).astype(np.float64), y)
    assert ours.converged_
    assert ours._gamma == pytest.approx(1.0 / (Xs.shape[1] * Xs.var()), rel=1e-6)
    assert list(ours.classes_) == list(ref.classes_)
    rng = np.random.default_rng(9)
    probe = np.vstack([Xs, Xs + rng.normal(0, 0.3, Xs.shape)])
    d_ours = ours.decision_function(probe)
    d_ref = ref.decision_function(probe)
    scale = np.max(np.abs(d_ref))
    assert np.max(np.abs(d_ours - d_ref)) < 1e-2 * scale
    differ = ours.predict(probe) != ref.predict(probe)
    assert np.all(np.abs(d_ref[differ]) < 1e-3)
    n_ours, n_ref = ours.n_support_.sum(), ref.n_support_.sum()
    assert abs(int(n_ours) - int(n_ref)) <= max(3, 0.05 * n_ref)
    # per class, in classes_ order (the sum alone passed with the classes swapped)
    assert np.all(np.abs(ours.n_support_.astype(int) - ref.n_support_.astype(int)) <= max(3, 0.05 * n_ref))
    assert ours.intercept_[0] == pytest.approx(ref.intercept_[0], abs=1e-2 * scale)


@pytest.mark.parametrize("name", sorted(DATASETS))
@pytest.mark.parametrize("C", [1.0, 10.0])
def test_decision_values_agree_with_sklearn_to_1e3(name: str, C: float) -> None:
    # Both solvers stop at their own tolerance (1e-3 by default, which alone allows differences
    # of that order); solved tighter, the two optima agree to far better than 1e-3.
    X, y = DATASETS[name]()
    Xs = _standardised(X)
    ours = SVC(C=C, gamma="scale", standardize=False, tol=1e-6).fit(Xs, y)
    ref = SkSVC(kernel="rbf", C=C, gamma="scale", tol=1e-6).fit(Xs.astype(np.float32).astype(np.float64), y)
    assert ours.converged_
    assert np.max(np.abs(ours.decision_function(Xs) - ref.decision_function(Xs))) < 1e-3


@pytest.mark.parametrize("name", sorted(DATASETS))
def test_standardize_equals_sklearn_on_standardised_data(name: str) -> None:
    X, y = DATASETS[name]()
    ours = SVC(C=1.0).fit(X, y)  # standardises internally; gamma="scale" on standardised data
    ref = SkSVC(kernel="rbf", C=1.0, gamma="scale").fit(_standardised(X), y)
    d_ours = ours.decision_function(X)
    d_ref = ref.decision_function(_standardised(X))
    assert np.max(np.abs(d_ours - d_ref)) < 1e-2 * np.max(np.abs(d_ref))
    np.testing.assert_allclose(ours.support_vectors_, X[ours.support_], rtol=1e-4, atol=1e-4)


def test_fixed_gamma_and_accuracy() -> None:
    X, y = _cn0_elevation(300, 4)
    clf = SVC(C=1.0, gamma=0.5).fit(X, y)
    assert clf._gamma == 0.5
    assert np.mean(clf.predict(X) == y) > 0.8
    assert set(np.unique(clf.predict(X))) <= {"LOS", "NLOS"}


def test_save_load_round_trip(tmp_path) -> None:
    X, y = DATASETS["moons"]()
    clf = SVC(C=3.0).fit(X, y)
    path = tmp_path / "svm.json"
    clf.save(path)
    back = SVC.load(path)
    np.testing.assert_array_equal(back.decision_function(X), clf.decision_function(X))
    np.testing.assert_array_equal(back.predict(X), clf.predict(X))
    np.testing.assert_array_equal(back.n_support_, clf.n_support_)
    np.testing.assert_array_equal(back.classes_, clf.classes_)


def test_load_rejects_other_files(tmp_path) -> None:
    path = tmp_path / "x.json"
    path.write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="not a skyvis SVM model"):
        SVC.load(path)


def test_errors() -> None:
    X, y = DATASETS["moons"]()
    with pytest.raises(ValueError, match="exactly two classes"):
        SVC().fit(X, np.zeros(len(X)))
    with pytest.raises(ValueError, match="exactly two classes"):
        SVC().fit(X, np.arange(len(X)) % 3)
    with pytest.raises(ValueError, match="2-D"):
        SVC().fit(X[:, 0], y)
    with pytest.raises(ValueError, match="one label per row"):
        SVC().fit(X, y[:-1])
    with pytest.raises(ValueError, match="NaN"):
        SVC().fit(np.where(np.arange(X.size).reshape(X.shape) == 3, np.nan, X), y)
    with pytest.raises(ValueError, match="C must be"):
        SVC(C=0).fit(X, y)
    with pytest.raises(ValueError, match="gamma must be"):
        SVC(gamma="wide").fit(X, y)
    with pytest.raises(ValueError, match="gamma must be"):
        SVC(gamma=-1.0).fit(X, y)
    with pytest.raises(ValueError, match="not fitted"):
        SVC().predict(X)
    clf = SVC().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        clf.decision_function(np.ones((3, 3)))


def test_capacities() -> None:
    rng = np.random.default_rng(5)
    n = _core.MAX_SVM_POINTS + 1
    with pytest.raises(ValueError, match="SKYVIS_MAX_SVM_POINTS"):
        SVC().fit(rng.normal(size=(n, 2)), np.arange(n) % 2)
    d = _core.MAX_SVM_FEATURES + 1
    with pytest.raises(ValueError, match="SKYVIS_MAX_SVM_FEATURES"):
        SVC().fit(rng.normal(size=(20, d)), np.arange(20) % 2)
    # Random labels: nearly every point is a support vector. Training holds them all; a model
    # file (what the engine loads) holds at most MAX_SUPPORT_VECTORS.
    n = _core.MAX_SVM_POINTS
    clf = SVC().fit(rng.normal(size=(n, 2)), rng.integers(0, 2, n))
    assert clf.dual_coef_.shape[1] > _core.MAX_SUPPORT_VECTORS
    with pytest.raises(ValueError, match="SKYVIS_MAX_SUPPORT_VECTORS"):
        SVC.from_text(clf.to_text())


def test_text_features_are_refused() -> None:
    """Found in review: fit() read ["1", "2"] rows as numbers, where skyvis.skymask refuses text."""
    with pytest.raises(TypeError, match="numbers"):
        SVC().fit([["1", "2"], ["3", "4"]], [0, 1])
    with pytest.raises(TypeError, match="numbers"):
        SVC().fit(np.array([[1, 2], [3, 4]], dtype=object), [0, 1])
    SVC().fit(np.array([[1, 2], [3, 4]], dtype=np.int16), [0, 1])  # integers are numbers
