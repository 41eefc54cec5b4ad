"""The pairwise IoU matrix of two box sets (algorithms/metrics/boxes.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.metrics.boxes import box_iou
from algorithms.metrics.tracking import iou


def test_box_iou_known_values_and_shapes():
    m = box_iou(np.array([[0, 0, 10, 10]]), np.array([[5, 0, 15, 10], [20, 20, 30, 30]]))
    assert m.shape == (1, 2)
    assert m[0, 0] == pytest.approx(1 / 3) and m[0, 1] == 0.0
    assert box_iou(np.zeros((0, 4)), np.array([[0, 0, 1, 1]])).shape == (0, 1)
    assert box_iou([[0, 0, 1, 1]], []).shape == (1, 0)


def test_box_iou_is_the_row_wise_iou_of_every_pair():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 100, (7, 2))
    a = np.c_[xy, xy + rng.uniform(1, 40, (7, 2))]
    xy = rng.uniform(0, 100, (5, 2))
    b = np.c_[xy, xy + rng.uniform(1, 40, (5, 2))]
    m = box_iou(a, b)
    for i in range(7):
        assert np.array_equal(m[i], iou(np.repeat(a[i:i + 1], 5, axis=0), b))
    # the closed form of the intersection over union, for comparison
    ix = np.clip(np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0]), 0, None)
    iy = np.clip(np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1]), 0, None)
    area = lambda q: (q[:, 2] - q[:, 0]) * (q[:, 3] - q[:, 1])
    assert np.array_equal(m, ix * iy / (area(a)[:, None] + area(b)[None, :] - ix * iy))
