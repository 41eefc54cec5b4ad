"""Scoring one scene (scenarios/experiments/radar_vision/scoring.py): the extension's depth cues and their
size-law fallback above the horizon."""

from __future__ import annotations

import numpy as np

from scenarios.experiments.radar_vision.scoring import ground_plane_depths
from sensors import CameraIntrinsics, Pose

K = CameraIntrinsics(width=640, height=480, fx=554.0, fy=554.0, cx=319.5, cy=239.5)
CAM = Pose((0.0, 1.5, 1.3), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
RADAR = (0.0, 1.5, 0.5)


def test_ground_plane_depths_cues_and_fallback():
    z = 20.0
    y1 = K.cy + K.fy * 1.3 / z  # a car's road contact 20 m ahead
    boxes = np.array([[K.cx - 25, y1 - 40, K.cx + 25, y1], [300.0, 100.0, 340.0, 140.0]])  # the second above the horizon
    const = K.fx * K.fy * 2.7
    for cue in ("depth", "range"):
        d = ground_plane_depths(boxes, const, K, CAM, RADAR, cue)
        assert abs(d[0] - z) < 0.05
        assert d[1] == np.sqrt(const / 1600.0)  # size-law depth for a box whose bottom is above the horizon
    assert ground_plane_depths(np.zeros((0, 4)), const, K, CAM, RADAR).shape == (0,)
