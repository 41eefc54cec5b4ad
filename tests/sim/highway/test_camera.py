"""Forward camera: analytic projection of 3-D boxes, visible fractions, the rendered image."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensors.records import GroundTruth, Pose
from sim.highway.camera import ForwardCamera
from sim.highway.config import default_rig
from sim.highway.vehicles import CLASS_SPECS


def _vehicle(oid: str, cls: str, x_right: float, rear_ahead_m: float, cam_y: float) -> GroundTruth:
    """A vehicle facing away from the ego (heading = rig +y) with its rear face ``rear_ahead_m``
    ahead of the camera; the world frame is the rig frame here."""
    spec = CLASS_SPECS[cls]
    return GroundTruth(t=0.0, object_id=oid, cls=cls,
                       position_m=(x_right, cam_y + rear_ahead_m + spec.length_m / 2, 0.0), heading_rad=math.pi / 2,
                       velocity_mps=(0.0, 0.0, 0.0), size_m=(spec.length_m, spec.width_m, spec.height_m))


@pytest.fixture(scope="module")
def camera():
    cam = ForwardCamera(default_rig().camera[0])
    yield cam
    cam.close()


def test_vehicle_straight_ahead_projects_centred(camera):
    spec = camera.spec
    k = camera.intrinsics
    assert (k.width, k.height) == (640, 480) and spec.hfov_deg == 60.0 and spec.position_m[2] == 1.3
    (g,) = camera.observe([_vehicle("a", "car", 0.0, 20.0, spec.position_m[1])], Pose())
    x0, y0, x1, y1 = g.image.box_xyxy
    car = CLASS_SPECS["car"]
    assert (x0 + x1) / 2 == pytest.approx(k.cx, abs=1e-6)
    # the rear face is the nearest face: its height and width set the box
    assert y1 - y0 == pytest.approx(k.fy * car.height_m / 20.0, rel=1e-6)
    assert x1 - x0 == pytest.approx(k.fx * car.width_m / 20.0, rel=1e-6)
    assert y1 == pytest.approx(k.cy + k.fy * spec.position_m[2] / 20.0, rel=1e-6)  # road contact below the horizon
    assert g.image.visible_fraction == pytest.approx(1.0, abs=0.02)
    assert g.image.depth_m == pytest.approx(20.0)


def test_car_hidden_behind_a_nearer_truck(camera):
    cy = camera.spec.position_m[1]
    truck = _vehicle("truck", "truck", 0.0, 15.0, cy)
    car = _vehicle("car", "car", 0.0, 15.0 + 12.0 + 5.0, cy)
    side = _vehicle("side", "car", 4.0, 30.0, cy)
    obs = {g.object_id: g for g in camera.observe([car, truck, side], Pose())}
    assert obs["car"].image.box_xyxy is not None
    assert obs["car"].image.visible_fraction < 0.02
    assert obs["truck"].image.visible_fraction > 0.98
    assert obs["side"].image.visible_fraction > 0.9  # the next lane is not behind the truck


def test_vehicle_behind_the_camera_is_not_in_view(camera):
    (g,) = camera.observe([_vehicle("b", "car", 0.0, -10.0, camera.spec.position_m[1])], Pose())
    assert g.image.box_xyxy is None and g.image.visible_fraction == 0.0


def test_rendered_frame_shows_the_vehicle_where_it_projects(camera):
    cy = camera.spec.position_m[1]
    truck = _vehicle("t", "truck", 0.0, 20.0, cy)
    (obs,) = camera.observe([truck], Pose())
    frame = camera.render([obs], Pose(), t=0.0, lanes=3)
    img = frame.image
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    x0, y0, x1, y1 = (int(round(v)) for v in obs.image.box_xyxy)
    inside = img[y0 + 3:y1 - 3, x0 + 3:x1 - 3].reshape(-1, 3).astype(float)
    # the truck's blue body dominates its box; just outside the box (above it) is sky, not blue
    blue = (inside[:, 2] > inside[:, 0] + 40).mean()
    assert blue > 0.4
    above = img[max(y0 - 15, 0):y0 - 3, x0:x1].reshape(-1, 3).astype(float)
    assert (above[:, 2] > above[:, 0] + 40).mean() < 0.05
    assert frame.intrinsics == camera.intrinsics


def test_visible_boxes_read_from_the_fill_windows_equal_a_scan_of_the_whole_image():
    """Each vehicle's visible box is read from the window its fill can paint (:func:`fill_window`); on random
    overlapping silhouettes -- inside, across the border, far outside, huge -- it is the box of all of its
    label's pixels in the image."""
    import cv2

    from sim.highway.camera import FILL_SHIFT, fill_window, visible_boxes

    rng = np.random.default_rng(4)
    w, h = 160, 120
    for _ in range(200):
        n = int(rng.integers(1, 8))
        labels = np.zeros((h, w), dtype=np.int32)
        windows = []
        for i in range(n):
            centre = rng.uniform([-60, -60], [w + 60, h + 60])
            size = rng.choice([0.4, 3.0, 30.0, 400.0])
            quad = centre + rng.uniform(-size, size, (4, 2))
            hull = cv2.convexHull(quad.astype(np.float32))
            pts = np.clip(np.round(hull.reshape(-1, 2) * (1 << FILL_SHIFT)).astype(np.int32), -(1 << 26), 1 << 26)
            cv2.fillConvexPoly(labels, pts, i + 1, lineType=cv2.LINE_8, shift=FILL_SHIFT)
            windows.append(fill_window(pts, w, h))
        counts = np.bincount(labels.ravel(), minlength=n + 1)[1:]
        got = visible_boxes(labels, windows, counts)
        for i in range(n):
            ys, xs = np.nonzero(labels == i + 1)
            if xs.size == 0:
                assert np.isnan(got[i]).all()
            else:
                assert got[i].tolist() == [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]


def test_ray_cast_and_tiny_renderer_images_agree_on_highway_scenes():
    """The default renderer (the ray caster) against TinyRenderer, the reference, on scenes of every shipped
    highway scenario: the same colours up to the edges of the boxes (the two rasterise a box's outline a
    pixel apart here and there)."""
    from pathlib import Path

    from sim.highway.config import load_scenario
    from sim.highway.scenes import SceneSimulator
    from tests.conftest import REPO

    paths = sorted((REPO / "scenarios" / "highway").glob("*.toml"))
    sim = SceneSimulator({p.stem: load_scenario(p) for p in paths}, np.random.default_rng(8))
    spec = sim.camera.spec
    cams = {r: ForwardCamera(spec.model_copy(update={"params": {**spec.params, "renderer": r}}))
            for r in ("raycast", "tiny")}
    try:
        assert sim.camera.renderer == "raycast" and cams["tiny"].renderer == "tiny"
        for k in range(2 * len(paths)):
            scene = sim.next_scene(paths[k % len(paths)].stem)
            a, b = (cams[r].render(scene.truths, scene.ego_pose, 0.0, scene.lanes).image.astype(int)
                    for r in ("raycast", "tiny"))
            d = np.abs(a - b).max(axis=2)
            assert np.median(d) == 0 and d.mean() < 2.0            # levels of 255
            assert (d > 40).mean() < 0.015                           # outline pixels only
            for g in scene.truths:      # each near, well-visible vehicle's colours (on a far car a sub-pixel
                if g.image.box_xyxy is not None and g.image.visible_fraction > 0.9:     # shift is most of it)
                    x0, y0, x1, y1 = (int(round(v)) for v in g.image.box_xyxy)
                    if (x1 - x0) * (y1 - y0) >= 900:
                        assert np.abs(a[y0:y1, x0:x1].mean((0, 1)) - b[y0:y1, x0:x1].mean((0, 1))).max() < 6.0
    finally:
        for c in cams.values():
            c.close()
        sim.close()


def test_an_unknown_renderer_is_one_line_naming_the_field():
    from sensors.errors import InputError

    spec = default_rig().camera[0]
    with pytest.raises(InputError, match="params.renderer"):
        ForwardCamera(spec.model_copy(update={"params": {"renderer": "opengl"}}))
