"""Single-target tracking metrics as the field uses them.

* centre error (px) and x-z error (m) per frame; RMSE;
* OTB (Wu, Lim & Yang 2013): success = share of frames whose overlap (IoU)
  exceeds 0.5, the success plot over overlap thresholds 0..1 and its area
  under the curve (AUC); precision = share of frames with centre error <= 20 px;
* the Princeton RGB-D Tracking Benchmark (Song & Xiao 2013) treatment of
  occlusion: the per-frame overlap is ``r = IoU(tracker, truth)`` if both
  report a box, ``r = 1`` if the target is fully occluded (no ground-truth box)
  *and* the tracker reports none, and ``r = -1`` otherwise (a box on a hidden
  target, or no box on a visible one) -- so a tracker has to say "occluded" on
  fully occluded frames, pointing at the occluder there is a failure. The same
  rule scores precision (no box on a hidden target = correct);
* identity switches to an occluder: frames where the tracker's box overlaps an
  occluder's ground-truth box more than the target's (and at least
  ``min_iou``), counted as switch events (entries into that condition) and frames.

:func:`evaluate` is the one scoring function of a single-target run: the
``xz-occlusion`` experiment, ``depthfusion track`` (on a dataset or a Princeton
sequence) and the IR + camera ``track`` all call it, so a report row and a
user's run cannot disagree.

Boxes are ``(x0, y0, x1, y1)`` pixels; a missing box is ``None`` (or a row of NaN).
"""

from __future__ import annotations

import numpy as np


def as_boxes(boxes) -> np.ndarray:
    """``(N, 4)`` float array; ``None`` entries become rows of NaN."""
    out = np.full((len(boxes), 4), np.nan)
    for i, b in enumerate(boxes):
        if b is not None:
            out[i] = np.asarray(b, dtype=float)[:4]
    return out


def iou(a, b) -> np.ndarray:
    """Row-wise intersection over union of ``(N, 4)`` boxes; NaN where either is missing."""
    a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
    ix = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    iy = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = ix * iy
    area = lambda q: np.clip(q[:, 2] - q[:, 0], 0, None) * np.clip(q[:, 3] - q[:, 1], 0, None)
    union = area(a) + area(b) - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / union, 0.0) + 0.0 * (a[:, 0] + b[:, 0])  # NaN propagates


def centre_error(a, b) -> np.ndarray:
    """Row-wise distance (px) between box centres; NaN where either is missing."""
    a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
    ca = 0.5 * (a[:, :2] + a[:, 2:4])
    cb = 0.5 * (b[:, :2] + b[:, 2:4])
    return np.hypot(*(ca - cb).T)


def xz_error(pred_xz, true_xz) -> np.ndarray:
    """Row-wise x-z distance (m); NaN where either is missing."""
    p = np.array([[np.nan, np.nan] if v is None else v for v in pred_xz], float).reshape(-1, 2)
    t = np.array([[np.nan, np.nan] if v is None else v for v in true_xz], float).reshape(-1, 2)
    return np.hypot(*(p - t).T)


def rmse(errors) -> float:
    """Root mean square of the finite entries (NaN if none)."""
    e = np.asarray(errors, float)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def ptb_overlap(pred, truth) -> np.ndarray:
    """Per-frame Princeton overlap ``r``: IoU if both boxes exist, 1 if neither, -1 if only one does."""
    p = pred if isinstance(pred, np.ndarray) else as_boxes(pred)
    t = truth if isinstance(truth, np.ndarray) else as_boxes(truth)
    hp, ht = np.isfinite(p).all(axis=1), np.isfinite(t).all(axis=1)
    r = np.full(len(p), -1.0)
    both = hp & ht
    r[both] = iou(p[both], t[both]) if both.any() else r[both]
    r[~hp & ~ht] = 1.0
    return r


def success_curve(overlaps, thresholds=None) -> tuple[np.ndarray, np.ndarray]:
    """OTB success plot: share of frames with overlap ``> t`` for each threshold ``t`` (default 0..1, 21 steps)."""
    t = np.linspace(0, 1, 21) if thresholds is None else np.asarray(thresholds, float)
    r = np.asarray(overlaps, float)
    return t, (r[None, :] > t[:, None]).mean(axis=1)


def success_auc(overlaps, thresholds=None) -> float:
    """Area under the success plot (the mean success over the thresholds)."""
    return float(np.mean(success_curve(overlaps, thresholds)[1]))


def success_rate(overlaps, threshold: float = 0.5) -> float:
    """Share of frames whose overlap exceeds ``threshold``."""
    return float(np.mean(np.asarray(overlaps, float) > threshold))


def precision(pred, truth, threshold_px: float = 20.0) -> float:
    """Share of frames with centre error ``<= threshold_px``; PTB rule for frames without a ground-truth box."""
    p, t = as_boxes(pred), as_boxes(truth)
    hp, ht = np.isfinite(p).all(axis=1), np.isfinite(t).all(axis=1)
    ok = np.zeros(len(p), bool)
    both = hp & ht
    if both.any():
        ok[both] = centre_error(p[both], t[both]) <= threshold_px
    ok[~hp & ~ht] = True
    return float(ok.mean())


def occluder_switches(pred, target_truth, occluder_truths, min_iou: float = 0.3) -> tuple[int, int]:
    """``(switch events, frames on an occluder)``.

    ``occluder_truths`` is a list (one per frame) of lists of occluder boxes.
    A frame is "on an occluder" when the tracker's box overlaps some occluder's
    box by at least ``min_iou`` and by more than it overlaps the target's box
    (0 when the target has no box, i.e. is fully hidden).
    """
    p, t = as_boxes(pred), as_boxes(target_truth)
    on = np.zeros(len(p), bool)
    for i in range(len(p)):
        if not np.isfinite(p[i]).all() or not occluder_truths[i]:
            continue
        occ = as_boxes(occluder_truths[i])
        occ = occ[np.isfinite(occ).all(axis=1)]
        if not len(occ):
            continue
        io = iou(np.repeat(p[i:i + 1], len(occ), 0), occ).max()
        it = float(iou(p[i:i + 1], t[i:i + 1])[0]) if np.isfinite(t[i]).all() else 0.0
        on[i] = io >= min_iou and io > it
    events = int(np.sum(on & ~np.concatenate([[False], on[:-1]])))
    return events, int(on.sum())


def target_truth_box(image, full_occlusion_fraction: float = 0.1, prefer: str = "best", pred=None):
    """The ground-truth box to score against (from the target's :class:`sensors.ImageTruth`), or None when the
    target is fully occluded or has no image truth.

    The target counts as fully occluded when ``visible_fraction < full_occlusion_fraction`` (or it has no
    visible box). ``prefer``: ``"full"`` (the amodal box), ``"visible"`` (Princeton: the visible part) or
    ``"best"`` (whichever of the two overlaps ``pred`` more: a tracker that outputs the whole person and one
    that outputs its visible part are both right).
    """
    if image is None:
        return None
    vf = image.visible(1.0)
    vis = image.visible_box_xyxy
    full = image.box_xyxy
    if vf < full_occlusion_fraction or (vis is None and full is None):
        return None
    if prefer == "full" or vis is None:
        return full
    if prefer == "visible" or full is None or pred is None:
        return vis
    a = iou(np.array([pred], float), np.array([full], float))[0]
    b = iou(np.array([pred], float), np.array([vis], float))[0]
    return full if a >= b else vis


def visible_share(image) -> float:
    """Share (0..1) of the target's silhouette that can be seen: its ``visible_fraction`` (occlusion) times its
    ``in_image_fraction`` (truncation by the image border) where the truth gives it. Truth with a visible box
    but no fraction (a hand-labelled box) counts as fully visible; no box or no image truth, as hidden."""
    if image is None or (image.box_xyxy is None and image.visible_box_xyxy is None):
        return 0.0
    inside = image.in_image_fraction
    vf = image.visible(1.0 if image.visible_box_xyxy is not None else 0.0)
    return vf * (1.0 if inside is None else float(inside))


def first_visible_frame(truth_images, fraction: float = 0.5) -> int | None:
    """Index of the first frame whose :func:`visible_share` is at least ``fraction`` (None: no such frame)."""
    hit = [k for k, e in enumerate(truth_images) if visible_share(e) >= fraction]
    return hit[0] if hit else None


def evaluate(pred_boxes, pred_xz, truth_images, occluder_boxes, *, full_occlusion_fraction: float = 0.1,
             prefer: str = "best", success_threshold: float = 0.5, precision_px: float = 20.0,
             switch_min_iou: float = 0.3) -> dict:
    """All the metrics of one run.

    ``pred_boxes``/``pred_xz``: per frame, the tracker's box (px) / x-z (m) or None;
    ``truth_images``: per frame, the target's :class:`sensors.ImageTruth` (``box_xyxy``,
    ``visible_box_xyxy``, ``visible_fraction``, ``xz_m``; ``None`` = no truth);
    ``occluder_boxes``: per frame, a list of the other people's/occluders' boxes, or ``None`` when the data
    does not say where the others are (a Princeton sequence): ``switches`` and ``frames_on_occluder`` are then
    ``None``. ``rmse_m`` is NaN when neither side gives an x-z position (an RGB tracker, truth without ``xz_m``).
    """
    tboxes = [target_truth_box(e, full_occlusion_fraction, prefer, p) for e, p in zip(truth_images, pred_boxes)]
    P, T = as_boxes(pred_boxes), as_boxes(tboxes)
    r = ptb_overlap(P, T)
    ce = centre_error(P, T) if len(P) else np.zeros(0)
    txz = [e.xz_m if t is not None else None for e, t in zip(truth_images, tboxes)]
    xe = xz_error(pred_xz, txz) if len(P) else np.zeros(0)
    ev, fr = (None, None) if occluder_boxes is None else occluder_switches(pred_boxes, tboxes, occluder_boxes,
                                                                           switch_min_iou)
    hidden = ~np.isfinite(T).all(axis=1)
    said = ~np.isfinite(P).all(axis=1)
    return {
        "frames": int(len(P)),
        "success": success_rate(r, success_threshold),
        "auc": success_auc(r),
        "precision": precision(pred_boxes, tboxes, precision_px),
        "rmse_px": rmse(ce),
        "rmse_m": rmse(xe),
        "switches": ev,
        "frames_on_occluder": fr,
        "hidden_frames": int(hidden.sum()),
        "hidden_frames_correct": int((hidden & said).sum()),
        "overlap": r.tolist(),
        "centre_error_px": [None if not np.isfinite(v) else float(v) for v in ce],
        "xz_error_m": [None if not np.isfinite(v) else float(v) for v in xe],
    }
