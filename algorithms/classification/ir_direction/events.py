"""Step 8 of section 2.3: one answer per motion -- per-window clusters grouped into :class:`Event` s.

A motion is seen by several overlapping windows; :func:`group_events` joins
the clusters one object could have produced (:func:`within_reach`: Eq. 3
across windows, plus lateral continuity), cuts them into motion phases and
labels each event from the slopes refitted on the union of its readings.
Times in seconds, positions in metres, slopes in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from algorithms.classification.ir_direction.cluster import Cluster
from algorithms.classification.ir_direction.constants import (
    DEFAULT_MAX_SPEED_MPS,
    DEFAULT_MAX_TIME_GAP_S,
    DEFAULT_SAMPLE_PERIOD_S,
    FEATURE_NAMES,
)
from algorithms.classification.ir_direction.features import cluster_features
from algorithms.classification.ir_direction.lines import prune, robust_line
from algorithms.classification.ir_direction.params import PipelineParams

if TYPE_CHECKING:
    from algorithms.classification.ir_direction.classifier import MotionDirectionClassifier

EVENT_LABEL_METHODS = ("refit", "vote")
"""How :func:`group_events` can label an event."""

DEFAULT_EVENT_LABEL = "refit"
"""How :func:`group_events` labels an event unless told otherwise."""

EVENT_FIT_MAX_READINGS = 600
"""Above this many readings an event's robust line is estimated from an evenly
spaced subsample of that size (the robust fits are O(n^2) in memory)."""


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
                 max_speed_mps: float = DEFAULT_MAX_SPEED_MPS, sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S,
                 lateral: bool = True) -> bool:
    """Could one walker have produced both clusters (possibly the same readings)?

    Eq. 3's ``"nearest"`` rule (:func:`~.merging.should_merge`) applied
    across windows: some reading of ``a`` and some reading of ``b`` at most
    ``max_gap_s`` (s) apart whose ranges differ by less than
    ``max_speed_mps * (|dt| + sample_period_s)`` (m) -- and, with
    ``lateral=True`` (the addition for events), whose lateral positions
    differ by less than the same reach. Clusters of overlapping windows that
    share readings always qualify (``dt = 0``, no displacement). With
    ``lateral=False`` and ``max_gap_s`` just above Eq. 3's 0.5 s this is
    :func:`~.merging.should_merge` (rule ``"nearest"``) with the time bound
    inclusive.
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


def _prune_event(c: Cluster, tol_m: float | None, method: str) -> Cluster:
    """:func:`~.lines.prune` for an event's union, with the robust line of a long
    event fitted on :data:`EVENT_FIT_MAX_READINGS` evenly spaced readings."""
    if tol_m is None or len(c) < 3:
        return c
    if len(c) <= EVENT_FIT_MAX_READINGS:
        return prune(c, tol_m, method)
    sub = c.take(np.linspace(0, len(c) - 1, EVENT_FIT_MAX_READINGS).round().astype(int))
    a, b = robust_line(sub.t, sub.y, tol_m, method)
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


def _span(run: list[Cluster]) -> float:
    """Time (s) from the first reading to the last of a run of clusters."""
    return max(c.t_end for c in run) - min(c.t_start for c in run)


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
    while len(runs) > 1:
        k = min(range(len(runs)), key=lambda i: (_span(runs[i]), i))
        if _span(runs[k]) >= min_phase_s:
            break
        if k == 0:
            into = 1
        elif k == len(runs) - 1:
            into = k - 1
        else:
            into = k - 1 if _span(runs[k - 1]) >= _span(runs[k + 1]) else k + 1
        lo, hi = min(k, into), max(k, into)
        runs[lo:hi + 1] = [runs[lo] + runs[hi]]
    return runs


def _label_unset(cs: list[Cluster], classifier: "MotionDirectionClassifier") -> None:
    """Label in place the clusters whose ``label`` is unset (one batched predict)."""
    todo = [c for c in cs if c.label is None]
    if todo:
        feats = np.array([c.features if c.features is not None else cluster_features(c) for c in todo])
        for c, lab in zip(todo, classifier.predict(feats)):
            c.label = str(lab)


def _make_event(part: list[Cluster], p: PipelineParams) -> Event:
    """The (unlabelled) event of the clusters ``part``: union, pruned refit, reading-weighted votes."""
    part = sorted(part, key=lambda c: (c.t_start, c.t_end))
    union = _union(part)
    fitted = _prune_event(union, p.outlier_tol_m, p.robust_line)
    votes: dict[str, int] = {}
    for c in part:
        if c.label is not None:
            votes[c.label] = votes.get(c.label, 0) + len(c)
    return Event(t_start=union.t_start, t_end=union.t_end, range_m=union.mean_range_m, lateral_m=union.lateral_m,
                 label=None, n_readings=len(union), features=cluster_features(fitted), clusters=part,
                 readings=fitted, votes=votes)


def _vote(e: Event) -> str | None:
    """The label with the most readings; ties -> the label of the biggest single cluster."""
    if not e.votes:
        return None
    best = max(e.votes.values())
    tied = [lab for lab, v in e.votes.items() if v == best]
    return tied[0] if len(tied) == 1 else max((c for c in e.clusters if c.label in tied), key=len).label


def group_events(clusters: Sequence[Cluster], classifier: "MotionDirectionClassifier | None" = None, *,
                 params: PipelineParams | None = None, max_gap_s: float | None = None,
                 sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S, label_method: str = DEFAULT_EVENT_LABEL,
                 min_phase_s: float | None = None, lateral: bool = True) -> list[Event]:
    """Join per-window clusters into events -- one answer per motion.

    1. **Same object.** Two clusters belong to one object if they are at
       most ``max_gap_s`` (s; default ``params.hop_s``) apart in time
       (overlap counts) and within a walker's reach (:func:`within_reach`:
       Eq. 3's bound ``params.max_speed_mps`` on the range -- and lateral --
       change between some pair of their readings); the relation is closed
       transitively into *tracks*.
    2. **Motion phases.** A track is cut where the per-window label changes
       (a person standing, walking away, standing again is three events);
       a run spanning less than ``min_phase_s`` (s; default
       ``params.window_s``) is merged, shortest first, into its longer
       neighbour, so the mislabelled edge windows of a crossing (few
       readings) join its middle. Unlabelled clusters (``classifier=None``,
       ``label`` unset) are not cut: one event per track.
    3. **Label.** ``label_method="refit"`` (default): the features are
       refitted on the union of the event's distinct readings -- pruned of
       readings off its robust y-t line like a window's super-cluster -- and
       classified, the event being "the cluster of the motion" of section
       2.3 -- the more faithful choice. ``depthfusion experiment
       ir-direction --select`` compares refit and vote end to end on the
       tuning seeds' data sets (default 7 and 11); an earlier hand-run
       comparison, with no committed command behind it, found them tied
       within noise (327/350 vs 324/350 motions right on the shipped
       scenarios at noise seeds 0-9 plus 280 random instances), and on the
       shipped scenarios alone ``scenarios/cli`` tests pin every class at
       seeds 0 and 1 (69/70 right over seeds 0-9 with the shipped model and
       :func:`motion_event`; the miss is left_to_right at seed 3, a spurious
       reading). ``label_method="vote"``: the per-window label with the
       most readings (the refitted features are still reported). Without a
       classifier the refit labels nothing (``label`` None) and "vote" uses
       the clusters' labels.

    With a ``classifier``, clusters whose ``label`` is unset are labelled in
    place first (features as computed by the pipeline). ``params`` supplies
    the Eq. 3 speed bound, the pruning tolerance and the defaults above
    (default :class:`PipelineParams`); ``sample_period_s`` is the sensor
    period (s). Events are returned ordered by start time.
    """
    if label_method not in EVENT_LABEL_METHODS:
        raise ValueError(f"label_method must be one of {', '.join(EVENT_LABEL_METHODS)}, got {label_method!r}")
    p = params or PipelineParams()
    gap = p.hop_s if max_gap_s is None else float(max_gap_s)
    min_phase = p.window_s if min_phase_s is None else float(min_phase_s)
    cs = [c for c in clusters if len(c)]
    if classifier is not None:
        _label_unset(cs, classifier)
    pieces: list[list[Cluster]] = []
    for idx in _tracks(cs, gap, p.max_speed_mps, sample_period_s, lateral):
        track = [cs[i] for i in idx]
        if all(c.label is not None for c in track):
            pieces.extend(_phases(track, min_phase))
        else:
            pieces.append(sorted(track, key=lambda c: (c.t_start, c.t_end)))
    events = [_make_event(part, p) for part in pieces]
    if label_method == "refit":
        if classifier is not None and events:
            for e, lab in zip(events, classifier.predict(np.array([e.features for e in events]))):
                e.label = str(lab)
    else:
        for e in events:
            e.label = _vote(e)
    events.sort(key=lambda e: (e.t_start, e.t_end))
    return events


def motion_event(events: Sequence[Event], still_label: str = "stationary") -> Event | None:
    """The motion of a recording of one person, found without truth: of its labelled ``events``, the one
    with the most readings among those not labelled ``still_label``; if none moves, the event with the
    most readings (a person who only stood); ``None`` for no event (nothing in the beams).

    Why not simply the biggest event: a walker who stands in the beams before and after the walk
    (``away`` / ``towards``) gives three events, and the two standing ones hold more readings than the
    walk. Ties go to the earlier event.
    """
    if not events:
        return None
    moving = [e for e in events if e.label != still_label]
    pool = moving or list(events)
    best = max(e.n_readings for e in pool)
    return next(e for e in pool if e.n_readings == best)
