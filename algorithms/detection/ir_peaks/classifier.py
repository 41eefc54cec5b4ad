"""Section 2.4: the SVM telling true-motion peaks from noise peaks, with its operating point and model file.

:class:`PeakClassifier` is a scikit-learn ``Pipeline(StandardScaler, SVC)``
over the four features of :mod:`algorithms.detection.ir_peaks.features`; how
its hyper-parameters and threshold are chosen is
:mod:`algorithms.detection.ir_peaks.selection`. Model files are ``.npz``
(arrays + JSON), never pickle.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from algorithms.detection.ir_peaks.extraction import Peaks
from algorithms.detection.ir_peaks.features import FEATURE_NAMES, FEATURE_PARAM_KEYS, peak_features
from sensors.errors import InputError
from sensors.validation import dumps_strict


class PeakClassifier:
    """An SVM telling true-motion peaks (1) from noise peaks (0).

    A scikit-learn ``Pipeline(StandardScaler, SVC)``. ``kernel`` ``"rbf"`` or
    ``"linear"``, ``C`` and ``gamma`` as in :class:`sklearn.svm.SVC`;
    ``class_weight`` ``"balanced"`` or ``None``. ``threshold`` is the operating
    point: a peak is predicted true iff the SVM's ``decision_function`` exceeds
    it (0 = the SVM's own boundary; :func:`select_threshold` chooses one from
    cross-validated decisions). ``feature_params`` (keyword arguments of
    :func:`peak_features`) travel with the model so :meth:`predict_peaks`
    featurises peaks the way the model was trained.

    Persistence (never pickle): :meth:`save` writes an ``.npz`` holding the
    training set and the parameters (threshold and feature parameters
    included) as JSON; :meth:`load` refits on it. libsvm training is
    deterministic (no ``probability=True``, no random state used), so the
    reloaded model makes identical predictions.
    """

    FORMAT = "depthfusion.peak_svm/2"
    _READS = ("depthfusion.peak_svm/1", "depthfusion.peak_svm/2")

    def __init__(self, kernel: str = "rbf", C: float = 1.0, gamma: str | float = "scale",
                 class_weight: str | None = None, threshold: float = 0.0, feature_params: dict | None = None):
        if kernel not in ("rbf", "linear"):
            raise InputError("PeakClassifier", "kernel", f"expected 'rbf' or 'linear', got {kernel!r}")
        if class_weight not in (None, "balanced"):
            raise InputError("PeakClassifier", "class_weight", f"expected None or 'balanced', got {class_weight!r}")
        fp = dict(feature_params or {})
        unknown = set(fp) - set(FEATURE_PARAM_KEYS)
        if unknown:
            raise InputError("PeakClassifier", "feature_params",
                             f"unknown keys {sorted(unknown)}; expected {FEATURE_PARAM_KEYS}")
        if not np.isfinite(float(threshold)):
            raise InputError("PeakClassifier", "threshold", f"expected a finite number, got {threshold}")
        self.kernel = kernel
        self.C = float(C)
        self.gamma = gamma
        self.class_weight = class_weight
        self.threshold = float(threshold)
        self.feature_params = fp
        self.pipeline_ = None
        self.X_ = None
        self.y_ = None

    def _make(self):
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler
        from sklearn.svm import SVC

        return make_pipeline(StandardScaler(), SVC(kernel=self.kernel, C=self.C, gamma=self.gamma,
                                                   class_weight=self.class_weight))

    def fit(self, X, y) -> "PeakClassifier":
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=int)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES) or len(X) != len(y):
            raise InputError("PeakClassifier.fit", "X", f"expected (N, {len(FEATURE_NAMES)}) features and N labels")
        self.X_, self.y_ = X, y
        if len(np.unique(y)) < 2:
            self.pipeline_ = None          # one class only: predict it
        else:
            self.pipeline_ = self._make().fit(X, y)
        return self

    def decision_function(self, X) -> np.ndarray:
        """Signed distance to the SVM boundary (positive: true-motion side). A
        one-class model returns +1 / -1 for its class."""
        if self.X_ is None:
            raise RuntimeError("PeakClassifier is not fitted")
        X = np.asarray(X, dtype=float).reshape(-1, len(FEATURE_NAMES))
        if self.pipeline_ is None:
            only = int(self.y_[0]) if len(self.y_) else 0
            return np.full(len(X), 1.0 if only == 1 else -1.0)
        if len(X) == 0:
            return np.zeros(0)
        return self.pipeline_.decision_function(X)

    def predict(self, X) -> np.ndarray:
        if self.X_ is None:
            raise RuntimeError("PeakClassifier is not fitted")
        X = np.asarray(X, dtype=float).reshape(-1, len(FEATURE_NAMES))
        if self.pipeline_ is None:
            return np.full(len(X), int(self.y_[0]) if len(self.y_) else 0, dtype=int)
        return (self.decision_function(X) > self.threshold).astype(int)

    def features(self, peaks: Peaks) -> np.ndarray:
        """:func:`peak_features` with this model's ``feature_params``."""
        return peak_features(peaks, **self.feature_params)

    def predict_peaks(self, peaks: Peaks) -> np.ndarray:
        """0/1 for every peak of ``peaks`` (featurised with ``feature_params``)."""
        return self.predict(self.features(peaks))

    def params(self) -> dict:
        return {"kernel": self.kernel, "C": self.C, "gamma": self.gamma, "class_weight": self.class_weight,
                "threshold": self.threshold, "feature_params": self.feature_params,
                "features": list(FEATURE_NAMES), "format": self.FORMAT}

    def save(self, path: str | Path) -> None:
        if self.X_ is None:
            raise RuntimeError("PeakClassifier is not fitted")
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, X=self.X_, y=self.y_, params=np.array(dumps_strict(self.params())))
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> "PeakClassifier":
        try:
            with np.load(path, allow_pickle=False) as z:
                params = json.loads(str(z["params"]))
                X, y = z["X"], z["y"]
        except (OSError, KeyError, ValueError) as exc:
            raise InputError(str(path), None, f"not a peak-classifier model file ({exc})") from None
        if params.get("format") not in cls._READS:
            raise InputError(str(path), "params.format", f"expected one of {cls._READS}")
        # format 1 had no threshold/feature parameters: the SVM boundary and the text's plain neighbourhood
        legacy = {"sensor_reach": 1, "range_gate_m": None, "same_sign": False, "max_speed_mps": None}
        clf = cls(kernel=params["kernel"], C=params["C"], gamma=params["gamma"], class_weight=params["class_weight"],
                  threshold=params.get("threshold", 0.0),
                  feature_params=params.get("feature_params", legacy))
        return clf.fit(X, y)
