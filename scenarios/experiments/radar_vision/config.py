"""The radar-vision experiment's options (:class:`Config`), its methods, the extension's candidate grid and
the dissertation's figures it is compared with (section 4).

Everything here is written once and read by the runs, the scoring, the report and ``depthfusion
associate``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pydantic

from scenarios import DATA_DIR, MODELS_DIR
from scenarios.experiments.base import ExperimentConfig

SCENE_TYPES = ("same_size_cars", "mixed_cars_trucks", "occluded_vehicle", "radar_miss")
"""The scene types, one scenario file each in ``scenarios/highway/``; runs cycle through them in turn."""
SCENARIO_DIR = DATA_DIR / "highway"

EXTENSION = "rank_constrained_ground_plane"
"""Our extension (not the dissertation's method): Eq. 29's exact rank-constrained DP, but with each
detection's depth from where its box bottom meets the road (``ground_plane_depth``) instead of the size
law, a relative (log) cost and a gate; its cost and gate are selected on separately seeded scenes."""
METHODS = ("rank_constrained", "hungarian", EXTENSION)
"""The methods, as named in the JSON and in ``depthfusion associate --method``."""

GP_DEFAULTS = {"sigma_px": None, "sigma_0_m": None, "amp_weight": 0.0}
"""Values of the later keys (normalized cost, amplitude cue) for candidates that do not use them."""
GP_FIXED = {"cue": "depth", "rank_by": "bottom", "cost": "log", "skip_cost": math.log(1.25) ** 2, **GP_DEFAULTS}
"""Extension parameters fixed a priori (used when ``--gp-calibration-scenes 0``): relative depth errors,
and a pair whose range and ground-plane depth differ by more than 25 % is not made."""
_COST_GATES = ([{"cost": "log", "skip_cost": None}]
               + [{"cost": "log", "skip_cost": math.log(1.0 + x) ** 2} for x in (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)]
               + [{"cost": "squared", "skip_cost": None}]
               + [{"cost": "squared", "skip_cost": d * d} for d in (1.0, 2.0, 3.0, 5.0, 8.0, 12.0)])
GP_CUES = (("depth", "bottom"), ("range", "bottom"), ("range", "depth"))
"""(cue, rank_by) variants of the extension. ``cue="depth"``: ``ground_plane_depth`` -- distance from the radar
to the road point under the box's bottom-centre pixel; ``cue="range"``: ``ground_plane_range`` -- horizontal
distance from the radar to the *nearest* point of the road segment under the box's bottom edge, i.e. a
predicted radar range (nearest-point echo). ``rank_by="bottom"``: Eq. 29's box-bottom rank order; ``"depth"``:
the order of the predicted ranges themselves (the order the radar's returns come in). Which cue and which rank
order are better is not assumed: both are candidates, selected on the calibration scenes with the cost and
gate."""
_NORMALIZED = ([{"cost": "normalized", "sigma_px": sp, "sigma_0_m": s0, "skip_cost": None if k is None else k * k}
                for sp in (0.5, 1.0, 2.0) for s0 in (0.2, 0.5) for k in (None, 3.0, 5.0, 8.0)]
               + [{"cost": "normalized", "sigma_px": sp, "sigma_0_m": 0.3, "skip_cost": None if k is None else k * k,
                   "amp_weight": w} for sp in (0.5, 1.0, 2.0) for k in (None, 5.0, 8.0) for w in (0.3, 1.0, 3.0, 10.0)])
"""Range-dependent candidates: ``cost="normalized"``, the squared residual between return range and cue in
units of the cue's expected st. dev. ``sigma(z) = sigma_px z^2 / (f h) + sigma_0_m`` (``ground_plane_sigma``:
``sigma_px`` px of box-bottom noise, ``f h`` from the intrinsics and the camera height; gate ``k^2`` = ``k``
sigmas); with ``amp_weight`` > 0 plus the amplitude cue (``RcsPrior.pair_cost``, the prior learned on the
calibration scenes)."""
GP_GRID = ([{"cue": c, "rank_by": rb, **GP_DEFAULTS, **cg} for c, rb in GP_CUES for cg in _COST_GATES]
           + [{"cue": c, "rank_by": rb, **GP_DEFAULTS, **cg} for c, rb in GP_CUES for cg in _NORMALIZED])
"""Candidate (cue, rank order, cost, gate) sets for the extension; ``skip_cost`` is in the unit of the cost
(log: squared log-ratio, ``ln(1 + x)^2`` gates at a relative depth error ``x``; squared: m^2); ``None`` = no
gate (exactly min(n, m) pairs, as Eq. 29). The simplest candidates (cue depth, bottom rank, log or metric
cost) come first, so a tie keeps them."""
GP_KEYS = ("cue", "rank_by", "cost", "skip_cost", "sigma_px", "sigma_0_m", "amp_weight")
REFERENCE_COMMAND = "depthfusion experiment radar-vision --seed 0 --select-only"
"""The committed command that re-derives ``GP_REFERENCE`` (and the held-out run's selections) and says whether
they agree."""
GP_REFERENCE = {"cue": "range", "rank_by": "bottom", "cost": "normalized", "skip_cost": 25.0, "sigma_px": 0.5,
                "sigma_0_m": 0.3, "amp_weight": 3.0}
"""The extension's parameters as the reference run (``--seed 0``, truth detector, 300 calibration scenes)
selects them from ``GP_GRID``: predicted-range cue, box-bottom rank, range-normalized cost with sigma =
0.5 px z^2 / (f h) + 0.3 m, a 5-sigma gate, the amplitude cue weighted 3. ``depthfusion associate`` uses
them, as a dataset brings no calibration scenes to select on. ``REFERENCE_COMMAND`` re-derives them (and
``tests/scenarios/experiments/radar_vision/test_heldout.py::test_reference_command_rederives_gp_reference``
holds them to it)."""

TRUTH_STREAM, HOG_STREAM, GP_CALIBRATION_STREAM = 1, 2, 3
"""Random streams ``default_rng([seed, 40, stream])``: the reported truth-detector scenes (scene seed ``k``:
``[seed, 40, 1, k]``), the HOG run (its
training, validation and reported scenes), and the extension's calibration scenes -- disjoint, so the
extension is never selected on the scenes it is scored on."""
CALIBRATION_RANGES_M = np.linspace(10.0, 75.0, 14)
"""Ranges (m) of the size-law calibration target (an average car's rear straight ahead, Figs. 27-28)."""
CALIBRATION_BOX_NOISE_PX = 0.5
"""St. dev. (px) of the calibration target's box edges."""
AVERAGE_CAR_REAR_M2 = 1.8 * 1.5
"""Width x height (m^2) of an average car's rear: ``fx * fy * AVERAGE_CAR_REAR_M2`` is the size constant of
Eq. 28 for a fronto-parallel patch of that area, which the calibration of Figs. 27-28 reproduces within a few
per cent; ``depthfusion associate``'s default constant."""
HOG_MODEL = MODELS_DIR / "radar_vision_hog_detector.npz"
"""The shipped HOG + linear SVM vehicle detector: the one the HOG run trains with ``--seed 0`` (SVM weights,
box regression, threshold; npz, no pickle). ``depthfusion associate --hog`` runs it."""

ERROR_KINDS = ("vehicle_gave_no_return", "box_order_contradicts_ranges", "undetected_return_nearer",
               "other")
"""Why a rank-constrained association was wrong (first that applies): the detected vehicle has no
return; the box-bottom order of the detections contradicts the order of their true ranges (lateral
offsets, box noise); a return of an undetected vehicle lies nearer than every detected vehicle's; other
(typically a size estimate so far off -- a truck, a partly hidden vehicle -- that another return fits)."""
EXT_ERROR_KINDS = ("took_undetected_vehicles_return", "took_another_detected_vehicles_return",
                   "took_unowned_return", "left_unassigned_despite_own_return", "silent_vehicle_took_a_return")
"""How the extension's wrong associations went wrong: the detection took the return of a vehicle no detection
belongs to (hidden, too small or out of the image), of another detected vehicle, or of nobody (noise); it
was left unassigned although its vehicle returned; its vehicle gave no return and it took one anyway."""

TARGET_ACCURACY = 0.98
"""The target on mixed_cars_trucks (truth detector): at least this share of detected vehicles correct."""
DISSERTATION_FIG30 = {"same_size_cars": "correct (Fig. 30a)", "mixed_cars_trucks": "correct (Fig. 30c, d)",
                      "occluded_vehicle": "correct, hidden car's return discarded (Fig. 30b)",
                      "radar_miss": "not tested"}
"""The dissertation's result per scene type (Fig. 30: four test images, all associated correctly)."""


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment radar-vision``."""

    scenes: int | None = pydantic.Field(None, ge=1, description="scenes to simulate", json_schema_extra={
        "default_text": "1000 with the truth detector, 100 with hog"})
    hog_scenes: int = pydantic.Field(100, ge=0, description="scenes of the HOG run when --detector is not given")
    detector: Literal["hog", "truth"] | None = pydantic.Field(None, description="vision detector", json_schema_extra={
        "default_text": "both: truth on --scenes, hog on --hog-scenes"})
    box_noise_px: pydantic.NonNegativeFloat = pydantic.Field(
        1.0, description="truth detector: standard deviation of each box edge (px)")
    miss_rate: pydantic.NonNegativeFloat = pydantic.Field(0.0, description="truth detector: miss probability")
    false_alarm_rate: pydantic.NonNegativeFloat = pydantic.Field(
        0.0, description="truth detector: false detections per image")
    skip_cost: pydantic.NonNegativeFloat | None = pydantic.Field(None, description=(
        "association: cost (m^2) of leaving a detection unassigned"), json_schema_extra={
        "default_text": "none -- exactly min(detections, returns) pairs, as in the dissertation"})
    gp_calibration_scenes: int = pydantic.Field(300, ge=0, description=(
        "scenes (own random stream, never the reported ones) on which the cue, rank order, cost and gate of the "
        "ground-plane extension are selected (0: fixed a priori -- bottom-centre cue, box-bottom rank, log cost, "
        "25 % relative gate)"))
    fluctuation_check_scenes: int | None = pydantic.Field(None, ge=0, description=(
        "truth detector: also run this many scenes with Swerling-1 (fluctuating) radar returns, the extension "
        "re-selected on fluctuating calibration scenes (0: off)"), json_schema_extra={"default_text": "as --scenes"})
    radar_scans: int = pydantic.Field(1, ge=1, le=20, description=(
        "truth detector: consecutive radar scans (20 Hz) per scene whose return powers are integrated for the "
        "extension's amplitude cue (1: a single scan, as the dissertation)"))
    fluctuation_integration_scans: int = pydantic.Field(4, ge=1, le=20, description=(
        "the Swerling-1 check is repeated with this many integrated scans per scene (4 = 0.15 s at 20 Hz; "
        "1: not repeated)"))
    cfar: Literal["ca", "os"] = pydantic.Field("os", description="CFAR method (os: CA-CFAR masks a car just "
                                                                "behind a truck)")
    scene_seeds: int = pydantic.Field(5, ge=1, le=100, description=(
        "truth detector: the reported scenes are drawn in this many scene seeds (streams [seed, 40, 1, k]), each "
        "with its own size-law calibration; the accuracy of each and their spread are reported"))
    heldout_scenes: int = pydantic.Field(60, ge=0, le=2000, description=(
        "truth detector: randomised generated highway scenarios (scenarios/authoring/generate_highway.py) of the "
        "held-out split, never used for any selection, split evenly over --heldout-seeds scene seeds (0: off)"))
    heldout_seeds: int = pydantic.Field(5, ge=1, le=100, description="scene seeds (blocks) of the held-out split")
    tuning_scenes: int = pydantic.Field(40, ge=1, le=2000, description=(
        "generated scenarios of the tuning split, on which the held-out run's extension parameters and the "
        "baselines' gates are selected"))
    frames_per_scene: int = pydantic.Field(8, ge=1, le=100, description=(
        "frames simulated per generated scenario (its traffic episodes of 2 frames in turn)"))
    workers: int = pydantic.Field(2, ge=1, description=(
        "processes for the run's independent blocks (the truth-detector run, the Swerling-1 checks, the held-out "
        "run, the HOG run)"))
    select_only: bool = pydantic.Field(False, description=(
        "only re-derive the selected parameters -- the extension's on the shipped scene types' calibration "
        "scenes (the reference GP_REFERENCE that 'depthfusion associate' uses) and the held-out run's on its "
        "tuning split -- and print them; no reported scenes are simulated"))

    @pydantic.model_validator(mode="after")
    def _every_seed_has_scenes(self):
        if 0 < self.heldout_scenes < self.heldout_seeds:
            raise ValueError(f"heldout_scenes ({self.heldout_scenes}) must be 0 or at least heldout_seeds "
                             f"({self.heldout_seeds}): every scene seed needs a scenario")
        if self.detector != "hog" and self.truth_scenes < self.scene_seeds:
            raise ValueError(f"scenes ({self.truth_scenes}) must be at least scene_seeds ({self.scene_seeds})")
        return self

    @property
    def truth_scenes(self) -> int:
        """Scenes of the truth-detector run (``scenes``, default 1000)."""
        return self.scenes or 1000

    @property
    def fluctuation_scenes(self) -> int:
        """Scenes of the Swerling-1 check (``fluctuation_check_scenes``, default as the truth run)."""
        return self.truth_scenes if self.fluctuation_check_scenes is None else self.fluctuation_check_scenes
