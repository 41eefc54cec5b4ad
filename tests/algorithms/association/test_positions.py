"""3-D positions of associated detections (algorithms/association/positions.py)."""

from __future__ import annotations

import numpy as np

from algorithms.association.positions import positions_3d
from sensors import Pose
from tests.algorithms.association.scenes import K, CAM_HEIGHT_M


def test_positions_3d_in_camera_and_rig_frames():
    rng = np.random.default_rng(12)
    pts = np.column_stack([rng.uniform(-6, 6, 8), np.full(8, CAM_HEIGHT_M), rng.uniform(8, 80, 8)])  # optical frame
    u = K.fx * pts[:, 0] / pts[:, 2] + K.cx
    v = K.fy * pts[:, 1] / pts[:, 2] + K.cy
    boxes = np.column_stack([u - 20, v - 30, u + 20, v])  # bottom-centre = the point
    rng_cam = np.linalg.norm(pts, axis=1)
    got = positions_3d(boxes, rng_cam, K)
    assert np.allclose(got, pts, atol=1e-9)
    # rig frame: a camera 1.3 m up looking along rig +y, the radar 1.8 m ahead of it and 0.8 m lower
    cam = Pose((0.0, 0.0, 1.3), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
    radar_pos = np.array([0.0, 1.8, 0.5])
    pts_rig = cam.apply(pts)
    rng_radar = np.linalg.norm(pts_rig - radar_pos, axis=1)
    got_rig = positions_3d(boxes, rng_radar, K, cam, radar_position_m=radar_pos)
    assert np.allclose(got_rig, pts_rig, atol=1e-6)
    # unassigned rows stay NaN
    r = rng_cam.copy()
    r[2] = np.nan
    out = positions_3d(boxes, r, K, cam)
    assert np.all(np.isnan(out[2])) and np.all(np.isfinite(np.delete(out, 2, axis=0)))
    centre = positions_3d(boxes, rng_cam, K, anchor="center")
    assert np.allclose(np.linalg.norm(centre, axis=1), rng_cam)
