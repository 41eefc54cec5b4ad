import math

import numpy as np
import pytest

from algorithms.geometry.ground_plane import GroundPlaneRemover, back_project, fit_plane_ransac
from sim.synthetic.xz_scene import SynthPerson, render_scene


def _cloud(rng, tilt_deg=8.0, height=0.9):
    """A tilted floor (optical frame, y down) with a box standing on it, plus noise."""
    t = math.radians(tilt_deg)
    n = np.array([0.0, -math.cos(t), -math.sin(t)])      # unit normal pointing up (towards the camera side)
    d = height
    # floor points: pick x, z, solve n.p + d = 0 for y
    x = rng.uniform(-2, 2, 4000)
    z = rng.uniform(1, 5, 4000)
    y = -(d + n[0] * x + n[2] * z) / n[1]
    floor = np.column_stack([x, y, z]) + rng.normal(0, 0.005, (4000, 3))
    # a 0.5 x 1.5 m box standing on the floor at z = 3 (its front face)
    bx = rng.uniform(-0.25, 0.25, 1500)
    bz = np.full(1500, 3.0)
    y_floor = -(d + n[0] * bx + n[2] * bz) / n[1]
    by = y_floor - rng.uniform(0.1, 1.5, 1500)           # 10 cm .. 1.5 m above the floor
    box = np.column_stack([bx, by, bz])
    return n, d, floor, box


def test_ransac_recovers_plane_and_separates_box():
    rng = np.random.default_rng(3)
    n, d, floor, box = _cloud(rng)
    pts = np.vstack([floor, box])
    n_hat, d_hat, inl = fit_plane_ransac(pts, np.random.default_rng(0), threshold_m=0.03, iterations=200)
    angle = math.degrees(math.acos(min(1.0, abs(float(n_hat @ n)))))
    assert angle < 1.0
    assert abs(d_hat - d) < 0.02
    assert inl[: len(floor)].mean() > 0.95           # floor points are inliers
    assert inl[len(floor):].mean() < 0.02            # the box standing on it is not


def test_a_larger_ceiling_is_not_taken_for_the_floor():
    # a generated held-out scene made the x-z tracker "remove the floor" 1.46 m above its camera: the ceiling
    # filled more of the view than the floor, and every pixel below it was zeroed
    rng = np.random.default_rng(4)
    floor = np.column_stack([rng.uniform(-1, 1, 600), np.full(600, 1.1), rng.uniform(1, 4, 600)])
    ceiling = np.column_stack([rng.uniform(-2, 2, 1500), np.full(1500, -1.5), rng.uniform(1, 4, 1500)])
    n_hat, d_hat, inl = fit_plane_ransac(np.vstack([floor, ceiling]), np.random.default_rng(0), threshold_m=0.03)
    assert d_hat == pytest.approx(1.1, abs=0.02) and n_hat[1] < -0.99
    assert inl[:600].mean() > 0.95 and inl[600:].mean() == 0.0
    with pytest.raises(ValueError):
        fit_plane_ransac(ceiling, np.random.default_rng(0))


def test_ransac_rejects_wall_only():
    rng = np.random.default_rng(1)
    wall = np.column_stack([rng.uniform(-2, 2, 500), rng.uniform(-1, 1, 500), np.full(500, 4.0)])
    with pytest.raises(ValueError):
        fit_plane_ransac(wall, rng, max_tilt_deg=30)


def test_remover_on_rgbd_frame():
    frames, truth = render_scene([SynthPerson("p", x0=0.0, z0=2.5)], 1, rng=np.random.default_rng(0),
                                 camera_height_m=0.8)
    f = frames[0]
    g = GroundPlaneRemover(threshold_m=0.04, rng=np.random.default_rng(0)).fit(f)
    assert abs(g.offset_m_ - 0.8) < 0.02                 # the camera height above the floor
    assert g.normal_ @ np.array([0, -1, 0]) > math.cos(math.radians(2))
    out = g.transform(f)
    K = f.intrinsics
    # floor rows below the person's feet are removed ...
    v_feet = int(K.fy * 0.8 / 2.5 + K.cy)
    below = f.depth_m[v_feet + 10:, :]
    assert (below > 0).mean() > 0.9 and (out.depth_m[v_feet + 10:, :] > 0).mean() < 0.05
    # ... the person standing on it is kept
    u0 = int(K.cx - 5)
    col = out.depth_m[v_feet - 200:v_feet - 5, u0]
    assert (np.abs(col - 2.5) < 0.1).mean() > 0.95
    # the input frame is left untouched
    assert (f.depth_m[v_feet + 10:, :] > 0).mean() > 0.9


def test_back_project_shape():
    frames, _ = render_scene([], 1, rng=np.random.default_rng(0))
    pts = back_project(frames[0].depth_m, frames[0].intrinsics, step=4)
    assert pts.ndim == 2 and pts.shape[1] == 3 and (pts[:, 2] > 0).all()
