"""The colour camera: frames, truth boxes around the projected person, lighting, a moving rig pose, bad specs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensors.errors import InputError
from sensors.records import CameraFrame, Pose
from sensors.rig import CameraSpec
from sim._pybullet import p
from sim.indoor import config
from sim.indoor.color_camera import ColorCamera
from sim.indoor.scene import Scene

# a reduced resolution with the C920's field of view: the same geometry, rendering ~16x cheaper
W, H = 160, 120


def spec(**params) -> CameraSpec:
    return CameraSpec(name="c920", kind="rgb", position_m=(0.0, -0.5, 1.1515), width=W, height=H,
                      hfov_deg=55.9, vfov_deg=43.3, params=params)


@pytest.fixture()
def scene():
    sc = config.IndoorScenario.model_validate(dict(
        scenario=dict(name="cam", duration_s=1.0),
        room=dict(x_min_m=-2.0, x_max_m=2.0, y_min_m=-1.5, y_max_m=8.0),
        person=[dict(id="target", trajectory=dict(kind="stationary", position_m=(0.4, 3.5))),
                dict(id="front", shirt_color=(0.1, 0.6, 0.2), trajectory=dict(kind="stationary", position_m=(-0.6, 2.0)))]))
    client = p.connect(p.DIRECT)
    s = Scene(sc, client)
    s.pose_at(0.0)
    yield s
    p.disconnect(physicsClientId=client)


def test_frames_are_colour_only_and_truth_boxes_contain_the_projected_person(scene):
    cam = ColorCamera(spec(noise=False))
    cam.annotate_scene(scene)
    recs = cam.sample(scene.client, 0.0, np.random.default_rng(0))
    f = recs[0]
    assert isinstance(f, CameraFrame) and f.image.shape == (H, W, 3) and f.image.dtype == np.uint8
    assert f.intrinsics == spec().intrinsics and f.extrinsics == spec().extrinsics
    truth = {g.object_id: g for g in recs[1:]}
    assert set(truth) == {"target", "front"}
    for pid, (x, y) in {"target": (0.4, 3.5), "front": (-0.6, 2.0)}.items():
        g = truth[pid]
        x0, y0, x1, y1 = g.image.box_xyxy
        # the torso centre, the top of the head and the feet project inside the full box (which is
        # clipped to the image: the feet of the near person are below its lower edge)
        uv, _ = cam.project([[x, y, 1.1], [x, y, 1.7], [x, y, 0.05]])
        v = np.clip(uv[:, 1], -0.5, H - 0.5)
        assert (uv[:, 0] >= x0).all() and (uv[:, 0] <= x1).all()
        assert (v >= y0 - 1).all() and (v <= y1 + 1).all()
        assert g.image.visible_fraction == pytest.approx(1.0) and g.image.occlusion == "none"
        assert g.position_m[:2] == pytest.approx((x, y)) and g.position_rig_m[:2] == pytest.approx((x, y))
        # the box is where the person's pixels are
        seg = cam.render(scene.client).seg == next(h.body for h in scene.humans if h.id == pid)
        ys, xs = np.nonzero(seg)
        assert (x0, y0, x1, y1) == pytest.approx((xs.min() - 0.5, ys.min() - 0.5, xs.max() + 0.5, ys.max() + 0.5))


def test_a_person_in_front_hides_part_of_another(scene):
    # move the green person into the line of sight of the target
    front = next(h for h in scene.humans if h.id == "front")
    p.resetBasePositionAndOrientation(front.body, (0.25, 2.0, 0.0), (0, 0, 0, 1), physicsClientId=scene.client)
    cam = ColorCamera(spec(noise=False))
    cam.annotate_scene(scene)
    g = {r.object_id: r for r in cam.sample(scene.client, 0.0, np.random.default_rng(0))[1:]}
    img = g["target"].image
    assert img.visible_fraction < 0.6 and img.occlusion in ("partial", "full")
    assert img.box_xyxy is not None and img.full_pixels > img.visible_pixels


def test_lighting_changes_the_image(scene):
    cam = ColorCamera(spec(color_noise=0.0, lighting=[{"t_s": 1.0, "gain": 0.4, "color": [1.0, 0.8, 0.6]}]))
    before = cam.sample(scene.client, 0.5, np.random.default_rng(1))[0].image
    after = cam.sample(scene.client, 1.5, np.random.default_rng(1))[0].image
    ratio = after.reshape(-1, 3).mean(0) / before.reshape(-1, 3).mean(0)
    np.testing.assert_allclose(ratio, [0.4, 0.32, 0.24], atol=0.02)
    # pixel noise is seeded by the generator passed in
    noisy = ColorCamera(spec())
    a = noisy.sample(scene.client, 0.0, np.random.default_rng(2))[0].image
    b = noisy.sample(scene.client, 0.0, np.random.default_rng(2))[0].image
    c = noisy.sample(scene.client, 0.0, np.random.default_rng(3))[0].image
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_moving_the_rig_moves_the_view_and_the_rig_frame_truth(scene):
    cam = ColorCamera(spec(noise=False))
    cam.annotate_scene(scene)
    u_static = cam.sample(scene.client, 0.0, np.random.default_rng(0))[1].image.box_xyxy
    # the rig one metre to the right, turned 10 deg to the left: the target drifts left in the image
    cam.set_rig_pose(Pose.from_yaw((1.0, 0.0, 0.0), math.radians(10)))
    g = cam.sample(scene.client, 0.0, np.random.default_rng(0))[1]
    assert g.object_id == "target" and g.image.box_xyxy[0] < u_static[0] - 5
    expected = Pose.from_yaw((1.0, 0.0, 0.0), math.radians(10)).inverse().apply([0.4, 3.5, 0.0])
    assert g.position_rig_m == pytest.approx(tuple(expected), abs=1e-9)
    assert g.position_m[:2] == pytest.approx((0.4, 3.5))


def test_bad_camera_specs_are_input_errors():
    with pytest.raises(InputError, match="kind"):
        ColorCamera(CameraSpec(name="c", kind="rgbd", position_m=(0, 0, 1)))
    with pytest.raises(InputError, match="params.depth_noise"):
        ColorCamera(spec(depth_noise=1))
    with pytest.raises(InputError, match="fps"):
        ColorCamera(spec(), fps=float("nan"))
    with pytest.raises(InputError, match="fps"):
        ColorCamera(spec(fps=1e9))
    with pytest.raises(ValueError, match="params.fps must be a finite number"):
        spec(fps=float("nan"))  # the rig schema itself refuses it
    with pytest.raises(InputError, match="near_m"):
        ColorCamera(spec(near_m=5.0, far_m=1.0))
