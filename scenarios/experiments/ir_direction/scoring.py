"""Scoring ``ir-direction``: stratified split, 5-fold CV on the training half, accuracy on the test half
(with Wilson 95 % intervals over the test instances)."""

from __future__ import annotations

import numpy as np

from scenarios.experiments.ir_direction.config import KS, OPPOSITES


def split(y: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The stratified, seeded 50/50 split: sorted index arrays ``(train, test)``."""
    from sklearn.model_selection import train_test_split

    tr, te = train_test_split(np.arange(len(y)), test_size=0.5, stratify=y, random_state=seed)
    return np.sort(tr), np.sort(te)


def cv_accuracy(X: np.ndarray, y: np.ndarray, k: int, folds: int, seed: int, scale: bool = True) -> float:
    """Mean stratified ``folds``-fold CV accuracy (fraction) of kNN on the finite rows of ``X``
    (missed rows are left out, as the training half's are)."""
    from sklearn.model_selection import StratifiedKFold

    from algorithms.classification.ir_direction import MotionDirectionClassifier

    ok = np.all(np.isfinite(X), axis=1)
    X, y = X[ok], y[ok]
    n_splits = int(min(folds, np.bincount(np.unique(y, return_inverse=True)[1]).min()))
    skf = StratifiedKFold(n_splits=max(2, n_splits), shuffle=True, random_state=seed)
    scores = [MotionDirectionClassifier(k=k, scale=scale).fit(X[a], y[a]).score(X[b], y[b])
              for a, b in skf.split(X, y)]
    return float(np.mean(scores))


def _interval(acc: float, n: int) -> list[float]:
    from algorithms.metrics.intervals import wilson

    return list(wilson(int(round(acc * n)), n))


def evaluate(X: np.ndarray, y: np.ndarray, seed: int) -> dict:
    """Split, cross-validate and test kNN on features ``X`` (NaN rows = missed instances)."""
    from sklearn.metrics import confusion_matrix

    from algorithms.classification.ir_direction import LABELS, MotionDirectionClassifier

    idx = np.arange(len(y))
    tr, te = split(y, seed)
    ok = np.all(np.isfinite(X), axis=1)
    tr_ok = tr[ok[tr]]
    te_ok = te[ok[te]]
    n_missed = int(len(te) - len(te_ok))

    cv = {str(k): cv_accuracy(X[tr_ok], y[tr_ok], k, 5, seed) for k in KS}

    acc, preds = {}, {}
    for k in KS:
        clf = MotionDirectionClassifier(k=k).fit(X[tr_ok], y[tr_ok])
        pred = clf.predict(X[te_ok])
        preds[k] = pred
        acc[str(k)] = float(np.sum(pred == y[te_ok]) / len(te))   # missed instances count as errors
    raw = {}
    for k in KS:   # the dissertation's plain kNN on the unscaled slopes, for comparison
        clf = MotionDirectionClassifier(k=k, scale=False).fit(X[tr_ok], y[tr_ok])
        raw[str(k)] = float(np.sum(clf.predict(X[te_ok]) == y[te_ok]) / len(te))
    cm = confusion_matrix(y[te_ok], preds[5], labels=list(LABELS))
    opp = {}
    for a, b in OPPOSITES:
        ia, ib = LABELS.index(a), LABELS.index(b)
        opp[f"{a}<->{b}"] = int(cm[ia, ib] + cm[ib, ia])
    part = np.array(["train"] * len(y), dtype=object)
    part[te] = "test"
    samples = [
        {"x_slope_mps": None if not ok[i] else float(X[i, 0]), "y_slope_mps": None if not ok[i] else float(X[i, 1]),
         "label": str(y[i]), "split": str(part[i])}
        for i in idx
    ]
    return {
        "accuracy": acc,
        "cv_accuracy": cv,
        "accuracy_unscaled": raw,
        "accuracy_interval": {k: _interval(v, len(te)) for k, v in acc.items()},
        "accuracy_unscaled_interval": {k: _interval(v, len(te)) for k, v in raw.items()},
        "confusion": {"labels": list(LABELS), "k5": cm.astype(int).tolist()},
        "n_train": int(len(tr)),
        "n_test": int(len(te)),
        "n_missed": n_missed,
        "n_missed_train": int(len(tr) - len(tr_ok)),
        "opposite_confusions": opp,
        "samples": samples,
    }
