"""Truth scoring of a radar-vision association (section 4.3): who owns each radar return, which vehicle
each detection box is.

* :func:`return_owners` -- each radar return's vehicle: one-to-one, the nearest true radar range within
  :data:`RETURN_TOL_M`;
* :func:`match_detections` -- each detection's vehicle: one-to-one by IoU with the vehicles' true image
  boxes, at least :data:`MATCH_MIN_IOU`, among vehicles at least :data:`MATCH_MIN_VISIBLE` visible.

A detection is then correct when it is assigned its vehicle's own return or, when its vehicle gave no
return, when it is left unassigned. ``depthfusion experiment radar-vision`` and ``depthfusion associate``
score with these same functions and thresholds.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import scipy.optimize

from algorithms.metrics.boxes import box_iou
from sensors.records import GroundTruth

RETURN_TOL_M = 0.3
"""A radar return within this of a vehicle's true range (m, two resolution cells) is that vehicle's."""
MATCH_MIN_IOU = 0.4
"""A detection box overlapping a vehicle's true box by at least this IoU is that vehicle's."""
MATCH_MIN_VISIBLE = 0.3
"""Vehicles showing less than this share of their silhouette are matched to no detection."""


def return_owners(scan_ranges: np.ndarray, true_ranges: np.ndarray, ids: Sequence[str],
                  tol: float = RETURN_TOL_M) -> list[str | None]:
    """For each radar return (``scan_ranges``, m) the id of the vehicle it belongs to or ``None``.

    One-to-one (``scipy.optimize.linear_sum_assignment`` on ``|range - true range|``) between the returns
    and the vehicles ``ids`` whose true radar ranges are ``true_ranges`` (m); a pair further apart than
    ``tol`` (m) is no ownership (noise, a sidelobe, a vehicle the radar missed).
    """
    owners: list[str | None] = [None] * len(scan_ranges)
    if len(scan_ranges) and len(true_ranges):
        cost = np.abs(np.asarray(scan_ranges)[:, None] - np.asarray(true_ranges)[None, :])
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            if cost[r, c] <= tol:
                owners[r] = ids[c]
    return owners


def match_detections(boxes: np.ndarray, truths: Sequence[GroundTruth], *, min_iou: float = MATCH_MIN_IOU,
                     min_visible: float = MATCH_MIN_VISIBLE,
                     truth_box: Callable | None = None) -> list[str | None]:
    """Source vehicle (``object_id``) of each detection box (n, 4) px, ``None`` for a false detection.

    One-to-one (maximum total IoU) with the vehicles of ``truths`` that have an image box and are at least
    ``min_visible`` visible; a pair overlapping less than ``min_iou`` is no match. ``truth_box`` maps a
    vehicle's true box to the box compared (e.g. ``square_box`` when the detections are a sliding
    window's squares); by default the true box itself.
    """
    vis = [g for g in truths if g.image is not None and g.image.box_xyxy is not None
           and g.image.visible(0.0) >= min_visible]
    srcs: list[str | None] = [None] * len(boxes)
    if vis and len(boxes):
        conv = truth_box or (lambda b: b)
        iou = box_iou(boxes, np.array([conv(g.image.box_xyxy) for g in vis], dtype=float))
        rows, cols = scipy.optimize.linear_sum_assignment(-iou)
        for r, c in zip(rows, cols):
            if iou[r, c] >= min_iou:
                srcs[r] = vis[c].object_id
    return srcs
