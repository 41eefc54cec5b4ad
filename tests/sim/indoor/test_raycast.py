"""The ray caster against TinyRenderer, the reference renderer, on shipped scenes.

Bounds (issue 13): median |depth difference| <= 2 mm on pixels both call valid,
segmentation labels agreeing on >= 99 % of pixels, visible fractions within 0.01.
"""

from __future__ import annotations

import numpy as np
import pytest

from sensors.errors import InputError
from sim._pybullet import p
from sim.indoor.raycast import RayCaster


def _renderers(kind: str, name: str):
    if kind == "rgbd":
        from scenarios.datasets.rgbd import load_xz_scenario
        from sim.indoor.rgbd import RGBDRenderer

        sc, rig, _, _ = load_xz_scenario(name)
        return RGBDRenderer(sc, rig, None, {}), RGBDRenderer(sc, rig, None, {"renderer": "tiny"})
    from scenarios.datasets.ir_camera import load_ir_camera_scenario
    from sim.indoor.rgb import ColorRenderer

    sc, rig, _, _ = load_ir_camera_scenario(name)
    return ColorRenderer(sc, rig, None, {}, 0), ColorRenderer(sc, rig, None, {"renderer": "tiny"}, 0)


SCENES = [
    ("rgbd", "fig20_crossing_partial", (0.5, 2.0, 3.5)),
    ("rgbd", "fig25_nested", (1.0, 3.0)),
    ("rgb", "hallway_platform_follow", (1.0, 4.0)),  # a moving camera, a 30 m far plane
    ("rgb", "lab_occlusion_similar_then_different", (2.0, 5.0)),
]


@pytest.mark.parametrize("kind,name,times", SCENES, ids=[s[1] for s in SCENES])
def test_agrees_with_tinyrenderer(kind, name, times):
    fast, ref = _renderers(kind, name)
    try:
        for t in times:
            frames = []
            for r in (fast, ref):
                r.scene.pose_at(t)
                if kind == "rgb" and r.motion.moving:
                    r.cam.set_rig_pose(r.motion.rig_pose(t))
                rend = r.cam.render(r.client)
                fracs = [r.cam.image_truth(r.client, h.body, rend)["visible_fraction"] for h in r.scene.humans]
                frames.append((rend, fracs))
            (a, fa), (b, fb) = frames
            valid = (a.seg >= 0) & (b.seg >= 0)
            assert valid.mean() > 0.5
            assert np.median(np.abs(a.z - b.z)[valid]) <= 0.002, (name, t)
            assert np.mean(a.seg == b.seg) >= 0.99, (name, t)
            assert np.allclose(fa, fb, atol=0.01), (name, t, fa, fb)
            # the room's flat faces are drawn the same colour by both; people differ at most a little
            same = (a.seg == b.seg) & np.isin(a.seg, fast.scene.background)
            assert np.mean(np.all(a.rgb[same] == b.rgb[same], axis=1)) > 0.99
            assert np.abs(a.rgb.astype(int) - b.rgb.astype(int)).mean() < 2.0
    finally:
        fast.close()
        ref.close()


def test_static_layer_changes_nothing():
    """Reusing the static layer gives the same images bit for bit as casting every body."""
    fast, ref = _renderers("rgbd", "fig20_crossing_partial")
    ref.close()
    try:
        cam, caster = fast.cam, RayCaster(fast.client)
        for t in (0.0, 1.0, 2.0):
            fast.scene.pose_at(t)
            with_layer = caster.render(cam.pose.matrix, cam.intrinsics, cam.near, cam.far)
            without = caster.render(cam.pose.matrix, cam.intrinsics, cam.near, cam.far, layer=False)
            for x, y in zip(with_layer, without):
                assert np.array_equal(x, y)
        # a static body that moves leaves the layer: the next render shows it at its new place
        occ = fast.scene.occluders[0][1] if fast.scene.occluders else fast.scene.walls[0]
        pos, orn = p.getBasePositionAndOrientation(occ, physicsClientId=fast.client)
        before = caster.render(cam.pose.matrix, cam.intrinsics, cam.near, cam.far)[2]
        p.resetBasePositionAndOrientation(occ, (pos[0] + 0.5, pos[1], pos[2]), orn, physicsClientId=fast.client)
        moved = caster.render(cam.pose.matrix, cam.intrinsics, cam.near, cam.far)
        fresh = caster.render(cam.pose.matrix, cam.intrinsics, cam.near, cam.far, layer=False)
        assert not np.array_equal(before, moved[2])
        for x, y in zip(moved, fresh):
            assert np.array_equal(x, y)
    finally:
        fast.close()


def _one_box_client(half=(0.5, 0.5, 0.5), at=(0.0, 3.0, 1.0)):
    c = p.connect(p.DIRECT)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(1, 0, 0, 1), physicsClientId=c)
    body = p.createMultiBody(0.0, -1, vis, at, physicsClientId=c)
    return c, body


def _camera_at(xyz):
    """Optical frame at ``xyz`` looking along world +y (x right, y down = world -z)."""
    m = np.eye(4)
    m[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
    m[:3, 3] = xyz
    return m


def test_depth_is_exact_and_back_faces_are_culled():
    from sensors.records import CameraIntrinsics

    intr = CameraIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5)
    c, body = _one_box_client()
    try:
        rc = RayCaster(c)
        _, z, seg = rc.render(_camera_at((0.0, 0.0, 1.0)), intr, 0.1, 10.0)
        assert seg[24, 32] == body and z[24, 32] == pytest.approx(2.5, abs=1e-6)  # the box's near face
        assert seg[0, 0] == -1 and z[0, 0] == pytest.approx(10.0)                   # nothing: the far plane
        # from inside the box every face is a back face: nothing is drawn
        _, z, seg = rc.render(_camera_at((0.0, 3.0, 1.0)), intr, 0.1, 10.0)
        assert (seg == -1).all()
        # the near face nearer than the near plane is clipped away, and the far face is a back face
        _, z, seg = rc.render(_camera_at((0.0, 2.45, 1.0)), intr, 0.1, 10.0)
        assert seg[24, 32] == -1
    finally:
        p.disconnect(physicsClientId=c)


def test_unsupported_shape_and_bad_renderer_are_input_errors():
    from sensors.records import CameraIntrinsics
    from sensors.rig import CameraSpec
    from sim.indoor.color_camera import ColorCamera

    c = p.connect(p.DIRECT)
    try:
        vis = p.createVisualShape(p.GEOM_PLANE, planeNormal=(0, 0, 1), physicsClientId=c)
        p.createMultiBody(0.0, -1, vis, (0, 0, 0), physicsClientId=c)
        with pytest.raises(InputError, match="renderer"):
            RayCaster(c).render(_camera_at((0.0, 0.0, 1.0)), CameraIntrinsics(8, 6, 5.0, 5.0, 3.5, 2.5), 0.1, 10.0)
    finally:
        p.disconnect(physicsClientId=c)
    spec = CameraSpec(name="cam", kind="rgb", position_m=(0, 0, 1), width=64, height=48, params={"renderer": "opengl"})
    with pytest.raises(InputError, match="params.renderer"):
        ColorCamera(spec)
