"""Counts of one or more scenes' scoring, per method, and the metrics (JSON) they give.

:class:`Tally` is filled by :func:`scenarios.experiments.radar_vision.scoring.score_scene` for one scene;
tallies of many scenes are merged and turned into the run's metrics by :meth:`Tally.metrics` (fractions in
[0, 1], ``None`` where there was nothing to count; distances in m).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from algorithms.metrics.intervals import as_list, bootstrap_mean, wilson
from scenarios.experiments.radar_vision.config import ERROR_KINDS, EXT_ERROR_KINDS, METHODS, SCENE_TYPES


def wilson_interval(k: int, n: int) -> list | None:
    """95 % Wilson interval ``[low, high]`` of ``k`` of ``n`` (``None`` when ``n == 0``)."""
    return as_list(wilson(int(k), int(n))) if n else None


def cluster_bootstrap(correct, total) -> list | None:
    """95 % cluster-bootstrap interval ``[low, high]`` of the pooled rate ``sum(correct) / sum(total)`` over
    clusters (scenes or episodes: decisions within one are correlated, clusters are not), by
    :func:`algorithms.metrics.intervals.bootstrap_mean` on the ratio's linearisation ``R + (c_i - R n_i) / n_bar``
    (its mean over a resample is the resample's pooled rate to first order); clipped to [0, 1]. ``None``
    without clusters or counts."""
    c, n = np.asarray(correct, dtype=float), np.asarray(total, dtype=float)
    if not c.size or n.sum() <= 0:
        return None
    r, nbar = c.sum() / n.sum(), n.mean()
    iv = as_list(bootstrap_mean(r + (c - r * n) / nbar))
    return None if iv is None else [max(0.0, iv[0]), min(1.0, iv[1])]


def paired_difference(correct_a, correct_b, total) -> dict:
    """``{"value", "cluster_bootstrap"}``: pooled accuracy of a minus b on the same clusters' detections and
    its 95 % cluster-bootstrap interval (the difference mapped to the rate ``(d + n) / 2n`` in [0, 1] and back)."""
    a, b, n = (np.asarray(x, dtype=float) for x in (correct_a, correct_b, total))
    tot = n.sum()
    if not n.size or tot <= 0:
        return {"value": None, "cluster_bootstrap": None}
    d = a - b
    iv = cluster_bootstrap(d + n, 2 * n)
    return {"value": float(d.sum() / tot), "cluster_bootstrap": None if iv is None else [2 * iv[0] - 1, 2 * iv[1] - 1]}


def cluster_counts(clusters: list) -> tuple[np.ndarray, np.ndarray]:
    """``(detected per cluster, correct per cluster and method (k, len(METHODS)))`` of ``(label, detected,
    correct per method)`` records; records with the same label (not ``None``) form one cluster."""
    groups: dict = {}
    for i, (label, det, corr) in enumerate(clusters):
        key = ("scene", i) if label is None else label
        g = groups.setdefault(key, [0, np.zeros(len(METHODS))])
        g[0] += det
        g[1] = g[1] + np.asarray(corr, dtype=float)
    n = np.array([g[0] for g in groups.values()], dtype=float)
    c = np.array([g[1] for g in groups.values()], dtype=float).reshape(-1, len(METHODS))
    return n, c


@dataclass
class Tally:
    """Per method (``METHODS``): correct detections, rejected extra returns, position errors (m), false alarms
    assigned, staged vehicles correct; plus the rank-constrained method's errors by kind and the extension's
    diagnostics (its cues' errors against the true radar range, m, and its wrong associations)."""

    correct: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    detected: int = 0
    extra_returns: int = 0
    rejected: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    pos_err: dict = field(default_factory=lambda: {m: [] for m in METHODS})
    false_alarm_dets: int = 0
    false_alarm_assigned: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    staged_total: int = 0
    staged_correct: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    scenes: int = 0
    errors: dict = field(default_factory=lambda: {k: 0 for k in ERROR_KINDS})
    cue_err: list = field(default_factory=list)  # (true range, depth cue - true, range cue - true), m
    ext_wrong_range: list = field(default_factory=list)  # true range (m) of the extension's wrong detections
    ext_errors: dict = field(default_factory=lambda: {k: 0 for k in EXT_ERROR_KINDS})
    clusters: list = field(default_factory=list)  # (label, detected, correct per METHODS) per scene

    def merge(self, o: "Tally") -> None:
        self.clusters += o.clusters
        self.cue_err += o.cue_err
        self.ext_wrong_range += o.ext_wrong_range
        for k in EXT_ERROR_KINDS:
            self.ext_errors[k] += o.ext_errors[k]
        self.detected += o.detected
        self.extra_returns += o.extra_returns
        self.false_alarm_dets += o.false_alarm_dets
        self.staged_total += o.staged_total
        self.scenes += o.scenes
        for k in ERROR_KINDS:
            self.errors[k] += o.errors[k]
        for m in METHODS:
            self.correct[m] += o.correct[m]
            self.rejected[m] += o.rejected[m]
            self.pos_err[m] += o.pos_err[m]
            self.false_alarm_assigned[m] += o.false_alarm_assigned[m]
            self.staged_correct[m] += o.staged_correct[m]

    def metrics(self) -> dict:
        def frac(a, b):
            return float(a / b) if b else None

        return {
            "scenes": self.scenes,
            "detected_vehicles": self.detected,
            "accuracy": {m: frac(self.correct[m], self.detected) for m in METHODS},
            "accuracy_interval": self._accuracy_intervals(),
            "accuracy_difference_vs_eq29": self._differences(),
            "false_return_rejection": {m: frac(self.rejected[m], self.extra_returns) for m in METHODS},
            "extra_returns": self.extra_returns,
            "position_error_m": {m: (float(np.median(self.pos_err[m])) if self.pos_err[m] else None) for m in METHODS},
            "false_alarm_detections": self.false_alarm_dets,
            "false_alarm_assigned": {m: frac(self.false_alarm_assigned[m], self.false_alarm_dets) for m in METHODS},
            "staged_vehicles": self.staged_total,
            "staged_accuracy": {m: frac(self.staged_correct[m], self.staged_total) for m in METHODS},
            "staged_accuracy_wilson": {m: wilson_interval(self.staged_correct[m], self.staged_total) for m in METHODS},
            "false_return_rejection_wilson": {m: wilson_interval(self.rejected[m], self.extra_returns)
                                              for m in METHODS},
            "rank_constrained_errors": dict(self.errors),
            "extension_diagnostics": self._ext_diag(),
        }

    def _accuracy_intervals(self) -> dict:
        """Per method: the 95 % Wilson interval over detected vehicles (as if independent) and the cluster
        bootstrap over the scenes' clusters (episodes where labelled), ``{"wilson", "cluster_bootstrap",
        "clusters"}``."""
        n, c = cluster_counts(self.clusters)
        out = {}
        for j, m in enumerate(METHODS):
            out[m] = {"wilson": wilson_interval(self.correct[m], self.detected),
                      "cluster_bootstrap": cluster_bootstrap(c[:, j], n) if len(n) else None,
                      "clusters": int(len(n))}
        return out

    def _differences(self) -> dict:
        """Each other method's accuracy minus Eq. 29's (``rank_constrained``) on the same detections, with the
        95 % cluster-bootstrap interval of the paired difference, ``{method: {"value", "cluster_bootstrap"}}``."""
        n, c = cluster_counts(self.clusters)
        return {m: paired_difference(c[:, j], c[:, 0], n) for j, m in enumerate(METHODS) if j > 0}

    def _ext_diag(self) -> dict:
        """The extension's cue against the true radar range, by range band, and where its errors lie."""
        e = np.array(self.cue_err, dtype=float).reshape(-1, 3)
        bands = {}
        for name, lo, hi in (("below_20m", 0.0, 20.0), ("20_to_40m", 20.0, 40.0), ("40m_and_beyond", 40.0, np.inf)):
            sel = e[(e[:, 0] >= lo) & (e[:, 0] < hi)]
            bands[name] = {"vehicles": int(len(sel))}
            if len(sel):
                bands[name]["median_abs_cue_difference_m"] = float(np.median(np.abs(sel[:, 1] - sel[:, 2])))
                for c, col in (("depth", 1), ("range", 2)):
                    x = sel[:, col]
                    bands[name][c] = {"median_abs_error_m": float(np.median(np.abs(x))),
                                      "p90_abs_error_m": float(np.percentile(np.abs(x), 90)),
                                      "mean_error_m": float(np.mean(x))}
        w = np.array(self.ext_wrong_range, dtype=float)
        return {"cue_error_by_range": bands, "errors": dict(self.ext_errors), "wrong_with_return": int(w.size),
                "wrong_at_40m_and_beyond": int(np.sum(w >= 40.0)),
                "wrong_median_range_m": float(np.median(w)) if w.size else None}


def summarise(tallies: dict[str, Tally], seconds: float, calib: dict, detector: str, extra: dict | None = None) -> dict:
    """The metrics of a run from its per-scene-type tallies (``seconds`` s, ``calib`` the size-law calibration)."""
    total = Tally()
    for t in tallies.values():
        total.merge(t)
    out = total.metrics()
    out["detector"] = detector
    out["by_scene_type"] = {k: tallies[k].metrics() for k in SCENE_TYPES if k in tallies}
    out["calibration"] = calib
    out["seconds"] = round(seconds, 2)
    if extra:
        out.update(extra)
    return out
