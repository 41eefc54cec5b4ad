"""Step 5 of section 2.3: a cluster's two features, the x-t and y-t slopes (m/s).

``x`` is the lateral position of a reading in the rig frame (for the
forward-facing section 2.3 rig simply the sensor's ``x``), ``y`` the
longitudinal one (the range); the slopes are least-squares fits against time.
"""

from __future__ import annotations

import numpy as np

from algorithms.classification.ir_direction.cluster import Cluster
from algorithms.classification.ir_direction.constants import FEATURE_NAMES
from algorithms.classification.ir_direction.lines import line_slope

__all__ = ["FEATURE_NAMES", "cluster_features"]


def cluster_features(cluster: Cluster) -> np.ndarray:
    """``[x-t slope, y-t slope]`` (m/s) of the straight lines fitted to the cluster."""
    return np.array([line_slope(cluster.t, cluster.x), line_slope(cluster.t, cluster.y)])
