"""The ground-plane extension's depth cues (algorithms/association/ground_plane.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.association.ground_plane import ground_plane_depth, ground_plane_range
from algorithms.association.hungarian import associate_hungarian
from algorithms.association.rank_constrained import associate_rank_constrained
from sensors import InputError, Pose
from tests.algorithms.association.scenes import K, CAM_HEIGHT_M, TRUCK, project_vehicle, CAR_CONST, RIG_CAM


def test_ground_plane_depth_and_depth_override():
    cam = Pose((0.0, 1.5, CAM_HEIGHT_M), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
    radar_pos = (0.0, 1.5, 0.5)
    z = np.array([8.0, 20.0, 45.0])
    x = np.array([0.0, 3.5, -3.5])
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, x)])
    got = ground_plane_depth(boxes, K, cam, radar_position_m=radar_pos)
    # the road point under each rear face, seen from the radar 0.5 m up
    expected = np.sqrt(x ** 2 + z ** 2 + 0.5 ** 2)
    assert np.allclose(got, expected, rtol=1e-9)
    above = np.array([[600.0, 100.0, 680.0, 200.0]])  # bottom above the horizon: no road point
    assert np.isnan(ground_plane_depth(above, K, cam)[0])
    # the truck case again, with ground-plane depths: even Hungarian gets it right now
    boxes2 = np.array([project_vehicle(20.0), project_vehicle(30.0, x=3.5, size=TRUCK)])
    g = ground_plane_depth(boxes2, K, cam)
    h = associate_hungarian([30.0, 20.0], boxes2, None, depth_m=g)
    r = associate_rank_constrained([30.0, 20.0], boxes2, None, depth_m=g)
    assert h.detection_to_return.tolist() == [1, 0] == r.detection_to_return.tolist()
    with pytest.raises(InputError, match="depth_m"):
        associate_rank_constrained([30.0, 20.0], boxes2, None, depth_m=[10.0])
    with pytest.raises(InputError, match="depth_m"):
        associate_rank_constrained([30.0, 20.0], boxes2, None, depth_m=[10.0, np.nan])
    with pytest.raises(InputError, match="size_const"):
        associate_rank_constrained([30.0, 20.0], boxes2, None)
    with pytest.raises(InputError, match="cost"):
        associate_hungarian([30.0, 20.0], boxes2, CAR_CONST, cost="abs")
    with pytest.raises(InputError, match="extrinsics"):
        ground_plane_depth(boxes2, K, None)


def test_ground_plane_range_known_answers():
    radar = (0.0, 1.5, 0.5)  # right under the camera, 0.5 m up
    # rear faces (1.8 m wide): straight ahead at 10 m; in the next lane (x = 3.5 m) at 20 m; far left at 40 m
    boxes = np.array([project_vehicle(10.0), project_vehicle(20.0, x=3.5), project_vehicle(40.0, x=-7.0)])
    near = ground_plane_range(boxes, K, RIG_CAM, radar_position_m=radar)
    # nearest point of each rear face, horizontally: the face in front of the radar; the inner rear corners
    assert np.allclose(near, [10.0, np.hypot(20.0, 3.5 - 0.9), np.hypot(40.0, 7.0 - 0.9)], rtol=1e-9)
    centre = ground_plane_range(boxes, K, RIG_CAM, radar_position_m=radar, point="centre")
    assert np.allclose(centre, [10.0, np.hypot(20.0, 3.5), np.hypot(40.0, 7.0)], rtol=1e-9)
    # a radar 0.5 m to the right of the camera: still 10 m to the face ahead (it spans x = +-0.9 m)
    assert ground_plane_range(boxes[:1], K, RIG_CAM, radar_position_m=(0.5, 1.5, 0.5))[0] == pytest.approx(10.0)
    # a radar 2 m behind the camera adds 2 m straight ahead
    assert ground_plane_range(boxes[:1], K, RIG_CAM, radar_position_m=(0.0, -0.5, 0.5))[0] == pytest.approx(12.0)
    above = np.array([[300.0, 100.0, 380.0, 200.0]])  # bottom above the horizon (cy = 360): no road point
    assert np.isnan(ground_plane_range(above, K, RIG_CAM, radar_position_m=radar)[0])
    with pytest.raises(InputError, match="point"):
        ground_plane_range(boxes, K, RIG_CAM, radar_position_m=radar, point="corner")
    with pytest.raises(InputError, match="radar_position_m"):
        ground_plane_range(boxes, K, RIG_CAM, radar_position_m=(0.0, 1.5))
    with pytest.raises(InputError, match="extrinsics"):
        ground_plane_range(boxes, K, None, radar_position_m=radar)


def test_rank_by_predicted_range_where_box_bottoms_contradict_ranges():
    """A car two lanes over at 20 m depth is *farther* in range (21.2 m) than a car straight ahead at 21 m:
    the box-bottom rank forces the wrong pairs, the predicted-range rank does not."""
    radar = (0.0, 1.5, 0.5)
    boxes = np.array([project_vehicle(20.0, x=8.0), project_vehicle(21.0)])
    true_r = np.array([np.hypot(20.0, 8.0 - 0.9), 21.0])
    pred = ground_plane_range(boxes, K, RIG_CAM, radar_position_m=radar)
    assert np.allclose(pred, true_r)
    returns = np.array([true_r[1], true_r[0]])  # radar order: nearest first
    by_range = associate_rank_constrained(returns, boxes, None, depth_m=pred, rank_by="depth")
    assert by_range.detection_to_return.tolist() == [1, 0]
    by_bottom = associate_rank_constrained(returns, boxes, None, depth_m=pred)  # default rank_by="bottom"
    assert by_bottom.detection_to_return.tolist() == [0, 1]
    assert by_bottom.order.tolist() == [0, 1] and by_range.order.tolist() == [1, 0]
    with pytest.raises(InputError, match="rank_by"):
        associate_rank_constrained(returns, boxes, None, depth_m=pred, rank_by="size")
