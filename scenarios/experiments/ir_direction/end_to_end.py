"""The oracle-free ``ir-direction`` pipeline: find the motion in the whole 10 s recording, then classify it.

Where truth is and is not used:

* **Test recordings: never.** Each test instance's whole recording goes
  through ``depthfusion ir classify --events`` (:meth:`DirectionPipeline.events`:
  per-window clusters, grouped into events cut where the per-window label
  changes, each refitted on its readings); :func:`motion_event` picks the
  motion (the moving event with the most readings, or the biggest event if
  none moves). Its refitted slopes are the instance's features; no event at
  all = *missed* (an error).
* **Training: labels, and the segmenter's windows.** The events are cut by
  per-window labels, so the pipeline needs a *segmenter* classifier: the kNN
  (k = :data:`SEGMENTER_K`) fitted on the training half's motion windows (the
  truth-centred second, as the dissertation hand-picked it -- the way the
  shipped ``ir classify`` model is trained). The *final* classifier of each
  k is fitted on the training half's end-to-end features (the same
  extraction as at test time, with the instance's class as label), so train
  and test see the same pipeline.
* **Scoring:** the instance's class, and (``localised``) whether the chosen
  event overlaps the truth-centred motion window.

``oracle_trained`` is the labelled variant: the end-to-end test features
classified by the kNN of the motion windows (what ``ir classify --events``
does with a model from ``ir train``).
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.experiments.ir_direction.config import KS

SEGMENTER_K = 5
"""Neighbours of the segmenter (the per-window labels that cut events): the dissertation's best k."""


def motion_events(logs, rig, params, segmenter, label_method: str = "refit", workers: int = 1) -> list:
    """The motion event (:func:`motion_event`) of every recording in ``logs``, or ``None`` if it has none;
    ``segmenter`` labels the windows (no truth is used); ``label_method`` labels the events
    (:func:`group_events`), which decides which of them count as moving. ``workers`` processes share the
    recordings (each recording's event depends on it alone, so not on ``workers``)."""
    from scenarios.parallel import parallel_map

    logs = list(logs)
    if workers <= 1 or len(logs) < 2:
        return _motion_events(logs, rig, params, segmenter, label_method)
    shares = min(len(logs), 4 * workers)          # a few shares per worker: they finish together
    chunks = [logs[j::shares] for j in range(shares)]
    parts = parallel_map(_motion_events, [(c, rig, params, segmenter, label_method) for c in chunks],
                         workers=workers)
    out: list = [None] * len(logs)
    for j, part in enumerate(parts):
        out[j::shares] = part
    return out


def _motion_events(logs, rig, params, segmenter, label_method: str) -> list:
    from algorithms.classification.ir_direction import DirectionPipeline, motion_event

    pipe = DirectionPipeline(rig, params, classifier=segmenter)
    return [motion_event(pipe.events(log, label_method=label_method)) for log in logs]


def event_features(events) -> np.ndarray:
    """``(n, 2)`` refitted slopes (m/s) of ``events``; NaN rows for ``None`` (missed)."""
    out = np.full((len(events), 2), math.nan)
    for i, e in enumerate(events):
        if e is not None:
            out[i] = e.features
    return out


def _counts(pred: np.ndarray, y: np.ndarray, te_ok: np.ndarray, n_test: int) -> dict:
    """``correct``, ``accuracy`` (missed = errors) and its Wilson 95 % interval."""
    from algorithms.metrics.intervals import wilson

    correct = int(np.sum(pred == y[te_ok]))
    lo, hi = wilson(correct, n_test)
    return {"correct": correct, "accuracy": correct / n_test if n_test else math.nan, "interval": [lo, hi]}


def evaluate_end_to_end(X_oracle: np.ndarray, logs, specs, y: np.ndarray, tr: np.ndarray, te: np.ndarray,
                        rig, params, scale: bool = True, label_method: str = "refit", workers: int = 1) -> dict:
    """Segment every recording without truth, fit on the training half's end-to-end features, score the test
    half (see the module docstring). ``X_oracle`` are the motion-window features (NaN = missed; the
    segmenter's training data); ``tr`` / ``te`` index the split; ``scale`` standardises the slopes (both
    classifiers); ``label_method`` is ``ir classify --event-label``; ``workers`` segment the recordings
    (:func:`motion_events`). The ``end_to_end`` JSON block: per-k ``accuracy``, ``interval``, ``correct``, the
    counts ``n`` (test instances), ``missed``, ``localised``, the k=5 ``confusion`` and ``oracle_trained``."""
    from sklearn.metrics import confusion_matrix

    from algorithms.classification.ir_direction import LABELS, MotionDirectionClassifier

    ok_o = np.all(np.isfinite(X_oracle), axis=1)
    seg = MotionDirectionClassifier(k=SEGMENTER_K, scale=scale).fit(X_oracle[tr[ok_o[tr]]], y[tr[ok_o[tr]]])
    events = motion_events(logs, rig, params, seg, label_method, workers)
    E = event_features(events)
    ok = np.all(np.isfinite(E), axis=1)
    tr_ok, te_ok = tr[ok[tr]], te[ok[te]]
    n = int(len(te))
    out: dict = {"accuracy": {}, "interval": {}, "correct": {}, "oracle_trained": {"accuracy": {}, "interval": {},
                                                                                     "correct": {}}}
    pred5 = np.zeros(0, dtype=str)
    for k in KS:
        for key, train_X, train_y in (("", E[tr_ok], y[tr_ok]), ("oracle_trained", X_oracle[tr[ok_o[tr]]],
                                                                  y[tr[ok_o[tr]]])):
            clf = MotionDirectionClassifier(k=k, scale=scale).fit(train_X, train_y)
            pred = clf.predict(E[te_ok])
            c = _counts(pred, y, te_ok, n)
            block = out[key] if key else out
            for f in ("accuracy", "interval", "correct"):
                block[f][str(k)] = c[f]
            if k == 5 and not key:
                pred5 = pred
    half = params.window_s / 2.0
    localised = sum(1 for i in te if events[i] is not None
                    and events[i].t_start < specs[i].motion_mid_s + half
                    and events[i].t_end > specs[i].motion_mid_s - half)
    out.update(
        n=n, missed=int(n - len(te_ok)), missed_train=int(len(tr) - len(tr_ok)), localised=int(localised),
        confusion={"labels": list(LABELS),
                   "k5": confusion_matrix(y[te_ok], pred5, labels=list(LABELS)).astype(int).tolist()},
        segmenter_k=SEGMENTER_K, scale=bool(scale), event_label=label_method,
        features=[None if not ok[i] else [float(E[i, 0]), float(E[i, 1])] for i in range(len(y))],
    )
    return out
