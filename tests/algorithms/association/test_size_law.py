"""Eq. 28's size law and the rank order by box bottom (algorithms/association/size_law.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.association.size_law import box_area_px2, fit_size_law, rank_by_bottom, relative_depth, size_constant_from_calibration
from tests.algorithms.association.scenes import K, TRUCK, project_vehicle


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
