"""Eq. 29's exact rank-constrained assignment against the Hungarian baseline and a brute-force solver (algorithms/association/rank_constrained.py, hungarian.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from algorithms.association.ground_plane import ground_plane_sigma
from algorithms.association.hungarian import associate_hungarian
from algorithms.association.positions import positions_3d
from algorithms.association.rank_constrained import associate_rank_constrained, Association, brute_force_rank_constrained, cost_matrix
from algorithms.association.size_law import box_area_px2, rank_by_bottom, relative_depth, size_constant_from_calibration
from sensors import InputError
from tests.algorithms.association.scenes import K, CAM_HEIGHT_M, CAR, TRUCK, project_vehicle, CAR_CONST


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


# --------------------------------------------------------------------------- extensions: log cost, normalized cost, pair cost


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
    c = cost_matrix(np.array([10.0, 100.0]), np.array([11.0, 110.0]), "log")
    assert c[0, 0] == pytest.approx(c[1, 1])
    assert cost_matrix(np.array([10.0]), np.array([11.0]))[0, 0] == pytest.approx(1.0)


def test_fitted_scale_with_log_cost():
    z = [9.0, 16.0, 28.0, 41.0, 70.0]
    boxes = np.array([project_vehicle(zz, x=xx) for zz, xx in zip(z, [0.0, 3.5, -3.5, 0.0, 3.5])])
    a = associate_rank_constrained(np.array(z) * 1.01, boxes, CAR_CONST / 4.0, scale="fit", cost="log")
    assert a.scale == pytest.approx(2.0 * 1.01, rel=0.01)
    assert np.allclose(a.ranges_m, np.array(z) * 1.01)


def test_normalized_cost_known_answer_far_detection_gets_a_wider_gate():
    """A near detection (sigma 0.5 m) and a far one (sigma 5 m): a 3 m miss is 9 m^2 in metres -- beyond a 4 m^2
    gate -- but only 0.6 sigma for the far detection, so the normalized cost with a 3-sigma gate assigns it."""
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
