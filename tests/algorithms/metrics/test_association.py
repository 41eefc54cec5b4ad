"""Truth scoring of radar-vision associations (algorithms/metrics/association.py): return owners, box matching."""

from __future__ import annotations

import numpy as np

from algorithms.metrics.association import MATCH_MIN_IOU, RETURN_TOL_M, match_detections, return_owners
from sensors.records import GroundTruth, ImageTruth


def _truth(oid, box, vis=1.0):
    return GroundTruth(t=0.0, object_id=oid, cls="car", position_m=(0.0, 0.0, 0.0), heading_rad=0.0,
                       velocity_mps=(0.0, 0.0, 0.0), size_m=(4.5, 1.8, 1.5),
                       image=ImageTruth(box_xyxy=None if box is None else tuple(box), visible_fraction=vis))


def test_return_owners_one_to_one_within_the_tolerance():
    owners = return_owners(np.array([10.0, 10.1, 30.0, 55.0]), np.array([10.05, 30.2]), ["a", "b"])
    assert owners.count("a") == 1 and owners[2] == "b" and owners[3] is None
    far = return_owners(np.array([10.0]), np.array([10.0 + RETURN_TOL_M + 0.01]), ["a"])
    assert far == [None]
    assert return_owners(np.zeros(0), np.array([1.0]), ["a"]) == []


def test_match_detections_by_iou_visibility_and_box_convention():
    truths = [_truth("a", (0, 0, 10, 10)), _truth("hidden", (50, 0, 60, 10), vis=0.1), _truth("away", None)]
    boxes = np.array([[1, 0, 11, 10], [50, 0, 60, 10], [200, 200, 210, 210]], dtype=float)
    assert match_detections(boxes, truths) == ["a", None, None]
    # a box overlapping just below the threshold is a false detection
    w = 10 * MATCH_MIN_IOU * 0.95
    assert match_detections(np.array([[0, 0, w, 10]]), truths) == [None]
    # square windows against square truth boxes: a flat truth box becomes a square
    flat = [_truth("f", (0, 4, 10, 6))]
    assert match_detections(np.array([[0, 0, 10, 10]]), flat) == [None]
    assert match_detections(np.array([[0, 0, 10, 10]]), flat,
                            truth_box=lambda b: (b[0], 0.0, b[2], 10.0)) == ["f"]
