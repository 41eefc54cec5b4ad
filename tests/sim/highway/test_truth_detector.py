"""The simulated vision detector: truth boxes with noise, misses, false alarms (sim/highway/truth_detector.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensors.errors import InputError
from sensors.records import GroundTruth, ImageTruth
from sim.highway.truth_detector import TruthBoxDetector


def _truth(oid, box, vis=1.0, inside=1.0):
    return GroundTruth(t=0.0, object_id=oid, cls="car", position_m=(0.0, 0.0, 0.0), heading_rad=0.0,
                       velocity_mps=(0.0, 0.0, 0.0), size_m=(4.5, 1.8, 1.5),
                       image=ImageTruth(box_xyxy=None if box is None else tuple(box), visible_fraction=vis,
                                        in_image_fraction=inside))


def test_truth_detector_noise_and_miss_statistics():
    truths = [_truth(f"v{i}", (100.0 + i, 200.0, 160.0 + i, 250.0)) for i in range(50)]
    det = TruthBoxDetector(box_noise_px=2.0, miss_rate=0.2, rng=np.random.default_rng(0))
    errs, kept = [], 0
    for _ in range(60):
        dets, srcs = det.detect_with_sources(truths, (640, 480))
        kept += len(dets)
        by_id = {t.object_id: np.array(t.image.box_xyxy) for t in truths}
        errs += [np.array(d.box_xyxy) - by_id[s] for d, s in zip(dets, srcs)]
    errs = np.array(errs)
    assert np.std(errs) == pytest.approx(2.0, rel=0.05)
    assert abs(np.mean(errs)) < 0.1
    n = 60 * 50
    assert kept / n == pytest.approx(0.8, abs=3 * math.sqrt(0.16 / n))


def test_truth_detector_false_alarms_and_visibility():
    truths = [_truth("seen", (100, 200, 160, 250)), _truth("hidden", (300, 200, 360, 250), vis=0.1),
              _truth("cut", (600, 200, 640, 250), inside=0.3), _truth("tiny", (300, 240, 310, 248)),
              _truth("away", None, vis=0.0)]
    det = TruthBoxDetector(box_noise_px=0.0, false_alarm_rate=1.5, rng=np.random.default_rng(1))
    n_fa = []
    for _ in range(400):
        dets, srcs = det.detect_with_sources(truths, (640, 480))
        assert [s for s in srcs if s is not None] == ["seen"]
        n_fa.append(sum(s is None for s in srcs))
        for d in dets:
            x0, y0, x1, y1 = d.box_xyxy
            assert 0 <= x0 < x1 <= 640 and 0 <= y0 < y1 <= 480
    assert np.mean(n_fa) == pytest.approx(1.5, abs=0.2)


def test_truth_detector_rejects_bad_parameters():
    with pytest.raises(InputError, match="miss_rate"):
        TruthBoxDetector(miss_rate=1.5)
