"""Options of the xz-occlusion experiment, the trackers it compares and how they are built.

The ``track`` command reads the same names, constructor and seed default.
"""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Literal

import pydantic

from algorithms.tracking.base import Tracker
from scenarios.experiments.base import ExperimentConfig

NAME = "xz-occlusion"

TrackerName = Literal["xz", "xy_color_pf", "opencv_mil"]
TRACKERS: tuple[str, ...] = typing.get_args(TrackerName)
"""``xz``: the section 3 x-z tracker (RGB-D); ``xy_color_pf``: an x-y colour-histogram particle filter (RGB);
``opencv_mil``: OpenCV's MIL tracker (RGB)."""

TARGET_ID = "target"
"""Object id of the tracked person in the scenarios' ground truth."""
DEFAULT_ROOT = Path("results/datasets/xz")
START_VISIBLE_FRACTION = 0.95
"""Every tracker starts on the first frame where at least this share of the target is visible."""
FULL_OCCLUSION_FRACTION = 0.1
"""A target with less than this share of its silhouette visible counts as fully occluded: it must get no box."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment xz-occlusion``."""

    scenarios: tuple[str, ...] | None = pydantic.Field(
        None, description="names of scenarios/xz scenarios to run", json_schema_extra={"default_text": "all",
                                                                                   "metavar": "NAME"})
    trackers: tuple[TrackerName, ...] = pydantic.Field(
        TRACKERS, min_length=1, description="trackers to run", json_schema_extra={"metavar": "TRACKER"})
    datasets: Path = pydantic.Field(DEFAULT_ROOT, description="where rendered datasets are cached")
    workers: int = pydantic.Field(2, ge=1, description="render processes for datasets not cached yet")
    frames: int | None = pydantic.Field(None, ge=2, description="use only the first N frames of every scenario",
                                        json_schema_extra={"default_text": "all"})


def make_tracker(name: str, seed: int) -> Tracker:
    """The tracker called ``name`` (one of :data:`TRACKERS`) with its default parameters, seeded by ``seed``."""
    from algorithms.tracking.rgb import ColorHistogramPF, OpenCVTracker
    from algorithms.tracking.xz import XZTracker

    if name == "xz":
        return XZTracker(seed=seed)
    if name == "xy_color_pf":
        return ColorHistogramPF(seed=seed)
    if name == "opencv_mil":
        return OpenCVTracker("MIL", seed=seed)
    raise ValueError(f"unknown tracker {name!r}; have: {', '.join(TRACKERS)}")
