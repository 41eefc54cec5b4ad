"""Straight-line fits of readings against time: least squares, the robust lines, and pruning clusters by them.

:func:`line_slope` (least squares) gives the features; :func:`theil_sen`
and :func:`consensus_line` are the robust y-t lines that :func:`prune`
uses to drop readings off a walker's line -- the addition to the
dissertation that :class:`~.params.PipelineParams` can switch off
(``outlier_tol_m=None``). Times in seconds, positions in metres.
"""

from __future__ import annotations

import numpy as np

from algorithms.classification.ir_direction.cluster import Cluster

ROBUST_LINES = ("theil_sen", "consensus")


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


def robust_line(t, v, tol: float, method: str = "theil_sen") -> tuple[float, float]:
    """``(a, b)`` of the robust line ``v = a + b t`` by ``method``:
    ``"theil_sen"`` (:func:`theil_sen`) or ``"consensus"``
    (:func:`consensus_line`, inliers within ``tol``)."""
    if method == "consensus":
        return consensus_line(t, v, tol)
    if method == "theil_sen":
        return theil_sen(t, v)
    raise ValueError(f"method must be 'consensus' or 'theil_sen', got {method!r}")


def inlier_mask(cluster: Cluster, tol_m: float, method: str = "theil_sen") -> np.ndarray:
    """Readings within ``tol_m`` (m) of the cluster's robust y-t line
    (:func:`robust_line`; by 10-fold CV on seeds 7 and 11 Theil-Sen with
    0.5 m did better than the consensus line, 96.4-96.8 % against
    93.6-93.9 % at k=5).

    Readings at a body's edge mix the person's and the background's return
    and fall between them; they sit far off the walker's y-t line and would
    tilt a least-squares fit of a short cluster."""
    a, b = robust_line(cluster.t, cluster.y, tol_m, method)
    return np.abs(cluster.y - (a + b * cluster.t)) <= tol_m


def prune(cluster: Cluster, tol_m: float | None, method: str = "theil_sen") -> Cluster:
    """``cluster`` without the readings more than ``tol_m`` (m) off its robust
    y-t line (unchanged for ``tol_m=None`` or fewer than 3 readings)."""
    if tol_m is None or len(cluster) < 3:
        return cluster
    m = inlier_mask(cluster, tol_m, method)
    return cluster if m.all() else cluster.take(m)
