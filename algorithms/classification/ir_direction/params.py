""":class:`PipelineParams`: every parameter of the section 2.3 pipeline and of event grouping, with its default."""

from __future__ import annotations

from dataclasses import dataclass, fields

from algorithms.classification.ir_direction.constants import (
    DEFAULT_BIN_WIDTH_M,
    DEFAULT_MAX_SPEED_MPS,
    DEFAULT_MAX_TIME_GAP_S,
    DEFAULT_SEPARATION_M,
    DEFAULT_THRESHOLD_M,
)


@dataclass
class PipelineParams:
    """Parameters of :class:`~.pipeline.DirectionPipeline` (SI units).

    * ``window_s`` / ``hop_s`` (s): window length and the hop between window starts;
    * ``cluster_separation_m``, ``bin_width_m`` (m): Eq. 2 and its seeding histogram;
    * ``max_time_gap_s`` (s), ``max_speed_mps`` (m/s): Eq. 3;
    * ``min_readings``: a super-cluster with fewer readings is dropped;
    * ``threshold_m`` (m): the fixed background threshold (12 ft);
    * ``outlier_tol_m`` (m): prune readings farther than this off a cluster's
      robust y-t line (``None``: no pruning, the plain method); chosen on
      data sets of other seeds than the experiment's -- ``depthfusion
      experiment ir-direction --select`` re-derives it (10-fold CV on seed
      7; it currently prefers 0.75 m by a hair, see the report);
    * ``merge_rule``: ``"nearest"`` or ``"junction"`` (:func:`~.merging.should_merge`);
    * ``split_gaps``: cut range clusters at time gaps of ``max_time_gap_s``;
    * ``robust_line``: ``"theil_sen"`` or ``"consensus"`` (:func:`~.lines.robust_line`).
    """

    window_s: float = 1.0
    hop_s: float = 0.5
    cluster_separation_m: float = DEFAULT_SEPARATION_M
    bin_width_m: float = DEFAULT_BIN_WIDTH_M
    max_time_gap_s: float = DEFAULT_MAX_TIME_GAP_S
    max_speed_mps: float = DEFAULT_MAX_SPEED_MPS
    min_readings: int = 3
    threshold_m: float = DEFAULT_THRESHOLD_M
    outlier_tol_m: float | None = 0.5
    merge_rule: str = "nearest"
    split_gaps: bool = True
    robust_line: str = "theil_sen"

    def to_dict(self) -> dict:
        """The parameters as a JSON-able dict (stored in a model's ``meta["pipeline"]``)."""
        return dict(self.__dict__)

    @classmethod
    def from_dict(cls, d: dict | None) -> "PipelineParams":
        """The parameters of ``d`` (e.g. a model's ``meta["pipeline"]``); unknown keys are ignored,
        missing ones take their defaults."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in (d or {}).items() if k in names})
