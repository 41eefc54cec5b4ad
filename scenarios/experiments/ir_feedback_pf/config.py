"""The options of ``ir-feedback-pf``, the filter settings it fixes, and the dissertation's figures (Figs. 11-14).

Filter settings shared by both motion models, fixed before looking at the results (:data:`FILTER`):

* position diffusion 0.1 m/sqrt(s) -- the "slight deviations" of a walker;
* 500 particles, likelihood sigma 0.1 m with a 10 % uniform outlier floor,
  initial spread 0.1 m (the tracker's own settings,
  :class:`algorithms.tracking.ir_array.IRArrayParams`).

Each model's own hyper-parameter is *selected* by the same procedure on the same
tuning runs (synthetic runs drawn with ``tuning_seed``, never reported): the
feedback coefficient over ``coefficients``, the fixed model's velocity noise
over ``velocity_stds``, each the lowest mean error (:mod:`.selection`). The
a-priori velocity noise 0.3 m/s (~1 ft/s, half the text's 1-3 ft/s spread of
walking speeds) is kept as the *untuned* reference row (``velocity_std``).
"""

from __future__ import annotations

import dataclasses

import pydantic

from algorithms.tracking.ir_array import IRArrayParams
from scenarios.experiments.base import ExperimentConfig
from sim.indoor.walks import WalkSource

DEFAULT_COEFFICIENT = 0.6
"""The controller coefficient (1/s) whose errors are the headline figures (the dissertation's best)."""
DEFAULT_COEFFICIENTS = tuple(round(0.1 * k, 1) for k in range(1, 11))
FILTER = IRArrayParams(position_std_m=0.1, velocity_std_mps=0.3)
DEFAULT_VELOCITY_STDS = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0)
"""The fixed model's velocity noises (m/s) its value is selected from (on the tuning runs)."""
TUNING_SEED_OFFSET = 1000
"""The tuning runs' seed is ``seed + TUNING_SEED_OFFSET`` unless ``--tuning-seed`` is given."""
LOST_M = 1.0
"""A run whose mean error exceeds this (m) counts as a lost track."""
BODY_RADIUS_M = 0.15
"""Added to a peak's range to map the body surface the beams see onto the body centre: about the
half-width of a person at the 0.75 m beam height (the simulated walkers read 0.15-0.17 m in front of
their centre)."""
PAPER = {"fixed_model_error_ft": 0.9008, "feedback_error_ft": [0.35, 0.40], "best_coefficient": 0.6,
         "real_fixed_ft": 0.64, "real_feedback_ft": 0.34}
"""Figs. 11-14 (synthetic) and Fig. 13's real-data errors (ft)."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-feedback-pf``."""

    coefficients: tuple[pydantic.NonNegativeFloat, ...] = pydantic.Field(
        DEFAULT_COEFFICIENTS, min_length=1,
        description="controller coefficients (1/s) the feedback filter's is selected from (on the tuning runs)")
    velocity_stds: tuple[pydantic.NonNegativeFloat, ...] = pydantic.Field(
        DEFAULT_VELOCITY_STDS, min_length=1,
        description="velocity noises (m/s) the fixed model's is selected from (on the tuning runs)")
    runs: int = pydantic.Field(30, ge=1, description="synthetic test runs, the reported ones (30, as in the "
                                                     "dissertation)")
    tuning_runs: int = pydantic.Field(30, ge=1, description="synthetic tuning runs, both models' hyper-parameters "
                                                            "are selected on them (never reported)")
    tuning_seed: int | None = pydantic.Field(
        None, ge=0, description="seed of the tuning runs (must differ from --seed)",
        json_schema_extra={"default_text": f"seed + {TUNING_SEED_OFFSET}", "metavar": "N"})
    filter_seeds: int = pydantic.Field(5, ge=1, description="particle-filter seeds per test run for the headline "
                                                            "(tuned) figures and their seed spread")
    select: bool = pydantic.Field(False, description="run the tuning stage only and print what it selects")
    workers: int = pydantic.Field(2, ge=1, description="processes for the data seeds (the results do not "
                                                       "depend on it)")
    data_seeds: int = pydantic.Field(
        5, ge=1, description="repeat tuning + synthetic test on this many data seeds (seed, seed+1, ...; tuning "
                             "seeds likewise) for the verdict's spread over data sets; the extra seeds use one "
                             "filter seed")
    walks: int = pydantic.Field(20, ge=0, description="simulated array walks: half train the SVM, half are "
                                                      "tracked (0 = skip, else at least 2)")
    source: WalkSource = pydantic.Field(
        "auto", description="simulator of the array walks (auto: PyBullet when it imports)")
    particles: int = pydantic.Field(FILTER.n_particles, ge=1,
                                    description="particles per filter (500, as in the dissertation)")
    velocity_std: pydantic.NonNegativeFloat = pydantic.Field(
        FILTER.velocity_std_mps, description="the fixed model's a-priori velocity noise (m/s) of the untuned "
                                             "reference row")

    @pydantic.field_validator("walks")
    @classmethod
    def _walks(cls, v):
        if v == 1:
            raise ValueError("expected 0 or at least 2 walks")
        return v

    @pydantic.model_validator(mode="after")
    def _tuning_seed(self):
        tests = set(range(self.seed, self.seed + self.data_seeds))
        tuning = {self.tuning_seed_value() + k for k in range(self.data_seeds)}
        if tests & tuning:
            raise ValueError(f"the tuning seed(s) {sorted(tuning)} must differ from the test seed(s) {sorted(tests)}: "
                             "the tuning runs are never reported")
        return self

    def tuning_seed_value(self) -> int:
        """The tuning runs' seed: ``tuning_seed`` or ``seed +`` :data:`TUNING_SEED_OFFSET`."""
        return int(self.tuning_seed) if self.tuning_seed is not None else int(self.seed) + TUNING_SEED_OFFSET

    def filter_params(self) -> IRArrayParams:
        """:data:`FILTER` with this run's particle count and the untuned fixed-model velocity noise."""
        return dataclasses.replace(FILTER, n_particles=self.particles, velocity_std_mps=float(self.velocity_std))
