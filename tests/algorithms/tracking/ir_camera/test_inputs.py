"""Bad input is a one-line InputError: boxes, points, rigs, frames, readings, params."""

import dataclasses

import numpy as np
import pytest

from algorithms.tracking.ir_camera import (
    CameraOnlyTracker,
    IRCameraParams,
    IRCameraTracker,
    IROnlyTracker,
    OpenCVCameraTracker,
)
from algorithms.tracking.rgb import opencv_tracker_available
from sensors.errors import InputError
from sensors.records import IRReading
from sensors.rig import Rig
from tests.algorithms.tracking.ir_camera.scene import Walker, make_rig, render

TRACKERS = [IRCameraTracker, IROnlyTracker, CameraOnlyTracker]


@pytest.fixture(scope="module")
def scene():
    rig = make_rig()
    frames, boxes, _ = render(rig, [Walker("target", ((0.0, 0.0, 3.0),))], [0.0, 1 / 30], np.random.default_rng(0))
    return rig, frames, tuple(boxes[0])


def _one_line(err):
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("cls", TRACKERS)
@pytest.mark.parametrize("box", [(600.0, 100.0, 700.0, 300.0), (-40.0, 10.0, 30.0, 200.0), (10, 10, 12, 200),
                                 (np.nan, 0, 50, 50), (100, 200, 50, 100), "box"])
def test_initial_box_outside_the_image_or_malformed(scene, cls, box):
    rig, frames, _ = scene
    with pytest.raises(InputError, match="box_xyxy") as err:
        cls(rig).init(frames[0], box, (0.0, 3.0))
    _one_line(err)


@pytest.mark.parametrize("cls", TRACKERS)
def test_rig_without_ir_sensors_or_without_the_camera(scene, cls):
    rig = scene[0]
    no_ir = Rig.from_dict({**rig.to_dict(), "ir_sensor": []})
    with pytest.raises(InputError, match="no IR sensors") as err:
        cls(no_ir)
    _one_line(err)
    with pytest.raises(InputError, match="no camera 'kinect'") as err:
        cls(rig, camera="kinect")
    _one_line(err)


@pytest.mark.parametrize("cls", TRACKERS)
def test_readings_of_sensors_not_in_the_rig(scene, cls):
    rig, frames, box = scene
    tr = cls(rig).init(frames[0], box, (0.0, 3.0))
    with pytest.raises(InputError, match="ir_back") as err:
        tr.update(frames[1], [IRReading(0.02, "ir_center", 2.8), IRReading(0.02, "ir_back", 2.0)])
    _one_line(err)


def test_frames_of_another_camera_or_size_and_points(scene):
    rig, frames, box = scene
    with pytest.raises(InputError, match="frame.sensor"):
        IRCameraTracker(rig).init(dataclasses.replace(frames[0], sensor="other"), box, (0.0, 3.0))
    tr = IRCameraTracker(rig).init(frames[0], box, (0.0, 3.0))
    small = dataclasses.replace(frames[1], image=frames[1].image[:240, :320].copy(),
                                intrinsics=dataclasses.replace(frames[1].intrinsics, width=320, height=240))
    with pytest.raises(InputError, match="another size"):
        tr.update(small, [])
    with pytest.raises(InputError, match="frame.intrinsics"):
        tr.update(dataclasses.replace(frames[1], image=frames[1].image[:240].copy()), [])
    with pytest.raises(InputError, match="not in front of the camera"):
        IRCameraTracker(rig).init(frames[0], box, (0.0, -1.0))
    with pytest.raises(InputError, match="point_rig_m"):
        IRCameraTracker(rig).init(frames[0], box, (0.0, np.inf))
    with pytest.raises(InputError, match="point_rig_m"):
        IRCameraTracker(rig).init(frames[0], box)
    CameraOnlyTracker(rig).init(frames[0], box)                      # it does not need the point
    with pytest.raises(RuntimeError):
        IRCameraTracker(rig).update(frames[1], [])


@pytest.mark.parametrize("change", [{"n_particles": 0}, {"ir_resampler": "best"}, {"sigma_hog": 0.0},
                                    {"thresh_match_ref": 1.5}, {"hog_cells": (1, 4)}, {"color_cells": (0, 2)},
                                    {"ir_min_speed_mps": 1.0}, {"max_iterations": 0}])
def test_bad_params(change):
    with pytest.raises(InputError, match="IRCameraParams") as err:
        IRCameraParams(**change)
    _one_line(err)


def test_params_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        IRCameraParams().n_particles = 3


@pytest.mark.skipif(not opencv_tracker_available("MIL"), reason="no cv2.TrackerMIL in this OpenCV build")
def test_opencv_baseline_checks_like_the_others(scene):
    rig, frames, box = scene
    with pytest.raises(InputError, match="box_xyxy"):
        OpenCVCameraTracker(rig).init(frames[0], (600.0, 100.0, 700.0, 300.0))
    with pytest.raises(InputError, match="ir_back"):
        OpenCVCameraTracker(rig).init(frames[0], box).update(frames[1], [IRReading(0.02, "ir_back", 2.0)])
