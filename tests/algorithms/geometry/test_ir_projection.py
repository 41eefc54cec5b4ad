import math

import numpy as np
import pytest

from algorithms.geometry.ir_projection import (
    ir_points_rig,
    optical_to_dissertation,
    optical_to_rig,
    pixel_ray_optical,
    project_pinhole,
    project_rectilinear,
    project_rig_points,
    rig_to_optical,
)
from sensors.records import CameraIntrinsics
from sensors.rig import CameraSpec


def _points(rng, n=200):
    return np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(0.3, 8, n)])


@pytest.mark.parametrize("intr", [CameraIntrinsics(640, 480, 453.2, 604.6, 319.5, 239.5),
                                  CameraIntrinsics(640, 480, 500.0, 500.0, 300.0, 250.0)])
def test_rectilinear_equals_pinhole_in_the_optical_frame(intr):
    pts = _points(np.random.default_rng(0))
    np.testing.assert_allclose(project_rectilinear(pts, intr), project_pinhole(pts, intr), atol=1e-9)


def test_eqs_8_to_11_literally_with_one_focal_length():
    f, xc, yc = 500.0, 320.0, 240.0
    intr = CameraIntrinsics(640, 480, f, f, xc, yc)
    for p in _points(np.random.default_rng(1), 20):
        x_cam, y_cam, z_cam = optical_to_dissertation(p)
        theta = math.atan(math.hypot(y_cam, z_cam) / x_cam)            # angle to the optical axis
        r = f * math.tan(theta)                                          # Eq. 8
        phi = math.atan2(y_cam, z_cam)                                   # Eq. 9 (quadrant-aware)
        expected = (-r * math.sin(phi) + xc, -r * math.cos(phi) + yc)    # Eqs. 11, 10
        np.testing.assert_allclose(project_rectilinear(p, intr), expected, atol=1e-9)


def test_axis_correspondence():
    # right in OpenCV's optical frame is -y_cam (y left); down is -z_cam (z up); forward is x_cam
    np.testing.assert_allclose(optical_to_dissertation([1.0, 2.0, 3.0]), [3.0, -1.0, -2.0])
    intr = CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0)
    u, v = project_rectilinear([0.5, -0.2, 2.0], intr)
    assert u > 320 and v < 240                       # right of and above the centre


def test_points_behind_the_camera_have_no_image():
    intr = CameraIntrinsics(640, 480, 500.0, 500.0, 320.0, 240.0)
    out = project_rectilinear([[0.1, 0.1, -1.0], [0.1, 0.0, 0.0], [0.0, 0.0, 1.0]], intr)
    assert np.isnan(out[:2]).all() and out[2] == pytest.approx((320.0, 240.0))
    assert np.isnan(project_pinhole([0.1, 0.1, -1.0], intr)).all()


def test_ir_points_lie_along_the_beams_at_the_sensor_height():
    pos = [[0.0, 0.0, 0.73], [-0.18, 0.0, 0.73], [0.18, 0.0, 0.73]]
    yaw = np.radians([0.0, 70.0, -70.0])
    pts = ir_points_rig(pos, yaw, [2.0, 1.5, 1.5])
    np.testing.assert_allclose(pts[0], [0.0, 2.0, 0.73])
    np.testing.assert_allclose(pts[1], [-0.18 - 1.5 * math.sin(math.radians(70)), 1.5 * math.cos(math.radians(70)), 0.73])
    assert pts[2, 0] > 0.18 and pts[1, 0] < -0.18                   # +70 deg turns left, -70 deg right


@pytest.mark.parametrize("yaw, pitch", [(0.0, 0.0), (12.0, -7.0), (-30.0, 5.0)])
def test_rig_to_optical_inverts_the_extrinsics(yaw, pitch):
    cam = CameraSpec(name="c", position_m=(0.1, -0.5, 1.15), yaw_deg=yaw, pitch_deg=pitch)
    pts = np.random.default_rng(2).uniform(-3, 3, (50, 3))
    np.testing.assert_allclose(optical_to_rig(rig_to_optical(pts, cam.extrinsics), cam.extrinsics), pts, atol=1e-12)


def test_rig_point_straight_ahead_at_camera_height_projects_to_the_principal_point():
    cam = CameraSpec(name="c920", position_m=(0.0, -0.5, 1.1515), hfov_deg=55.9, vfov_deg=43.3)
    intr = cam.intrinsics
    np.testing.assert_allclose(project_rig_points([0.0, 3.0, 1.1515], intr, cam.extrinsics), (intr.cx, intr.cy))
    u, v = project_rig_points([0.5, 3.0, 0.7315], intr, cam.extrinsics)   # right of and below the camera
    assert u == pytest.approx(intr.cx + intr.fx * 0.5 / 3.5) and v == pytest.approx(intr.cy + intr.fy * 0.42 / 3.5)


def test_pixel_ray_is_the_inverse_of_the_pinhole():
    intr = CameraIntrinsics(640, 480, 453.2, 604.6, 319.5, 239.5)
    pts = _points(np.random.default_rng(3), 30)
    rays = pixel_ray_optical(project_pinhole(pts, intr), intr)
    np.testing.assert_allclose(rays * pts[:, 2:], pts, atol=1e-9)
