"""Scoring ``ir-direction``: stratified split, 5-fold CV on the training half, accuracy on the test half."""

from __future__ import annotations

import numpy as np

from scenarios.experiments.ir_direction.config import KS, OPPOSITES


def evaluate(X: np.ndarray, y: np.ndarray, seed: int) -> dict:
    """Split, cross-validate and test kNN on features ``X`` (NaN rows = missed instances)."""
    from sklearn.metrics import confusion_matrix
    from sklearn.model_selection import StratifiedKFold, train_test_split

    from algorithms.classification.ir_direction import LABELS, MotionDirectionClassifier

    idx = np.arange(len(y))
    tr, te = train_test_split(idx, test_size=0.5, stratify=y, random_state=seed)
    tr, te = np.sort(tr), np.sort(te)
    ok = np.all(np.isfinite(X), axis=1)
    tr_ok = tr[ok[tr]]
    te_ok = te[ok[te]]
    n_missed = int(len(te) - len(te_ok))

    cv = {}
    n_splits = int(min(5, np.bincount(np.unique(y[tr_ok], return_inverse=True)[1]).min()))
    skf = StratifiedKFold(n_splits=max(2, n_splits), shuffle=True, random_state=seed)
    for k in KS:
        scores = []
        for a, b in skf.split(X[tr_ok], y[tr_ok]):
            clf = MotionDirectionClassifier(k=k).fit(X[tr_ok][a], y[tr_ok][a])
            scores.append(clf.score(X[tr_ok][b], y[tr_ok][b]))
        cv[str(k)] = float(np.mean(scores))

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
    split = np.array(["train"] * len(y), dtype=object)
    split[te] = "test"
    samples = [
        {"x_slope_mps": None if not ok[i] else float(X[i, 0]), "y_slope_mps": None if not ok[i] else float(X[i, 1]),
         "label": str(y[i]), "split": str(split[i])}
        for i in idx
    ]
    return {
        "accuracy": acc,
        "cv_accuracy": cv,
        "accuracy_unscaled": raw,
        "confusion": {"labels": list(LABELS), "k5": cm.astype(int).tolist()},
        "n_train": int(len(tr)),
        "n_test": int(len(te)),
        "n_missed": n_missed,
        "n_missed_train": int(len(tr) - len(tr_ok)),
        "opposite_confusions": opp,
        "samples": samples,
    }
