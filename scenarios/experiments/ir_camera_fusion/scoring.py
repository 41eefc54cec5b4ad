"""Scoring one tracker on one section 2.5 sequence against the target's ground truth.

Per frame the truth is the target's :class:`sensors.ImageTruth` in the camera
(``None`` when the dataset has none). The target counts as *visible* when its
visible fraction is at least :data:`VISIBLE_FRACTION` (a sliver seen behind
an occluder is not a trackable target, as in the x-z experiment's scoring).

* **Mean track error (Eq. 20)**: the mean distance (px) between the centre of
  the target's box and the tracker's box centre, over the frames where the
  target is visible -- evaluated three times per second (every
  ``fps / 3``-th frame, the dissertation's rate) and on every frame. A frame
  where the tracker reports no box counts with its last reported centre (a
  robot acting on the track keeps its last estimate); before any estimate the
  frame is skipped.
* **Success**: the Princeton/OTB success rate with the Princeton rule for
  hidden targets (overlap > 0.5; on frames where the target is not visible a
  tracker that reports no box is right), from :mod:`algorithms.metrics.tracking`.
* **Precision**: the share of the visible frames whose centre error is at most :data:`PRECISION_PX`
  (OTB's precision at 20 px; it suits a fixed-size box, whose overlap shrinks as the target walks away).
* **Lost while visible** / **tracked while hidden**: frames the tracker
  reported no box although the target was visible / a box although it was not.
* **Failures and restarts**: frames where the tracker declared a failure
  (entered its lost state) and where it restarted, as frame indices.
* **Recovery**: for each time the target reappears after being hidden for at
  least :data:`MIN_HIDDEN_S`, the time (s) until the tracker's box overlaps
  the target's by at least :data:`RECOVERED_IOU` again (``None``: never).
* **Off-target spells**: runs of at least :data:`OFF_TARGET_MIN_S` in which the target is visible and
  the tracker's box centre (its last one, when it reports none) lies outside the target's box -- the
  tracker has failed, whether the target was hidden before or not (a look-alike took it, it drifted).
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.metrics import tracking as tm

VISIBLE_FRACTION = 0.1
"""Visible fraction from which the target counts as visible (0..1)."""
EVALUATION_HZ = 3.0
"""The dissertation evaluates its trackers three times per second."""
MIN_HIDDEN_S = 0.2
"""A hidden spell shorter than this (s) is not an occlusion to recover from."""
RECOVERED_IOU = 0.3
"""Overlap with the target's box (IoU) from which a tracker is back on the target."""
OFF_TARGET_MIN_S = 1.0
"""Shortest run (s) of visible frames with the box centre off the target that counts as a failure."""
PRECISION_PX = 20.0
"""Centre error (px) up to which a frame counts as precisely tracked."""


def truth_arrays(images) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(full boxes (F, 4) px, visible boxes (F, 4) px, visible (F,) bool)`` from per-frame image truth."""
    full = tm.as_boxes([None if g is None else g.box_xyxy for g in images])
    vis_box = tm.as_boxes([None if g is None else g.visible_box_xyxy for g in images])
    visible = np.array([g is not None and g.visible(0.0) >= VISIBLE_FRACTION and g.box_xyxy is not None
                        for g in images], dtype=bool)
    return full, vis_box, visible


def held_centres(pred: np.ndarray) -> np.ndarray:
    """``(F, 2)`` box centres (px) with each missing one replaced by the last reported (NaN before the first)."""
    c = 0.5 * (pred[:, :2] + pred[:, 2:4])
    ok = np.isfinite(c).all(axis=1)
    idx = np.where(ok, np.arange(len(c)), -1)
    np.maximum.accumulate(idx, out=idx)
    out = np.full_like(c, np.nan)
    has = idx >= 0
    out[has] = c[idx[has]]
    return out


def mean_track_error(pred: np.ndarray, full: np.ndarray, visible: np.ndarray, step: int = 1) -> float:
    """Eq. 20 over every ``step``-th frame with the target visible (px; NaN if no frame qualifies)."""
    centres = held_centres(pred)
    truth = 0.5 * (full[:, :2] + full[:, 2:4])
    sel = np.zeros(len(pred), dtype=bool)
    sel[::max(1, step)] = True
    sel &= visible & np.isfinite(centres).all(axis=1)
    if not sel.any():
        return math.nan
    return float(np.mean(np.hypot(*(centres[sel] - truth[sel]).T)))


def precision(pred: np.ndarray, full: np.ndarray, visible: np.ndarray) -> float:
    """Share of the visible frames with the tracker's (held) centre within :data:`PRECISION_PX` of the truth's."""
    centres = held_centres(pred)
    truth = 0.5 * (full[:, :2] + full[:, 2:4])
    if not visible.any():
        return math.nan
    err = np.hypot(*(centres[visible] - truth[visible]).T)
    return float(np.mean(np.nan_to_num(err, nan=np.inf) <= PRECISION_PX))


def hidden_spells(visible: np.ndarray, times: np.ndarray) -> list[tuple[int, int]]:
    """``(first hidden frame, first visible frame after it)`` of every hidden spell of at least
    :data:`MIN_HIDDEN_S` that ends with the target visible again."""
    out, start = [], None
    for k, v in enumerate(visible):
        if not v and start is None and k > 0 and visible[k - 1]:
            start = k
        elif v and start is not None:
            if times[k] - times[start] >= MIN_HIDDEN_S:
                out.append((start, k))
            start = None
    return out


def recovery_times(pred: np.ndarray, full: np.ndarray, visible: np.ndarray, times: np.ndarray) -> list:
    """Per hidden spell, seconds from the target's reappearance until the tracker overlaps it (``None``: never)."""
    ov = tm.iou(pred, full)
    out = []
    for _, back in hidden_spells(visible, times):
        hit = np.flatnonzero((ov[back:] >= RECOVERED_IOU) & visible[back:])
        out.append(None if hit.size == 0 else round(float(times[back + hit[0]] - times[back]), 3))
    return out


def off_target_spells(pred: np.ndarray, full: np.ndarray, visible: np.ndarray, times: np.ndarray) -> list:
    """``[start (s), duration (s)]`` of every run of at least :data:`OFF_TARGET_MIN_S` of visible frames
    whose held box centre lies outside the target's box (hidden frames neither break nor extend a run)."""
    c = held_centres(pred)
    inside = ((c[:, 0] >= full[:, 0]) & (c[:, 0] <= full[:, 2]) & (c[:, 1] >= full[:, 1])
              & (c[:, 1] <= full[:, 3]))
    off = visible & ~inside & np.isfinite(c).all(axis=1)
    out, start, last = [], None, None
    for k in np.flatnonzero(visible):
        if off[k]:
            start, last = (k if start is None else start), k
        elif start is not None:
            out.append((start, last))
            start = None
    if start is not None:
        out.append((start, last))
    return [[round(float(times[a]), 3), round(float(times[b] - times[a]), 3)] for a, b in out
            if times[b] - times[a] >= OFF_TARGET_MIN_S]


def score(pred_boxes, statuses, images, times, fps: float, events: dict | None = None) -> dict:
    """All the figures of one tracker on one sequence (see the module docstring).

    ``pred_boxes``/``statuses``/``images``/``times`` are per frame; ``events`` maps ``"failures"`` and
    ``"restarts"`` to frame indices (trackers without failure handling give none).
    """
    pred = tm.as_boxes(pred_boxes)
    full, vis_box, visible = truth_arrays(images)
    times = np.asarray(times, dtype=float)
    truth_for_success = np.where(visible[:, None], full, np.nan)
    r = tm.ptb_overlap(pred, truth_for_success)
    has_box = np.isfinite(pred).all(axis=1)
    step = max(1, int(round(fps / EVALUATION_HZ)))
    events = events or {}
    rec = recovery_times(pred, full, visible, times)
    return {
        "frames": int(len(pred)),
        "visible_frames": int(visible.sum()),
        "mean_track_error_px": _round(mean_track_error(pred, full, visible, step), 2),
        "mean_track_error_every_frame_px": _round(mean_track_error(pred, full, visible, 1), 2),
        "success": _round(tm.success_rate(r), 4),
        "precision_20px": _round(precision(pred, full, visible), 4),
        "lost_while_visible": int((~has_box & visible).sum()),
        "tracked_while_hidden": int((has_box & ~visible).sum()),
        "failures": [int(k) for k in events.get("failures", [])],
        "restarts": [int(k) for k in events.get("restarts", [])],
        "recovery_s": rec,
        "off_target_spells_s": off_target_spells(pred, full, visible, times),
        "status_counts": {s: int(sum(1 for x in statuses if x == s)) for s in sorted(set(statuses))},
    }


def error_curve(pred_boxes, images, fps: float) -> list:
    """Eq. 20's per-evaluation error (px, ``None`` where not evaluated) at 3 Hz, for Fig. 17's plot."""
    pred = tm.as_boxes(pred_boxes)
    full, _, visible = truth_arrays(images)
    centres = held_centres(pred)
    truth = 0.5 * (full[:, :2] + full[:, 2:4])
    step = max(1, int(round(fps / EVALUATION_HZ)))
    out = []
    for k in range(0, len(pred), step):
        ok = visible[k] and np.isfinite(centres[k]).all()
        out.append(_round(float(np.hypot(*(centres[k] - truth[k]))), 2) if ok else None)
    return out


def _round(v: float, nd: int):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)
