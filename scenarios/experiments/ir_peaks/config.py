"""The options of ``ir-peaks``, the settings it fixes, and the dissertation's figures it is compared with (Table 4)."""

from __future__ import annotations

import pydantic

from algorithms.detection.ir_peaks import PeakPipeline
from scenarios.experiments.base import ExperimentConfig
from sim.indoor.walks import WalkParams, WalkSource

PAPER = {"tpr": 0.92, "fpr": 0.15}
"""Table 4: the SVM's true- and false-positive rates on the real array."""
TARGETS = {"tpr_min": 0.95, "fpr_max": 0.10}
"""What the testbed aims for on the test half (fractions)."""
FIG10_WALK = WalkParams(x_start_m=-1.8, x_end_m=1.8, y_start_m=2.2, y_end_m=2.3, speed_mps=0.6, wobble_m=0.04,
                        to_and_fro=True)
"""Fig. 10's walk: across the array at 0.6 m/s, 2.2-2.3 m away, and back 0.3 m further away."""
FIG10_SENSORS = (4, 5)
"""The two neighbouring middle sensors whose streams Fig. 10 shows."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-peaks``."""

    runs: int = pydantic.Field(120, ge=2, description="simulated walks (half train, half test)")
    seeds: int = pydantic.Field(5, ge=1, description=(
        "seeds run (seed, seed+1, ...): the first gives the headline and Fig. 10, all give the spread"))
    max_cv_fpr: float = pydantic.Field(PeakPipeline.max_cv_fpr, ge=0.0, le=1.0, description=(
        "operating point: the highest cross-validated false-positive rate allowed on the training half"))
    source: WalkSource = pydantic.Field(
        "auto", description="simulator: PyBullet (auto = when available) or the 2-D geometric walks")
    workers: int = pydantic.Field(2, ge=1, description="processes for the further seeds (each seed one task)")

    def pipeline(self) -> PeakPipeline:
        """The section 2.4 peak pipeline with this run's operating-point bound."""
        return PeakPipeline(max_cv_fpr=self.max_cv_fpr)
