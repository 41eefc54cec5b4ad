"""Section 2.4: choosing the peak classifier -- grouped cross-validation over walks, the operating point, the fit.

:class:`PeakPipeline` holds every setting of the section 2.4 peak pipeline:
the extractor's (fixed from the sensor physics), the grid searched by
cross-validation, the neighbourhood refinements (fixed) and the operating-point
rule. :func:`select_and_fit` runs the selection on a training set of walks:
everything that is chosen -- the features' neighbour time window and sensor
reach, the SVM's ``C``, ``gamma`` and class weighting, and the operating point
(the threshold on ``decision_function``) -- is chosen by ``n_splits``-fold
cross-validation *grouped by walk* (all peaks of one walk in one fold): for
every setting, the out-of-fold decisions give the lowest threshold whose CV
false-positive rate is at most ``max_cv_fpr``; the setting with the highest CV
true-positive rate at its threshold wins (ties: lower CV FPR, then the first
in the grid). The winner is then fitted on the whole training set.

Units: seconds, metres, metres per second; rates are fractions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterator

import numpy as np

from algorithms.detection.ir_peaks.classifier import PeakClassifier
from algorithms.detection.ir_peaks.extraction import PeakExtractor
from algorithms.detection.ir_peaks.features import REFINEMENTS, peak_features
from sensors.errors import InputError


@dataclass(frozen=True)
class PeakPipeline:
    """The settings of the section 2.4 peak pipeline (see the module docstring).

    ``extractor`` -- :class:`PeakExtractor` keyword arguments, from the sensor
    physics (not fitted to results): a 3-reading (0.3 s) window (the text:
    0.1-0.5 s); ``s`` = 10 cm, about twice the Eq. 1 noise at 3.5 m (a still
    person passes, the noisy far background mostly does not); a person
    stepping into a beam changes the range by >= 1 m within ~0.3 s, hence
    3 m/s; the sensor's 1-5.5 m interval.
    ``time_windows_s`` (s), ``sensor_reach`` -- the neighbourhoods searched;
    ``refinements`` -- the fixed neighbourhood refinements
    (:data:`algorithms.detection.ir_peaks.features.REFINEMENTS`);
    ``c_values``, ``gammas``, ``class_weights`` -- the SVM settings searched.
    ``max_cv_fpr`` -- the operating point's bound on the CV false-positive
    rate: a 10 % target minus a margin for the sampling error of a CV rate
    estimated on ~150 noise peaks (about 2.5 points). ``n_splits`` -- CV folds.
    """

    extractor: dict = field(default_factory=lambda: dict(window=3, std_threshold_m=0.1, peak_threshold_mps=3.0,
                                                         min_range_m=1.0, max_range_m=5.5))
    time_windows_s: tuple[float, ...] = (0.75, 1.0, 1.5)
    sensor_reach: tuple[int, ...] = (1, 2)
    refinements: dict = field(default_factory=lambda: dict(REFINEMENTS))
    c_values: tuple[float, ...] = (1.0, 10.0)
    gammas: tuple[str | float, ...] = ("scale", 1.0)
    class_weights: tuple[str | None, ...] = (None, "balanced")
    max_cv_fpr: float = 0.08
    n_splits: int = 5

    def make_extractor(self) -> PeakExtractor:
        return PeakExtractor(**self.extractor)

    def feature_grid(self) -> Iterator[dict]:
        """Every :func:`peak_features` keyword set searched, in grid order."""
        for tw in self.time_windows_s:
            for reach in self.sensor_reach:
                yield dict(time_window_s=tw, sensor_reach=reach, **self.refinements)

    def svm_grid(self) -> Iterator[tuple[float, str | float, str | None]]:
        """Every ``(C, gamma, class_weight)`` searched, in grid order."""
        for c in self.c_values:
            for gamma in self.gammas:
                for cw in self.class_weights:
                    yield c, gamma, cw


def rates(y_true, y_pred) -> dict:
    """``tpr``, ``fpr`` (NaN without positives / negatives) and ``confusion`` ``[[TN, FP], [FN, TP]]``
    of 0/1 predictions."""
    y_true = np.asarray(y_true, dtype=int)
    y_pred = np.asarray(y_pred, dtype=int)
    tp = int(((y_pred == 1) & (y_true == 1)).sum())
    fn = int(((y_pred == 0) & (y_true == 1)).sum())
    fp = int(((y_pred == 1) & (y_true == 0)).sum())
    tn = int(((y_pred == 0) & (y_true == 0)).sum())
    return {"tpr": tp / (tp + fn) if tp + fn else math.nan, "fpr": fp / (fp + tn) if fp + tn else math.nan,
            "confusion": [[tn, fp], [fn, tp]]}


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


def grouped_cv_decision(make_classifier, X, y, groups, n_splits: int) -> np.ndarray:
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



def _cv_setting(X, y, groups, svm, pipeline: PeakPipeline, resolvable: bool) -> tuple[float, dict]:
    """``(threshold, CV rates)`` of one SVM setting ``(C, gamma, class_weight)`` on features ``X``."""
    if len(np.unique(groups)) < 2 or len(np.unique(y)) != 2:
        return 0.0, {"tpr": math.nan, "fpr": math.nan}      # too little data to cross-validate: the SVM's boundary
    c, gamma, cw = svm
    dec = grouped_cv_decision(lambda: PeakClassifier(C=c, gamma=gamma, class_weight=cw), X, y, groups,
                              pipeline.n_splits)
    thr = select_threshold(dec, y, pipeline.max_cv_fpr) if resolvable else 0.0
    return thr, rates(y, (dec > thr).astype(int))


def _rank(cv: dict, resolvable: bool) -> tuple[float, float]:
    """The sort key of a setting (higher is better): CV TPR then lower CV FPR, or with an unresolvable
    bound CV TPR - FPR then lower FPR; an undefined rate ranks worst."""
    tpr = -1.0 if math.isnan(cv["tpr"]) else cv["tpr"]
    fpr = 1.0 if math.isnan(cv["fpr"]) else cv["fpr"]
    return (tpr, -fpr) if resolvable else (tpr - fpr, -fpr)


def select_and_fit(train, pipeline: PeakPipeline) -> tuple[PeakClassifier, dict, dict]:
    """Choose the feature neighbourhood, the SVM and its threshold by grouped CV on ``train`` and fit.

    ``train``: a list of ``(peaks, labels)``, one per walk (the CV groups); see the module docstring.
    Returns ``(classifier, feature_params, info)``; ``info`` holds the whole CV table and the choice."""
    y = np.concatenate([lab for _, lab in train]) if train else np.zeros(0, int)
    g = np.concatenate([np.full(len(lab), i) for i, (_, lab) in enumerate(train)]) if train else np.zeros(0, int)
    # An FPR bound needs enough noise peaks to be resolved: with fewer than 1 / max_cv_fpr of them the
    # bound would demand zero CV false positives. Then (tiny training sets only) the operating point is the
    # SVM's own boundary (threshold 0) and the setting is the one with the highest CV TPR - FPR there.
    resolvable = int((y == 0).sum()) * pipeline.max_cv_fpr >= 1.0
    table, best = [], None
    for fp in pipeline.feature_grid():
        X = np.concatenate([peak_features(pk, **fp) for pk, _ in train]) if train else np.zeros((0, 4))
        for svm in pipeline.svm_grid():
            thr, cv = _cv_setting(X, y, g, svm, pipeline, resolvable)
            row = {"time_window_s": fp["time_window_s"], "sensor_reach": fp["sensor_reach"], "C": svm[0],
                   "gamma": svm[1], "class_weight": svm[2] or "none", "threshold": thr,
                   "cv_tpr": cv["tpr"], "cv_fpr": cv["fpr"]}
            table.append(row)
            key = _rank(cv, resolvable)
            if best is None or key > best[0]:
                best = (key, fp, svm, thr, X, row)
    _, fp, (c, gamma, cw), thr, X, row = best
    clf = PeakClassifier(C=c, gamma=gamma, class_weight=cw, threshold=thr, feature_params=fp).fit(X, y)
    criterion = ("max CV TPR s.t. CV FPR <= max_cv_fpr" if resolvable
                 else "SVM boundary, max CV TPR - FPR (too few noise peaks)")
    info = {"cv": table, "time_window_s": fp["time_window_s"], "sensor_reach": fp["sensor_reach"], "C": c,
            "gamma": gamma, "class_weight": cw or "none", "threshold": thr, "max_cv_fpr": pipeline.max_cv_fpr,
            "criterion": criterion, "cv_tpr": row["cv_tpr"], "cv_fpr": row["cv_fpr"], "feature_params": fp,
            "n_splits": pipeline.n_splits}
    return clf, fp, info
