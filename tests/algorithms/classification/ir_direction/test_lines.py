"""Least-squares and robust y-t lines, and pruning clusters by them."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import consensus_line, line_slope, prune, robust_line, theil_sen

from tests.algorithms.classification.ir_direction.helpers import cluster


def test_slopes_of_a_known_line():
    t = np.linspace(0, 1, 11)
    assert line_slope(t, 2.0 - 1.25 * t) == pytest.approx(-1.25)
    assert line_slope([1.0, 1.0], [0.0, 5.0]) == 0.0
    y = 1.0 + 0.5 * t
    y[3] += 2.0                               # one outlier
    a, b = theil_sen(t, y)
    assert b == pytest.approx(0.5) and a == pytest.approx(1.0)


def test_robust_lines_ignore_edge_readings():
    t = np.array([0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.3, 0.4])
    y = 2.0 - 0.5 * t
    y[:2] += [1.2, 0.9]                            # two mixed (person/wall) readings where the body enters
    a, b = consensus_line(t, y, tol=0.3)
    assert b == pytest.approx(-0.5) and a == pytest.approx(2.0)
    a_w, b_w = theil_sen(t, y, weighted=True)
    assert np.isfinite(a_w) and np.isfinite(b_w)
    assert consensus_line([1.0, 1.0], [2.0, 3.0], 0.1) == (2.5, 0.0)
    assert robust_line(t, y, 0.3, "consensus") == consensus_line(t, y, 0.3)
    assert robust_line(t, y, 0.3) == theil_sen(t, y)
    with pytest.raises(ValueError, match="method"):
        robust_line(t, y, 0.3, "ransac")


def test_prune_drops_readings_off_the_line():
    t = np.linspace(0.0, 0.9, 10)
    y = 2.0 + 1.0 * t
    y[4] = 3.8                                    # one wall reading
    c = cluster(t, y)
    kept = prune(c, 0.5)
    assert len(kept) == 9 and 3.8 not in kept.y
    assert prune(c, None) is c                    # the plain method
    assert prune(cluster(t[:2], y[:2]), 0.5) is not None
    clean = cluster(t, 2.0 + t)
    assert prune(clean, 0.5) is clean              # nothing to drop: the same cluster
