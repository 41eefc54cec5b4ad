"""Step 7 of section 2.3: :class:`DirectionPipeline`, steps 1-6 over an IR log in sliding windows."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from algorithms.classification.ir_direction.background import BackgroundFilter
from algorithms.classification.ir_direction.classifier import MotionDirectionClassifier
from algorithms.classification.ir_direction.cluster import Cluster
from algorithms.classification.ir_direction.events import Event, group_events
from algorithms.classification.ir_direction.features import cluster_features
from algorithms.classification.ir_direction.lines import prune
from algorithms.classification.ir_direction.merging import merge_clusters, split_in_time
from algorithms.classification.ir_direction.params import PipelineParams
from algorithms.classification.ir_direction.range_clustering import cluster_ranges
from sensors.errors import InputError
from sensors.formats.irlog import IRLog
from sensors.rig import Rig

_EPS_S = 1e-9
"""Tolerance (s) of window bounds, so a reading on a bound falls in the window it starts."""


class DirectionPipeline:
    """Section 2.3.3's processing over a whole IR log.

    The log is cut into windows ``[t0 + i*hop_s, t0 + i*hop_s + window_s)``
    (s; ``t0`` = the first reading; the last window reaches the last
    reading). In each window the kept readings (``background``, default a
    fixed 12 ft threshold within the rig's valid interval) are clustered by
    Eq. 2; with ``params.outlier_tol_m`` set (``None`` = the plain method)
    every range cluster and super-cluster is pruned of readings more than
    that off its robust Theil-Sen y-t line (mixed edge returns, spurious
    readings -- an addition to the dissertation); clusters are merged by
    Eq. 3, and every super-cluster with at least ``params.min_readings``
    readings at two or more instants becomes a :class:`Cluster` with its
    features. :meth:`classify` labels them with one batched ``predict``;
    :meth:`classify_window` is the one-window streaming path.
    """

    def __init__(self, rig: Rig, params: PipelineParams | None = None, background: BackgroundFilter | None = None,
                 classifier: MotionDirectionClassifier | None = None):
        self.rig = rig
        self.params = params or PipelineParams()
        if self.params.window_s <= 0 or self.params.hop_s <= 0:
            raise ValueError("window_s and hop_s must be > 0")
        self.background = background or BackgroundFilter.from_rig(rig, threshold_m=self.params.threshold_m)
        self.classifier = classifier
        self.sample_period_s = 1.0 / rig.ir_model.sample_rate_hz
        specs = rig.ir_sensor
        self._pos = np.array([s.position_m for s in specs], dtype=float).reshape(-1, 3)
        self._dir = np.array([s.direction for s in specs], dtype=float).reshape(-1, 3)
        self._lookup = {s.name: i for i, s in enumerate(specs)}

    @classmethod
    def from_classifier(cls, rig: Rig, classifier: MotionDirectionClassifier,
                        background: BackgroundFilter | None = None, **overrides) -> "DirectionPipeline":
        """A pipeline with the parameters the classifier was trained with (its
        ``meta["pipeline"]``), except the :class:`PipelineParams` fields given
        in ``overrides`` that are not ``None`` (e.g. ``window_s=2.0``)."""
        params = PipelineParams.from_dict(classifier.meta.get("pipeline"))
        params = dataclasses.replace(params, **{k: v for k, v in overrides.items() if v is not None})
        return cls(rig, params, background=background, classifier=classifier)

    # --- geometry ---
    def _prepare(self, log: IRLog):
        kept = self.background.transform(log)
        try:
            idx = np.array([self._lookup[s] for s in kept.sensor], dtype=int)
        except KeyError as exc:
            raise InputError("log", "sensor", f"unknown sensor {exc.args[0]!r}; the rig has {', '.join(self._lookup)}") from None
        pts = self._pos[idx] + kept.range_m[:, None] * self._dir[idx]
        order = np.argsort(kept.t, kind="stable")
        return kept.t[order], pts[order, 0], pts[order, 1], kept.range_m[order], idx[order]

    def window_arrays(self, log: IRLog):
        """``(t, x, y, range_m, sensor)`` of the kept readings of ``log`` in time
        order (s, m, m, m, sensor index), the input of :meth:`window_clusters` /
        :meth:`classify_window`."""
        return self._prepare(log)

    def window_starts(self, log: IRLog) -> np.ndarray:
        """Start times (s) of the windows covering ``log``."""
        if len(log) == 0:
            return np.zeros(0)
        t0, t1 = float(log.t.min()), float(log.t.max())
        p = self.params
        n = max(0, int(math.ceil((t1 - t0 - p.window_s) / p.hop_s - 1e-9))) + 1
        return t0 + p.hop_s * np.arange(n)

    # --- one window ---
    def window_clusters(self, t, x, y, r, s, window_start: float = math.nan) -> list[Cluster]:
        """Eq. 2 + Eq. 3 + features for the readings of one window (arrays in time order)."""
        p = self.params
        if len(t) == 0:
            return []
        labels = cluster_ranges(y, cluster_separation_m=p.cluster_separation_m, bin_width_m=p.bin_width_m)
        whole = Cluster(t, x, y, r, s, window_start)
        parts = []
        for k in range(int(labels.max()) + 1):
            band = whole.take(labels == k)
            pieces = split_in_time(band, p.max_time_gap_s) if p.split_gaps else [band]
            pruned = (prune(piece, p.outlier_tol_m, p.robust_line) for piece in pieces)
            parts += [q for q in pruned if len(q)]        # a tight tolerance can empty a small piece
        supers = merge_clusters(parts, p.max_time_gap_s, p.max_speed_mps, self.sample_period_s, p.merge_rule)
        out = []
        for c in supers:
            c = prune(c, p.outlier_tol_m, p.robust_line)
            if len(c) >= p.min_readings and c.t_end > c.t_start:
                c.features = cluster_features(c)
                out.append(c)
        return out

    def classify_window(self, t, x, y, r, s, window_start: float = math.nan) -> list[Cluster]:
        """The streaming path: clusters of one window's arrays, labelled."""
        cs = self.window_clusters(t, x, y, r, s, window_start)
        if cs:
            self._label(cs)
        return cs

    # --- a whole log ---
    def clusters(self, log: IRLog) -> list[Cluster]:
        """Every cluster of every window of ``log``, in window order."""
        t, x, y, r, s = self._prepare(log)
        out: list[Cluster] = []
        for w0 in self.window_starts(log):
            a = int(np.searchsorted(t, w0 - _EPS_S, side="left"))
            b = int(np.searchsorted(t, w0 + self.params.window_s - _EPS_S, side="left"))
            out.extend(self.window_clusters(t[a:b], x[a:b], y[a:b], r[a:b], s[a:b], float(w0)))
        return out

    def clusters_between(self, log: IRLog, t_start: float, t_end: float) -> list[Cluster]:
        """The clusters of the single window ``[t_start, t_end)`` (s) of ``log``."""
        t, x, y, r, s = self._prepare(log)
        a = int(np.searchsorted(t, t_start - _EPS_S, side="left"))
        b = int(np.searchsorted(t, t_end - _EPS_S, side="left"))
        return self.window_clusters(t[a:b], x[a:b], y[a:b], r[a:b], s[a:b], float(t_start))

    def classify(self, log: IRLog) -> list[Cluster]:
        """:meth:`clusters` with ``label`` set by the classifier (one batched predict)."""
        if self.classifier is None:
            raise RuntimeError("DirectionPipeline.classify needs a classifier")
        cs = self.clusters(log)
        if cs:
            self._label(cs)
        return cs

    def events(self, log: IRLog, **kwargs) -> list[Event]:
        """:meth:`classify`, then :func:`~.events.group_events` with this
        pipeline's parameters, classifier and sensor period: one
        :class:`~.events.Event` per motion (keyword arguments pass through to
        :func:`~.events.group_events`)."""
        kwargs.setdefault("params", self.params)
        kwargs.setdefault("sample_period_s", self.sample_period_s)
        return group_events(self.classify(log), self.classifier, **kwargs)

    def _label(self, cs: list[Cluster]) -> None:
        """Set ``label`` of every cluster of ``cs`` (one batched predict)."""
        for c, lab in zip(cs, self.classifier.predict(np.array([c.features for c in cs]))):
            c.label = str(lab)
