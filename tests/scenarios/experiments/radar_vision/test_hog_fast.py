"""The fast HOG detection (algorithms/detection/hog_sparse.py) is the same detector as the per-level OpenCV
computation it replaced (``score_windows_reference``), on the radar-vision experiment's own frames: the
shipped model's windows, scores and detections, and a reduced HOG run's precision and recall."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.detection.hog import HOGVehicleDetector
from scenarios.experiments.radar_vision.config import HOG_MODEL, HOG_STREAM
from scenarios.experiments.radar_vision.harness import make_simulator, scene_type_cycle
from scenarios.experiments.radar_vision.hog_runs import run_hog
from scenarios.experiments.radar_vision.hog_training import detectable, match_windows


def _reference_detect(det, image):
    return det.detections_from_scores(*det.score_windows_reference(image), np.asarray(image).shape[:2])


def _counts(scenes, windows_per_scene):
    """(detections, matched, detectable found, detectable) -- the HOG run's precision/recall tallies."""
    n = matched = found = want_n = 0
    for scene, win in zip(scenes, windows_per_scene):
        hit = {s for s in match_windows(win, scene.truths) if s is not None}
        want = detectable(scene.truths)
        n, matched, found, want_n = n + len(win), matched + len(hit), found + len(hit & want), want_n + len(want)
    return n, matched, found, want_n


@pytest.fixture(scope="module")
def scenes():
    """8 frames (two per scene type) of the experiment's rendered highway scenes, the HOG run's stream."""
    sim = make_simulator(np.random.default_rng([0, 40, HOG_STREAM]), render=True)
    out = [sim.next_scene(st) for st in scene_type_cycle(8)]
    sim.close()
    return out


def test_shipped_detector_same_windows_scores_and_detections_as_reference(scenes):
    det = HOGVehicleDetector.load(HOG_MODEL)
    fast_wins, ref_wins = [], []
    for scene in scenes:
        boxes, scores = det.score_windows(scene.image)
        ref_boxes, ref_scores = det.score_windows_reference(scene.image)
        assert np.array_equal(boxes, ref_boxes)
        np.testing.assert_allclose(scores, ref_scores, rtol=0, atol=1e-5)
        fast = det.detect(scene.image)
        ref = _reference_detect(det, scene.image)
        assert [d.box_xyxy for d in fast] == [d.box_xyxy for d in ref]
        np.testing.assert_allclose([d.score for d in fast], [d.score for d in ref], rtol=0, atol=1e-5)
        fast_wins.append(np.array([d.box_xyxy for d in fast]).reshape(-1, 4))
        ref_wins.append(np.array([d.box_xyxy for d in ref]).reshape(-1, 4))
    counts = _counts(scenes, fast_wins)
    assert counts[0] >= 8 and counts[2] >= 4  # the frames have vehicles and the detector finds them
    assert counts == _counts(scenes, ref_wins)


def test_reduced_hog_run_same_precision_recall_as_with_reference(monkeypatch):
    """The HOG run trains (hard negatives, threshold) and detects with score_windows/detect: with the fast path
    and with the reference it gets the same precision and recall (within 1 point)."""
    fast = run_hog(6, 0, train_episodes=3, keep_examples=False)["vision"]
    monkeypatch.setattr(HOGVehicleDetector, "score_windows", HOGVehicleDetector.score_windows_reference)
    monkeypatch.setattr(HOGVehicleDetector, "detect", _reference_detect)
    ref = run_hog(6, 0, train_episodes=3, keep_examples=False)["vision"]
    assert fast["detections"] > 0 and fast["threshold"] == ref["threshold"]
    assert abs(fast["precision"] - ref["precision"]) <= 0.01 and abs(fast["recall"] - ref["recall"]) <= 0.01
