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
DEFAULT_TRACKER_SEEDS = (0, 1, 2, 3, 4)
"""Tracker seeds of the default run (five: one seed hid a 0.88-vs-0.99 swing on a same-shirt walker)."""
DEFAULT_HELDOUT = 50
"""Generated held-out scenarios of the default run: the reported generalisation figure (~21 CPU s each,
rendering included, so about 9 minutes of two idle cores; ``--heldout 10`` for a quick look)."""
FULL_OCCLUSION_FRACTION = 0.1
"""A target with less than this share of its silhouette visible counts as fully occluded: it must get no box."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment xz-occlusion``."""

    scenarios: tuple[str, ...] | None = pydantic.Field(
        None, description="scenarios/xz scenarios to run: shipped names or scenario file paths",
        json_schema_extra={"default_text": "all shipped", "metavar": "NAME|PATH"})
    shipped: bool = pydantic.Field(True, description="run the shipped (or --scenarios) scenarios")
    tracker_seeds: tuple[int, ...] = pydantic.Field(
        DEFAULT_TRACKER_SEEDS, min_length=1, description="seeds of the trackers' own random generators: every "
        "tracker runs once per seed on every shipped scenario; held-out scenario i uses seed i mod their number",
        json_schema_extra={"metavar": "SEED"})
    select: bool = pydantic.Field(
        False, description="instead of the report's run: choose every tracker's key parameters (GRIDS) by mean "
        "success on the first --select-scenarios generated scenarios of the 'tune' split")
    select_scenarios: int = pydantic.Field(6, ge=1, le=2000, description=(
        "tuning scenarios of --select (6: what the shipped SELECTED values were chosen on)"))
    heldout: int = pydantic.Field(
        DEFAULT_HELDOUT, ge=0, le=2000, description="generated held-out scenarios to run (scenarios.authoring."
        "generate_xz split 'heldout', never used for tuning); 0: none")
    trackers: tuple[TrackerName, ...] = pydantic.Field(
        TRACKERS, min_length=1, description="trackers to run", json_schema_extra={"metavar": "TRACKER"})
    datasets: Path = pydantic.Field(DEFAULT_ROOT, description="where rendered datasets are cached")
    workers: int = pydantic.Field(2, ge=1, description="worker processes, one scenario each (rendered there if "
                                  "not cached yet, then every tracker on it)")
    frames: int | None = pydantic.Field(None, ge=2, description="use only the first N frames of every scenario",
                                        json_schema_extra={"default_text": "all"})


GRIDS: dict[str, dict[str, tuple]] = {
    "xz": {"gate_xz_m": (0.4, 0.6, 0.9), "thresh_occ": (0.05, 0.1, 0.2)},
    "xy_color_pf": {"sigma": (0.1, 0.2, 0.3), "accel_std_pxps2": (300.0, 600.0, 1200.0)},
    "opencv_mil": {"search_window_px": (15, 25, 40), "track_in_radius_px": (2.0, 4.0, 8.0)},
}
"""Each tracker's key parameters and the values ``--select`` tries (3 x 3 each, the default in the middle):
the x-z tracker's x-z gate (m) and occlusion threshold (share of nearer pixels, Eq. 21); the colour PF's
likelihood width and acceleration noise (px/s^2); MIL's search window (px) and positive-sample radius (px)."""
SELECT_COMMAND = "depthfusion experiment xz-occlusion --select --select-scenarios 6"
"""The command that chose :data:`SELECTED` (scene seed 0, tracker seeds 0-4 cyclically over the scenarios)."""
SELECTED: dict[str, dict] = {
    "xz": {"gate_xz_m": 0.4, "thresh_occ": 0.2},
    "xy_color_pf": {"sigma": 0.3, "accel_std_pxps2": 1200.0},
    "opencv_mil": {"search_window_px": 15, "track_in_radius_px": 4.0},
}
"""The parameters every run uses, as :data:`SELECT_COMMAND` chose them on the first 6 scenarios of the generated
tuning split (see :mod:`.select`). Before it the x-z tracker ran with its hand-chosen 0.6 m / 0.1 (0.001 lower
mean success on the tuning split: its surface is flat there), the colour PF with 0.2 / 600 px/s^2 (0.761 against
0.828) and MIL with OpenCV's 25 px / 4 px (0.469 against 0.724)."""


def make_tracker(name: str, seed: int, params: dict | None = None) -> Tracker:
    """The tracker called ``name`` (one of :data:`TRACKERS`) with the :data:`SELECTED` parameters (or ``params``:
    keyword values of its key parameters, for the selection), seeded by ``seed``."""
    import dataclasses

    from algorithms.tracking.rgb import ColorHistogramPF, OpenCVTracker
    from algorithms.tracking.xz import XZTracker, XZTrackerParams

    if name not in TRACKERS:
        raise ValueError(f"unknown tracker {name!r}; have: {', '.join(TRACKERS)}")
    kw = dict(SELECTED[name] if params is None else params)
    if name == "xz":
        return XZTracker(dataclasses.replace(XZTrackerParams(), **kw), seed=seed)
    if name == "xy_color_pf":
        return ColorHistogramPF(seed=seed, **kw)
    return OpenCVTracker("MIL", seed=seed, **kw)
