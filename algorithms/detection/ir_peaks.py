"""Section 2.4: sliding-window peak extraction and the SVM true/noise peak classifier.

Pipeline (the *Algorithm* box of section 2.4.3), per IR sensor:

1. slide a window of ``n`` readings over the sensor's stream with an overlap
   of ``n - 1`` (one window per reading, vectorised with
   :func:`numpy.lib.stride_tricks.sliding_window_view`);
2. drop readings outside ``[min_range_m, max_range_m]`` (NaN too);
3. if the standard deviation of what is left is below ``std_threshold_m``
   the window is kept and represented by the *histogram mode*: the readings
   are binned on a fixed grid of ``bin_width_m`` and the mean of the readings
   in the fullest bin is the window's value; otherwise the window is
   discarded. A window whose readings are (mostly) *beyond* ``max_range_m``
   -- an empty beam, the background "at a much farther distance" of Fig. 10 --
   is kept with the value ``max_range_m`` (``no_return_as_max=True``), so a
   person stepping into an empty beam still produces a gradient;
4. the gradient of the kept values over time (m/s) between consecutive kept
   windows, placed at the midpoint of their centre times;
5. a *peak* where ``|gradient| > peak_threshold_mps``. Consecutive flagged
   gradients of the same sign (one depth step seen across several windows)
   are merged into one peak at the steepest of them.

A peak's ``range_m`` is the *near* side of its depth step (the object's
range, whichever direction the step goes); its ``gradient_mps`` is signed
(negative: something appeared in the beam; positive: it left).

Features (section 2.4.3, four per peak) over the *corroborating* peaks of
the neighbouring sensors ``i - reach .. i + reach`` within ``+-time_window_s``:
the number of those peaks (the peak itself excluded), the standard deviation
of their ranges, the mean spacing between time-consecutive peaks in the
(lateral, range) plane, and the sum of squared residuals of a least-squares
line ``range = a + b lateral`` through them (the peak itself included in the
last three).

Refinements of the text's neighbourhood (documented, each switchable off in
:func:`peak_features`; with ``sensor_reach=1, range_gate_m=None,
same_sign=False, max_speed_mps=None`` the plain neighbourhood is recovered):

* **range gate** -- only neighbours whose range is within ``range_gate_m`` of
  the peak's count. The text's argument is that a true peak is corroborated by
  "peaks at similar range values" on the neighbouring sensors; a burst of
  wrong readings while the person passes nearby would otherwise inherit the
  person's peaks as neighbours;
* **signed gradient** -- on the *other* sensors only peaks with the same sign
  (a body *entering* beam ``i`` is corroborated by it entering beam ``i +- 1``,
  not by it leaving); on the peak's own sensor both signs count (its own
  enter/leave pair, "or even i" in the text);
* **x-t consistency** -- a neighbour on a sensor ``dx`` away must lie at least
  ``dx / max_speed_mps - crossing_slack_s`` away in time: one walking person
  cannot cross two beams 0.4 m apart in 0.1 s, whereas the flat far wall's
  noise and coincident bursts can show up on several sensors at once;
* **reach 2** -- a sensor whose step was too weak to flag (a person in front
  of a near wall) does not break the chain of neighbours.

Units: seconds, metres, metres per second.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from sensors.errors import InputError

FEATURE_NAMES = ("count", "range_std_m", "mean_spacing_m", "line_sse_m2")


@dataclass
class Peaks:
    """Peaks of a sensor array, one entry per peak (all arrays of equal length).

    ``t`` (s), ``sensor`` (index into the array), ``lateral_m`` (the sensor's
    lateral position along the array, m), ``range_m`` (near side of the depth
    step, m), ``gradient_mps`` (signed, m/s).
    """

    t: np.ndarray
    sensor: np.ndarray
    lateral_m: np.ndarray
    range_m: np.ndarray
    gradient_mps: np.ndarray

    def __len__(self) -> int:
        return int(len(self.t))

    @classmethod
    def empty(cls) -> "Peaks":
        z = np.zeros(0)
        return cls(z.copy(), np.zeros(0, dtype=int), z.copy(), z.copy(), z.copy())

    @classmethod
    def concatenate(cls, parts: Sequence["Peaks"]) -> "Peaks":
        parts = list(parts)
        if not parts:
            return cls.empty()
        p = cls(*(np.concatenate([getattr(q, f) for q in parts]) for f in ("t", "sensor", "lateral_m", "range_m", "gradient_mps")))
        return p.select(np.argsort(p.t, kind="stable"))

    def select(self, idx) -> "Peaks":
        return Peaks(self.t[idx], self.sensor[idx], self.lateral_m[idx], self.range_m[idx], self.gradient_mps[idx])

    def points(self) -> np.ndarray:
        """``(N, 2)`` observations for a tracker: (lateral_m, range_m)."""
        return np.column_stack([self.lateral_m, self.range_m])


@dataclass
class WindowValues:
    """Per-window output of the extractor for one sensor: centre time (s),
    value (m, NaN where discarded), and whether the window was kept."""

    t: np.ndarray
    value_m: np.ndarray
    kept: np.ndarray


class PeakExtractor:
    """Sliding-window peak extraction of section 2.4.3 (see the module docstring).

    Parameters
    ----------
    window
        ``n``, readings per window (overlap ``n - 1``); 10 Hz readings give
        ``n / 10`` s windows (the text: 0.1-0.5 s).
    std_threshold_m
        ``s``: a window whose in-range readings have a standard deviation at
        or above this (m) is discarded.
    peak_threshold_mps
        ``|dF/dt|`` above this (m/s) flags a peak.
    min_range_m, max_range_m
        The sensor's valid interval (m); readings outside it are filtered.
    bin_width_m
        Histogram bin width (m) of the mode estimate.
    min_valid
        Fewest in-range readings a window needs (default ``ceil(n / 2)``).
    no_return_as_max
        Keep beyond-range windows as ``max_range_m`` (see the module docstring).
    """

    def __init__(self, window: int = 5, std_threshold_m: float = 0.05, peak_threshold_mps: float = 1.0,
                 min_range_m: float = 1.0, max_range_m: float = 5.5, bin_width_m: float = 0.03,
                 min_valid: int | None = None, no_return_as_max: bool = True):
        if int(window) < 2:
            raise InputError("PeakExtractor", "window", f"expected an integer >= 2, got {window}")
        if std_threshold_m <= 0 or peak_threshold_mps <= 0 or bin_width_m <= 0:
            raise InputError("PeakExtractor", "thresholds", "std_threshold_m, peak_threshold_mps and bin_width_m must be > 0")
        if min_range_m >= max_range_m:
            raise InputError("PeakExtractor", "min_range_m", f"must be below max_range_m ({max_range_m}), got {min_range_m}")
        self.window = int(window)
        self.std_threshold_m = float(std_threshold_m)
        self.peak_threshold_mps = float(peak_threshold_mps)
        self.min_range_m = float(min_range_m)
        self.max_range_m = float(max_range_m)
        self.bin_width_m = float(bin_width_m)
        self.min_valid = int(np.ceil(self.window / 2)) if min_valid is None else int(min_valid)
        self.no_return_as_max = bool(no_return_as_max)

    # -- steps (i)-(iii): one value per window --------------------------------
    def window_values(self, t, range_m) -> WindowValues:
        """Windows of one sensor's stream: ``t`` (s) non-decreasing, ``range_m`` (m)."""
        t = np.asarray(t, dtype=float)
        r = np.asarray(range_m, dtype=float)
        n = self.window
        if len(t) < n:
            z = np.zeros(0)
            return WindowValues(z, z.copy(), np.zeros(0, dtype=bool))
        tw = sliding_window_view(t, n)
        rw = sliding_window_view(r, n)
        valid = np.isfinite(rw) & (rw >= self.min_range_m) & (rw <= self.max_range_m)
        beyond = ~np.isfinite(rw) | (rw > self.max_range_m)
        nv = valid.sum(axis=1)
        safe_nv = np.maximum(nv, 1)
        x = np.where(valid, rw, 0.0)
        mean = x.sum(axis=1) / safe_nv
        var = np.where(valid, (rw - mean[:, None]) ** 2, 0.0).sum(axis=1) / safe_nv
        std = np.sqrt(var)
        # histogram mode on a fixed grid: count equal bins among valid readings
        q = np.floor(np.where(valid, rw, 0.0) / self.bin_width_m).astype(np.int64)
        same = (q[:, :, None] == q[:, None, :]) & valid[:, :, None] & valid[:, None, :]
        counts = same.sum(axis=2)                       # (W, n) readings sharing each reading's bin
        best = np.argmax(counts, axis=1)                 # first fullest bin, in time order
        in_best = same[np.arange(len(best)), best]       # (W, n) readings in that bin
        mode_val = np.where(in_best, rw, 0.0).sum(axis=1) / np.maximum(in_best.sum(axis=1), 1)
        kept_valid = (nv >= self.min_valid) & (std < self.std_threshold_m)
        value = np.where(kept_valid, mode_val, np.nan)
        if self.no_return_as_max:
            empty = (nv < self.min_valid) & (beyond.sum(axis=1) >= self.min_valid)
            value = np.where(empty, self.max_range_m, value)
            kept = kept_valid | empty
        else:
            kept = kept_valid
        return WindowValues(tw.mean(axis=1), value, kept)

    # -- steps (iv)-(v): gradients and peaks -------------------------------------
    def extract_sensor(self, t, range_m):
        """Peaks of one sensor: ``(t_s, range_m, gradient_mps)`` arrays."""
        w = self.window_values(t, range_m)
        tk, vk = w.t[w.kept], w.value_m[w.kept]
        if len(tk) < 2:
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        dt = np.diff(tk)
        ok = dt > 0
        grad = np.zeros_like(dt)
        grad[ok] = np.diff(vk)[ok] / dt[ok]
        tg = 0.5 * (tk[1:] + tk[:-1])
        near = np.minimum(vk[1:], vk[:-1])
        flag = np.abs(grad) > self.peak_threshold_mps
        sign = np.sign(grad) * flag
        if not flag.any():
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        # merge runs of consecutive flagged gradients of one sign
        idx = np.flatnonzero(flag)
        new_run = np.ones(len(idx), dtype=bool)
        new_run[1:] = (np.diff(idx) > 1) | (sign[idx[1:]] != sign[idx[:-1]])
        run_id = np.cumsum(new_run) - 1
        mag = np.abs(grad[idx])
        # steepest member of each run: sort by (run, -mag) and take the first
        order = np.lexsort((-mag, run_id))
        first = np.ones(len(order), dtype=bool)
        first[1:] = run_id[order[1:]] != run_id[order[:-1]]
        pick = idx[order[first]]
        # the near range of the whole run (the object's range)
        run_near = np.full(run_id.max() + 1, np.inf)
        np.minimum.at(run_near, run_id, near[idx])
        return tg[pick], run_near, grad[pick]

    def extract(self, t, sensor, range_m, lateral_m: Sequence[float]) -> Peaks:
        """Peaks of a whole array from column arrays of readings.

        ``t`` (s), ``sensor`` (integer index of each reading's sensor),
        ``range_m`` (m); ``lateral_m[i]`` is sensor ``i``'s position along the
        array (m, rig x).
        """
        t = np.asarray(t, dtype=float)
        sensor = np.asarray(sensor, dtype=int)
        r = np.asarray(range_m, dtype=float)
        lateral = np.asarray(lateral_m, dtype=float)
        parts = []
        for i in range(len(lateral)):
            m = sensor == i
            if not m.any():
                continue
            order = np.argsort(t[m], kind="stable")
            tp, rp, gp = self.extract_sensor(t[m][order], r[m][order])
            parts.append(Peaks(tp, np.full(len(tp), i, dtype=int), np.full(len(tp), lateral[i]), rp, gp))
        return Peaks.concatenate(parts)

    def extract_readings(self, readings: Iterable, sensor_names: Sequence[str], lateral_m: Sequence[float]) -> Peaks:
        """Peaks from :class:`sensors.IRReading` records (other records are ignored)."""
        lookup = {n: i for i, n in enumerate(sensor_names)}
        rows = [(r.t, lookup[r.sensor], r.range_m) for r in readings
                if hasattr(r, "range_m") and getattr(r, "sensor", None) in lookup]
        if not rows:
            return Peaks.empty()
        a = np.array(rows, dtype=float)
        return self.extract(a[:, 0], a[:, 1].astype(int), a[:, 2], lateral_m)


# --- the four geometric features ------------------------------------------------

def peak_features(peaks: Peaks, time_window_s: float = 1.0, sensor_reach: int = 2,
                  range_gate_m: float | None = 0.3, same_sign: bool = True,
                  max_speed_mps: float | None = 1.5, crossing_slack_s: float = 0.05) -> np.ndarray:
    """``(N, 4)`` features of every peak (see the module docstring; :data:`FEATURE_NAMES`).

    Neighbours of peak ``p``: peaks ``q != p`` with ``|sensor_q - sensor_p| <=
    sensor_reach`` and ``|t_q - t_p| <= time_window_s`` (s), and, unless
    disabled (``None`` / ``False``): ``|range_q - range_p| <= range_gate_m``
    (m); the same gradient sign when ``q`` is on another sensor; ``|t_q - t_p|
    >= |lateral_q - lateral_p| / max_speed_mps - crossing_slack_s`` (m/s, s)
    when ``q`` is on another sensor.
    """
    n = len(peaks)
    out = np.zeros((n, 4))
    if n == 0:
        return out
    ds = np.abs(peaks.sensor[:, None] - peaks.sensor[None, :])
    dt = np.abs(peaks.t[:, None] - peaks.t[None, :])
    other = ds > 0
    near = (ds <= int(sensor_reach)) & (dt <= time_window_s)
    if range_gate_m is not None:
        near &= np.abs(peaks.range_m[:, None] - peaks.range_m[None, :]) <= range_gate_m
    if same_sign:
        sg = np.sign(peaks.gradient_mps)
        near &= ~other | (sg[:, None] == sg[None, :])
    if max_speed_mps is not None:
        dx = np.abs(peaks.lateral_m[:, None] - peaks.lateral_m[None, :])
        near &= ~other | (dt >= dx / max_speed_mps - crossing_slack_s)
    np.fill_diagonal(near, True)
    out[:, 0] = near.sum(axis=1) - 1
    order = np.argsort(peaks.t, kind="stable")
    for i in np.flatnonzero(out[:, 0] > 0):
        members = order[near[i, order]]          # the peak and its neighbours, in time order
        x = peaks.lateral_m[members]
        y = peaks.range_m[members]
        out[i, 1] = np.std(y)
        out[i, 2] = np.mean(np.hypot(np.diff(x), np.diff(y)))
        a = np.column_stack([np.ones_like(x), x - x.mean()])
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        out[i, 3] = float(np.sum((y - a @ coef) ** 2))
    return out


FEATURE_PARAM_KEYS = ("time_window_s", "sensor_reach", "range_gate_m", "same_sign", "max_speed_mps",
                      "crossing_slack_s")


# --- choosing the operating point ----------------------------------------------------

def select_threshold(decision, y, max_fpr: float) -> float:
    """The lowest decision threshold ``t`` (a peak is "true" iff ``decision > t``)
    whose false-positive rate on ``(decision, y)`` is at most ``max_fpr``.

    That maximises the true-positive rate under the FPR constraint. With no
    negatives every peak is accepted (``t`` below the smallest decision)."""
    decision = np.asarray(decision, dtype=float)
    y = np.asarray(y, dtype=int)
    if not 0.0 <= max_fpr <= 1.0:
        raise InputError("select_threshold", "max_fpr", f"expected a rate in [0, 1], got {max_fpr}")
    neg = np.sort(decision[y == 0])[::-1]
    k = int(np.floor(max_fpr * len(neg) + 1e-9))       # false positives allowed
    if k >= len(neg):
        return float(decision.min() - 1.0) if len(decision) else 0.0
    return float(neg[k])


def grouped_cv_decision(make_classifier, X, y, groups, n_splits: int = 5) -> np.ndarray:
    """Out-of-fold ``decision_function`` values of ``make_classifier()`` by
    :class:`sklearn.model_selection.GroupKFold` (all peaks of one group -- one
    walk -- in the same fold). Folds whose training part holds one class only
    give that class's constant (+-1)."""
    from sklearn.model_selection import GroupKFold

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=int)
    groups = np.asarray(groups)
    n_splits = min(int(n_splits), len(np.unique(groups)))
    dec = np.zeros(len(y))
    if n_splits < 2:
        raise InputError("grouped_cv_decision", "groups", "need at least 2 groups for cross-validation")
    for tr, te in GroupKFold(n_splits=n_splits).split(X, y, groups):
        dec[te] = make_classifier().fit(X[tr], y[tr]).decision_function(X[te])
    return dec


# --- the SVM ---------------------------------------------------------------------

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
            raise InputError("PeakClassifier", "feature_params", f"unknown keys {sorted(unknown)}; expected {FEATURE_PARAM_KEYS}")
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
        np.savez(tmp, X=self.X_, y=self.y_, params=np.array(json.dumps(self.params())))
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
