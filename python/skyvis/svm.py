# SPDX-License-Identifier: BSD-3-Clause
"""RBF-kernel support vector classifier in the scikit-learn shape, trained by the C++ core's SMO.

    from skyvis.svm import SVC
    clf = SVC(C=1.0, gamma="scale").fit(X, y)       # X: (n, d) features, y: any two labels
    clf.predict(X_new); clf.decision_function(X_new)
    clf.save("los_svm.txt"); clf = SVC.load("los_svm.txt")

Standardisation: with ``standardize=True`` (default) every feature is centred and divided by its
population standard deviation (as sklearn's ``StandardScaler``) before the kernel, and
``gamma="scale"`` is computed on the *standardised* features, i.e. ``1 / (n_features *
Xs.var())`` (= 1 / n_features unless a feature is constant). With ``standardize=False`` the
model is exactly sklearn's ``SVC(kernel="rbf", C=C, gamma=gamma)``: decision values agree up to
the solvers' stopping tolerance (``tol``, 1e-3 in both).

The decision is positive for ``classes_[1]`` (sklearn's convention). Capacities are compile-time
(``skyvis._core.MAX_SVM_POINTS``, ``MAX_SVM_FEATURES``, ``MAX_SUPPORT_VECTORS``).

Files are the engine's model format (``skyvis-svm 1``, include/skyvis/classify/svm_model_file.hpp),
read back by the engine's own C++ parser, so a model saved here is what ``skyvis-stream
--classifier svm --svm-model FILE`` runs. For the engine, ``feature_names`` (``fit(...,
feature_names=[...])``) must be names of ``skyvis._core.CLASSIFIER_FEATURES`` and the classes
"LOS" and "NLOS". A model file holds at most ``MAX_SUPPORT_VECTORS`` support vectors (what the
engine loads); training may produce up to ``MAX_SVM_POINTS``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from skyvis import _args, _core

_HEADER = "skyvis-svm 1"


class SVC:
    """Two-class C-SVC with the RBF kernel ``K(a, b) = exp(-gamma |a - b|^2)``."""

    def __init__(
        self,
        C: float = 1.0,
        gamma: str | float = "scale",
        standardize: bool = True,
        tol: float = 1e-3,
        max_iter: int = 1_000_000,
    ) -> None:
        self.C = C
        self.gamma = gamma
        self.standardize = standardize
        self.tol = tol
        self.max_iter = max_iter

    # ---- training -------------------------------------------------------------------------
    def fit(self, X: Any, y: Any, feature_names: Any = None) -> SVC:
        """Train on rows X with labels y; ``feature_names`` (one token per column) are saved
        with the model."""
        X = _as_rows(X, "X")
        y = np.asarray(y)
        if y.ndim != 1 or y.shape[0] != X.shape[0]:
            raise ValueError(f"y must be 1-D with one label per row of X: got shape {y.shape} for X {X.shape}")
        if y.dtype.kind in "fc" and not np.all(np.isfinite(y)):
            raise ValueError("y contains NaN or infinite labels")
        classes = np.unique(y)
        if classes.size != 2:
            raise ValueError(f"SVC needs exactly two classes in y, got {classes.size}: {classes[:5].tolist()}")
        n, d = X.shape
        if n > _core.MAX_SVM_POINTS:
            raise ValueError(f"{n} training points exceed SKYVIS_MAX_SVM_POINTS = {_core.MAX_SVM_POINTS}")
        if d > _core.MAX_SVM_FEATURES:
            raise ValueError(f"{d} features exceed SKYVIS_MAX_SVM_FEATURES = {_core.MAX_SVM_FEATURES}")
        _args.real("C", self.C, 0.0, lo_open=True)
        gamma = self._gamma_value(X)
        y_pm = np.where(y == classes[1], 1, -1).astype(np.int8)
        tol = _args.real("tol", self.tol, 0.0, lo_open=True)
        max_iter = _args.whole("max_iter", self.max_iter, 1, 2**31 - 1)
        m = _core.svm_fit(X, y_pm, float(self.C), gamma, bool(self.standardize), tol, max_iter)
        if feature_names is not None:
            names = [str(f) for f in feature_names]
            if len(names) != d or any(not f or any(c.isspace() for c in f) for f in names):
                raise ValueError(f"feature_names must be {d} names without spaces, got {feature_names!r}")
            self.feature_names_in_ = np.asarray(names, dtype=object)
        elif hasattr(self, "feature_names_in_"):  # a refit without names: the old ones no longer apply
            del self.feature_names_in_
        self.classes_ = classes
        self.n_features_in_ = d
        self._gamma = float(m["gamma"])
        self.scale_mean_ = np.asarray(m["scale_mean"], np.float32)
        self.scale_std_ = np.asarray(m["scale_std"], np.float32)
        self.intercept_ = np.array([m["bias"]], np.float32)
        self.dual_coef_ = np.asarray(m["dual_coef"], np.float32)[None, :]
        self._sv_std = np.asarray(m["support_vectors"], np.float32)
        self.support_ = np.asarray(m["support"], np.int32)
        self.n_iter_ = int(m["iterations"])
        self.converged_ = bool(m["converged"])
        return self

    def _gamma_value(self, X: np.ndarray) -> float:
        if isinstance(self.gamma, str):
            if self.gamma not in ("scale", "auto"):
                raise ValueError(f"gamma must be 'scale', 'auto' or a positive number, got {self.gamma!r}")
            if self.gamma == "auto":
                return 1.0 / X.shape[1]
            Xd = X.astype(np.float64)
            if self.standardize:
                sd = Xd.std(axis=0)
                Xd = (Xd - Xd.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
            var = Xd.var()
            return 1.0 / (X.shape[1] * var) if var > 0 else 1.0
        g = _args.real("gamma", self.gamma, 0.0, lo_open=True)
        return g

    # ---- inference ------------------------------------------------------------------------
    def decision_function(self, X: Any) -> np.ndarray:
        self._check_fitted()
        X = _as_rows(X, "X")
        if X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {X.shape[1]} features, the model was fitted with {self.n_features_in_}")
        return _core.svm_decision(self.scale_mean_, self.scale_std_, self._gamma, float(self.intercept_[0]),
                                  self._sv_std, self.dual_coef_[0], X)

    def predict(self, X: Any) -> np.ndarray:
        return np.where(self.decision_function(X) > 0, self.classes_[1], self.classes_[0])

    @property
    def n_support_(self) -> np.ndarray:
        """Support vectors per class, in the order of ``classes_`` (as sklearn)."""
        self._check_fitted()
        pos = int(np.count_nonzero(self.dual_coef_[0] > 0))
        return np.array([self.dual_coef_.shape[1] - pos, pos], np.int32)

    @property
    def support_vectors_(self) -> np.ndarray:
        """Support vectors in the original (unstandardised) feature units."""
        self._check_fitted()
        return self._sv_std * self.scale_std_ + self.scale_mean_

    def _check_fitted(self) -> None:
        if not hasattr(self, "classes_"):
            raise ValueError("this SVC is not fitted yet: call fit(X, y) or SVC.load(path)")

    # ---- persistence ----------------------------------------------------------------------
    def to_text(self) -> str:
        """The model in the engine's text format."""
        self._check_fitted()
        names = getattr(self, "feature_names_in_", None)
        if names is None:
            names = [f"x{k}" for k in range(self.n_features_in_)]
        classes = [str(c) for c in self.classes_]
        if any(not c or any(ch.isspace() for ch in c) for c in classes):
            raise ValueError(f"class labels must be tokens without spaces to be saved, got {classes!r}")

        def row(v) -> str:
            return " ".join(repr(float(x)) for x in v)

        lines = [_HEADER,
                 f"features {' '.join(str(n) for n in names)}",
                 f"classes {' '.join(classes)}",
                 f"C {float(self.C)!r}",
                 f"gamma {self._gamma!r}",
                 f"bias {float(self.intercept_[0])!r}",
                 f"scale_mean {row(self.scale_mean_)}",
                 f"scale_std {row(self.scale_std_)}",
                 f"support_vectors {self.dual_coef_.shape[1]}"]
        lines += [row([c, *z]) for c, z in zip(self.dual_coef_[0], self._sv_std)]
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_text())

    @classmethod
    def load(cls, path: str | Path) -> SVC:
        """Reads a model file; ValueError (with the file and line) when it is not one."""
        try:
            text = Path(path).read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise ValueError(f"{path}: cannot read the model: {e}") from e
        try:
            return cls.from_text(text)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from e

    @classmethod
    def from_text(cls, text: str) -> SVC:
        doc = _core.svm_parse(text)
        clf = cls(C=float(doc["C"]) or 1.0, gamma=float(doc["gamma"]))
        labels = list(doc["classes"])
        clf.classes_ = np.asarray([int(c) for c in labels]) if all(_is_int(c) for c in labels) else np.asarray(labels)
        clf.feature_names_in_ = np.asarray(doc["features"], dtype=object)
        clf.n_features_in_ = len(doc["features"])
        clf._gamma = float(doc["gamma"])
        clf.intercept_ = np.array([doc["bias"]], np.float32)
        clf.scale_mean_ = np.asarray(doc["scale_mean"], np.float32)
        clf.scale_std_ = np.asarray(doc["scale_std"], np.float32)
        clf.standardize = bool(np.any(clf.scale_mean_ != 0) or np.any(clf.scale_std_ != 1))
        clf._sv_std = np.asarray(doc["support_vectors"], np.float32).reshape(-1, clf.n_features_in_)
        clf.dual_coef_ = np.asarray(doc["dual_coef"], np.float32)[None, :]
        clf.support_ = np.full(clf.dual_coef_.shape[1], -1, np.int32)  # training rows are not stored
        return clf


def _is_int(s: str) -> bool:
    try:
        int(s)
        return True
    except ValueError:
        return False


def _as_rows(X: Any, name: str) -> np.ndarray:
    raw = np.asarray(X)
    if raw.dtype.kind not in "biuf":  # text ("1") would be read as a number, booleans are 0/1
        raise TypeError(f"{name} must hold numbers, not {raw.dtype} values")
    X = raw.astype(np.float32)
    if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array (n_samples, n_features), got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return np.ascontiguousarray(X)
