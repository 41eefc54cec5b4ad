"""The Kinect-like RGB-D camera: depth recovery, noise model, invalid pixels, lighting, truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensors.errors import InputError
from sensors.records import Pose, RGBDFrame
from sensors.rig import CameraSpec
from sim._pybullet import p
from sim.indoor.kinect import KinectCamera, occlusion_level
from sim.physics.kinect_noise import axial_sigma_m, edge_mask

# a reduced resolution with the Kinect v2 field of view: geometry is the same, rendering ~16x cheaper
W, H = 128, 106


def spec(**params) -> CameraSpec:
    return CameraSpec(name="k", kind="rgbd", position_m=(0.0, 0.0, 1.0), width=W, height=H,
                      hfov_deg=70.6, vfov_deg=60.0, min_range_m=0.5, max_range_m=4.5, params=params)


@pytest.fixture()
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(physicsClientId=c)


def box(client, half, centre, rgba=(0.8, 0.8, 0.8, 1.0)) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba), physicsClientId=client)
    return p.createMultiBody(0.0, col, vis, list(centre), physicsClientId=client)


def wall(client, y_face: float) -> int:
    """A wall facing the camera whose front face is the plane y = ``y_face`` (m), wider than the view."""
    return box(client, (20.0, 0.05, 20.0), (0.0, y_face + 0.05, 1.0))


def test_plane_depth_is_recovered_exactly_without_noise(client):
    wall(client, 2.37)
    cam = KinectCamera(spec(noise=False))
    f = cam.sample(client, 0.0, np.random.default_rng(0))[0]
    assert isinstance(f, RGBDFrame) and f.depth_m.shape == (H, W) and f.color.shape == (H, W, 3)
    d = f.depth_m
    assert (d > 0).all()  # a plane inside the range: every pixel valid
    assert abs(float(d.mean()) - 2.37) < 0.01
    assert float(np.abs(d - 2.37).max()) <= 0.0011  # only the 1 mm quantisation remains
    assert f.intrinsics == cam.intrinsics and f.extrinsics == cam.extrinsics


@pytest.mark.parametrize("dist", [1.0, 2.5, 4.0])
def test_axial_noise_matches_the_model(client, dist):
    wall(client, dist)
    cam = KinectCamera(spec(color_noise=0.0))
    d = cam.sample(client, 0.0, np.random.default_rng(1))[0].depth_m
    valid = d[d > 0]
    assert valid.size > 0.95 * d.size
    sigma = float(axial_sigma_m(dist))
    assert abs(float(valid.mean()) - dist) < 3 * sigma / math.sqrt(valid.size) + 0.0005
    measured = float(valid.std())
    expected = math.sqrt(sigma ** 2 + 0.001 ** 2 / 12)  # plus the 1 mm quantisation
    assert measured == pytest.approx(expected, rel=0.1)


def test_noise_grows_with_distance(client):
    rng = np.random.default_rng(2)
    stds = []
    body = None
    for dist in (0.8, 1.8, 2.8, 3.8):
        if body is not None:
            p.removeBody(body, physicsClientId=client)
        body = wall(client, dist)
        d = KinectCamera(spec(color_noise=0.0)).sample(client, 0.0, rng)[0].depth_m
        stds.append(float(d[d > 0].std()))
    assert all(a < b for a, b in zip(stds, stds[1:]))
    # quadratic growth: sigma(3.8) / sigma(1.8) is about 4 in the model
    assert stds[3] / stds[1] == pytest.approx(float(axial_sigma_m(3.8) / axial_sigma_m(1.8)), rel=0.2)


def test_out_of_range_is_invalid(client):
    far = wall(client, 5.0)
    cam = KinectCamera(spec())
    assert (cam.sample(client, 0.0, np.random.default_rng(3))[0].depth_m == 0).all()
    p.removeBody(far, physicsClientId=client)
    wall(client, 0.3)
    assert (cam.sample(client, 0.0, np.random.default_rng(3))[0].depth_m == 0).all()
    # nothing hit at all (an empty world) is invalid too
    c2 = p.connect(p.DIRECT)
    try:
        assert (cam.sample(c2, 0.0, np.random.default_rng(3))[0].depth_m == 0).all()
    finally:
        p.disconnect(physicsClientId=c2)


def test_depth_discontinuities_are_invalid(client):
    wall(client, 4.0)
    b = box(client, (0.3, 0.1, 0.3), (0.0, 2.1, 1.0), (1, 0, 0, 1))
    cam = KinectCamera(spec(noise=False))
    r = cam.render(client)
    d = cam.sample(client, 0.0, np.random.default_rng(4))[0].depth_m
    inside = r.seg == b
    # the silhouette boundary (box pixels with a wall neighbour and vice versa)
    boundary = edge_mask(np.where(inside, 2.0, 4.0).astype(np.float32), 0.05, 0.04)
    assert boundary.sum() > 50
    assert (d[boundary] == 0).all()
    # away from the boundary both surfaces are valid and at their depth
    core = inside & ~np.roll(boundary, 1, 0) & ~np.roll(boundary, -1, 0) & ~boundary
    assert (d[core] > 0).all() and abs(float(d[core].mean()) - 2.0) < 0.002
    assert (d[~inside & ~boundary] > 0).mean() > 0.99
    # with noise on, the edge is still dropped (lateral jitter moves it by about a pixel)
    dn = KinectCamera(spec()).sample(client, 0.0, np.random.default_rng(5))[0].depth_m
    row = dn[H // 2]
    jumps = np.nonzero(np.diff((row > 0).astype(int)))[0]
    assert jumps.size >= 2


def test_lighting_changes_colour_not_depth(client):
    wall(client, 3.0)
    box(client, (0.3, 0.1, 0.5), (0.2, 2.0, 1.0), (0.2, 0.6, 0.3, 1))
    cam = KinectCamera(spec(lighting=[{"t_s": 1.0, "gain": 0.4, "color": [1.0, 0.8, 0.6]}]))
    before = cam.sample(client, 0.5, np.random.default_rng(6))[0]
    after = cam.sample(client, 1.5, np.random.default_rng(6))[0]
    np.testing.assert_array_equal(before.depth_m, after.depth_m)
    ratio = after.color.reshape(-1, 3).mean(0) / before.color.reshape(-1, 3).mean(0)
    np.testing.assert_allclose(ratio, [0.4, 0.32, 0.24], atol=0.02)


def test_ramped_lighting_is_gradual():
    from sim.physics.lighting import LightingSchedule

    s = LightingSchedule.from_params([{"t_s": 1.0, "gain": 0.5, "ramp_s": 2.0}])
    assert s.factors(0.9).tolist() == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(s.factors(2.0), [0.75] * 3)
    np.testing.assert_allclose(s.factors(5.0), [0.5] * 3)
    with pytest.raises(InputError):
        LightingSchedule.from_params([{"t_s": 1.0, "gain": -1}])


def test_projection_matches_the_intrinsics(client):
    wall(client, 4.0)
    b = box(client, (0.1, 0.1, 0.1), (0.7, 2.0, 1.4), (1, 0, 0, 1))
    cam = KinectCamera(spec(noise=False), rig_pose=Pose.from_yaw((0.2, -0.1, 0.0), math.radians(10)))
    r = cam.render(client)
    ys, xs = np.nonzero(r.seg == b)
    assert xs.size > 20
    # the centre of the box's front face projects inside its rendered silhouette, near its centroid
    uv, z = cam.project([[0.7, 1.9, 1.4]])
    u, v = uv[0]
    assert xs.min() <= u <= xs.max() and ys.min() <= v <= ys.max()
    # and the rendered depth there is the optical-axis distance of that point
    assert r.z[int(round(v)), int(round(u))] == pytest.approx(z[0], abs=0.002)


def test_ground_truth_visible_fraction_behind_an_occluder(client):
    wall(client, 4.4)
    floor = box(client, (10, 10, 0.05), (0, 0, -0.05), (0.5, 0.5, 0.5, 1))
    target = box(client, (0.3, 0.1, 0.4), (0.0, 3.0, 1.0), (1, 0, 0, 1))
    # an occluder covering the left half of the target's image (its right edge on the ray x = 0)
    occ = box(client, (0.5, 0.05, 1.0), (-0.5, 1.5, 1.0), (0, 0, 1, 1))
    # -> the occluder spans x in [-1.0, 0.0] at y = 1.5: the ray x = 0 is its right edge
    cam = KinectCamera(spec(noise=False))
    cam.annotate({"target": target, "occluder": occ}, background=[floor])
    recs = cam.sample(client, 0.0, np.random.default_rng(7))
    g = {r.object_id: r for r in recs[1:]}
    e = g["target"].image
    assert e.camera == "k"
    assert e.visible_fraction == pytest.approx(0.5, abs=0.06)
    assert e.occlusion == "partial" == occlusion_level(e.visible_fraction)
    x0, y0, x1, y1 = e.box_xyxy
    vx0, vy0, vx1, vy1 = e.visible_box_xyxy
    assert x0 < vx0 and vx1 <= x1 + 1e-9 and y0 <= vy0 and vy1 <= y1
    # the full box is where the unoccluded target would be
    uv, _ = cam.project([[-0.3, 2.9, 0.6], [0.3, 2.9, 1.4]])
    assert x0 == pytest.approx(uv[0, 0], abs=1.5) and x1 == pytest.approx(uv[1, 0], abs=1.5)
    assert e.xz_m == pytest.approx((0.0, 3.0), abs=1e-6)
    assert g["occluder"].image.visible_fraction == pytest.approx(1.0)
    # the silhouette pass put every body back
    assert p.getBasePositionAndOrientation(occ, physicsClientId=client)[0] == pytest.approx((-0.5, 1.5, 1.0))
    # fully hidden: visible fraction 0, full box still known
    p.resetBasePositionAndOrientation(occ, (0.0, 1.5, 1.0), (0, 0, 0, 1), physicsClientId=client)
    e = cam.sample(client, 0.1, np.random.default_rng(7))[1].image
    assert e.visible_fraction == 0.0 and e.visible_box_xyxy is None and e.box_xyxy is not None
    assert e.occlusion == "full"


def test_bad_camera_specs_are_input_errors():
    with pytest.raises(InputError, match="kind"):
        KinectCamera(CameraSpec(name="c", kind="rgb", position_m=(0, 0, 1)))
    with pytest.raises(InputError, match="params.bogus"):
        KinectCamera(spec(bogus=1))
    with pytest.raises(InputError, match="fps"):
        KinectCamera(spec(fps=0))


def test_camera_as_extra_sensor_of_the_indoor_simulation():
    sim = pytest.importorskip("sim.indoor.simulation")
    from sensors.rig import Rig
    from sim.indoor.config import IndoorScenario

    sc = IndoorScenario.model_validate({
        "scenario": {"name": "t", "duration_s": 0.2},
        "room": {"y_max_m": 5.0},
        "person": [{"id": "target", "trajectory": {"kind": "straight", "start_m": [0.0, 2.5], "heading_deg": 0, "speed_mps": 1.0}}],
    })
    rig = Rig(name="r")
    cam = KinectCamera(spec(fps=15.0, noise=False))
    with sim.IndoorSimulation(sc, rig, extra_sensors=[cam]) as s:
        cam.annotate_scene(s.scene)
        s.reset(seed=0)
        recs = []
        while (tick := s.step()) is not None:
            recs += tick
    frames = [r for r in recs if isinstance(r, RGBDFrame)]
    assert [f.t for f in frames] == pytest.approx([0.0, 1 / 15, 2 / 15])
    truth = [r for r in recs if getattr(r, "image", None) is not None and r.image.camera == "k"]
    assert len(truth) == 3
    for g, f in zip(truth, frames):
        # the person walks along x at 1 m/s, 2.5 m ahead
        assert g.image.xz_m == pytest.approx([f.t, 2.5], abs=0.01)
        assert g.image.visible_fraction == pytest.approx(1.0)
