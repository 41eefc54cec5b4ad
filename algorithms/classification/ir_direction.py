"""Section 2.3: motion-direction classification from a small IR range array.

The pipeline of the dissertation, as small scikit-learn-like objects:

1. :class:`BackgroundFilter` -- drops out-of-range and background readings:
   a fixed threshold (12 ft = 3.6576 m by default) or a per-sensor background
   (a wall) learnt from a few initial observations of the empty scene, plus
   the sensor's valid interval (``rig.ir_model.min_range_m`` ...
   ``max_range_m``).
2. :func:`histogram_peaks` -- the range histogram of a window and its
   regional maxima (peaks with no higher peak within one cluster
   separation), the initial cluster means.
3. :func:`cluster_ranges` -- Eq. 2, iterative clustering in the range
   domain: a reading joins the cluster whose mean is nearest if that mean is
   closer than ``cluster_separation_m`` (2 ft = 0.6096 m), else it starts a
   new cluster; repeated with the updated means until the assignment is
   stable, so that every cluster is tight (standard deviation below the
   separation).
4. :func:`merge_clusters` -- Eq. 3, time-domain merging (see
   :func:`should_merge` for the units chosen and which readings
   "correspond"). Additions to the dissertation, both switchable off in
   :class:`PipelineParams`: each range cluster and super-cluster is pruned of
   readings far off its robust (Theil-Sen) y-t line (:func:`prune`: mixed
   person/wall returns at body edges, spurious readings).
5. :func:`cluster_features` -- the slopes of straight lines fitted in the
   x-t and y-t planes (m/s): ``x`` is the lateral position of the reading in
   the rig frame (for the forward-facing section 2.3 rig, simply the
   sensor's ``x``), ``y`` the longitudinal one (the range).
6. :class:`MotionDirectionClassifier` -- kNN (scikit-learn) over the two
   slopes, standardised by default (``scale=False``: the raw slopes), saved
   as JSON or npz (never pickle).
7. :class:`DirectionPipeline` -- runs 2-5 over a log in windows of
   ``window_s`` (1 s) every ``hop_s`` and, with a classifier, labels every
   cluster (one batched ``predict`` for the whole log;
   :meth:`DirectionPipeline.classify_window` is the one-window streaming path).
8. :func:`group_events` -- one answer per motion: the clusters of
   overlapping / adjacent windows that one object could have produced
   (:func:`within_reach`, Eq. 3 across windows, plus lateral continuity)
   are joined, cut into motion phases, and each :class:`Event` is labelled
   from the slopes refitted on the union of its readings
   (:meth:`DirectionPipeline.events` runs it on a log).

Frames and units: the rig frame (x right, y forward along the beams, z up),
metres, seconds; slopes in m/s. The seven classes are :data:`LABELS`.

This module knows only the sensor interface (``sensors``) and numpy /
scipy / scikit-learn; it never imports a simulator.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from sensors.errors import InputError
from sensors.formats.irlog import IRLog
from sensors.rig import Rig

LABELS: tuple[str, ...] = (
    "away",
    "towards",
    "left_to_right",
    "right_to_left",
    "diagonal_left_to_right",
    "diagonal_right_to_left",
    "stationary",
)
"""The seven motion classes, in the dissertation's order (classes 1-7)."""

FEATURE_NAMES: tuple[str, str] = ("x_slope_mps", "y_slope_mps")

FT = 0.3048
"""One foot in metres."""

DEFAULT_THRESHOLD_M = 12 * FT          # 3.6576 m: "any value above 12 ft has been ignored"
DEFAULT_SEPARATION_M = 2 * FT          # 0.6096 m: Eq. 2 cluster separation
DEFAULT_MAX_TIME_GAP_S = 0.5           # Eq. 3: "time gap < 500 ms"
DEFAULT_MAX_SPEED_MPS = 0.8 * FT / 0.1  # Eq. 3: 0.8 ft per 100 ms tick = 2.4384 m/s


# --- 1. background / out-of-range filtering --------------------------------------

class BackgroundFilter:
    """Drop readings that are out of range or belong to the background.

    ``mode="fixed"``: keep readings with ``valid_min <= range <= threshold_m``
    (the dissertation ignores everything above 12 ft).

    ``mode="learned"``: :meth:`fit` on a few observations of the empty scene
    learns, per sensor, the background range (the median of its valid
    readings -- a wall); :meth:`transform` then keeps readings nearer than
    ``background - margin_m``. A sensor that saw nothing valid while learning
    (open space) keeps everything in its valid interval.

    In both modes readings outside the sensor's valid interval
    ``valid_range_m = (min, max)`` (m) are dropped.
    """

    def __init__(self, mode: str = "fixed", threshold_m: float = DEFAULT_THRESHOLD_M,
                 valid_range_m: tuple[float, float] = (1.0, 5.5), margin_m: float = 0.3,
                 learn_s: float | None = None):
        if mode not in ("fixed", "learned"):
            raise ValueError(f"mode must be 'fixed' or 'learned', got {mode!r}")
        self.mode = mode
        self.threshold_m = float(threshold_m)
        self.valid_range_m = (float(valid_range_m[0]), float(valid_range_m[1]))
        self.margin_m = float(margin_m)
        self.learn_s = learn_s
        self.background_m_: dict[str, float] | None = None

    @classmethod
    def from_rig(cls, rig: Rig, **kwargs) -> "BackgroundFilter":
        """A filter using the rig's IR valid interval."""
        kwargs.setdefault("valid_range_m", (rig.ir_model.min_range_m, rig.ir_model.max_range_m))
        return cls(**kwargs)

    def fit(self, log: IRLog) -> "BackgroundFilter":
        """Learn the per-sensor background from ``log`` (its first ``learn_s``
        seconds if set). A no-op for ``mode="fixed"``."""
        if self.mode == "fixed":
            return self
        sel = log
        if self.learn_s is not None and len(log):
            sel = log.select(log.t <= log.t[0] + self.learn_s)
        lo, hi = self.valid_range_m
        bg: dict[str, float] = {}
        for name in np.unique(sel.sensor.astype(str)):
            r = sel.range_m[(sel.sensor == name)]
            r = r[(r >= lo) & (r <= hi)]
            bg[str(name)] = float(np.median(r)) if len(r) else math.inf
        self.background_m_ = bg
        return self

    def mask(self, log: IRLog) -> np.ndarray:
        """Boolean mask of the readings kept."""
        lo, hi = self.valid_range_m
        r = log.range_m
        keep = (r >= lo) & (r <= hi)
        if self.mode == "fixed":
            return keep & (r <= self.threshold_m)
        if self.background_m_ is None:
            raise RuntimeError("BackgroundFilter(mode='learned') must be fitted before transform")
        limit = np.array([self.background_m_.get(str(s), math.inf) for s in log.sensor], dtype=float) - self.margin_m
        return keep & (r < limit)

    def transform(self, log: IRLog) -> IRLog:
        """The readings of ``log`` that are in range and not background."""
        return log.select(self.mask(log))

    def fit_transform(self, log: IRLog) -> IRLog:
        return self.fit(log).transform(log)


# --- 2. histogram and regional peaks -------------------------------------------

def histogram_peaks(range_m, bin_width_m: float = 0.1524,
                    min_separation_m: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Range histogram and its regional maxima.

    Returns ``(counts, edges, peaks_m)``: bin counts, bin edges (m, bins of
    ``bin_width_m`` aligned to multiples of it) and the centres (m) of the
    regional peaks -- bins whose count is positive and above both
    neighbours; a flat run of equal maximal bins gives one peak at its middle.

    With ``min_separation_m`` a peak is *regional* only if no higher peak
    (ties: the nearer range wins) lies within that distance -- non-maximum
    suppression, so that initial cluster means are at least one cluster
    separation apart. Peaks are returned in increasing range.
    """
    r = np.asarray(range_m, dtype=float)
    if r.size == 0:
        return np.zeros(0, dtype=int), np.zeros(1), np.zeros(0)
    lo = math.floor(r.min() / bin_width_m) * bin_width_m
    n = max(1, int(math.floor((r.max() - lo) / bin_width_m)) + 1)
    edges = lo + bin_width_m * np.arange(n + 1)
    idx = np.minimum(((r - lo) / bin_width_m).astype(int), n - 1)
    counts = np.bincount(idx, minlength=n)
    peaks = []
    c = counts.tolist()
    i = 0
    while i < n:
        if c[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < n and c[j + 1] == c[i]:
            j += 1
        left = c[i - 1] if i > 0 else 0
        right = c[j + 1] if j + 1 < n else 0
        if c[i] > left and c[i] > right:
            peaks.append(0.5 * (i + j))
        i = j + 1
    centres = lo + bin_width_m * (np.asarray(peaks, dtype=float) + 0.5)
    if min_separation_m is not None and len(centres) > 1:
        height = [c[int(round(pk - 0.25))] for pk in peaks]   # count of the (left-middle) plateau bin
        order = sorted(range(len(centres)), key=lambda i: (-height[i], centres[i]))
        kept: list[float] = []
        for i in order:
            if all(abs(centres[i] - k) >= min_separation_m - 1e-12 for k in kept):
                kept.append(float(centres[i]))
        centres = np.array(sorted(kept))
    return counts, edges, centres


# --- 3. Eq. 2: iterative clustering in the range domain ---------------------------

def _assign(ranges: list[float], seeds: list[float], sep: float) -> list[int]:
    """One pass of Eq. 2 over ``ranges`` in time order; running cluster means."""
    means = list(seeds)
    sums = [0.0] * len(means)
    counts = [0] * len(means)
    labels = []
    for d in ranges:
        best, best_dist = -1, math.inf
        for i, m in enumerate(means):
            dist = abs(d - m)
            if dist < best_dist:
                best, best_dist = i, dist
        if best < 0 or best_dist >= sep:
            means.append(d)
            sums.append(d)
            counts.append(1)
            labels.append(len(means) - 1)
        else:
            sums[best] += d
            counts[best] += 1
            means[best] = sums[best] / counts[best]
            labels.append(best)
    return labels


def cluster_ranges(range_m, seeds_m=None, cluster_separation_m: float = DEFAULT_SEPARATION_M,
                   bin_width_m: float = 0.1524, max_iter: int = 10) -> np.ndarray:
    """Eq. 2: cluster labels (0, 1, ...) of ``range_m`` (m, in time order).

    Each reading joins the cluster whose mean is nearest if
    ``|d - mean| < cluster_separation_m``; otherwise it forms a new cluster.
    The initial means are ``seeds_m`` (default: the regional peaks of the
    range histogram, :func:`histogram_peaks`, at least one separation apart). The pass is repeated with the
    means it ended with as the new seeds until the labels no longer change
    (at most ``max_iter`` passes), which leaves tight clusters: every member
    lies within the separation of its cluster's mean. Labels are renumbered
    in order of first appearance; empty seed clusters disappear.
    """
    r = [float(v) for v in np.asarray(range_m, dtype=float)]
    if not r:
        return np.zeros(0, dtype=int)
    if seeds_m is None:
        seeds = histogram_peaks(r, bin_width_m, cluster_separation_m)[2].tolist()
    else:
        seeds = [float(s) for s in np.asarray(seeds_m, dtype=float).ravel()]
    labels: list[int] | None = None
    for _ in range(max(1, max_iter)):
        new = _assign(r, seeds, cluster_separation_m)
        new = _renumber(new)
        if new == labels:
            break
        labels = new
        k = max(labels) + 1
        sums = [0.0] * k
        counts = [0] * k
        for d, lab in zip(r, labels):
            sums[lab] += d
            counts[lab] += 1
        seeds = [s / c for s, c in zip(sums, counts)]
    return np.asarray(labels, dtype=int)


def _renumber(labels: list[int]) -> list[int]:
    order: dict[int, int] = {}
    return [order.setdefault(lab, len(order)) for lab in labels]


# --- clusters ----------------------------------------------------------------------

@dataclass
class Cluster:
    """A set of readings believed to come from one object.

    Arrays share one length: ``t`` (s), ``x`` lateral and ``y`` longitudinal
    position of each reading in the rig frame (m), ``range_m`` (m) and
    ``sensor`` (index into the rig's IR sensors). ``label`` is filled in by a
    classifier.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    range_m: np.ndarray
    sensor: np.ndarray
    window_start: float = math.nan
    features: np.ndarray | None = None
    label: str | None = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def t_start(self) -> float:
        return float(self.t.min())

    @property
    def t_end(self) -> float:
        return float(self.t.max())

    @property
    def mean_range_m(self) -> float:
        return float(self.range_m.mean())

    @property
    def lateral_m(self) -> float:
        return float(self.x.mean())

    def take(self, idx) -> "Cluster":
        return Cluster(self.t[idx], self.x[idx], self.y[idx], self.range_m[idx], self.sensor[idx], self.window_start)

    @staticmethod
    def concat(parts: Sequence["Cluster"]) -> "Cluster":
        cat = [np.concatenate([getattr(p, a) for p in parts]) for a in ("t", "x", "y", "range_m", "sensor")]
        order = np.argsort(cat[0], kind="stable")
        return Cluster(*(c[order] for c in cat), window_start=parts[0].window_start)

    def to_dict(self) -> dict:
        """The JSON view: times (s), mean range (m), mean lateral position (m), label."""
        out = {
            "t_start": self.t_start,
            "t_end": self.t_end,
            "range_m": self.mean_range_m,
            "lateral_m": self.lateral_m,
            "n_readings": len(self),
            "label": self.label,
        }
        if self.features is not None:
            out.update({name: float(v) for name, v in zip(FEATURE_NAMES, self.features)})
        return out


# --- 4. Eq. 3: time-domain merging -----------------------------------------------------

def _junction(a: Cluster, b: Cluster) -> tuple[float, float]:
    """(time gap s, range gap m) between the end of ``a`` and the start of ``b``."""
    ta, tb = a.t_end, b.t_start
    ra = float(a.y[a.t == ta].mean())
    rb = float(b.y[b.t == tb].mean())
    return tb - ta, abs(rb - ra)


def should_merge(a: Cluster, b: Cluster, max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S,
                 max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = 0.1,
                 rule: str = "nearest") -> bool:
    """Eq. 3 for two range clusters, ``a`` starting no later than ``b``.

    ``time gap < 500 ms and range gap < time gap * 0.8``, read with the
    dissertation's units of feet and 100 ms sensor ticks: a walker covers at
    most 0.8 ft per tick, i.e. ``max_speed_mps`` = 2.44 m/s, a brisk walk
    (0.8 m/s or 0.8 ft/s would be slower than ordinary walking and would not
    join the range bands of a person walking away; 0.8 ft/ms is absurd).
    Time gaps are counted in whole ticks inclusively -- the speed bound is
    applied to ``|gap| + sample_period_s`` -- so that two range bands a
    walker crosses between two readings of the same tick can merge.

    Which readings "correspond":

    * ``rule="junction"`` -- the last reading of ``a`` and the first of ``b``
      (the literal reading; time gap ``t_b,first - t_a,last`` must be
      < 500 ms, ranges compared at those instants, the mean if a tick holds
      several). Fragile when a stray edge reading extends a cluster in time.
    * ``rule="nearest"`` (default) -- the pair of readings, one from each
      cluster, less than 500 ms apart, that best satisfies the bound: the
      clusters merge if *some* reading of one lies within a walker's reach of
      some reading of the other. Readings so merged that do not fit the
      walker's line are removed afterwards by the pipeline's robust pruning.
    """
    if rule == "junction":
        dt, dr = _junction(a, b)
        if not dt < max_time_gap_s:
            return False
        return dr < max_speed_mps * (max(dt, 0.0) + sample_period_s)
    if rule != "nearest":
        raise ValueError(f"rule must be 'nearest' or 'junction', got {rule!r}")
    dt = np.abs(a.t[:, None] - b.t[None, :])
    dr = np.abs(a.y[:, None] - b.y[None, :])
    ok = (dt < max_time_gap_s) & (dr < max_speed_mps * (dt + sample_period_s))
    return bool(ok.any())


def merge_clusters(clusters: Sequence[Cluster], max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S,
                   max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = 0.1,
                   rule: str = "nearest") -> list[Cluster]:
    """Eq. 3: join range clusters that one walker could have produced.

    Repeatedly merges the first pair ``(i, j)`` (ordered by start time) that
    :func:`should_merge` accepts until no pair qualifies. Returns the merged
    ("super") clusters ordered by start time.
    """
    cs = sorted(clusters, key=lambda c: (c.t_start, c.t_end))
    merged = True
    while merged and len(cs) > 1:
        merged = False
        for i in range(len(cs)):
            for j in range(i + 1, len(cs)):
                if should_merge(cs[i], cs[j], max_time_gap_s, max_speed_mps, sample_period_s, rule):
                    joined = Cluster.concat([cs[i], cs[j]])
                    cs = [c for k, c in enumerate(cs) if k not in (i, j)] + [joined]
                    cs.sort(key=lambda c: (c.t_start, c.t_end))
                    merged = True
                    break
            if merged:
                break
    return cs


# --- 5. features ---------------------------------------------------------------------

def line_slope(t, v) -> float:
    """Least-squares slope of ``v`` against ``t`` (units of v per second); 0 if
    all ``t`` are equal."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    tc = t - t.mean()
    den = float(tc @ tc)
    if den <= 0:
        return 0.0
    return float(tc @ (v - v.mean())) / den


def theil_sen(t, v, weighted: bool = False) -> tuple[float, float]:
    """Theil-Sen line ``v = a + b t``: ``(a, b)`` with ``b`` the median of all
    pairwise slopes over distinct times (0 if there are none) and ``a`` the
    median of ``v - b t``. ``weighted=True`` takes the median weighted by
    each pair's time difference (the Sievers-Scholz estimator), so that
    pairs one sample apart, whose slopes range noise dominates, count less."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    dt = t[None, :] - t[:, None]
    dv = v[None, :] - v[:, None]
    sel = dt > 1e-9
    if not sel.any():
        b = 0.0
    elif weighted:
        slopes = dv[sel] / dt[sel]
        w = dt[sel]
        order = np.argsort(slopes, kind="stable")
        cw = np.cumsum(w[order])
        b = float(slopes[order][np.searchsorted(cw, 0.5 * cw[-1])])
    else:
        b = float(np.median(dv[sel] / dt[sel]))
    return float(np.median(v - b * t)), b


def consensus_line(t, v, tol: float) -> tuple[float, float]:
    """The line ``v = a + b t`` with the most readings within ``tol`` of it,
    among the lines through every pair of readings at distinct times
    (exhaustive, deterministic RANSAC); ties go to the smaller sum of squared
    inlier residuals. ``(a, b)``; a horizontal line through the median if all
    times are equal."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    i, j = np.triu_indices(len(t), k=1)
    keep = np.abs(t[j] - t[i]) > 1e-9
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return float(np.median(v)), 0.0
    b = (v[j] - v[i]) / (t[j] - t[i])
    a = v[i] - b * t[i]
    res = np.abs(v[None, :] - (a[:, None] + b[:, None] * t[None, :]))
    inl = res <= tol
    count = inl.sum(axis=1)
    sse = np.where(inl, res * res, 0.0).sum(axis=1)
    best = np.lexsort((sse, -count))[0]
    return float(a[best]), float(b[best])


def split_in_time(cluster: Cluster, max_gap_s: float) -> list[Cluster]:
    """``cluster`` cut wherever consecutive readings are ``max_gap_s`` (s) or
    more apart: Eq. 3 joins only clusters less than that apart in time, so a
    range cluster spanning such a gap holds two observations."""
    if len(cluster) < 2:
        return [cluster]
    order = np.argsort(cluster.t, kind="stable")
    c = cluster.take(order)
    cuts = np.flatnonzero(np.diff(c.t) >= max_gap_s) + 1
    if not len(cuts):
        return [c]
    bounds = [0, *cuts.tolist(), len(c)]
    return [c.take(np.arange(a, b)) for a, b in zip(bounds[:-1], bounds[1:])]


def inlier_mask(cluster: Cluster, tol_m: float, method: str = "theil_sen") -> np.ndarray:
    """Readings within ``tol_m`` (m) of the cluster's robust y-t line
    (``method``: ``"theil_sen"``, :func:`theil_sen`, or ``"consensus"``,
    :func:`consensus_line`; by 10-fold CV on seeds 7 and 11 Theil-Sen with
    0.5 m did better, 96.4-96.8 % against 93.6-93.9 % at k=5).

    Readings at a body's edge mix the person's and the background's return
    and fall between them; they sit far off the walker's y-t line and would
    tilt a least-squares fit of a short cluster."""
    if method == "consensus":
        a, b = consensus_line(cluster.t, cluster.y, tol_m)
    elif method == "theil_sen":
        a, b = theil_sen(cluster.t, cluster.y)
    else:
        raise ValueError(f"method must be 'consensus' or 'theil_sen', got {method!r}")
    return np.abs(cluster.y - (a + b * cluster.t)) <= tol_m


def prune(cluster: Cluster, tol_m: float | None, method: str = "theil_sen") -> Cluster:
    """``cluster`` without the readings off its robust y-t line (unchanged for ``tol_m=None``)."""
    if tol_m is None or len(cluster) < 3:
        return cluster
    m = inlier_mask(cluster, tol_m, method)
    return cluster if m.all() else cluster.take(m)


def cluster_features(cluster: Cluster) -> np.ndarray:
    """``[x-t slope, y-t slope]`` (m/s) of the straight lines fitted to the cluster."""
    return np.array([line_slope(cluster.t, cluster.x), line_slope(cluster.t, cluster.y)])


# --- 6. the classifier ------------------------------------------------------------------

MODEL_FORMAT = "depthfusion.ir_direction.knn"


class MotionDirectionClassifier:
    """kNN over the two slope features (scikit-learn ``KNeighborsClassifier``).

    ``k`` neighbours (1, 3 or 5 in the dissertation), uniform votes,
    Euclidean distance. With ``scale=True`` (default) each feature is first
    standardised by the training set's mean and standard deviation
    (scikit-learn ``StandardScaler``): the x-t slopes spread less than the
    y-t slopes, and unscaled distances would let the y-t slope dominate;
    ``scale=False`` is the dissertation's plain kNN on the raw slopes (m/s).
    ``meta`` is free
    JSON-able data stored with the model (e.g. the pipeline parameters and
    the training seed). Models are saved as JSON or npz -- never pickle.
    """

    def __init__(self, k: int = 5, scale: bool = True, meta: dict | None = None):
        self.k = int(k)
        self.scale = bool(scale)
        self.meta = dict(meta or {})
        self._knn = None
        self.X_: np.ndarray | None = None
        self.y_: np.ndarray | None = None

    def fit(self, X, y) -> "MotionDirectionClassifier":
        from sklearn.neighbors import KNeighborsClassifier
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
        from sklearn.neighbors import KDTree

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
        return self._knn.classes_

    FAST_BELOW = 16
    """Batches smaller than this go through :meth:`predict_fast`."""

    def predict(self, X) -> np.ndarray:
        """Labels of ``(n, 2)`` features; one batched call (empty input -> empty).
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
        return float(np.mean(self.predict(X) == np.asarray(y)))

    # --- persistence (data only) ---
    def to_dict(self) -> dict:
        if self.X_ is None:
            raise RuntimeError("MotionDirectionClassifier is not fitted")
        return {
            "format": MODEL_FORMAT,
            "version": 1,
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
        d = self.to_dict()
        if path.suffix == ".npz":
            buf = io.BytesIO()
            np.savez(buf, format=np.array(MODEL_FORMAT), version=np.array(1), k=np.array(self.k), scale=np.array(self.scale),
                     X=self.X_, y=self.y_.astype(str), meta=np.array(json.dumps(self.meta, sort_keys=True)))
            atomic_write_bytes(path, buf.getvalue())
        else:
            atomic_write_text(path, json.dumps(d, indent=1, sort_keys=True) + "\n")
        os.chmod(path, 0o644)          # a data file, readable like any other (mkstemp makes it 0600)
        return path

    @classmethod
    def from_dict(cls, d: dict, where: str = "model") -> "MotionDirectionClassifier":
        if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
            raise InputError(where, "format", f"not a depthfusion motion-direction model (expected format {MODEL_FORMAT!r})")
        try:
            k = int(d["k"])
            scale = bool(d.get("scale", False))
            X = np.asarray(d["X"], dtype=float)
            y = [str(v) for v in d["y"]]
            meta = d.get("meta") or {}
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(where, None, f"malformed model file ({exc})") from None
        if X.ndim != 2 or X.shape[1] != 2 or len(X) != len(y) or len(X) < k or k < 1 or not np.all(np.isfinite(X)):
            raise InputError(where, "X", f"expected an (n, 2) finite feature array with n >= k and one label per row")
        try:
            return cls(k=k, scale=scale, meta=meta).fit(X, y)
        except ValueError as exc:
            raise InputError(where, "y", str(exc)) from None

    @classmethod
    def load(cls, path: str | Path) -> "MotionDirectionClassifier":
        """Read a model written by :meth:`save`; a missing or bad file -> :class:`InputError`."""
        path = Path(path)
        where = str(path)
        if not path.is_file():
            raise InputError(where, None, "model file not found")
        if path.suffix == ".npz":
            try:
                with np.load(path, allow_pickle=False) as z:
                    d = {
                        "format": str(z["format"]),
                        "k": int(z["k"]),
                        "scale": bool(z["scale"]) if "scale" in z.files else False,
                        "X": z["X"],
                        "y": [str(v) for v in z["y"]],
                        "meta": json.loads(str(z["meta"])),
                    }
            except Exception as exc:  # zip errors, missing arrays, object arrays ...
                raise InputError(where, None, f"not a readable npz model ({type(exc).__name__}: {exc})") from None
        else:
            try:
                d = json.loads(path.read_text(encoding="utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise InputError(where, None, f"not a JSON model ({exc})") from None
        return cls.from_dict(d, where)


# --- 7. the windowed pipeline -----------------------------------------------------------

@dataclass
class PipelineParams:
    """Parameters of :class:`DirectionPipeline` (SI units)."""

    window_s: float = 1.0
    hop_s: float = 0.5
    cluster_separation_m: float = DEFAULT_SEPARATION_M
    bin_width_m: float = 0.1524
    max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS
    min_readings: int = 3
    threshold_m: float = DEFAULT_THRESHOLD_M
    outlier_tol_m: float | None = 0.5
    merge_rule: str = "nearest"
    split_gaps: bool = True
    robust_line: str = "theil_sen"

    def to_dict(self) -> dict:
        return dict(self.__dict__)


class DirectionPipeline:
    """Sections 2.3.3's processing over a whole IR log.

    The log is cut into windows ``[t0 + i*hop_s, t0 + i*hop_s + window_s)``
    (``t0`` = the first reading; the last window reaches the last reading).
    In each window the kept readings (``background``, default a fixed 12 ft
    threshold within the rig's valid interval) are clustered by Eq. 2; with
    ``params.outlier_tol_m`` set (default 0.5 m, chosen by 10-fold CV on a data set of seed 7, not the experiment's; ``None`` = the plain
    method) every range cluster and super-cluster is pruned of readings more
    than that off its robust Theil-Sen y-t line (mixed edge returns, spurious
    readings -- an addition to the dissertation); clusters are merged by Eq. 3, and every super-cluster with at least ``min_readings`` readings
    at two or more instants becomes a :class:`Cluster` with its features.
    :meth:`classify` labels them with one batched ``predict``.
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

    def window_starts(self, log: IRLog) -> np.ndarray:
        """Start times (s) of the windows covering ``log``."""
        if len(log) == 0:
            return np.zeros(0)
        t0, t1 = float(log.t.min()), float(log.t.max())
        p = self.params
        n = max(0, int(math.ceil((t1 - t0 - p.window_s) / p.hop_s - 1e-9))) + 1
        return t0 + p.hop_s * np.arange(n)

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
            parts += [prune(piece, p.outlier_tol_m, p.robust_line) for piece in pieces]
        supers = merge_clusters(parts, p.max_time_gap_s, p.max_speed_mps, self.sample_period_s, p.merge_rule)
        out = []
        for c in supers:
            c = prune(c, p.outlier_tol_m, p.robust_line)
            if len(c) >= p.min_readings and c.t_end > c.t_start:
                c.features = cluster_features(c)
                out.append(c)
        return out

    def clusters(self, log: IRLog) -> list[Cluster]:
        """Every cluster of every window of ``log``, in window order."""
        t, x, y, r, s = self._prepare(log)
        out: list[Cluster] = []
        eps = 1e-9
        for w0 in self.window_starts(log):
            a = int(np.searchsorted(t, w0 - eps, side="left"))
            b = int(np.searchsorted(t, w0 + self.params.window_s - eps, side="left"))
            out.extend(self.window_clusters(t[a:b], x[a:b], y[a:b], r[a:b], s[a:b], float(w0)))
        return out

    def clusters_between(self, log: IRLog, t_start: float, t_end: float) -> list[Cluster]:
        """The clusters of the single window ``[t_start, t_end)`` (s) of ``log``."""
        t, x, y, r, s = self._prepare(log)
        eps = 1e-9
        a = int(np.searchsorted(t, t_start - eps, side="left"))
        b = int(np.searchsorted(t, t_end - eps, side="left"))
        return self.window_clusters(t[a:b], x[a:b], y[a:b], r[a:b], s[a:b], float(t_start))

    def window_arrays(self, log: IRLog):
        """``(t, x, y, range_m, sensor)`` of the kept readings of ``log`` in time
        order, the input of :meth:`window_clusters` / :meth:`classify_window`."""
        return self._prepare(log)

    def classify_window(self, t, x, y, r, s, window_start: float = math.nan) -> list[Cluster]:
        """The streaming path: clusters of one window's arrays, labelled."""
        cs = self.window_clusters(t, x, y, r, s, window_start)
        if cs:
            for c, lab in zip(cs, self.classifier.predict(np.array([c.features for c in cs]))):
                c.label = str(lab)
        return cs

    def classify(self, log: IRLog) -> list[Cluster]:
        """:meth:`clusters` with ``label`` set by the classifier (one batched predict)."""
        if self.classifier is None:
            raise RuntimeError("DirectionPipeline.classify needs a classifier")
        cs = self.clusters(log)
        if cs:
            labels = self.classifier.predict(np.array([c.features for c in cs]))
            for c, lab in zip(cs, labels):
                c.label = str(lab)
        return cs

    def events(self, log: IRLog, **kwargs) -> list["Event"]:
        """:meth:`classify`, then :func:`group_events` with this pipeline's
        parameters, classifier and sensor period: one :class:`Event` per
        motion (keyword arguments pass through to :func:`group_events`)."""
        kwargs.setdefault("params", self.params)
        kwargs.setdefault("sample_period_s", self.sample_period_s)
        return group_events(self.classify(log), self.classifier, **kwargs)


# --- 8. events: one answer per motion -------------------------------------------------------

EVENT_LABEL_METHODS = ("refit", "vote")


@dataclass
class Event:
    """One object's motion over several (overlapping) windows.

    ``t_start`` / ``t_end`` (s) span its readings; ``range_m`` (m) is their
    mean range and ``lateral_m`` (m) their mean lateral position in the rig
    frame; ``n_readings`` counts distinct readings (a reading seen by two
    overlapping windows counts once); ``features`` are the event's
    ``[x-t slope, y-t slope]`` (m/s) refitted on the union of its readings;
    ``label`` is the event's class; ``clusters`` are the per-window
    :class:`Cluster` objects it was built from, in time order; ``readings``
    is the union itself (a :class:`Cluster`, pruned of readings off its
    robust y-t line when the refit used pruning); ``votes`` maps each
    per-window label to the number of readings of the clusters carrying it.
    """

    t_start: float
    t_end: float
    range_m: float
    lateral_m: float
    label: str | None
    n_readings: int
    features: np.ndarray
    clusters: list
    readings: Cluster | None = None
    votes: dict | None = None

    def to_dict(self) -> dict:
        """The JSON view: times (s), mean range (m), mean lateral position (m), label, counts, slopes (m/s)."""
        out = {
            "t_start": self.t_start,
            "t_end": self.t_end,
            "range_m": self.range_m,
            "lateral_m": self.lateral_m,
            "label": self.label,
            "n_readings": self.n_readings,
            "n_clusters": len(self.clusters),
        }
        out.update({name: float(v) for name, v in zip(FEATURE_NAMES, self.features)})
        return out


def within_reach(a: Cluster, b: Cluster, max_gap_s: float = DEFAULT_MAX_TIME_GAP_S,
                 max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = 0.1,
                 lateral: bool = True) -> bool:
    """Could one walker have produced both clusters (possibly the same readings)?

    Eq. 3's ``"nearest"`` rule (:func:`should_merge`) applied across windows:
    some reading of ``a`` and some reading of ``b`` at most ``max_gap_s`` (s)
    apart whose ranges differ by less than ``max_speed_mps * (|dt| +
    sample_period_s)`` -- and, with ``lateral=True`` (the addition for
    events), whose lateral positions differ by less than the same reach.
    Clusters of overlapping windows that share readings always qualify
    (``dt = 0``, no displacement). With ``lateral=False`` and ``max_gap_s``
    just above Eq. 3's 0.5 s this is :func:`should_merge` (rule ``"nearest"``)
    with the time bound inclusive.
    """
    if len(a) == 0 or len(b) == 0:
        return False
    dt = np.abs(a.t[:, None] - b.t[None, :])
    reach = max_speed_mps * (dt + sample_period_s)
    ok = (dt <= max_gap_s + 1e-9) & (np.abs(a.y[:, None] - b.y[None, :]) < reach)
    if lateral:
        ok &= np.abs(a.x[:, None] - b.x[None, :]) < reach
    return bool(ok.any())


def _union(parts: Sequence[Cluster]) -> Cluster:
    """The readings of ``parts`` without duplicates (same time and sensor), in time order."""
    c = Cluster.concat(list(parts))
    if len(c) < 2:
        return c
    key = np.stack([c.t, c.sensor.astype(float)], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    return c.take(np.sort(first))


EVENT_FIT_MAX_READINGS = 600
"""Above this many readings an event's robust line is estimated from an evenly
spaced subsample of that size (the robust fits are O(n^2) in memory)."""


def _prune_event(c: Cluster, tol_m: float | None, method: str) -> Cluster:
    """:func:`prune` for an event's union, with the robust line of a long
    event fitted on :data:`EVENT_FIT_MAX_READINGS` evenly spaced readings."""
    if tol_m is None or len(c) < 3:
        return c
    if len(c) <= EVENT_FIT_MAX_READINGS:
        return prune(c, tol_m, method)
    sub = c.take(np.linspace(0, len(c) - 1, EVENT_FIT_MAX_READINGS).round().astype(int))
    if method == "consensus":
        a, b = consensus_line(sub.t, sub.y, tol_m)
    elif method == "theil_sen":
        a, b = theil_sen(sub.t, sub.y)
    else:
        raise ValueError(f"method must be 'consensus' or 'theil_sen', got {method!r}")
    m = np.abs(c.y - (a + b * c.t)) <= tol_m
    return c if m.all() else c.take(m)


def _tracks(clusters: Sequence[Cluster], max_gap_s: float, max_speed_mps: float, sample_period_s: float,
            lateral: bool) -> list[list[int]]:
    """Connected components (union-find) of the 'same object' relation; indices in time order."""
    n = len(clusters)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    order = sorted(range(n), key=lambda i: (clusters[i].t_start, clusters[i].t_end))
    for ii, i in enumerate(order):
        a = clusters[i]
        for j in order[ii + 1:]:
            b = clusters[j]
            if b.t_start - a.t_end > max_gap_s + 1e-9:
                break                      # sorted by start: later ones start even later
            if find(i) != find(j) and within_reach(a, b, max_gap_s, max_speed_mps, sample_period_s, lateral):
                parent[find(j)] = find(i)
    groups: dict[int, list[int]] = {}
    for i in order:
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values(), key=lambda g: (clusters[g[0]].t_start, clusters[g[0]].t_end))


def _phases(track: list[Cluster], min_phase_s: float) -> list[list[Cluster]]:
    """Cut a track into runs of equal per-window label; runs spanning less than
    ``min_phase_s`` (s) are merged, shortest first, into their longer neighbour."""
    mid = sorted(track, key=lambda c: (0.5 * (c.t_start + c.t_end), c.t_start))
    runs: list[list[Cluster]] = []
    for c in mid:
        if runs and runs[-1][-1].label == c.label:
            runs[-1].append(c)
        else:
            runs.append([c])

    def span(run):
        return max(c.t_end for c in run) - min(c.t_start for c in run)

    while len(runs) > 1:
        k = min(range(len(runs)), key=lambda i: (span(runs[i]), i))
        if span(runs[k]) >= min_phase_s:
            break
        if k == 0:
            into = 1
        elif k == len(runs) - 1:
            into = k - 1
        else:
            into = k - 1 if span(runs[k - 1]) >= span(runs[k + 1]) else k + 1
        lo, hi = min(k, into), max(k, into)
        runs[lo:hi + 1] = [runs[lo] + runs[hi]]
    return runs


def group_events(clusters: Sequence[Cluster], classifier: "MotionDirectionClassifier | None" = None, *,
                 params: PipelineParams | None = None, max_gap_s: float | None = None,
                 sample_period_s: float = 0.1, label_method: str = "refit", min_phase_s: float | None = None,
                 lateral: bool = True) -> list[Event]:
    """Join per-window clusters into events -- one answer per motion.

    1. **Same object.** Two clusters belong to one object if they are at
       most ``max_gap_s`` (s; default ``params.hop_s``, 0.5 s) apart in time
       (overlap counts) and within a walker's reach (:func:`within_reach`:
       Eq. 3's bound ``params.max_speed_mps`` on the range -- and lateral --
       change between some pair of their readings); the relation is closed
       transitively into *tracks*.
    2. **Motion phases.** A track is cut where the per-window label changes
       (a person standing, walking away, standing again is three events);
       a run spanning less than ``min_phase_s`` (s; default
       ``params.window_s``, 1 s) is merged, shortest first, into its longer
       neighbour, so the mislabelled edge windows of a crossing (few
       readings) join its middle. Unlabelled clusters (``classifier=None``,
       ``label`` unset) are not cut: one event per track.
    3. **Label.** ``label_method="refit"`` (default): the features are
       refitted on the union of the event's distinct readings -- pruned of
       readings off its robust y-t line like a window's super-cluster -- and
       classified, the event being "the cluster of the motion" of section
       2.3 -- the more faithful choice. Measured on simulated runs (the 7
       scenarios of ``scenarios/ir`` at noise seeds 0-9 and 2 x 140 random
       ``ir_direction_data`` instances, seeds 4242/4243), the event covering
       the motion was right 327/350 times with refit, 324/350 with vote --
       a tie within noise; refit 69/70 and vote 67/70 on the shipped
       scenarios (``tests/test_ir_events.py``).
       ``label_method="vote"``: the per-window label with the most readings
       (the refitted features are still reported). Without a classifier the
       refit labels nothing (``label`` None) and "vote" uses the clusters'
       labels.

    With a ``classifier``, clusters whose ``label`` is unset are labelled in
    place first (features as computed by the pipeline).

    ``params`` supplies the Eq. 3 speed bound, the pruning tolerance and the
    defaults above (default :class:`PipelineParams`); ``sample_period_s`` is
    the sensor period (s). Events are returned ordered by start time.
    """
    if label_method not in EVENT_LABEL_METHODS:
        raise ValueError(f"label_method must be one of {', '.join(EVENT_LABEL_METHODS)}, got {label_method!r}")
    p = params or PipelineParams()
    gap = p.hop_s if max_gap_s is None else float(max_gap_s)
    min_phase = p.window_s if min_phase_s is None else float(min_phase_s)
    cs = [c for c in clusters if len(c)]
    if classifier is not None:
        todo = [c for c in cs if c.label is None]
        if todo:
            feats = np.array([c.features if c.features is not None else cluster_features(c) for c in todo])
            for c, lab in zip(todo, classifier.predict(feats)):
                c.label = str(lab)
    pieces: list[list[Cluster]] = []
    for idx in _tracks(cs, gap, p.max_speed_mps, sample_period_s, lateral):
        track = [cs[i] for i in idx]
        if all(c.label is not None for c in track):
            pieces.extend(_phases(track, min_phase))
        else:
            pieces.append(sorted(track, key=lambda c: (c.t_start, c.t_end)))
    events: list[Event] = []
    for part in pieces:
        part = sorted(part, key=lambda c: (c.t_start, c.t_end))
        union = _union(part)
        fitted = _prune_event(union, p.outlier_tol_m, p.robust_line)
        feats = cluster_features(fitted)
        votes: dict[str, int] = {}
        for c in part:
            if c.label is not None:
                votes[c.label] = votes.get(c.label, 0) + len(c)
        events.append(Event(t_start=union.t_start, t_end=union.t_end, range_m=union.mean_range_m,
                            lateral_m=union.lateral_m, label=None, n_readings=len(union), features=feats,
                            clusters=part, readings=fitted, votes=votes))
    if label_method == "refit":
        if classifier is not None and events:
            for e, lab in zip(events, classifier.predict(np.array([e.features for e in events]))):
                e.label = str(lab)
    else:
        for e in events:
            if e.votes:
                # most readings; ties -> the label of the biggest single cluster
                best = max(e.votes.values())
                tied = [lab for lab, v in e.votes.items() if v == best]
                e.label = tied[0] if len(tied) == 1 else max((c for c in e.clusters if c.label in tied), key=len).label
    events.sort(key=lambda e: (e.t_start, e.t_end))
    return events

