"""Steps 2-3 of section 2.3: the range histogram's regional peaks and Eq. 2, iterative range clustering.

:func:`histogram_peaks` gives the initial cluster means (peaks of the range
histogram at least one cluster separation apart); :func:`cluster_ranges`
runs Eq. 2 from them until the assignment is stable. Ranges in metres.
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.classification.ir_direction.constants import DEFAULT_BIN_WIDTH_M, DEFAULT_SEPARATION_M

DEFAULT_MAX_ITER = 10
"""Passes of Eq. 2 at most (it is usually stable after two or three)."""


def _regional_maxima(c: list[int]) -> list[float]:
    """Bin positions (fractional for a flat run: its middle) of the bins whose
    positive count is above both neighbours."""
    n = len(c)
    peaks = []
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
    return peaks


def _suppress(centres: np.ndarray, peaks: list[float], c: list[int], min_separation_m: float) -> np.ndarray:
    """Non-maximum suppression: keep a peak only if no higher one (ties: the
    nearer range) lies within ``min_separation_m`` (m); increasing range."""
    height = [c[int(round(pk - 0.25))] for pk in peaks]   # count of the (left-middle) plateau bin
    order = sorted(range(len(centres)), key=lambda i: (-height[i], centres[i]))
    kept: list[float] = []
    for i in order:
        if all(abs(centres[i] - k) >= min_separation_m - 1e-12 for k in kept):
            kept.append(float(centres[i]))
    return np.array(sorted(kept))


def histogram_peaks(range_m, bin_width_m: float = DEFAULT_BIN_WIDTH_M,
                    min_separation_m: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Range histogram and its regional maxima.

    Returns ``(counts, edges, peaks_m)``: bin counts, bin edges (m, bins of
    ``bin_width_m`` aligned to multiples of it) and the centres (m) of the
    regional peaks -- bins whose count is positive and above both
    neighbours; a flat run of equal maximal bins gives one peak at its middle.

    With ``min_separation_m`` (m) a peak is *regional* only if no higher peak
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
    c = counts.tolist()
    peaks = _regional_maxima(c)
    centres = lo + bin_width_m * (np.asarray(peaks, dtype=float) + 0.5)
    if min_separation_m is not None and len(centres) > 1:
        centres = _suppress(centres, peaks, c, min_separation_m)
    return counts, edges, centres


def _assign(ranges: list[float], seeds: list[float], sep: float) -> list[int]:
    """One pass of Eq. 2 over ``ranges`` (m) in time order; running cluster means."""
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


def _renumber(labels: list[int]) -> list[int]:
    """Labels renumbered 0, 1, ... in order of first appearance."""
    order: dict[int, int] = {}
    return [order.setdefault(lab, len(order)) for lab in labels]


def _means(r: list[float], labels: list[int]) -> list[float]:
    """Mean range (m) of every cluster ``0 .. max(labels)``."""
    k = max(labels) + 1
    sums = [0.0] * k
    counts = [0] * k
    for d, lab in zip(r, labels):
        sums[lab] += d
        counts[lab] += 1
    return [s / c for s, c in zip(sums, counts)]


def cluster_ranges(range_m, seeds_m=None, cluster_separation_m: float = DEFAULT_SEPARATION_M,
                   bin_width_m: float = DEFAULT_BIN_WIDTH_M, max_iter: int = DEFAULT_MAX_ITER) -> np.ndarray:
    """Eq. 2: cluster labels (0, 1, ...) of ``range_m`` (m, in time order).

    Each reading joins the cluster whose mean is nearest if
    ``|d - mean| < cluster_separation_m`` (m); otherwise it forms a new
    cluster. The initial means are ``seeds_m`` (m; default: the regional
    peaks of the range histogram, :func:`histogram_peaks`, at least one
    separation apart). The pass is repeated with the means it ended with as
    the new seeds until the labels no longer change (at most ``max_iter``
    passes), which leaves tight clusters: every member lies within the
    separation of its cluster's mean. Labels are renumbered in order of first
    appearance; empty seed clusters disappear.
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
        new = _renumber(_assign(r, seeds, cluster_separation_m))
        if new == labels:
            break
        labels = new
        seeds = _means(r, labels)
    return np.asarray(labels, dtype=int)
