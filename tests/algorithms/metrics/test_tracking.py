import dataclasses

import numpy as np
import pytest

from algorithms.metrics import tracking as tm
from sensors.records import ImageTruth
def test_iou_and_centre_error():
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10]], float)
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30]], float)
    assert tm.iou(a, b) == pytest.approx([50 / 150, 1.0, 0.0])
    assert tm.centre_error(a, b) == pytest.approx([5.0, 0.0, np.hypot(20, 20)])
    assert np.isnan(tm.iou(np.array([[np.nan] * 4]), a[:1])[0])


def test_ptb_overlap_rules():
    box = [0, 0, 10, 10]
    r = tm.ptb_overlap([box, None, None, box], [box, None, box, None])
    # both boxes -> IoU; both absent (hidden target, tracker says occluded) -> 1; one absent -> -1
    assert r.tolist() == [1.0, 1.0, -1.0, -1.0]


def test_success_auc_precision():
    r = np.array([0.9, 0.6, 0.4, -1.0])
    assert tm.success_rate(r, 0.5) == 0.5
    t, s = tm.success_curve(r, [0.0, 0.5, 1.0])
    assert s.tolist() == [0.75, 0.5, 0.0]
    assert tm.success_auc(r, [0.0, 0.5, 1.0]) == pytest.approx(1.25 / 3)
    pred = [[0, 0, 10, 10], [30, 0, 40, 10], None, [0, 0, 10, 10]]
    truth = [[5, 0, 15, 10], [0, 0, 10, 10], None, None]
    # errors 5 (ok), 30 (miss), hidden & no box (ok), box on a hidden target (miss)
    assert tm.precision(pred, truth, 20) == 0.5


def test_occluder_switches():
    tgt = [[0, 0, 10, 20]] * 5
    occ = [[[8, 0, 18, 20]]] * 5
    pred = [[0, 0, 10, 20], [7, 0, 17, 20], [8, 0, 18, 20], [1, 0, 11, 20], [8, 0, 18, 20]]
    ev, frames = tm.occluder_switches(pred, tgt, occ, min_iou=0.3)
    assert (ev, frames) == (2, 3)
    assert tm.occluder_switches(pred[:1] * 5, tgt, occ) == (0, 0)


def test_rmse_and_xz():
    e = tm.xz_error([(0, 1), None, (3, 5)], [(0, 2), (1, 1), (0, 1)])
    assert e[0] == pytest.approx(1.0) and np.isnan(e[1]) and e[2] == pytest.approx(5.0)
    assert tm.rmse(e) == pytest.approx(np.sqrt((1 + 25) / 2))


def test_evaluate_scores_fully_occluded_frames_like_ptb():
    full = [0, 0, 10, 20]
    extras = [
        ImageTruth(box_xyxy=full, visible_box_xyxy=full, visible_fraction=1.0, xz_m=(0, 2)),
        ImageTruth(box_xyxy=full, visible_box_xyxy=(0, 0, 3, 20), visible_fraction=0.05, xz_m=(0, 2)),
        ImageTruth(box_xyxy=full, visible_box_xyxy=None, visible_fraction=0.0, xz_m=(0, 2)),
        ImageTruth(box_xyxy=full, visible_box_xyxy=(0, 0, 5, 20), visible_fraction=0.5, xz_m=(0, 2)),
    ]
    occ = [[[20, 0, 30, 20]], [[0, 0, 12, 22]], [[0, 0, 12, 22]], [[4, 0, 16, 22]]]
    says_occluded = [full, None, None, [0, 0, 5, 20]]
    ev = tm.evaluate(says_occluded, [(0, 2), None, None, (0, 2.1)], extras, occ)
    assert ev["success"] == 1.0 and ev["switches"] == 0
    assert ev["hidden_frames"] == 2 and ev["hidden_frames_correct"] == 2
    assert ev["rmse_m"] == pytest.approx(np.sqrt(0.01 / 2))
    points_at_occluder = [full, [0, 0, 12, 22], [0, 0, 12, 22], [4, 0, 16, 22]]
    ev2 = tm.evaluate(points_at_occluder, [(0, 2)] * 4, extras, occ)
    assert ev2["success"] == 0.25                    # hidden frames with a box and the last frame fail
    assert ev2["switches"] == 1 and ev2["frames_on_occluder"] == 3


def test_target_truth_box_best_of_full_and_visible():
    e = ImageTruth(box_xyxy=(0, 0, 10, 20), visible_box_xyxy=(0, 0, 4, 20), visible_fraction=0.4)
    assert tm.target_truth_box(e, pred=[0, 0, 4, 20]) == (0, 0, 4, 20)
    assert tm.target_truth_box(e, pred=[0, 0, 10, 20]) == (0, 0, 10, 20)
    assert tm.target_truth_box(e, prefer="full") == (0, 0, 10, 20)
    assert tm.target_truth_box(dataclasses.replace(e, visible_fraction=0.05)) is None
    assert tm.target_truth_box(None) is None


def test_evaluate_without_occluder_truth_reports_no_switch_count():
    full = [0, 0, 10, 20]
    truth = [ImageTruth(box_xyxy=full, visible_box_xyxy=full), None]
    ev = tm.evaluate([full, [0, 0, 12, 22]], [None, None], truth, None)
    assert ev["switches"] is None and ev["frames_on_occluder"] is None
    assert ev["hidden_frames"] == 1 and ev["hidden_frames_correct"] == 0 and ev["success"] == 0.5
    assert np.isnan(ev["rmse_m"])                    # no x-z from either side


def test_visible_share_and_the_first_half_visible_frame():
    box = (0, 0, 10, 20)
    frames = [None,
              ImageTruth(box_xyxy=box, visible_box_xyxy=None, visible_fraction=0.0),
              ImageTruth(box_xyxy=box, visible_box_xyxy=(0, 0, 4, 20), visible_fraction=0.4),
              ImageTruth(box_xyxy=box, visible_box_xyxy=(0, 0, 9, 20), visible_fraction=0.9, in_image_fraction=0.5),
              ImageTruth(box_xyxy=box, visible_box_xyxy=box, visible_fraction=0.6),
              ImageTruth(box_xyxy=box, visible_box_xyxy=box)]           # a hand-labelled box: fully visible
    assert [tm.visible_share(f) for f in frames] == pytest.approx([0.0, 0.0, 0.4, 0.45, 0.6, 1.0])
    assert tm.first_visible_frame(frames, 0.5) == 4
    assert tm.first_visible_frame(frames, 0.45) == 3
    assert tm.first_visible_frame(frames[:4], 0.5) is None
