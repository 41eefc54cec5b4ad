"""Step 5: the x-t / y-t slope features, on a known line and on noise-free walks of every class."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import LABELS, DirectionPipeline, cluster_features

from tests.algorithms.classification.ir_direction.helpers import cluster, ideal_log, rig

EXPECTED_SIGNS = {
    "away": (0, 1), "towards": (0, -1), "left_to_right": (1, 0), "right_to_left": (-1, 0),
    "diagonal_left_to_right": (1, -1), "diagonal_right_to_left": (-1, 1), "stationary": (0, 0),
}


def test_features_of_a_known_line():
    t = np.linspace(0, 1, 11)
    c = cluster(t, 3.0 - 0.8 * t, x=0.2)
    np.testing.assert_allclose(cluster_features(c), [0.0, -0.8], atol=1e-12)


@pytest.mark.parametrize("label", LABELS)
def test_feature_signs_per_direction_on_ideal_data(label):
    pipe = DirectionPipeline(rig())
    cs = pipe.clusters_between(ideal_log(label), 4.5, 5.5)
    assert cs, "no cluster found"
    c = max(cs, key=len)
    fx, fy = c.features
    sx, sy = EXPECTED_SIGNS[label]
    for value, sign in ((fx, sx), (fy, sy)):
        if sign == 0:
            assert abs(value) < 0.05
        else:
            assert value * sign > 0.2
    assert 1.0 < c.mean_range_m < 3.5
