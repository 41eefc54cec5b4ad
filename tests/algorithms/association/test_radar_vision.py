"""Size law, ranking and the rank-constrained association of section 4.3 (algorithms/radar_vision.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from algorithms.association.radar_vision import (
    Association,
    associate_hungarian,
    associate_rank_constrained,
    box_area_px2,
    brute_force_rank_constrained,
    fit_size_law,
    positions_3d,
    rank_by_bottom,
    relative_depth,
    size_constant_from_calibration,
)
from sensors import CameraIntrinsics, InputError, Pose

K = CameraIntrinsics(width=1280, height=720, fx=900.0, fy=900.0, cx=640.0, cy=360.0)
CAM_HEIGHT_M = 1.3
CAR = (1.8, 1.5)  # width, height (m) of the average car the size constant is calibrated on
TRUCK = (2.5, 3.8)


def project_vehicle(z, x=0.0, size=CAR):
    """Box (px) of a vehicle's rear face (width, height) at depth z (m), lateral x (m), on a flat road."""
    w, h = size
    x0 = K.cx + K.fx * (x - w / 2) / z
    x1 = K.cx + K.fx * (x + w / 2) / z
    y1 = K.cy + K.fy * CAM_HEIGHT_M / z  # road contact (below the camera)
    y0 = K.cy + K.fy * (CAM_HEIGHT_M - h) / z
    return [x0, y0, x1, y1]


CAR_CONST = K.fx * K.fy * CAR[0] * CAR[1]  # Eq. 28 with no skew: alpha beta l h (px^2 m^2)


# --------------------------------------------------------------------------- size law


def test_size_constant_recovered_from_a_synthetic_calibration():
    """A fixed-size chessboard at increasing ranges (Figs. 27-28), with 2 % size noise."""
    rng = np.random.default_rng(0)
    board = (0.6, 0.45)
    ranges = np.linspace(2.0, 6.0, 14)
    boxes = np.array([project_vehicle(z, size=board) for z in ranges])
    sizes = box_area_px2(boxes) * (1 + 0.02 * rng.standard_normal(ranges.size))
    true_const = K.fx * K.fy * board[0] * board[1]
    assert size_constant_from_calibration(sizes, ranges) == pytest.approx(true_const, rel=0.02)
    const, power = fit_size_law(sizes, ranges)
    assert power == pytest.approx(2.0, abs=0.05)  # Eq. 28's 1/z^2
    # and the relative depth of the calibration target is its range again
    assert np.allclose(relative_depth(sizes, true_const), ranges, rtol=0.035)  # 2 % in size = 1 % in depth, 3.5 sigma


def test_rank_by_bottom_nearest_first_ties_by_area():
    boxes = np.array([project_vehicle(30.0), project_vehicle(10.0), project_vehicle(20.0, x=3.5),
                      project_vehicle(20.0, x=-3.5, size=TRUCK)])
    order = rank_by_bottom(boxes)
    assert order.tolist() == [1, 3, 2, 0]  # equal bottoms at 20 m: the bigger box first


# --------------------------------------------------------------------------- hand-made cases


def test_same_size_cars_both_methods_correct():
    z = [12.0, 25.0, 40.0, 60.0]
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, [0.0, 3.5, -3.5, 0.0])])
    radar = np.array([40.03, 11.96, 60.1, 25.02])  # unsorted, with a few cm of noise
    for fn in (associate_rank_constrained, associate_hungarian):
        a = fn(radar, boxes, CAR_CONST)
        assert isinstance(a, Association)
        assert a.detection_to_return.tolist() == [1, 3, 0, 2]
        assert np.allclose(a.ranges_m, [11.96, 25.02, 40.03, 60.1])
        assert a.discarded_returns.size == 0


def test_truck_that_looks_nearer_than_it_is_rank_constraint_fixes_it():
    """A truck at 30 m behind a car at 20 m: its big box says ~16 m, so Hungarian swaps them."""
    boxes = np.array([project_vehicle(20.0, x=0.0), project_vehicle(30.0, x=3.5, size=TRUCK)])
    v = relative_depth(box_area_px2(boxes), CAR_CONST)
    assert v[1] < v[0]  # the truck looks nearer than the car
    radar = np.array([30.0, 20.0])
    hung = associate_hungarian(radar, boxes, CAR_CONST)
    rank = associate_rank_constrained(radar, boxes, CAR_CONST)
    assert hung.detection_to_return.tolist() == [0, 1]  # wrong: car <- 30 m, truck <- 20 m
    assert rank.detection_to_return.tolist() == [1, 0]  # right
    assert np.allclose(rank.ranges_m, [20.0, 30.0])
    assert hung.cost < rank.cost  # the unconstrained optimum is cheaper, but violates the rank order


def test_extra_radar_return_of_an_occluded_vehicle_is_discarded():
    """Fig. 30(b): three radar returns, two visible vehicles (a car hidden behind a truck)."""
    boxes = np.array([project_vehicle(15.0, size=TRUCK), project_vehicle(35.0, x=3.5)])
    radar = np.array([15.02, 21.0, 35.05])  # 21 m: the car hidden behind the truck
    a = associate_rank_constrained(radar, boxes, CAR_CONST)
    assert a.detection_to_return.tolist() == [0, 2]
    assert a.discarded_returns.tolist() == [1]
    assert np.allclose(a.ranges_m, [15.02, 35.05])


def test_fewer_returns_than_detections_leaves_the_worst_fitting_detection_unassigned():
    z = [10.0, 22.0, 45.0]
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, [0.0, 3.5, -3.5])])
    radar = np.array([45.1, 10.05])  # the radar missed the 22 m car
    a = associate_rank_constrained(radar, boxes, CAR_CONST)  # min(n, m) = 2 pairs
    assert a.detection_to_return.tolist() == [1, -1, 0]
    assert np.isnan(a.ranges_m[1]) and a.n_assigned == 2
    assert a.discarded_returns.size == 0
    # with a per-skip penalty the same answer, and the penalty is in the cost
    b = associate_rank_constrained(radar, boxes, CAR_CONST, skip_cost=25.0)
    assert b.detection_to_return.tolist() == [1, -1, 0]
    assert b.cost == pytest.approx(a.cost + 25.0)


def test_skip_cost_gates_a_detection_with_no_plausible_return():
    """One detection (a false alarm box) fits no return: with a gate it stays unassigned."""
    boxes = np.array([project_vehicle(12.0), project_vehicle(30.0, x=3.5), project_vehicle(50.0, x=-3.5)])
    radar = np.array([12.0, 30.1, 90.0])  # 90 m: a return from something the camera does not detect
    strict = associate_rank_constrained(radar, boxes, CAR_CONST)
    assert strict.detection_to_return.tolist() == [0, 1, 2]  # min(n, m) pairs: forced to take 90 m
    gated = associate_rank_constrained(radar, boxes, CAR_CONST, skip_cost=100.0)  # 10 m gate
    assert gated.detection_to_return.tolist() == [0, 1, -1]
    assert gated.discarded_returns.tolist() == [2]
    hung = associate_hungarian(radar, boxes, CAR_CONST, skip_cost=100.0)
    assert hung.detection_to_return.tolist() == [0, 1, -1]


def test_fitted_scale_when_the_constant_is_off():
    z = [9.0, 16.0, 28.0, 41.0, 70.0]
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, [0.0, 3.5, -3.5, 0.0, 3.5])])
    radar = np.array(z)[::-1] + 0.05
    wrong_const = CAR_CONST / 9.0  # v three times too small
    a = associate_rank_constrained(radar, boxes, wrong_const, scale="fit")
    assert a.scale == pytest.approx(3.0, rel=0.02)
    assert np.allclose(a.ranges_m, np.array(z) + 0.05)
    assert a.cost < 1.0


def test_empty_inputs():
    boxes = np.array([project_vehicle(10.0)])
    a = associate_rank_constrained([], boxes, CAR_CONST)
    assert a.detection_to_return.tolist() == [-1] and np.isnan(a.ranges_m[0])
    b = associate_rank_constrained([10.0, 20.0], np.zeros((0, 4)), CAR_CONST)
    assert b.detection_to_return.size == 0 and b.discarded_returns.tolist() == [0, 1]
    c = associate_hungarian([10.0], np.zeros((0, 4)), CAR_CONST)
    assert c.discarded_returns.tolist() == [0]


# --------------------------------------------------------------------------- exactness


def _random_case(rng, n, m):
    z = rng.uniform(6.0, 90.0, n)
    kinds = rng.random(n) < 0.3
    boxes = np.array([project_vehicle(zz, x=rng.choice([-3.5, 0.0, 3.5]), size=TRUCK if t else CAR)
                      for zz, t in zip(z, kinds)]).reshape(-1, 4)
    boxes[:, [1, 3]] += rng.normal(0, 2.0, (n, 2))  # noisy boxes: rank order no longer the truth
    boxes[:, 3] = np.maximum(boxes[:, 3], boxes[:, 1] + 1)
    radar = rng.uniform(5.0, 100.0, m)
    return radar, boxes


@pytest.mark.parametrize("skip_cost", [None, 4.0, 400.0])
def test_dp_equals_brute_force_on_random_small_cases(skip_cost):
    rng = np.random.default_rng(10)
    for _ in range(150):
        n, m = int(rng.integers(0, 6)), int(rng.integers(0, 7))
        radar, boxes = _random_case(rng, n, m)
        a = associate_rank_constrained(radar, boxes, CAR_CONST, skip_cost=skip_cost)
        b = brute_force_rank_constrained(radar, boxes, CAR_CONST, skip_cost=skip_cost)
        assert a.cost == pytest.approx(b.cost, rel=1e-9, abs=1e-9)
        # the DP's assignment has exactly the cost it reports
        ok = a.detection_to_return >= 0
        recomputed = float(np.sum((a.relative_depth_m[ok] - radar[a.detection_to_return[ok]]) ** 2))
        recomputed += (skip_cost or 0.0) * int(np.sum(~ok))
        assert recomputed == pytest.approx(a.cost, rel=1e-9, abs=1e-9)


def test_rank_order_and_cardinality_always_hold_and_hungarian_is_a_lower_bound():
    rng = np.random.default_rng(11)
    for _ in range(100):
        n, m = int(rng.integers(1, 21)), int(rng.integers(1, 26))
        radar, boxes = _random_case(rng, n, m)
        a = associate_rank_constrained(radar, boxes, CAR_CONST)
        h = associate_hungarian(radar, boxes, CAR_CONST)
        assert a.n_assigned == min(n, m) == h.n_assigned
        assigned = [a.ranges_m[i] for i in rank_by_bottom(boxes) if a.detection_to_return[i] >= 0]
        assert np.all(np.diff(assigned) >= 0)  # nearer by box bottom -> nearer range
        assert len(set(a.detection_to_return[a.detection_to_return >= 0].tolist())) == a.n_assigned
        assert a.discarded_returns.size == m - a.n_assigned
        assert h.cost <= a.cost + 1e-9


# --------------------------------------------------------------------------- 3-D positions


def test_positions_3d_in_camera_and_rig_frames():
    rng = np.random.default_rng(12)
    pts = np.column_stack([rng.uniform(-6, 6, 8), np.full(8, CAM_HEIGHT_M), rng.uniform(8, 80, 8)])  # optical frame
    u = K.fx * pts[:, 0] / pts[:, 2] + K.cx
    v = K.fy * pts[:, 1] / pts[:, 2] + K.cy
    boxes = np.column_stack([u - 20, v - 30, u + 20, v])  # bottom-centre = the point
    rng_cam = np.linalg.norm(pts, axis=1)
    got = positions_3d(boxes, rng_cam, K)
    assert np.allclose(got, pts, atol=1e-9)
    # rig frame: a camera 1.3 m up looking along rig +y, the radar 1.8 m ahead of it and 0.8 m lower
    cam = Pose((0.0, 0.0, 1.3), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
    radar_pos = np.array([0.0, 1.8, 0.5])
    pts_rig = cam.apply(pts)
    rng_radar = np.linalg.norm(pts_rig - radar_pos, axis=1)
    got_rig = positions_3d(boxes, rng_radar, K, cam, radar_position_m=radar_pos)
    assert np.allclose(got_rig, pts_rig, atol=1e-6)
    # unassigned rows stay NaN
    r = rng_cam.copy()
    r[2] = np.nan
    out = positions_3d(boxes, r, K, cam)
    assert np.all(np.isnan(out[2])) and np.all(np.isfinite(np.delete(out, 2, axis=0)))
    centre = positions_3d(boxes, rng_cam, K, anchor="center")
    assert np.allclose(np.linalg.norm(centre, axis=1), rng_cam)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "radar, boxes, const, field",
    [
        ([-1.0, 10.0], [project_vehicle(10.0)], CAR_CONST, "radar_ranges_m"),
        ([float("nan")], [project_vehicle(10.0)], CAR_CONST, "radar_ranges_m"),
        ([[1.0, 2.0]], [project_vehicle(10.0)], CAR_CONST, "radar_ranges_m"),
        ([10.0], [[1.0, 2.0, 3.0]], CAR_CONST, "boxes_xyxy"),
        ([10.0], [[10.0, 10.0, 5.0, 20.0]], CAR_CONST, "boxes_xyxy[0]"),
        ([10.0], [[0.0, float("nan"), 5.0, 20.0]], CAR_CONST, "boxes_xyxy"),
        ([10.0], [project_vehicle(10.0)], 0.0, "size_const"),
        ([10.0], [project_vehicle(10.0)], float("nan"), "size_const"),
    ],
)
def test_bad_inputs_raise_input_error(radar, boxes, const, field):
    for fn in (associate_rank_constrained, associate_hungarian):
        with pytest.raises(InputError) as err:
            fn(radar, boxes, const)
        assert field in str(err.value) and "\n" not in str(err.value)


def test_bad_options_raise_input_error():
    boxes = [project_vehicle(10.0)]
    with pytest.raises(InputError, match="skip_cost"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, skip_cost=-1.0)
    with pytest.raises(InputError, match="scale"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, scale="auto")
    with pytest.raises(InputError, match="scale"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, scale=-2.0)
    with pytest.raises(InputError, match="ranges_m"):
        size_constant_from_calibration([100.0, 200.0], [1.0])
    with pytest.raises(InputError, match="sizes_px"):
        size_constant_from_calibration([100.0, -5.0], [1.0, 2.0])
    with pytest.raises(InputError, match="ranges_m"):
        positions_3d([project_vehicle(10.0)], [1.0, 2.0], K)
    with pytest.raises(InputError, match="anchor"):
        positions_3d([project_vehicle(10.0)], [10.0], K, anchor="top")
    with pytest.raises(InputError, match="intrinsics"):
        positions_3d([project_vehicle(10.0)], [10.0], K.matrix)
    assert math.isfinite(relative_depth([1000.0], CAR_CONST)[0])


# --------------------------------------------------------------------------- near-ties in the rank order


def test_tie_px_keeps_box_noise_from_flipping_side_by_side_vehicles():
    a = project_vehicle(24.0, x=-3.5)
    b = project_vehicle(25.0, x=3.5)
    b[3] += 3.0  # 3 px of box noise: the farther car's bottom now looks nearer
    boxes = np.array([a, b])
    radar = np.array([25.0, 24.0])
    strict = associate_rank_constrained(radar, boxes, CAR_CONST)
    assert strict.detection_to_return.tolist() == [0, 1]  # wrong: a <- 25 m
    tied = associate_rank_constrained(radar, boxes, CAR_CONST, tie_px=4.0)
    assert tied.detection_to_return.tolist() == [1, 0]  # right: sizes decide inside the tie
    assert rank_by_bottom(boxes).tolist() == [1, 0] and rank_by_bottom(boxes, tie_px=4.0).tolist() == [0, 1]
    with pytest.raises(InputError, match="tie_px"):
        associate_rank_constrained(radar, boxes, CAR_CONST, tie_px=-1.0)


def test_tie_groups_are_solved_exactly():
    """DP with tie groups == brute force over all assignments respecting the partial order."""
    from itertools import combinations, permutations

    rng = np.random.default_rng(13)
    tie = 6.0
    for _ in range(60):
        n, m = int(rng.integers(1, 5)), int(rng.integers(1, 6))
        radar, boxes = _random_case(rng, n, m)
        a = associate_rank_constrained(radar, boxes, CAR_CONST, tie_px=tie)
        v = relative_depth(box_area_px2(boxes), CAR_CONST)
        by = np.argsort(-boxes[:, 3], kind="stable")
        grp = np.empty(n, dtype=int)
        grp[by] = np.concatenate([[0], np.cumsum(-np.diff(boxes[by, 3]) > tie)])
        k = min(n, m)
        best = np.inf
        for dets in combinations(range(n), k):
            for rets in permutations(range(m), k):
                ok = all(not (grp[d1] < grp[d2]) or radar[r1] < radar[r2]
                         for (d1, r1) in zip(dets, rets) for (d2, r2) in zip(dets, rets))
                if ok:
                    best = min(best, float(np.sum((v[list(dets)] - radar[list(rets)]) ** 2)))
        assert a.cost == pytest.approx(best, rel=1e-9, abs=1e-9)


# --------------------------------------------------------------------------- extensions: log cost, other depth cues


@pytest.mark.parametrize("skip_cost", [None, 0.02])
def test_log_cost_dp_equals_brute_force(skip_cost):
    rng = np.random.default_rng(14)
    for _ in range(80):
        n, m = int(rng.integers(0, 6)), int(rng.integers(0, 7))
        radar, boxes = _random_case(rng, n, m)
        a = associate_rank_constrained(radar, boxes, CAR_CONST, skip_cost=skip_cost, cost="log")
        b = brute_force_rank_constrained(radar, boxes, CAR_CONST, skip_cost=skip_cost, cost="log")
        assert a.cost == pytest.approx(b.cost, rel=1e-9, abs=1e-12)


def test_log_cost_weighs_relative_errors():
    """A far car 10 % off and a near car 10 % off cost the same under the log cost."""
    from algorithms.association.radar_vision import cost_matrix

    c = cost_matrix(np.array([10.0, 100.0]), np.array([11.0, 110.0]), "log")
    assert c[0, 0] == pytest.approx(c[1, 1])
    assert cost_matrix(np.array([10.0]), np.array([11.0]))[0, 0] == pytest.approx(1.0)


def test_ground_plane_depth_and_depth_override():
    from algorithms.association.radar_vision import ground_plane_depth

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


def test_fitted_scale_with_log_cost():
    z = [9.0, 16.0, 28.0, 41.0, 70.0]
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, [0.0, 3.5, -3.5, 0.0, 3.5])])
    a = associate_rank_constrained(np.array(z) * 1.01, boxes, CAR_CONST / 4.0, scale="fit", cost="log")
    assert a.scale == pytest.approx(2.0 * 1.01, rel=0.01)
    assert np.allclose(a.ranges_m, np.array(z) * 1.01)


RIG_CAM = Pose((0.0, 1.5, CAM_HEIGHT_M), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
"""Camera optical -> rig (rig x right, y forward, z up): CAM_HEIGHT_M above the road, looking along rig y."""


def test_ground_plane_range_known_answers():
    from algorithms.association.radar_vision import ground_plane_range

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
    from algorithms.association.radar_vision import ground_plane_range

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


# --------------------------------------------------------------------------- normalized (range-dependent) cost


def test_normalized_cost_known_answer_far_detection_gets_a_wider_gate():
    """A near detection (sigma 0.5 m) and a far one (sigma 5 m): a 3 m miss is 9 m^2 in metres -- beyond a 4 m^2
    gate -- but only 0.6 sigma for the far detection, so the normalized cost with a 3-sigma gate assigns it."""
    from algorithms.association.radar_vision import ground_plane_sigma

    boxes = [project_vehicle(20.0), project_vehicle(50.0)]
    depth = [20.0, 50.0]
    radar = [47.0, 20.3]
    sq = associate_rank_constrained(radar, boxes, None, depth_m=depth, skip_cost=4.0)
    assert sq.detection_to_return.tolist() == [1, -1]
    nz = associate_rank_constrained(radar, boxes, None, depth_m=depth, cost="normalized", sigma_m=[0.5, 5.0],
                                    skip_cost=9.0)
    assert nz.detection_to_return.tolist() == [1, 0]
    assert nz.cost == pytest.approx((0.3 / 0.5) ** 2 + (3.0 / 5.0) ** 2)
    # the same 3 m miss on the near detection is 6 sigma: gated
    nz2 = associate_rank_constrained([23.0, 50.0], boxes, None, depth_m=depth, cost="normalized",
                                     sigma_m=[0.5, 5.0], skip_cost=9.0)
    assert nz2.detection_to_return.tolist() == [-1, 1]
    # sigma(z) = sigma_px z^2 / (f h) + sigma_0
    s = ground_plane_sigma([10.0, 90.0], K, CAM_HEIGHT_M, sigma_px=1.0, sigma_0_m=0.2)
    assert s == pytest.approx([100.0 / (900.0 * 1.3) + 0.2, 8100.0 / (900.0 * 1.3) + 0.2])


def test_pair_cost_flips_a_choice_and_normalized_dp_equals_brute_force():
    boxes = [project_vehicle(30.0)]
    a = associate_rank_constrained([29.5, 31.0], boxes, None, depth_m=[30.0])
    assert a.detection_to_return.tolist() == [0]
    b = associate_rank_constrained([29.5, 31.0], boxes, None, depth_m=[30.0], pair_cost=[[5.0, 0.0]])
    assert b.detection_to_return.tolist() == [1]
    rng = np.random.default_rng(11)
    for _ in range(120):
        n, m = int(rng.integers(0, 6)), int(rng.integers(0, 7))
        radar, bx = _random_case(rng, n, m)
        depth = rng.uniform(5.0, 100.0, n)
        sig = rng.uniform(0.2, 5.0, n)
        pc = rng.uniform(0.0, 3.0, (n, m))
        for lam in (None, 9.0):
            kw = dict(depth_m=depth, cost="normalized", sigma_m=sig, pair_cost=pc, skip_cost=lam)
            x = associate_rank_constrained(radar, bx, None, **kw)
            y = brute_force_rank_constrained(radar, bx, None, **kw)
            assert x.cost == pytest.approx(y.cost, rel=1e-9, abs=1e-9)


def test_normalized_cost_bad_inputs():
    boxes = [project_vehicle(10.0)]
    with pytest.raises(InputError, match="sigma_m"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, cost="normalized")
    with pytest.raises(InputError, match="sigma_m"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, cost="normalized", sigma_m=[0.0])
    with pytest.raises(InputError, match="sigma_m"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, sigma_m=[1.0])
    with pytest.raises(InputError, match="pair_cost"):
        associate_rank_constrained([10.0], boxes, CAR_CONST, pair_cost=[[1.0, 2.0]])
    with pytest.raises(InputError, match="cost"):
        associate_hungarian([10.0], boxes, CAR_CONST, cost="normalized")


# --------------------------------------------------------------------------- amplitude cue (RcsPrior)


def test_apparent_rcs_db_follows_the_radar_equation():
    from algorithms.association.radar_vision import apparent_rcs_db

    # the same target at twice the range: amplitude^2 falls 16-fold (R^-4), apparent RCS unchanged
    a = np.array([4.0, 1.0])
    r = np.array([10.0, 20.0])
    d = apparent_rcs_db(a, r)
    assert d[0] == pytest.approx(d[1])
    # ten times the RCS at the same range: +10 dB
    assert apparent_rcs_db([np.sqrt(10.0)], [10.0])[0] - apparent_rcs_db([1.0], [10.0])[0] == pytest.approx(10.0)
    with pytest.raises(InputError, match="amplitudes"):
        apparent_rcs_db([0.0], [10.0])
    with pytest.raises(InputError, match="one amplitude per range"):
        apparent_rcs_db([1.0, 2.0], [10.0])


def _prior_samples(rng, n=400, spread_db=1.5):
    """Cars 1.5 m tall at 10 dB, trucks 3.5 m at 20 dB (arbitrary dB offset 37), heights 3 % noisy."""
    truck = rng.random(n) < 0.3
    h = np.where(truck, 3.5, 1.5) * (1.0 + 0.03 * rng.standard_normal(n))
    d = 37.0 + np.where(truck, 20.0, 10.0) + spread_db * rng.standard_normal(n)
    return h, d


def test_rcs_prior_learns_a_monotone_height_to_rcs_relation():
    from algorithms.association.radar_vision import RcsPrior

    rng = np.random.default_rng(0)
    h, d = _prior_samples(rng)
    prior = RcsPrior().fit(h, d)
    car, truck = prior.predict([1.5, 3.5])
    assert truck - car == pytest.approx(10.0, abs=0.5)
    assert car == pytest.approx(47.0, abs=0.5)
    assert np.all(np.diff(prior.predict(np.linspace(1.0, 4.0, 50))) >= 0)  # taller is never weaker
    assert prior.sigma_db_ == pytest.approx(1.5, rel=0.2)
    # a round trip through the JSON form predicts the same
    again = RcsPrior.from_dict(prior.to_dict())
    assert np.allclose(again.predict([1.2, 2.5, 4.0]), prior.predict([1.2, 2.5, 4.0]))


def test_rcs_prior_pair_cost_tells_a_car_from_a_truck_at_the_same_range():
    from algorithms.association.radar_vision import RcsPrior

    rng = np.random.default_rng(1)
    prior = RcsPrior(cap=9.0).fit(*_prior_samples(rng))
    fy, r = 900.0, np.array([30.0, 31.0])
    # a car's return (47 dB) and a truck's (57 dB) as amplitudes: 10 log10(a^2 R^4) = dB
    amp = np.sqrt(10 ** (np.array([47.0, 57.0]) / 10.0) / r**4)
    car_box = [0.0, 100.0, 60.0, 100.0 + 1.5 * fy / 30.0]
    truck_box = [100.0, 50.0, 180.0, 50.0 + 3.5 * fy / 31.0]
    pc = prior.pair_cost([car_box, truck_box], r, amp, fy)
    assert pc.shape == (2, 2)
    assert pc[0, 0] < 1.0 and pc[1, 1] < 1.0
    assert pc[0, 1] == pytest.approx(9.0) and pc[1, 0] == pytest.approx(9.0)  # capped
    # one truck box, two returns: a hidden car's at 30 m and the truck's own at 33 m; the box-bottom depth
    # (30.5 m) alone takes the car's, the amplitude cue the truck's
    r2 = np.array([30.0, 33.0])
    amp2 = np.sqrt(10 ** (np.array([47.0, 57.0]) / 10.0) / r2**4)
    kw = dict(depth_m=[30.5], cost="normalized", sigma_m=[2.0], skip_cost=25.0)
    assert associate_rank_constrained(r2, [truck_box], None, **kw).detection_to_return.tolist() == [0]
    pc2 = prior.pair_cost([truck_box], r2, amp2, fy)
    assert associate_rank_constrained(r2, [truck_box], None, pair_cost=pc2, **kw).detection_to_return.tolist() == [1]


def test_rcs_prior_bad_inputs():
    from algorithms.association.radar_vision import RcsPrior

    with pytest.raises(InputError, match="not fitted"):
        RcsPrior().predict([1.5])
    with pytest.raises(InputError, match="at least 2"):
        RcsPrior().fit([1.5], [10.0])
    with pytest.raises(InputError, match="one value per height"):
        RcsPrior().fit([1.5, 2.0], [10.0])
    with pytest.raises(InputError, match="heights > 0"):
        RcsPrior().fit([1.5, float("nan")], [10.0, 11.0])
    with pytest.raises(InputError, match="NaN"):
        RcsPrior().fit([1.5, 2.0], [10.0, float("nan")])
    with pytest.raises(InputError, match="keys of RcsPrior.to_dict"):
        RcsPrior.from_dict({"heights_m": [1.0]})


def _scan(ranges, amps):
    from sensors.records import RadarDetection, RadarScan

    return RadarScan(t=0.0, sensor="radar", range_bins_m=np.zeros(1), profile=np.zeros(1),
                     detections=tuple(RadarDetection(float(r), float(a)) for r, a in zip(ranges, amps)))


def test_integrate_amplitudes_follows_drifting_returns_and_averages_power():
    from algorithms.association.radar_vision import integrate_amplitudes

    # two targets drifting 0.2 m per scan; the far one is missed in the oldest scan; a noise return at 40 m
    scans = [_scan([20.0], [1.0]),
             _scan([20.2, 30.2, 40.0], [2.0, 3.0, 9.0]),
             _scan([20.4, 30.4], [3.0, 1.0])]
    r, a, n = integrate_amplitudes(scans, gate_m=0.5)
    assert r.tolist() == [20.4, 30.4]
    assert n.tolist() == [3, 2]
    assert a[0] == pytest.approx(np.sqrt((1 + 4 + 9) / 3))
    assert a[1] == pytest.approx(np.sqrt((9 + 1) / 2))
    # a single scan is returned unchanged
    r1, a1, n1 = integrate_amplitudes(scans[-1:])
    assert a1.tolist() == [3.0, 1.0] and n1.tolist() == [1, 1]


def test_integration_narrows_a_fluctuating_returns_apparent_rcs():
    """Swerling 1: exponential power per scan; the mean of 4 scans has half the spread in dB (roughly)."""
    from algorithms.association.radar_vision import apparent_rcs_db, integrate_amplitudes

    rng = np.random.default_rng(3)
    one, four = [], []
    for _ in range(400):
        p = rng.exponential(1.0, 4)
        scans = [_scan([50.0], [np.sqrt(x)]) for x in p]
        one.append(apparent_rcs_db(np.sqrt(p[-1:]), [50.0])[0])
        four.append(apparent_rcs_db(integrate_amplitudes(scans)[1], [50.0])[0])
    assert np.std(four) < 0.55 * np.std(one)


def test_integrate_amplitudes_bad_inputs():
    from algorithms.association.radar_vision import integrate_amplitudes

    with pytest.raises(InputError, match="at least one radar scan"):
        integrate_amplitudes([])
    with pytest.raises(InputError, match="scans\\[0\\]"):
        integrate_amplitudes([object()])
    with pytest.raises(InputError, match="gate"):
        integrate_amplitudes([_scan([1.0], [1.0])], gate_m=0.0)
    with pytest.raises(InputError, match="NaN"):
        integrate_amplitudes([_scan([float("nan")], [1.0])])
