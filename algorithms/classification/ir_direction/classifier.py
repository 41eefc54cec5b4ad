"""Step 6 of section 2.3: :class:`MotionDirectionClassifier`, kNN over the two slopes, and its model files.

A model file is data, never pickle: JSON (``format``, ``version``, ``k``,
``scale``, ``feature_names``, ``labels``, the training features ``X`` in m/s
and labels ``y``, and free ``meta``) or npz holding the same as plain arrays
(``meta`` as a JSON string).
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

from algorithms.classification.ir_direction.constants import FEATURE_NAMES, LABELS
from sensors.errors import InputError
from sensors.validation import dumps_strict

MODEL_FORMAT = "depthfusion.ir_direction.knn"
"""The ``format`` tag of a model file."""

MODEL_VERSION = 1
"""The ``version`` of the model files written."""

DISSERTATION_KS = (1, 3, 5)
"""The neighbour counts of the dissertation's Tables 2-3."""

DEFAULT_K = 5
"""Neighbours of the kNN (of :data:`DISSERTATION_KS`, 5 did best)."""


class MotionDirectionClassifier:
    """kNN over the two slope features (scikit-learn ``KNeighborsClassifier``).

    ``k`` neighbours (1, 3 or 5 in the dissertation), uniform votes,
    Euclidean distance. With ``scale=True`` (default) each feature is first
    standardised by the training set's mean and standard deviation
    (scikit-learn ``StandardScaler``): the x-t slopes spread less than the
    y-t slopes, and unscaled distances would let the y-t slope dominate;
    ``scale=False`` is the dissertation's plain kNN on the raw slopes (m/s).
    ``meta`` is free JSON-able data stored with the model (e.g. the pipeline
    parameters and the training seed). Models are saved as JSON or npz --
    never pickle.
    """

    FAST_BELOW = 16
    """Batches smaller than this go through :meth:`predict_fast`."""

    def __init__(self, k: int = DEFAULT_K, scale: bool = True, meta: dict | None = None):
        self.k = int(k)
        self.scale = bool(scale)
        self.meta = dict(meta or {})
        self._knn = None
        self.X_: np.ndarray | None = None
        self.y_: np.ndarray | None = None

    def fit(self, X, y) -> "MotionDirectionClassifier":
        """Fit on features ``X`` (``(n, 2)``, m/s) and labels ``y`` (names of :data:`LABELS`)."""
        from sklearn.neighbors import KDTree, KNeighborsClassifier
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        X = np.asarray(X, dtype=float).reshape(-1, 2)
        y = np.asarray([str(v) for v in y])
        if len(X) != len(y) or len(X) < self.k:
            raise ValueError(f"need at least k={self.k} training samples with one label each, got {len(X)} and {len(y)}")
        bad = sorted(set(y) - set(LABELS))
        if bad:
            raise ValueError(f"unknown label {bad[0]!r}; labels are {', '.join(LABELS)}")
        self.X_, self.y_ = X, y
        knn = KNeighborsClassifier(n_neighbors=self.k)
        self._knn = (make_pipeline(StandardScaler(), knn) if self.scale else knn).fit(X, y)
        # the streaming path: the same neighbours from a KD-tree, without sklearn's per-call overhead
        if self.scale:
            sc = self._knn[0]
            self._mu, self._sd = sc.mean_.copy(), sc.scale_.copy()
        else:
            self._mu, self._sd = np.zeros(2), np.ones(2)
        self._tree = KDTree((X - self._mu) / self._sd)
        self._codes = np.searchsorted(self.classes_, y)
        return self

    @property
    def classes_(self) -> np.ndarray:
        """The class names, sorted (scikit-learn's order)."""
        return self._knn.classes_

    def predict(self, X) -> np.ndarray:
        """Labels of ``(n, 2)`` features (m/s); one batched call (empty input -> empty).
        Small batches (the streaming path) use :meth:`predict_fast`."""
        if self._knn is None:
            raise RuntimeError("MotionDirectionClassifier is not fitted")
        X = np.asarray(X, dtype=float).reshape(-1, 2)
        if len(X) == 0:
            return np.zeros(0, dtype=self.y_.dtype)
        if len(X) < self.FAST_BELOW:
            return self.predict_fast(X)
        return self._knn.predict(X)

    def predict_fast(self, X) -> np.ndarray:
        """The same labels as scikit-learn's ``predict`` (same scaling, same
        neighbours, ties going to the first class in sorted order), from a
        ``KDTree`` query: ~0.1 ms instead of ~1 ms per call."""
        X = (np.asarray(X, dtype=float).reshape(-1, 2) - self._mu) / self._sd
        ind = self._tree.query(X, k=self.k, return_distance=False)
        votes = self._codes[ind]
        n = len(self.classes_)
        counts = np.zeros((len(X), n), dtype=int)
        np.add.at(counts, (np.repeat(np.arange(len(X)), self.k), votes.ravel()), 1)
        return self.classes_[counts.argmax(axis=1)]

    def score(self, X, y) -> float:
        """Fraction of ``X`` labelled ``y``."""
        return float(np.mean(self.predict(X) == np.asarray(y)))

    # --- persistence (data only) ---
    def to_dict(self) -> dict:
        """The JSON model (see the module docstring)."""
        if self.X_ is None:
            raise RuntimeError("MotionDirectionClassifier is not fitted")
        return {
            "format": MODEL_FORMAT,
            "version": MODEL_VERSION,
            "k": self.k,
            "scale": self.scale,
            "feature_names": list(FEATURE_NAMES),
            "labels": list(LABELS),
            "X": self.X_.tolist(),
            "y": self.y_.tolist(),
            "meta": self.meta,
        }

    def save(self, path: str | Path) -> Path:
        """Write the model atomically: ``.npz`` as numpy arrays (no object
        arrays), anything else as JSON."""
        from sensors.atomic import atomic_write_bytes, atomic_write_text

        path = Path(path)
        d = self.to_dict()                # raises if not fitted
        if path.suffix == ".npz":
            buf = io.BytesIO()
            np.savez(buf, format=np.array(MODEL_FORMAT), version=np.array(MODEL_VERSION), k=np.array(self.k),
                     scale=np.array(self.scale), X=self.X_, y=self.y_.astype(str),
                     meta=np.array(dumps_strict(self.meta, sort_keys=True)))
            atomic_write_bytes(path, buf.getvalue())
        else:
            atomic_write_text(path, dumps_strict(d, indent=1, sort_keys=True) + "\n")
        os.chmod(path, 0o644)          # a data file, readable like any other (mkstemp makes it 0600)
        return path

    @classmethod
    def from_dict(cls, d: dict, where: str = "model") -> "MotionDirectionClassifier":
        """The fitted classifier of a model dict; a malformed one -> :class:`InputError` naming ``where``."""
        if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
            raise InputError(where, "format", f"not a depthfusion motion-direction model (expected format {MODEL_FORMAT!r})")
        try:
            k = int(d["k"])
            scale = bool(d.get("scale", False))
            X = np.asarray(d["X"], dtype=float)
            y = [str(v) for v in d["y"]]
            meta = d.get("meta") or {}
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise InputError(where, None, f"malformed model file ({exc})") from None
        if not isinstance(meta, dict):
            raise InputError(where, "meta", f"expected an object, got {type(meta).__name__}")
        if X.ndim != 2 or X.shape[1] != 2 or len(X) != len(y) or len(X) < k or k < 1 or not np.all(np.isfinite(X)):
            raise InputError(where, "X", "expected an (n, 2) finite feature array with n >= k and one label per row")
        try:
            return cls(k=k, scale=scale, meta=meta).fit(X, y)
        except ValueError as exc:
            raise InputError(where, "y", str(exc)) from None

    @classmethod
    def load(cls, path: str | Path) -> "MotionDirectionClassifier":
        """Read a model written by :meth:`save`; a missing or bad file -> :class:`InputError`."""
        path = Path(path)
        if not path.is_file():
            raise InputError(str(path), None, "model file not found")
        d = _read_npz(path) if path.suffix == ".npz" else _read_json(path)
        return cls.from_dict(d, str(path))


def _read_npz(path: Path) -> dict:
    """The model dict of an npz model file (plain arrays only, ``allow_pickle=False``)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return {
                "format": str(z["format"]),
                "k": int(z["k"]),
                "scale": bool(z["scale"]) if "scale" in z.files else False,
                "X": z["X"],
                "y": [str(v) for v in z["y"]],
                "meta": json.loads(str(z["meta"])),
            }
    except Exception as exc:  # zip errors, missing arrays, object arrays ...
        raise InputError(str(path), None, f"not a readable npz model ({type(exc).__name__}: {exc})") from None


def _read_json(path: Path) -> dict:
    """The model dict of a JSON model file."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(str(path), None, f"not a JSON model ({exc})") from None
