"""Step 4 of section 2.3: Eq. 3, time-domain merging of range clusters, and cutting clusters at time gaps.

:func:`should_merge` is Eq. 3 for one pair of clusters, :func:`merge_clusters`
applies it until no pair qualifies, :func:`split_in_time` cuts a range
cluster where Eq. 3 could not have joined its readings. Times in seconds,
positions in metres, speeds in m/s.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from algorithms.classification.ir_direction.cluster import Cluster
from algorithms.classification.ir_direction.constants import (
    DEFAULT_MAX_SPEED_MPS,
    DEFAULT_MAX_TIME_GAP_S,
    DEFAULT_SAMPLE_PERIOD_S,
)

MERGE_RULES = ("nearest", "junction")


def _junction(a: Cluster, b: Cluster) -> tuple[float, float]:
    """(time gap s, range gap m) between the end of ``a`` and the start of ``b``."""
    ta, tb = a.t_end, b.t_start
    ra = float(a.y[a.t == ta].mean())
    rb = float(b.y[b.t == tb].mean())
    return tb - ta, abs(rb - ra)


def should_merge(a: Cluster, b: Cluster, max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S,
                 max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S,
                 rule: str = "nearest") -> bool:
    """Eq. 3 for two range clusters, ``a`` starting no later than ``b``.

    ``time gap < 500 ms and range gap < time gap * 0.8``, read with the
    dissertation's units of feet and 100 ms sensor ticks: a walker covers at
    most 0.8 ft per tick, i.e. ``max_speed_mps`` = 2.44 m/s, a brisk walk
    (0.8 m/s or 0.8 ft/s would be slower than ordinary walking and would not
    join the range bands of a person walking away; 0.8 ft/ms is absurd).
    Time gaps are counted in whole ticks inclusively -- the speed bound is
    applied to ``|gap| + sample_period_s`` (s) -- so that two range bands a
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


def _first_mergeable(cs: list[Cluster], *args) -> tuple[int, int] | None:
    """The first pair ``(i, j)``, ``i < j``, that :func:`should_merge` accepts."""
    for i in range(len(cs)):
        for j in range(i + 1, len(cs)):
            if should_merge(cs[i], cs[j], *args):
                return i, j
    return None


def merge_clusters(clusters: Sequence[Cluster], max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S,
                   max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S,
                   rule: str = "nearest") -> list[Cluster]:
    """Eq. 3: join range clusters that one walker could have produced.

    Repeatedly merges the first pair ``(i, j)`` (ordered by start time) that
    :func:`should_merge` accepts until no pair qualifies. Returns the merged
    ("super") clusters ordered by start time. Empty clusters (a small piece
    that pruning emptied) are dropped: they have no time span to order by.
    """
    cs = sorted((c for c in clusters if len(c)), key=lambda c: (c.t_start, c.t_end))
    while len(cs) > 1:
        pair = _first_mergeable(cs, max_time_gap_s, max_speed_mps, sample_period_s, rule)
        if pair is None:
            break
        i, j = pair
        joined = Cluster.concat([cs[i], cs[j]])
        cs = [c for k, c in enumerate(cs) if k not in (i, j)] + [joined]
        cs.sort(key=lambda c: (c.t_start, c.t_end))
    return cs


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
