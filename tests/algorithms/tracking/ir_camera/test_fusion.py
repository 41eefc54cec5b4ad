"""The fused IR-camera tracker: Eqs. 16-19, failure detection and restart, determinism."""

import dataclasses

import numpy as np
import pytest

from algorithms.tracking.base import TrackState
from algorithms.tracking.ir_camera import MODES, CameraOnlyTracker, IRCameraParams, IRCameraState, IRCameraTracker
from tests.algorithms.tracking.ir_camera.scene import Walker, centre_errors, ir_readings, make_rig, render, run

FPS = 30.0
TARGET = Walker("target", ((0.0, -0.3, 3.0), (1.5, 0.2, 3.0), (3.0, -0.4, 2.8), (4.0, 0.0, 3.0)))
CROSSER = Walker("occluder", ((0.0, -2.5, 1.8), (5.0, 2.5, 1.8)), shirt=(40, 160, 60), trousers=(120, 120, 120))


def _sequence(walkers, duration_s, seed):
    rig = make_rig()
    rng = np.random.default_rng(seed)
    frames, boxes, visible = render(rig, walkers, np.arange(0.0, duration_s, 1 / FPS), rng)
    return rig, frames, boxes, visible, ir_readings(rig, walkers, duration_s, rng)


@pytest.fixture(scope="module")
def occlusion():
    return _sequence([TARGET, CROSSER], 4.0, seed=0)


@pytest.fixture(scope="module")
def fused_run(occlusion):
    rig, frames, boxes, _, ir = occlusion
    tr = IRCameraTracker(rig, "c920", IRCameraParams(), seed=1).init(frames[0], boxes[0], TARGET.position(0))
    return run(tr, frames, ir)


def test_fused_beats_camera_only_through_an_occlusion(occlusion, fused_run):
    rig, frames, boxes, visible, ir = occlusion
    cam = run(CameraOnlyTracker(rig, seed=1).init(frames[0], boxes[0], TARGET.position(0)), frames, ir)
    seen = visible[1:] > 0.9
    err_fused = centre_errors(fused_run, boxes[1:])
    err_cam = centre_errors(cam, boxes[1:])
    assert np.nanmean(err_fused[seen]) < 0.3 * np.nanmean(err_cam[seen])
    assert np.nanmean(err_fused[seen]) < 8.0
    assert all(s.mode == "eq19" for s in cam)


def test_the_failure_is_detected_and_the_tracker_restarts_within_a_second(occlusion, fused_run):
    _, _, boxes, visible, _ = occlusion
    modes = np.array([s.mode for s in fused_run])
    hidden = np.flatnonzero(visible[1:] < 0.5)
    lost = np.flatnonzero(modes == "lost")
    assert fused_run[-1].failures >= 1 and fused_run[-1].restarts >= 1
    assert lost.size and lost.min() >= hidden.min() - 10 and lost.max() <= hidden.max() + 30
    back = hidden.max() + 1                                          # the first frame it is in view again
    restart = np.flatnonzero(modes == "restarted")
    assert restart.size and back - 5 <= restart.max() <= back + FPS
    err = centre_errors(fused_run, boxes[1:])
    assert err[restart.max()] < 30.0 and np.all(err[restart.max() + 5:] < 15.0)   # it settles in a few frames
    assert all(s.status == "occluded" and s.box_xyxy is not None for s in np.array(fused_run)[lost])


def test_eq18_while_the_sensors_agree(occlusion, fused_run):
    _, _, _, visible, _ = occlusion
    first = fused_run[: int(np.flatnonzero(visible < 0.9).min()) - 1]
    modes = [s.mode for s in first]
    assert modes.count("eq18") > 0.8 * len(modes)
    assert all(s.ir_camera_overlap > 0.5 and s.patch_matches > 0.1 for s in first if s.mode == "eq18")


def test_the_state_record(occlusion, fused_run):
    s = fused_run[10]
    assert isinstance(s, TrackState) and isinstance(s, IRCameraState) and s.mode in MODES
    assert s.status == "tracking" and len(s.box_xyxy) == 4 and s.t == pytest.approx(11 / FPS)
    x, z = s.xz_m                                                     # the IR estimate in the optical frame
    assert abs(x - TARGET.position(s.t)[0]) < 0.3 and 3.0 < z < 3.6
    assert s.ir_point_px[1] > s.ir_centre_px[1]                      # the IR plane is below the box centre
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mode = "lost"


def test_same_seed_same_run_and_rng_argument(occlusion):
    rig, frames, boxes, _, ir = occlusion
    short = frames[:25]

    def boxes_of(**kw):
        tr = IRCameraTracker(rig, **kw).init(short[0], boxes[0], TARGET.position(0))
        return np.array([s.box_xyxy for s in run(tr, short, ir)])

    np.testing.assert_array_equal(boxes_of(seed=3), boxes_of(seed=3))
    np.testing.assert_array_equal(boxes_of(rng=np.random.default_rng(3)), boxes_of(seed=3))
    assert not np.array_equal(boxes_of(seed=3), boxes_of(seed=4))


@pytest.fixture(scope="module")
def hidden_for_long():
    still = Walker("target", ((0.0, 0.0, 3.0),))
    blocker = Walker("blocker", ((0.0, -2.0, 1.6), (0.6, 0.0, 1.6), (2.6, 0.0, 1.6), (3.2, 2.0, 1.6)),
                     shirt=(230, 230, 40), trousers=(90, 60, 20))
    return _sequence([still, blocker], 4.5, seed=5) + (still,)


@pytest.mark.parametrize("quit_when_lost", [False, True])
def test_lost_after_max_iterations_then_search_on_or_quit(hidden_for_long, quit_when_lost):
    rig, frames, boxes, visible, ir, still = hidden_for_long
    params = IRCameraParams(max_iterations=15, quit_when_lost=quit_when_lost)
    out = run(IRCameraTracker(rig, params=params, seed=2).init(frames[0], boxes[0], still.position(0)), frames, ir)
    status = [s.status for s in out]
    first_lost = status.index("lost")
    assert out[first_lost].box_xyxy is None and out[first_lost].search_frames == 15
    assert status[first_lost - 14:first_lost] == ["occluded"] * 14
    if quit_when_lost:
        assert all(s.status == "lost" for s in out[first_lost:]) and out[-1].restarts == 0
    else:
        assert out[-1].restarts == 1 and out[-1].status == "tracking"
        assert centre_errors(out[-10:], boxes[-10:]).max() < 10.0


def test_a_blind_ir_array_leaves_the_camera_to_eq19(occlusion):
    rig, frames, boxes, _, _ = occlusion
    blind = [r for r in ir_readings(rig, [], 4.0, np.random.default_rng(0))]   # nothing in any beam
    out = run(IRCameraTracker(rig, seed=1).init(frames[0], boxes[0], TARGET.position(0)), frames[:60], blind)
    late = [s for s in out if s.t > 1.0 + 1e-9]
    assert all(s.ir_fresh is False and s.mode == "eq19" and s.ir_camera_overlap == 0.0 for s in late)
    assert any(s.mode == "eq18" for s in out if s.t <= 1.0)
