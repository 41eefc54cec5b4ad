"""Overlap of image boxes for scoring detections: the IoU of every pair of two box sets.

Boxes are ``(x0, y0, x1, y1)`` in pixels. The overlap of one pair is :func:`algorithms.metrics.tracking.iou`
(row-wise); :func:`box_iou` applies it to all pairs.
"""

from __future__ import annotations

import numpy as np

from algorithms.metrics.tracking import iou


def box_iou(a, b) -> np.ndarray:
    """IoU matrix ``(len(a), len(b))`` of two arrays of ``xyxy`` boxes (px); 0 for boxes that do not overlap."""
    a = np.asarray(a, dtype=float).reshape(-1, 4)
    b = np.asarray(b, dtype=float).reshape(-1, 4)
    n, m = len(a), len(b)
    if n == 0 or m == 0:
        return np.zeros((n, m))
    return iou(np.repeat(a, m, axis=0), np.tile(b, (n, 1))).reshape(n, m)
