"""The options of ``ir-direction`` and the dissertation's figures it is compared with (Tables 2-3)."""

from __future__ import annotations

import pydantic

from algorithms.classification.ir_direction import DISSERTATION_KS
from scenarios.experiments.base import ExperimentConfig

KS = DISSERTATION_KS
"""The neighbour counts scored (Table 2)."""

PAPER_ACCURACY = {"1": 0.912, "3": 0.930, "5": 0.936}
"""The dissertation's kNN accuracy (fraction) by k (Table 2)."""

PAPER_CONFUSION_K5 = [
    [20, 0, 0, 0, 0, 0, 0],
    [0, 20, 0, 0, 0, 0, 0],
    [0, 0, 19, 0, 1, 0, 0],
    [0, 0, 0, 18, 0, 1, 1],
    [0, 0, 2, 0, 18, 0, 0],
    [1, 0, 0, 3, 0, 16, 0],
    [0, 0, 0, 0, 0, 0, 20],
]
"""The dissertation's confusion matrix at k=5 (Table 3; counts, rows actual, columns predicted)."""

OPPOSITES = (("away", "towards"), ("left_to_right", "right_to_left"),
             ("diagonal_left_to_right", "diagonal_right_to_left"))
"""The pairs of opposite directions that the dissertation never confused."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-direction``."""

    per_class: int = pydantic.Field(40, ge=4, description="simulated instances per motion class (7 classes)")
    workers: int = pydantic.Field(2, ge=1, description=(
        "processes that simulate and segment the recordings (the results do not depend on it)"))
    select: bool = pydantic.Field(False, description=(
        "instead of the experiment: re-derive the tuning choices (pruning tolerance, standardisation) on the "
        "data sets of --tuning-seeds, never on --seed"))
    tuning_seeds: list[int] = pydantic.Field([7, 11], min_length=1, description=(
        "with --select: the data-set seeds the choices are made on (the pruning tolerance on the first, "
        "the standardisation on all); must not include --seed"))


TOLERANCES_M = (None, 0.25, 0.5, 0.75, 1.0)
"""The pruning tolerances (m; ``None`` = no pruning, the dissertation's plain method) ``--select`` compares."""

SELECT_FOLDS = 10
"""Folds of the cross-validation ``--select`` chooses by."""

SELECT_K = 5
"""The neighbour count ``--select`` chooses at (the dissertation's best)."""

SELECT_COMMAND = "depthfusion experiment ir-direction --select"
"""The committed command that re-derives the tuning choices (named in the report)."""
