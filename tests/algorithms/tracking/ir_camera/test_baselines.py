"""The baselines take the fused tracker's inputs and give its record."""

import numpy as np
import pytest

from algorithms.tracking.ir_camera import CameraOnlyTracker, IRCameraState, IROnlyTracker, OpenCVCameraTracker
from algorithms.tracking.rgb import opencv_tracker_available
from tests.algorithms.tracking.ir_camera.scene import Walker, centre_errors, ir_readings, make_rig, render, run

WALK = Walker("target", ((0.0, 0.0, 2.5), (3.0, 0.0, 3.4)))


@pytest.fixture(scope="module")
def walk():
    rig = make_rig()
    rng = np.random.default_rng(0)
    frames, boxes, _ = render(rig, [WALK], np.arange(0.0, 3.0, 1 / 30), rng)
    return rig, frames, boxes, ir_readings(rig, [WALK], 3.0, rng)


def test_ir_only_box_has_the_initial_size_and_follows_the_ir(walk):
    rig, frames, boxes, ir = walk
    out = run(IROnlyTracker(rig, seed=0).init(frames[0], boxes[0], WALK.position(0)), frames, ir)
    w0, h0 = boxes[0, 2] - boxes[0, 0], boxes[0, 3] - boxes[0, 1]
    b = np.array([s.box_xyxy for s in out])
    np.testing.assert_allclose(b[:, 2] - b[:, 0], round(w0))
    np.testing.assert_allclose(b[:, 3] - b[:, 1], round(h0))
    assert all(s.mode == "ir" and s.status == "tracking" for s in out)
    centres = 0.5 * (b[:, :2] + b[:, 2:])
    np.testing.assert_allclose(centres, np.array([s.ir_centre_px for s in out]))
    assert np.nanmean(centre_errors(out, boxes[1:])) < 12.0
    # walking away: the metric offset brings the expected centre up towards the horizon with the depth
    assert out[-1].ir_centre_px[1] < out[0].ir_centre_px[1] - 5


def test_camera_only_reports_eq19_and_its_matches(walk):
    rig, frames, boxes, ir = walk
    out = run(CameraOnlyTracker(rig, seed=0).init(frames[0], boxes[0]), frames, ir)
    assert all(isinstance(s, IRCameraState) and s.mode == "eq19" for s in out)
    assert all(s.ir_point_px is None and np.isnan(s.ir_camera_overlap) for s in out)
    assert np.mean([s.patch_matches for s in out]) > 0.5
    assert np.nanmean(centre_errors(out, boxes[1:])) < 8.0


@pytest.mark.skipif(not opencv_tracker_available("MIL"), reason="no cv2.TrackerMIL in this OpenCV build")
def test_opencv_baseline_on_the_same_inputs(walk):
    rig, frames, boxes, ir = walk
    out = run(OpenCVCameraTracker(rig, seed=0).init(frames[0], boxes[0], WALK.position(0)), frames[:20], ir)
    assert all(s.mode == "opencv" for s in out)
    assert np.nanmean(centre_errors(out, boxes[1:20])) < 20.0
