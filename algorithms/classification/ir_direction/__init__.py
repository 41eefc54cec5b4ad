"""Section 2.3: motion-direction classification from a small IR range array.

The pipeline of the dissertation, as small scikit-learn-like objects, one
module per step:

1. :mod:`.background` -- :class:`BackgroundFilter` drops out-of-range and
   background readings: a fixed threshold (12 ft = 3.6576 m by default) or a
   per-sensor background (a wall) learnt from a few initial observations of
   the empty scene, plus the sensor's valid interval
   (``rig.ir_model.min_range_m`` ... ``max_range_m``).
2. :mod:`.range_clustering` -- :func:`histogram_peaks`: the range histogram
   of a window and its regional maxima (peaks with no higher peak within one
   cluster separation), the initial cluster means; :func:`cluster_ranges`:
   Eq. 2, iterative clustering in the range domain (a reading joins the
   cluster whose mean is nearest if that mean is closer than
   ``cluster_separation_m``, 2 ft = 0.6096 m, else it starts a new cluster;
   repeated with the updated means until the assignment is stable).
3. :mod:`.merging` -- :func:`merge_clusters`: Eq. 3, time-domain merging
   (:func:`should_merge` for the units chosen and which readings
   "correspond"); :func:`split_in_time` cuts a range cluster at time gaps.
4. :mod:`.lines` -- least-squares and robust (Theil-Sen, consensus) y-t lines;
   :func:`prune` drops readings far off a cluster's robust line (mixed
   person/wall returns at body edges, spurious readings) -- an addition to
   the dissertation, switchable off in :class:`PipelineParams`.
5. :mod:`.features` -- :func:`cluster_features`: the slopes (m/s) of straight
   lines fitted in the x-t and y-t planes (``x`` lateral, ``y`` longitudinal
   position of a reading in the rig frame).
6. :mod:`.classifier` -- :class:`MotionDirectionClassifier`: kNN
   (scikit-learn) over the two slopes, standardised by default, saved as
   JSON or npz (never pickle).
7. :mod:`.params`, :mod:`.pipeline` -- :class:`PipelineParams` (every
   default of a run) and :class:`DirectionPipeline`: steps 1-5 over a log in
   windows of ``window_s`` every ``hop_s`` and, with a classifier, a label
   for every cluster (:meth:`DirectionPipeline.classify_window` is the
   one-window streaming path).
8. :mod:`.events` -- :func:`group_events`: one :class:`Event` per motion,
   from the clusters of overlapping / adjacent windows that one object could
   have produced (:meth:`DirectionPipeline.events` runs it on a log);
   :func:`motion_event` picks the motion of a one-person recording from them
   (no truth: the moving event with the most readings).

:mod:`.constants` holds the seven classes (:data:`LABELS`), the feature
names and the dissertation's constants. Frames and units: the rig frame
(x right, y forward along the beams, z up), metres, seconds; slopes in m/s.

This package knows only the sensor interface (``sensors``) and numpy /
scikit-learn; it never imports a simulator. The public names below are
re-exported here, so ``from algorithms.classification.ir_direction import X``
works for each of them.
"""

from __future__ import annotations

from algorithms.classification.ir_direction.background import BackgroundFilter
from algorithms.classification.ir_direction.classifier import (
    DEFAULT_K,
    DISSERTATION_KS,
    MODEL_FORMAT,
    MotionDirectionClassifier,
)
from algorithms.classification.ir_direction.cluster import Cluster
from algorithms.classification.ir_direction.constants import (
    DEFAULT_MAX_SPEED_MPS,
    DEFAULT_MAX_TIME_GAP_S,
    DEFAULT_SEPARATION_M,
    DEFAULT_THRESHOLD_M,
    FEATURE_NAMES,
    FT,
    LABELS,
)
from algorithms.classification.ir_direction.events import (
    DEFAULT_EVENT_LABEL,
    EVENT_FIT_MAX_READINGS,
    EVENT_LABEL_METHODS,
    Event,
    group_events,
    motion_event,
    within_reach,
)
from algorithms.classification.ir_direction.features import cluster_features
from algorithms.classification.ir_direction.lines import (
    consensus_line,
    inlier_mask,
    line_slope,
    prune,
    robust_line,
    theil_sen,
)
from algorithms.classification.ir_direction.merging import merge_clusters, should_merge, split_in_time
from algorithms.classification.ir_direction.params import PipelineParams
from algorithms.classification.ir_direction.pipeline import DirectionPipeline
from algorithms.classification.ir_direction.range_clustering import cluster_ranges, histogram_peaks

__all__ = [
    "BackgroundFilter",
    "Cluster",
    "DEFAULT_EVENT_LABEL",
    "DEFAULT_K",
    "DEFAULT_MAX_SPEED_MPS",
    "DEFAULT_MAX_TIME_GAP_S",
    "DEFAULT_SEPARATION_M",
    "DEFAULT_THRESHOLD_M",
    "DISSERTATION_KS",
    "DirectionPipeline",
    "EVENT_FIT_MAX_READINGS",
    "EVENT_LABEL_METHODS",
    "Event",
    "FEATURE_NAMES",
    "FT",
    "LABELS",
    "MODEL_FORMAT",
    "MotionDirectionClassifier",
    "PipelineParams",
    "cluster_features",
    "cluster_ranges",
    "consensus_line",
    "group_events",
    "histogram_peaks",
    "inlier_mask",
    "line_slope",
    "merge_clusters",
    "motion_event",
    "prune",
    "robust_line",
    "should_merge",
    "split_in_time",
    "theil_sen",
    "within_reach",
]
