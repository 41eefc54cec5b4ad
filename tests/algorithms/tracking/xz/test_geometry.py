import numpy as np
import pytest

from algorithms.tracking.xz.geometry import NEAR_M, ImageGrid, iou, mode_depth
from sim.synthetic.xz_scene import KINECT


@pytest.fixture
def grid():
    return ImageGrid(KINECT, 2, 0.4)


def test_grid_shape_and_columns(grid):
    assert (grid.h2, grid.w2) == (212, 256)
    assert grid.cols.shape == (212, 256) and grid.cols[5, 7] == 7


def test_clip_half_rounds_outwards_and_clips(grid):
    assert grid.clip_half([10.0, 11.0, 20.0, 21.0]).tolist() == [5, 5, 10, 11]
    assert grid.clip_half([-50.0, -5.0, 2000.0, 2000.0]).tolist() == [0, 0, 256, 212]
    assert grid.clip_half([600.0, 10.0, 700.0, 20.0]) is None


def test_projections_invert(grid):
    x, z = 0.4, 2.5
    u = grid.u_of(x, z)
    assert grid.x_of(u / grid.s, z) == pytest.approx(x)
    assert grid.u_of(1.0, 0.0) == pytest.approx(KINECT.fx * 1.0 / NEAR_M + KINECT.cx)   # clamped depth


def test_roi_covers_the_lateral_range(grid):
    c0, c1 = grid.roi(0.0, 2.0, 3.0, 0.5)
    for x, z in ((-0.5, 2.0), (0.5, 2.0), (-0.5, 3.0), (0.5, 3.0)):
        assert c0 <= grid.u_of(x, z) / grid.s <= c1
    assert grid.roi(100.0, 2.0, 3.0, 0.1) is None         # far outside the image


def test_iou_and_mode_depth():
    assert iou([0, 0, 2, 2], [1, 0, 3, 2]) == pytest.approx(1 / 3)
    assert iou([0, 0, 1, 1], [2, 2, 3, 3]) == 0.0
    vals = np.concatenate([np.full(50, 2.0), np.full(20, 3.0)])
    assert mode_depth(vals) == pytest.approx(2.0)
