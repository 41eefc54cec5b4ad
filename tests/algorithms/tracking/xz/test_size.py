import pytest

from algorithms.tracking.xz.appearance import SizeByDepth
from algorithms.tracking.xz.size import TargetSize
from sim.synthetic.xz_scene import KINECT


def test_start_scales_to_the_initial_box_and_boxes_follow():
    size = TargetSize(SizeByDepth.from_pinhole(KINECT, 1.7, 0.5), KINECT)
    h0, w0 = size.at(2.0)
    box = (200.0, 60.0, 200.0 + 0.9 * w0, 60.0 + 1.1 * h0)
    size.start(box, 2.0)
    assert size.w_scale == pytest.approx(0.9, rel=1e-3) and size.h_scale == pytest.approx(1.1, rel=1e-3)
    x = (0.5 * (box[0] + box[2]) - KINECT.cx) / KINECT.fx * 2.0
    b = size.box_from_xz(x, 2.0)
    assert b == pytest.approx(box, abs=0.5)                    # the box at the start position is the user's
    near = size.box_from_xz(x, 1.0)
    assert near[3] - near[1] == pytest.approx(2 * (b[3] - b[1]), rel=0.02)


def test_update_is_a_running_mean_and_skips_border_patches():
    size = TargetSize(SizeByDepth.from_pinhole(KINECT, 1.7, 0.5), KINECT)
    h, w = size.table.predict(2.0)
    big = (100.0, 50.0, 100.0 + 2 * w, 50.0 + h)
    size.update(big, 2.0, 0.5)
    assert size.w_scale == pytest.approx(1.5) and size.h_scale == pytest.approx(1.0)
    size.update((0.0, 50.0, 2 * w, 50.0 + h), 2.0, 0.5)        # touches the left border: no update
    assert size.w_scale == pytest.approx(1.5)
    size.update(big, 2.0, 0.0)                                 # rate 0: no update
    assert size.w_scale == pytest.approx(1.5)
