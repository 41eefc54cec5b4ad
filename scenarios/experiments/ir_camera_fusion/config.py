"""Options of the ir-camera-fusion experiment, the trackers it compares, its tuning grid and the paper's claims.

The ``track`` command reads the same tracker names and constructor.
"""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Literal

import pydantic

from scenarios.experiments.base import ExperimentConfig

NAME = "ir-camera-fusion"

TrackerName = Literal["fused", "camera_only", "ir_only", "opencv_mil"]
TRACKERS: tuple[str, ...] = typing.get_args(TrackerName)
"""``fused``: the dissertation's IR-guided camera tracker (Eqs. 8-19, failure detection and restart);
``camera_only``: the same camera tracker with Eq. 19 always and no restart; ``ir_only``: the IR tracker's
projected estimate as the box centre; ``opencv_mil``: OpenCV's MIL tracker on the colour frames."""

CAMERA = "c920"
"""The colour camera of the section 2.5 rig."""
TARGET_ID = "target"
"""Object id of the tracked person in the scenarios' ground truth."""
DEFAULT_ROOT = Path("results/datasets/ir_camera")
START_VISIBLE_FRACTION = 0.95
"""Every tracker starts on the first frame where at least this share of the target is visible."""
TUNING_SEED_OFFSET = 1000
"""Tuning renders scenarios with ``seed + TUNING_SEED_OFFSET``: other IR noise, other jitter, other random
walks -- never the reported seed's data."""
TUNING_SCENARIOS = ("hallway_passerby_occlusion", "lab_occlusion_similar_then_different", "hallway_zigzag")
"""The scenarios whose tuning-seed renderings choose the trackers' settings."""
TUNING_STAGES: tuple[tuple[str, dict[str, tuple]], ...] = (
    ("camera_only", {"position_noise_px": (20.0, 40.0), "velocity_noise_pxps": (75.0, 150.0)}),
    ("ir_only", {"ir_max_speed_mps": (0.45, 1.0, 1.5)}),
    ("fused", {"thresh_ir_camera_overlap": (0.3, 0.5), "thresh_restart": (0.3, 0.36),
               "sigma_ir_px": (25.0, 50.0)}),
)
"""The tuning, stage by stage: each stage's tracker searches its own settings (cartesian product) on the
tuning renderings with the earlier stages' choices in place, so every component is tuned once, by the same
procedure, on the tracker that consists of it alone: the camera tracker's motion noise (px, px/s) as
``camera_only``, the IR tracker's speed bound (m/s; Eq. 11's 0.45 is slower than the scenarios' walkers) as
``ir_only``, and the fusion's own thresholds and Eq. 18's IR width (px) as ``fused``, which inherits the two
components. The rest of :class:`algorithms.tracking.ir_camera.IRCameraParams` keeps its defaults."""

OCCLUSION_RECOVERY_S = 1.0
"""Target: after every occlusion, the fused tracker is back on the target within this time (s)."""
TARGET_SHARE_BETTER = 0.9
"""Target: the fused error is below both single-sensor trackers' on at least this share of the sequences."""
TARGET_RATIO_CAMERA = 0.6
"""Target: the fused error is on average at most this times the camera-only error."""
SEED_TRACKERS = ("fused", "camera_only")
"""The trackers rerun at the extra tracker seeds (their comparison is the headline). The reruns step through a
sequence together with the first seed's trackers, sharing each frame's integral images
(:func:`~scenarios.experiments.ir_camera_fusion.run.run_trackers`), so each costs a fraction of a lone run."""

PAPER = {
    "fused_beats_both": "Fig. 17: the combined tracker performs better overall than either tracker alone",
    "occlusion_recovery": "Fig. 16(b): the IR-camera tracker recovers the person immediately after the "
                          "occlusion; the camera baseline loses it after the first occlusion and drifts",
    "illumination": "Fig. 16(f): the baseline camera tracker does not fail in the dim hallway, and the "
                    "IR-camera tracker improves on it (its success does not depend on the illumination)",
}


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-camera-fusion``."""

    scenarios: tuple[str, ...] | None = pydantic.Field(
        None, description="names of scenarios/ir_camera scenarios to report", json_schema_extra={
            "default_text": "all", "metavar": "NAME"})
    trackers: tuple[TrackerName, ...] = pydantic.Field(
        TRACKERS, min_length=1, description="trackers to run", json_schema_extra={"metavar": "TRACKER"})
    tune: bool = pydantic.Field(True, description=(
        "choose the trackers' settings (TUNING_STAGES) on tuning-seed renderings of the tuning scenarios "
        "(off: the trackers' defaults)"))
    tracker_seeds: int = pydantic.Field(5, ge=1, description=(
        "tracker seeds (seed, seed+1, ...) for the spread of the fused and camera-only trackers over their "
        "random draws; the first seed gives the per-sequence tables"))
    datasets: Path = pydantic.Field(DEFAULT_ROOT, description="where rendered datasets are cached")
    workers: int = pydantic.Field(2, ge=1, description="processes for rendering and tracking")


def make_tracker(name: str, rig, params=None, seed: int = 0, camera: str = CAMERA):
    """The tracker called ``name`` (one of :data:`TRACKERS`) on ``rig``'s ``camera``, seeded by ``seed``."""
    from algorithms.tracking import ir_camera as ic

    if name not in TRACKERS:
        from sensors.errors import InputError

        raise InputError("--tracker", None, f"unknown tracker {name!r}; known: {', '.join(TRACKERS)}")
    cls = {"fused": ic.IRCameraTracker, "camera_only": ic.CameraOnlyTracker, "ir_only": ic.IROnlyTracker,
           "opencv_mil": ic.OpenCVCameraTracker}[name]
    return cls(rig, camera=camera, params=params, seed=seed)
