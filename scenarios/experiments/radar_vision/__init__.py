"""``depthfusion experiment radar-vision``: radar-vision association on highway traffic (section 4).

Pipeline per scene: highway-env traffic frame (:mod:`sim.highway.traffic`) ->
forward-camera boxes and visible fractions (:mod:`sim.highway.camera`) -> a
vision detector (ground-truth boxes with noise, or HOG + linear SVM on the
rendered image) -> 76.5 GHz range profile of every vehicle in the radar beam
(:mod:`sim.physics.radar`) and CFAR (:mod:`algorithms.detection.cfar`) -> association of radar
ranges to detections (:mod:`algorithms.association.radar_vision`) by three methods -> score:

* ``rank_constrained`` -- the dissertation's Eq. 29 as written: size-law depth
  ``v = sqrt(const / box area)``, squared cost, exactly ``min(n, m)`` pairs under
  the box-bottom rank order, solved exactly (DP). The headline method.
* ``hungarian`` -- the unconstrained baseline on the same costs.
* ``rank_constrained_ground_plane`` -- **our extension, not the dissertation's
  method**: the same exact order-preserving DP, but each detection's depth comes
  from where its box bottom meets the flat road (the camera's known height and
  pitch) -- ``cue="depth"``: the radar's distance to the road point under the
  bottom-centre pixel (``ground_plane_depth``, the first version);
  ``cue="range"``: a predicted radar *range*, the horizontal distance from the
  radar to the nearest point of the road segment under the box's bottom edge
  (``ground_plane_range``: a vehicle in another lane echoes from its inner rear
  corner) -- the rank order is the box bottoms' (Eq. 29) or, with
  ``rank_by="depth"``, the predicted ranges' own order (the order the radar's
  returns come in; the box-bottom order is depth order, which differs for
  vehicles in other lanes at nearly the same depth), the cost compares depths by
  their log ratio or in metres, and a gate (``skip_cost``) lets a detection stay
  unassigned when no return is near it. All four (cue, rank order, cost, gate)
  are **selected** together from ``GP_GRID``
  on calibration scenes drawn from their own random stream
  (``default_rng([seed, 40, 3])``; the reported truth scenes use stream 1, the
  HOG scenes stream 2), never on the reported scenes: ``--gp-calibration-scenes``
  (default 300) truth-detector scenes, best accuracy over all detected vehicles.
  The HOG run selects its own (cost, gate) the same way on the HOG detector's
  validation frames (separately seeded training episodes, which also fix the
  detector's score threshold): HOG boxes' bottoms are far noisier. With
  ``--gp-calibration-scenes 0`` both are fixed a priori (``GP_FIXED``: log
  cost, a 25 % relative-error gate, bottom-centre cue, box-bottom rank).
  Later candidates (the first versions' stay in the grid, first, so a tie keeps them):
  ``cost="normalized"`` -- the residual between range and cue over the cue's expected
  st. dev. ``sigma(z) = sigma_px z^2 / (f h) + sigma_0`` (``ground_plane_sigma``: one
  pixel of box bottom is ``z^2 / (f h)`` metres), a gate in sigmas -- and, with
  ``amp_weight > 0``, an **amplitude cue**: each return's apparent RCS
  ``amplitude^2 R^4`` (radar equation, dB) against the RCS expected of the box's
  physical height at that range, a weighted log-RCS residual added to every pair's
  cost; the height-to-RCS relation is *learned* on the same calibration scenes
  (``fit_rcs_prior``: isotonic regression, :class:`algorithms.association.radar_vision.RcsPrior`),
  not read off the simulator. The simulated radar's RCS is class-mean and
  constant (Swerling 0) by default, which makes that cue unrealistically clean, so
  the run repeats the truth-detector scenes with Swerling-1 returns
  (``fluctuation_check``, ``--fluctuation-check-scenes``), the extension re-selected
  on fluctuating calibration scenes, once from single scans and once with each
  return's power integrated over ``--fluctuation-integration-scans`` consecutive
  scans (``integrate_amplitudes``; ``--radar-scans`` does the same for the main run).

The size constant of Eq. 28 is calibrated once per run, as in Figs. 27-28: an
average car's rear (the calibration target) straight ahead at 14 increasing
ranges, its image size (box area, px^2) against the radar-measured range.

Scoring (per detected vehicle; false-alarm detections are scored separately):

* each CFAR return is owned by the vehicle whose true radar range (nearest point
  of its footprint) is within ``RETURN_TOL_M`` of it (one-to-one), or by nobody
  (noise, sidelobe);
* a detection is **correct** when it is assigned its vehicle's own return, or --
  when its vehicle gave no return (``radar_miss``) -- when it is left unassigned;
* ``false_return_rejection``: of the returns owned by no detected vehicle
  (occluded or out-of-view vehicles, noise), the fraction left unassigned;
* ``position_error_m``: median distance between the 3-D position from the
  assigned range (``positions_3d``) and the vehicle's true rear-face centre.

Without ``--detector`` both detectors run: the truth detector on ``--scenes``
(default 1,000) scenes -- its metrics are the top-level keys -- and HOG on
``--hog-scenes`` (default 100) rendered scenes, reported under ``hog`` with
the same keys (plus ``vision``: precision, recall, threshold, timings). The HOG
detector is trained in the run on crops of separately seeded rendered scenes
(two rounds of hard-negative mining, threshold chosen for F1 on held-out frames).

JSON (fractions in [0, 1], ``None`` where there was nothing to count):
``scenes``, ``detected_vehicles``; ``accuracy``, ``false_return_rejection``,
``position_error_m`` (median, m), ``staged_accuracy``, ``false_alarm_assigned``
-- each ``{"rank_constrained": .., "hungarian": .., "rank_constrained_ground_plane": ..}``;
``by_scene_type`` (the same per scene type); ``rank_constrained_errors`` (Eq. 29's
errors, counts by cause, see ``ERROR_KINDS``); ``extension_diagnostics`` (both
ground-plane cues' errors against the true radar range by range band, and the
true ranges of the extension's wrong associations); ``calibration``; ``detector``;
``cfar``; ``seconds``; ``extension`` (the extension's cost, gate and how they were
selected, with the calibration accuracy of every candidate, and its learned ``rcs_prior``);
``fluctuation_check`` (the Swerling-1 repeat: selected parameters, accuracy overall and per scene type) and
``fluctuation_check_integrated`` (the same with ``--fluctuation-integration-scans`` scans' powers integrated);
``radar_scans``; ``hog``.

Scene types (``scenarios/highway/*.toml``): ``same_size_cars``; ``mixed_cars_trucks``
(a truck or bus staged 4-15 m behind a car in the next lane); ``occluded_vehicle``
(a car hidden behind a truck in the ego lane: radar yes, camera no);
``radar_miss`` (one camera-visible vehicle gives no return).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pydantic

import numpy as np
import scipy.optimize

from sensors.records import GroundTruth, Pose

from scenarios import DATA_DIR  # noqa: E402
from scenarios.experiments.base import ExperimentConfig

NAME = "radar-vision"
HELP = ("section 4: associate radar ranges with camera detections on highway traffic (rank-constrained Eq. 29 vs "
        "Hungarian, plus our ground-plane extension)")
ORDER = 40

SCENE_TYPES = ("same_size_cars", "mixed_cars_trucks", "occluded_vehicle", "radar_miss")
SCENARIO_DIR = DATA_DIR / "highway"
RETURN_TOL_M = 0.3
"""A CFAR return within this of a vehicle's true range (m, two resolution cells) is that vehicle's."""
EXTENSION = "rank_constrained_ground_plane"
"""Our extension (not the dissertation's method): Eq. 29's exact rank-constrained DP, but with each
detection's depth from where its box bottom meets the road (``ground_plane_depth``) instead of the size
law, a relative (log) cost and a gate; its cost and gate are selected on separately seeded scenes."""
METHODS = ("rank_constrained", "hungarian", EXTENSION)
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
to the road point under the box's bottom-centre pixel (the first version); ``cue="range"``:
``ground_plane_range`` -- horizontal distance from the radar to the *nearest* point of the road segment under
the box's bottom edge, i.e. a predicted radar range (nearest-point echo). ``rank_by="bottom"``: Eq. 29's
box-bottom rank order; ``"depth"``: the order of the predicted ranges themselves (the order the radar's
returns come in). Which cue and which rank order are better is not assumed: both are candidates, selected on
the calibration scenes with the cost and gate."""
_NORMALIZED = ([{"cost": "normalized", "sigma_px": sp, "sigma_0_m": s0, "skip_cost": None if k is None else k * k}
                for sp in (0.5, 1.0, 2.0) for s0 in (0.2, 0.5) for k in (None, 3.0, 5.0, 8.0)]
               + [{"cost": "normalized", "sigma_px": sp, "sigma_0_m": 0.3, "skip_cost": None if k is None else k * k,
                   "amp_weight": w} for sp in (0.5, 1.0, 2.0) for k in (None, 5.0, 8.0) for w in (0.3, 1.0, 3.0, 10.0)])
"""Range-dependent candidates (added after the first versions): ``cost="normalized"``, the squared residual
between return range and cue in units of the cue's expected st. dev. ``sigma(z) = sigma_px z^2 / (f h) +
sigma_0_m`` (``ground_plane_sigma``: ``sigma_px`` px of box-bottom noise, ``f h`` from the intrinsics and the
camera height; gate ``k^2`` = ``k`` sigmas); with ``amp_weight`` > 0 plus the amplitude cue
(``RcsPrior.pair_cost``, the prior learned by :func:`fit_rcs_prior` on the calibration scenes)."""
GP_GRID = ([{"cue": c, "rank_by": rb, **GP_DEFAULTS, **cg} for c, rb in GP_CUES for cg in _COST_GATES]
           + [{"cue": c, "rank_by": rb, **GP_DEFAULTS, **cg} for c, rb in GP_CUES for cg in _NORMALIZED])
"""Candidate (cue, rank order, cost, gate) sets for the extension; ``skip_cost`` is in the unit of the cost
(log: squared log-ratio, ``ln(1 + x)^2`` gates at a relative depth error ``x``; squared: m^2); ``None`` = no
gate (exactly min(n, m) pairs, as Eq. 29). The first version's candidates (cue depth, bottom rank) come
first, so a tie keeps them."""
GP_KEYS = ("cue", "rank_by", "cost", "skip_cost", "sigma_px", "sigma_0_m", "amp_weight")
GP_CALIBRATION_STREAM = 3
"""Random stream of the extension's calibration scenes: ``default_rng([seed, 40, 3])``, disjoint from the
reported truth scenes (stream 1) and the HOG scenes (stream 2)."""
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
CALIBRATION_RANGES_M = np.linspace(10.0, 75.0, 14)

_ARTEFACTS: dict = {}
"""Example scenes kept by :func:`run` for :func:`report` (images, boxes, scans); not JSON."""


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


# ---------------------------------------------------------------------------
# simulation of one scene


@dataclass
class Scene:
    scene_type: str
    t: float
    truths: list[GroundTruth]          # with camera extra (box_xyxy, visible_fraction)
    ego_pose: Pose
    lanes: int
    radar_ids: list[str]               # vehicles in the radar beam that return
    radar_true_ranges_m: np.ndarray
    scan: object                       # sensors.RadarScan
    image: np.ndarray | None = None
    earlier_scans: tuple = ()          # scans before ``scan``, oldest first (``radar_scans`` > 1)

    def returns(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ranges_m, amplitudes)`` of the latest scan's returns; with earlier scans the amplitudes are
        integrated over them (``integrate_amplitudes``), the ranges stay the latest scan's."""
        if self.earlier_scans:
            from algorithms.association.radar_vision import integrate_amplitudes

            r, a, _ = integrate_amplitudes([*self.earlier_scans, self.scan])
            return r, a
        d = self.scan.detections
        return np.array([x.range_m for x in d], dtype=float), np.array([x.amplitude for x in d], dtype=float)


class _Simulator:
    """Traffic, camera and radar for the four scene types."""

    def __init__(self, rng: np.random.Generator, cfar: str = "os", render: bool = False, swerling: int | None = None,
                 radar_scans: int = 1):
        from algorithms.detection.cfar import CFARDetector
        from sim.highway.camera import ForwardCamera
        from sim.highway.config import load_scenario
        from sim.highway.traffic import HighwayTraffic
        from sim.physics.radar import RCS_M2, RadarModel, RadarParams

        self.rng = rng
        self.render = render
        self.scenarios = {k: load_scenario(SCENARIO_DIR / f"{k}.toml") for k in SCENE_TYPES}
        self.traffic = {k: HighwayTraffic(sc) for k, sc in self.scenarios.items()}
        rig = next(iter(self.traffic.values())).rig
        self.rig = rig
        self.camera = ForwardCamera(rig.camera[0])
        self.radar_spec = rig.radar[0]
        params = dict(self.radar_spec.params)
        if swerling is not None:  # override the rig's fluctuation model (robustness check of the amplitude cue)
            params["swerling"] = int(swerling)
        self.radar = RadarModel(RadarParams.from_dict(params, "rig.radar[0].params"))
        self.cfar = CFARDetector(method=cfar, **self.radar.cfar_params())
        self.rcs = RCS_M2
        self.radar_scans = int(radar_scans)
        self._pending: dict[str, int] = {k: 0 for k in SCENE_TYPES}

    def close(self):
        self.camera.close()

    def next_scene(self, scene_type: str) -> Scene:
        tr = self.traffic[scene_type]
        truths = tr.step() if self._pending[scene_type] else None
        if truths is None:
            tr.reset(seed=int(self.rng.integers(2**31 - 1)))
            truths = tr.step()
        self._pending[scene_type] = 1
        ego = tr.ego_pose
        obs = self.camera.observe(truths, ego)
        ids, ranges, az, rcs = self.radar_targets(obs, ego)
        scan = self.radar.scan(ranges, rcs, self.rng, t=tr.t, sensor=self.radar_spec.name, detector=self.cfar,
                               azimuth_rad=az)
        keep = np.abs(az) <= math.radians(self.radar.params.azimuth_fov_deg) / 2
        keep &= ranges <= self.radar.params.max_range_m
        earlier = self.earlier_scans(tr, obs, ego)
        image = None
        if self.render:
            image = self.camera.render(obs, ego, tr.t, tr.scenario.road.lanes).image
        return Scene(scene_type, tr.t, obs, ego, tr.scenario.road.lanes, [i for i, k in zip(ids, keep) if k],
                     ranges[keep], scan, image, earlier)

    def earlier_scans(self, tr, truths: list[GroundTruth], ego: Pose) -> tuple:
        """The ``radar_scans - 1`` scans before the current one (oldest first), ``1 / scan_rate_hz`` apart, each
        vehicle moved back by its velocity relative to the ego's (constant over the fraction of a second)."""
        import dataclasses

        if self.radar_scans <= 1:
            return ()
        h = -float(tr.ego.heading)
        v_ego = float(tr.ego.speed) * np.array([math.cos(h), math.sin(h), 0.0])
        out = []
        for k in range(self.radar_scans - 1, 0, -1):
            dt = k / self.radar.params.scan_rate_hz
            back = [dataclasses.replace(g, position_m=tuple((np.asarray(g.position_m)
                                                             - dt * (np.asarray(g.velocity_mps) - v_ego)).tolist()))
                    for g in truths]
            _, r, az, rcs = self.radar_targets(back, ego)
            out.append(self.radar.scan(r, rcs, self.rng, t=tr.t - dt, sensor=self.radar_spec.name,
                                       detector=self.cfar, azimuth_rad=az))
        return tuple(out)

    def radar_targets(self, truths: list[GroundTruth], ego: Pose):
        """``(ids, ranges_m, azimuth_rad, rcs_m2)`` of vehicles that return (radar_return True)."""
        from sim.highway.camera import nearest_point_distance

        ret = [g for g in truths if (g.radar is None or g.radar.returns)]
        if not ret:
            return [], np.zeros(0), np.zeros(0), np.zeros(0)
        radar_world = ego.apply(np.asarray(self.radar_spec.position_m))
        ranges, nearest = nearest_point_distance(ret, radar_world, return_points=True)
        rel = ego.inverse().apply(nearest) - np.asarray(self.radar_spec.position_m)
        # the echo comes from the vehicle's nearest point: its azimuth decides whether it is in the beam
        az = np.arctan2(rel[:, 0], rel[:, 1]) - math.radians(self.radar_spec.yaw_deg)
        ok = ranges > 0.5
        ret = [g for g, k in zip(ret, ok) if k]
        return ([g.object_id for g in ret], ranges[ok], az[ok], np.array([self.rcs[g.cls] for g in ret]))


def _rear_centre_rig(g: GroundTruth, ego: Pose) -> np.ndarray:
    """Rig-frame centre of the rear face's bottom edge (m, on the road): the truth for a detection's
    3-D position (``positions_3d`` back-projects the box's bottom-centre pixel)."""
    L = g.size_m[0]
    c, s = math.cos(g.heading_rad), math.sin(g.heading_rad)
    p = np.array(g.position_m) + np.array([-c * L / 2, -s * L / 2, 0.0])
    return ego.inverse().apply(p)


# ---------------------------------------------------------------------------
# calibration (Eq. 28, Figs. 27-28)


def calibrate(sim: _Simulator, rng: np.random.Generator, box_convention=None) -> dict:
    """Average car straight ahead at ``CALIBRATION_RANGES_M``; sizes (px^2) vs radar-measured range."""
    from algorithms.association.radar_vision import size_constant_from_calibration
    from sim.highway.vehicles import CLASS_SPECS

    spec = CLASS_SPECS["car"]
    cam_y = sim.rig.camera[0].position_m[1]
    sizes, measured = [], []
    ego = Pose()
    for d in CALIBRATION_RANGES_M:
        # rig frame == world frame for the calibration bench: target rear face d m ahead of the sensors
        g = GroundTruth(t=0.0, object_id="target", cls="car", position_m=(0.0, cam_y + d + spec.length_m / 2, 0.0),
                        heading_rad=math.pi / 2, velocity_mps=(0.0, 0.0, 0.0),
                        size_m=(spec.length_m, spec.width_m, spec.height_m))
        (obs,) = sim.camera.observe([g], ego)
        box = np.array(obs.image.box_xyxy) + rng.normal(0.0, 0.5, 4)
        if box_convention is not None:
            box = np.array(box_convention(box))
        sizes.append(float((box[2] - box[0]) * (box[3] - box[1])))
        _, r, az, rcs = sim.radar_targets([obs], ego)
        scan = sim.radar.scan(r, rcs, rng, detector=sim.cfar, azimuth_rad=az)
        rr = np.array([x.range_m for x in scan.detections])
        measured.append(float(rr[np.argmin(np.abs(rr - r[0]))]) if rr.size else float(r[0]))
    sizes_a, ranges_a = np.array(sizes), np.array(measured)
    const = float(size_constant_from_calibration(sizes_a, ranges_a))
    prod = sizes_a * ranges_a**2
    return {"size_constant_px2_m2": const, "ranges_m": ranges_a.tolist(), "sizes_px2": sizes_a.tolist(),
            "size_x_range2_cv": float(np.std(prod) / np.mean(prod))}


# ---------------------------------------------------------------------------
# scoring


@dataclass
class _Tally:
    correct: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    detected: int = 0
    extra_returns: int = 0
    rejected: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    pos_err: dict = field(default_factory=lambda: {m: [] for m in METHODS})
    false_alarm_dets: int = 0
    false_alarm_assigned: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    staged_total: int = 0
    staged_correct: dict = field(default_factory=lambda: {m: 0 for m in METHODS})
    scenes: int = 0
    errors: dict = field(default_factory=lambda: {k: 0 for k in ERROR_KINDS})
    cue_err: list = field(default_factory=list)  # (true range, depth cue - true, range cue - true), m
    ext_wrong_range: list = field(default_factory=list)  # true range (m) of the extension's wrong detections
    ext_errors: dict = field(default_factory=lambda: {k: 0 for k in EXT_ERROR_KINDS})

    def merge(self, o: "_Tally") -> None:
        self.cue_err += o.cue_err
        self.ext_wrong_range += o.ext_wrong_range
        for k in EXT_ERROR_KINDS:
            self.ext_errors[k] += o.ext_errors[k]
        self.detected += o.detected
        self.extra_returns += o.extra_returns
        self.false_alarm_dets += o.false_alarm_dets
        self.staged_total += o.staged_total
        self.scenes += o.scenes
        for k in ERROR_KINDS:
            self.errors[k] += o.errors[k]
        for m in METHODS:
            self.correct[m] += o.correct[m]
            self.rejected[m] += o.rejected[m]
            self.pos_err[m] += o.pos_err[m]
            self.false_alarm_assigned[m] += o.false_alarm_assigned[m]
            self.staged_correct[m] += o.staged_correct[m]

    def metrics(self) -> dict:
        def frac(a, b):
            return float(a / b) if b else None

        return {
            "scenes": self.scenes,
            "detected_vehicles": self.detected,
            "accuracy": {m: frac(self.correct[m], self.detected) for m in METHODS},
            "false_return_rejection": {m: frac(self.rejected[m], self.extra_returns) for m in METHODS},
            "extra_returns": self.extra_returns,
            "position_error_m": {m: (float(np.median(self.pos_err[m])) if self.pos_err[m] else None) for m in METHODS},
            "false_alarm_detections": self.false_alarm_dets,
            "false_alarm_assigned": {m: frac(self.false_alarm_assigned[m], self.false_alarm_dets) for m in METHODS},
            "staged_vehicles": self.staged_total,
            "staged_accuracy": {m: frac(self.staged_correct[m], self.staged_total) for m in METHODS},
            "rank_constrained_errors": dict(self.errors),
            "extension_diagnostics": self._ext_diag(),
        }

    def _ext_diag(self) -> dict:
        """The extension's cue against the true radar range, by range band, and where its errors lie."""
        e = np.array(self.cue_err, dtype=float).reshape(-1, 3)
        bands = {}
        for name, lo, hi in (("below_20m", 0.0, 20.0), ("20_to_40m", 20.0, 40.0), ("40m_and_beyond", 40.0, np.inf)):
            sel = e[(e[:, 0] >= lo) & (e[:, 0] < hi)]
            bands[name] = {"vehicles": int(len(sel))}
            if len(sel):
                bands[name]["median_abs_cue_difference_m"] = float(np.median(np.abs(sel[:, 1] - sel[:, 2])))
                for c, col in (("depth", 1), ("range", 2)):
                    x = sel[:, col]
                    bands[name][c] = {"median_abs_error_m": float(np.median(np.abs(x))),
                                      "p90_abs_error_m": float(np.percentile(np.abs(x), 90)),
                                      "mean_error_m": float(np.mean(x))}
        w = np.array(self.ext_wrong_range, dtype=float)
        return {"cue_error_by_range": bands, "errors": dict(self.ext_errors), "wrong_with_return": int(w.size),
                "wrong_at_40m_and_beyond": int(np.sum(w >= 40.0)),
                "wrong_median_range_m": float(np.median(w)) if w.size else None}


def return_owners(scan_ranges: np.ndarray, true_ranges: np.ndarray, ids: list[str], tol: float = RETURN_TOL_M):
    """For each CFAR return the id of the vehicle it belongs to (one-to-one within ``tol`` m) or ``None``."""
    owners: list[str | None] = [None] * len(scan_ranges)
    if len(scan_ranges) and len(true_ranges):
        cost = np.abs(scan_ranges[:, None] - true_ranges[None, :])
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            if cost[r, c] <= tol:
                owners[r] = ids[c]
    return owners


def ground_plane_depths(boxes: np.ndarray, size_const: float, intrinsics, extrinsics, radar_position_m=None,
                        cue: str = "depth"):
    """Depth (m, from the radar) of each box for the extension. ``cue="depth"``: where its bottom-centre ray
    meets the road (z = 0 in the rig frame; ``ground_plane_depth``); ``cue="range"``: the predicted radar
    range, horizontal distance to the nearest point of the road segment under the box's bottom edge
    (``ground_plane_range``, needs ``radar_position_m``). A box whose bottom is at or above the horizon
    falls back to the size-law depth ``sqrt(const / area)``."""
    from algorithms.association.radar_vision import ground_plane_depth, ground_plane_range

    b = np.asarray(boxes, dtype=float).reshape(-1, 4)
    if not len(b):
        return np.zeros(0)
    if cue == "range":
        d = np.asarray(ground_plane_range(b, intrinsics, extrinsics, radar_position_m=radar_position_m), dtype=float)
    else:
        d = np.asarray(ground_plane_depth(b, intrinsics, extrinsics, radar_position_m=radar_position_m), dtype=float)
    v = np.sqrt(size_const / ((b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])))
    d = np.where(np.isfinite(d), d, v)
    return np.maximum(d, 0.1)


def rcs_samples(samples, fy: float) -> tuple[np.ndarray, np.ndarray]:
    """``(heights_m, rcs_db)`` of every detected vehicle in ``samples`` (``(scene, boxes, sources)`` triples
    with ground truth) that has its own return: physical height ``box height x own return's range / fy`` (m)
    and that return's apparent RCS (dB, ``apparent_rcs_db``; integrated amplitudes when the scene has several
    scans)."""
    from algorithms.association.radar_vision import apparent_rcs_db

    heights, rcs = [], []
    for scene, boxes, srcs in samples:
        ranges, amps = scene.returns()
        if not ranges.size:
            continue
        owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
        owner_of = {o: j for j, o in enumerate(owners) if o is not None}
        b = np.asarray(boxes, dtype=float).reshape(-1, 4)
        for i, s_ in enumerate(srcs):
            j = owner_of.get(s_, -1) if s_ is not None else -1
            if j >= 0 and amps[j] > 0:
                heights.append(float(b[i, 3] - b[i, 1]) * ranges[j] / float(fy))
                rcs.append(float(apparent_rcs_db(amps[j:j + 1], ranges[j:j + 1])[0]))
    return np.array(heights), np.array(rcs)


def fit_rcs_prior(samples, fy: float):
    """:class:`algorithms.association.radar_vision.RcsPrior` learned from labelled scenes ``samples`` -- ``(scene, boxes,
    sources)`` triples with ground truth -- on every detected vehicle that has its own return (:func:`rcs_samples`).
    ``None`` when fewer than 2 such pairs exist (then the amplitude-cue candidates are not offered)."""
    from algorithms.association.radar_vision import RcsPrior

    heights, rcs = rcs_samples(samples, fy)
    if len(heights) < 2:
        return None
    return RcsPrior().fit(heights, rcs)


def extension_kwargs(par: dict, depth: np.ndarray, boxes: np.ndarray, scene, intrinsics, extrinsics,
                     rcs_prior=None) -> dict:
    """Keyword arguments of ``associate_rank_constrained`` for extension parameters ``par`` (a ``GP_GRID``
    entry) given the cue's depths ``depth`` (m) and the ``Scene`` (its returns); the amplitude cue (``amp_weight`` > 0) needs ``rcs_prior``
    (an ``RcsPrior`` or its ``to_dict()``), learned on calibration scenes by :func:`fit_rcs_prior`."""
    from algorithms.association.radar_vision import RcsPrior, ground_plane_sigma

    kw = {"depth_m": depth, "rank_by": par["rank_by"], "cost": par["cost"], "skip_cost": par["skip_cost"]}
    if par["cost"] == "normalized":
        kw["sigma_m"] = ground_plane_sigma(depth, intrinsics, float(extrinsics.position_m[2]),
                                           sigma_px=par["sigma_px"], sigma_0_m=par["sigma_0_m"])
    w = par.get("amp_weight") or 0.0
    if w > 0:
        if rcs_prior is None:
            raise ValueError("the amplitude cue (amp_weight > 0) needs a fitted RcsPrior")
        prior = rcs_prior if isinstance(rcs_prior, RcsPrior) else RcsPrior.from_dict(rcs_prior)
        ranges, amps = scene.returns()
        kw["pair_cost"] = (w * prior.pair_cost(boxes, ranges, amps, intrinsics.fy) if len(boxes) and len(ranges)
                           else np.zeros((len(boxes), len(ranges))))
    return kw


def score_scene(scene: Scene, boxes: np.ndarray, sources: list[str | None], size_const: float, intrinsics,
                extrinsics, radar_position_m=None, skip_cost=None, extension: dict | None = None
                ) -> tuple[_Tally, dict]:
    """Associate with the three methods (``METHODS``) and score one scene; also returns the associations.

    ``skip_cost`` applies to the two Eq. 29 methods; ``extension`` (``{"cost", "skip_cost"}``, default
    ``GP_FIXED``) parametrises ``EXTENSION``.
    """
    from algorithms.association.radar_vision import associate_hungarian, associate_rank_constrained, positions_3d

    ext = {**GP_FIXED, **GP_DEFAULTS, **(extension or {})}
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    cues = {c: ground_plane_depths(boxes, size_const, intrinsics, extrinsics, radar_position_m, c)
            for c in ("depth", "range")}
    gp = cues[ext["cue"]]
    runs = (("rank_constrained", associate_rank_constrained, {"skip_cost": skip_cost}),
            ("hungarian", associate_hungarian, {"skip_cost": skip_cost}),
            (EXTENSION, associate_rank_constrained, extension_kwargs(ext, gp, boxes, scene, intrinsics,
                                                                     extrinsics, ext.get("rcs_prior"))))

    tally = _Tally(scenes=1)
    ranges = np.array([d.range_m for d in scene.scan.detections], dtype=float)
    owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
    owner_of = {o: k for k, o in enumerate(owners) if o is not None}
    truth_by_id = {g.object_id: g for g in scene.truths}
    true_range = {i: float(r) for i, r in zip(scene.radar_ids, scene.radar_true_ranges_m)}
    detected_ids = {s for s in sources if s is not None}
    extra = [k for k, o in enumerate(owners) if o is None or o not in detected_ids]
    tally.detected = sum(s is not None for s in sources)
    tally.false_alarm_dets = sum(s is None for s in sources)
    tally.extra_returns = len(extra)
    staged = [i for i, s in enumerate(sources) if s is not None and truth_by_id[s].staged in
              ("near_car", "far_big")]
    tally.staged_total = len(staged)
    assocs = {}
    for m, fn, kw in runs:
        a = fn(ranges, boxes, size_const, **kw)
        assocs[m] = a
        d2r = np.asarray(a.detection_to_return, dtype=int).reshape(-1)
        assigned = set(int(k) for k in d2r if k >= 0)
        tally.rejected[m] = sum(k not in assigned for k in extra)
        ok_det = []
        for i, s in enumerate(sources):
            if s is None:
                tally.false_alarm_assigned[m] += int(d2r[i] >= 0)
                continue
            ok = d2r[i] == owner_of.get(s, -1)
            ok_det.append(ok)
            tally.correct[m] += int(ok)
            if m == EXTENSION and s in true_range:
                tally.cue_err.append((true_range[s], float(cues["depth"][i]) - true_range[s],
                                      float(cues["range"][i]) - true_range[s]))
                if not ok:
                    tally.ext_wrong_range.append(true_range[s])
            if m == EXTENSION and not ok:
                got = int(d2r[i])
                kind = ("silent_vehicle_took_a_return" if s not in owner_of else
                        "left_unassigned_despite_own_return" if got < 0 else
                        "took_unowned_return" if owners[got] is None else
                        "took_another_detected_vehicles_return" if owners[got] in detected_ids else
                        "took_undetected_vehicles_return")
                tally.ext_errors[kind] += 1
        tally.staged_correct[m] = sum(int(d2r[i] == owner_of.get(sources[i], -1)) for i in staged)
        if m == "rank_constrained" and not all(ok_det):
            order = [i for i in np.asarray(a.order, dtype=int) if sources[i] in owner_of]
            tr = np.array([ranges[owner_of[sources[i]]] for i in order])
            contradicts = bool(np.any(np.diff(tr) < 0))
            det_r = [ranges[owner_of[s]] for s in sources if s in owner_of]
            nearer = bool(det_r) and any(r < min(det_r) and (o is None or o not in detected_ids)
                                         for r, o in zip(ranges, owners))
            for ok, s in zip(ok_det, [s for s in sources if s is not None]):
                if ok:
                    continue
                kind = ("vehicle_gave_no_return" if s not in owner_of else "box_order_contradicts_ranges"
                        if contradicts else "undetected_return_nearer" if nearer else "other")
                tally.errors[kind] += 1
        sel = [i for i, s in enumerate(sources) if s is not None and d2r[i] >= 0]
        if sel:
            pts = np.asarray(positions_3d(boxes[sel], ranges[d2r[sel]], intrinsics, extrinsics,
                                          radar_position_m=radar_position_m), dtype=float)
            for j, i in enumerate(sel):
                truth = _rear_centre_rig(truth_by_id[sources[i]], scene.ego_pose)
                tally.pos_err[m].append(float(np.linalg.norm(pts[j] - truth)))
    return tally, {"ranges": ranges, "owners": owners, "assoc": assocs}


# ---------------------------------------------------------------------------
# the two detector runs


def _scene_type_cycle(n: int) -> list[str]:
    return [SCENE_TYPES[i % len(SCENE_TYPES)] for i in range(n)]


def _progress(iterable, total, desc, enabled):
    if not enabled:
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit="scene", leave=False)


def _summarise(tallies: dict[str, _Tally], seconds: float, calib: dict, detector: str, extra: dict | None = None) -> dict:
    total = _Tally()
    for t in tallies.values():
        total.merge(t)
    out = total.metrics()
    out["detector"] = detector
    out["by_scene_type"] = {k: tallies[k].metrics() for k in SCENE_TYPES if k in tallies}
    out["calibration"] = calib
    out["seconds"] = round(seconds, 2)
    if extra:
        out.update(extra)
    return out


def select_extension(n_scenes: int, seed: int, *, box_noise_px=1.0, miss_rate=0.0, false_alarm_rate=0.0,
                     cfar="os", progress=False, swerling: int | None = None, radar_scans: int = 1) -> dict:
    """Choose the extension's (cue, rank order, cost, gate) from ``GP_GRID`` on calibration scenes of their own seed.

    ``n_scenes`` truth-detector scenes (the four types in turn) are drawn from
    ``default_rng([seed, 40, GP_CALIBRATION_STREAM])`` -- different traffic episodes, box noise and radar
    noise from the reported scenes -- and the grid entry with the highest accuracy over all detected
    vehicles is kept (ties: the first in ``GP_GRID``). ``n_scenes == 0`` returns ``GP_FIXED`` unselected.
    Returns ``{"cue", "rank_by", "cost", "skip_cost", "selected_on", "calibration_scenes",
    "calibration_vehicles", "grid"}``.
    """
    from algorithms.detection.hog import TruthBoxDetector

    if n_scenes <= 0:
        return {**GP_FIXED, "selected_on": "fixed a priori (log cost, 25 % relative gate)",
                "calibration_scenes": 0, "calibration_vehicles": 0, "grid": []}
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 40, GP_CALIBRATION_STREAM])
    sim = _Simulator(rng, cfar=cfar, swerling=swerling, radar_scans=radar_scans)
    calib = calibrate(sim, rng)
    k = sim.camera.intrinsics
    det = TruthBoxDetector(box_noise_px=box_noise_px, miss_rate=miss_rate, false_alarm_rate=false_alarm_rate, rng=rng)
    samples = []
    for st in _progress(_scene_type_cycle(n_scenes), n_scenes, "radar-vision (extension calibration)", progress):
        scene = sim.next_scene(st)
        dets, srcs = det.detect_with_sources(scene.truths, (k.width, k.height))
        samples.append((scene, np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4), srcs))
    sim.close()
    grid = _GridScore(fit_rcs_prior(samples, k.fy))
    _ARTEFACTS.setdefault("rcs_samples", {})[(int(swerling or 0), int(radar_scans))] = rcs_samples(samples, k.fy)
    for scene, boxes, srcs in samples:
        grid.add(scene, boxes, srcs, calib["size_constant_px2_m2"], k, sim.camera.extrinsics, sim.radar_spec.position_m)
    return grid.best(f"{n_scenes} calibration scenes, rng stream [seed, 40, {GP_CALIBRATION_STREAM}] "
                     "(not the reported scenes)", n_scenes, time.perf_counter() - t0)


class _GridScore:
    """Accuracy of every ``GP_GRID`` candidate over the scenes added; :meth:`best` picks the first maximum.
    ``rcs_prior``: the amplitude cue's learned prior (``None``: amplitude-cue candidates are skipped)."""

    def __init__(self, rcs_prior=None):
        self.rcs_prior = rcs_prior
        self.grid = [par for par in GP_GRID if rcs_prior is not None or not par.get("amp_weight")]
        self.correct = np.zeros(len(self.grid), dtype=int)
        self.vehicles = 0

    def add(self, scene: Scene, boxes, srcs, size_const, intrinsics, extrinsics, radar_position_m) -> None:
        from algorithms.association.radar_vision import associate_rank_constrained

        boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
        ranges = np.array([d.range_m for d in scene.scan.detections], dtype=float)
        owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
        owner_of = {o: j for j, o in enumerate(owners) if o is not None}
        want = np.array([owner_of.get(s_, -1) for s_ in srcs], dtype=int)
        real = np.array([s_ is not None for s_ in srcs], dtype=bool)
        self.vehicles += int(real.sum())
        gp = {c: ground_plane_depths(boxes, size_const, intrinsics, extrinsics, radar_position_m, c)
              for c in {c for c, _ in GP_CUES}}
        for g, par in enumerate(self.grid):
            a = associate_rank_constrained(ranges, boxes, None, **extension_kwargs(
                {**GP_DEFAULTS, **par}, gp[par["cue"]], boxes, scene, intrinsics, extrinsics, self.rcs_prior))
            self.correct[g] += int(np.sum((np.asarray(a.detection_to_return, dtype=int) == want) & real))

    def best(self, selected_on: str, n_scenes: int, seconds: float) -> dict:
        b = int(np.argmax(self.correct))  # first maximum
        v = self.vehicles
        grid = [{**par, "accuracy": float(c / v) if v else None} for par, c in zip(self.grid, self.correct)]
        prior = None if self.rcs_prior is None else self.rcs_prior.to_dict()
        return {**GP_DEFAULTS, **self.grid[b], "rcs_prior": prior, "selected_on": selected_on, "calibration_scenes": n_scenes, "calibration_vehicles": v,
                "seconds": round(seconds, 2), "grid": grid}


def run_truth(n_scenes: int, seed: int, *, box_noise_px=1.0, miss_rate=0.0, false_alarm_rate=0.0, cfar="os",
              progress=False, keep_examples=True, skip_cost=None, extension: dict | None = None,
              gp_calibration_scenes: int = 300, swerling: int | None = None, radar_scans: int = 1) -> dict:
    """Truth-detector run. ``extension``: the extension's ``{"cost", "skip_cost"}`` (e.g. from
    :func:`select_extension`); ``None`` selects it here on ``gp_calibration_scenes`` separate scenes."""
    from algorithms.detection.hog import TruthBoxDetector

    if extension is None:
        extension = select_extension(gp_calibration_scenes, seed, box_noise_px=box_noise_px, miss_rate=miss_rate,
                                     false_alarm_rate=false_alarm_rate, cfar=cfar, progress=progress,
                                     swerling=swerling, radar_scans=radar_scans)

    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 40, 1])
    sim = _Simulator(rng, cfar=cfar, swerling=swerling, radar_scans=radar_scans)
    calib = calibrate(sim, rng)
    k = sim.camera.intrinsics
    det = TruthBoxDetector(box_noise_px=box_noise_px, miss_rate=miss_rate, false_alarm_rate=false_alarm_rate, rng=rng)
    tallies = {s: _Tally() for s in SCENE_TYPES}
    examples = {}
    for st in _progress(_scene_type_cycle(n_scenes), n_scenes, "radar-vision (truth)", progress):
        scene = sim.next_scene(st)
        dets, srcs = det.detect_with_sources(scene.truths, (k.width, k.height))
        boxes = np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4)
        tally, info = score_scene(scene, boxes, srcs, calib["size_constant_px2_m2"], k, sim.camera.extrinsics,
                                   sim.radar_spec.position_m, skip_cost, extension)
        tallies[st].merge(tally)
        if keep_examples and st not in examples and _interesting(scene, srcs, tally):
            examples[st] = (scene, boxes, srcs, info)
    sim.close()
    if keep_examples:
        _ARTEFACTS["truth"] = {"examples": examples, "calibration": calib, "seed": seed}
    return _summarise(tallies, time.perf_counter() - t0, calib, "truth",
                      {"truth_detector": {"box_noise_px": box_noise_px, "miss_rate": miss_rate,
                                          "false_alarm_rate": false_alarm_rate}, "cfar": cfar,
                       "radar_scans": radar_scans,
                       "skip_cost_m2": skip_cost, "extension": _extension_info(extension)})


def _extension_info(extension: dict) -> dict:
    """The extension's parameters and how they were chosen, for the JSON."""
    ext = {**GP_FIXED, **GP_DEFAULTS, **extension}
    depth = ("ground_plane_range (predicted radar range: horizontal distance from the radar to the nearest point "
             "of the road segment under the box bottom; camera height and pitch)" if ext["cue"] == "range" else
             "ground_plane_depth (radar to the road point under the box's bottom centre; camera height and pitch)")
    return {"method": EXTENSION, "depth": depth, "cue": ext["cue"], "rank_by": ext["rank_by"],
            "cost": ext["cost"], "skip_cost": ext["skip_cost"], "sigma_px": ext["sigma_px"],
            "sigma_0_m": ext["sigma_0_m"], "amp_weight": ext["amp_weight"],
            **{k: extension[k] for k in ("rcs_prior", "selected_on", "calibration_scenes", "calibration_vehicles",
                                         "seconds", "grid")
               if k in extension}}


def _interesting(scene: Scene, srcs, tally: _Tally) -> bool:
    """A good example for the annotated figure: several detections, staged vehicles seen."""
    n = sum(s is not None for s in srcs)
    if scene.scene_type == "mixed_cars_trucks":
        return tally.staged_total == 2 and n >= 3
    if scene.scene_type == "occluded_vehicle":
        hidden = [g for g in scene.truths if g.staged == "hidden"]
        return bool(hidden) and hidden[0].object_id in scene.radar_ids and n >= 2
    return n >= 3


def hog_training_set(sim: _Simulator, detector, n_episodes: int, rng: np.random.Generator, progress=False):
    """Rendered frames of training episodes (separate seeds) -> positive and negative crops."""
    from algorithms.detection.hog import box_iou, square_box

    pos, neg, frames = [], [], []
    types = _scene_type_cycle(n_episodes * 3)
    for st in _progress(types, len(types), "hog training frames", progress):
        scene = sim.next_scene(st)
        frames.append(scene)
        boxes = [g.image.box_xyxy for g in scene.truths if g.image.box_xyxy is not None]
        allb = np.array([square_box(b) for b in boxes]).reshape(-1, 4)
        for g in scene.truths:
            b = g.image.box_xyxy
            if b is None or g.image.visible_fraction < 0.8 or max(b[2] - b[0], b[3] - b[1]) < 14:
                continue
            c = detector.crop_for_training(scene.image, b)
            pos += [c, np.ascontiguousarray(c[:, ::-1])]
        w, h = sim.camera.intrinsics.width, sim.camera.intrinsics.height
        side = np.exp(rng.uniform(math.log(16), math.log(260), 60))
        xy = rng.uniform(0, 1, (60, 2)) * (np.array([w, h]) - side[:, None] * 0.5)
        cand = np.c_[xy, xy + side[:, None]]
        if allb.size:
            cand = cand[box_iou(cand, allb).max(axis=1) < 0.2]
        neg += [detector.crop_for_training(scene.image, b) for b in cand]
    return pos, neg, frames


def _fit_box_regressor(det, frames: list[Scene], rng: np.random.Generator, per_vehicle: int = 8) -> None:
    """Train ``det``'s bounding-box regression on ``frames``: for every vehicle at least 80 % visible and
    >= 14 px, ``per_vehicle`` square windows around its box, shifted by up to 15 % of the side and scaled by
    0.85-1.18 (the pyramid's quantisation and a bit more), each paired with the true box."""
    from algorithms.detection.hog import square_box

    crops, windows, boxes = [], [], []
    for scene in frames:
        for g in scene.truths:
            b = g.image.box_xyxy
            if b is None or g.image.visible_fraction < 0.8 or max(b[2] - b[0], b[3] - b[1]) < 14:
                continue
            x0, y0, x1, y1 = square_box(b)
            side = x1 - x0
            for _ in range(per_vehicle):
                s2 = side * math.exp(rng.uniform(math.log(0.85), math.log(1.18)))
                cx, cy = (x0 + x1) / 2 + rng.uniform(-0.15, 0.15) * side, (y0 + y1) / 2 + rng.uniform(-0.15, 0.15) * side
                w = (cx - s2 / 2, cy - s2 / 2, cx + s2 / 2, cy + s2 / 2)
                crops.append(det.crop_for_training(scene.image, w))
                windows.append(w)
                boxes.append(b)
    if len(crops) >= 2:
        det.fit_box_regressor(crops, windows, boxes)


def _match_detections(boxes: np.ndarray, truths: list[GroundTruth], min_iou: float = 0.4) -> list[str | None]:
    """Source vehicle of each detection box (IoU >= ``min_iou`` with its square truth box, one-to-one)."""
    from algorithms.detection.hog import box_iou, square_box

    vis = [g for g in truths if g.image.box_xyxy is not None and g.image.visible_fraction >= 0.3]
    srcs: list[str | None] = [None] * len(boxes)
    if vis and len(boxes):
        iou = box_iou(boxes, np.array([square_box(g.image.box_xyxy) for g in vis]))
        rows, cols = scipy.optimize.linear_sum_assignment(-iou)
        for r, c in zip(rows, cols):
            if iou[r, c] >= min_iou:
                srcs[r] = vis[c].object_id
    return srcs


def _detectable(truths: list[GroundTruth]) -> set[str]:
    """Vehicles a detector should find: at least half visible and half inside the image, >= 16 px."""
    out = set()
    for g in truths:
        b = g.image.box_xyxy
        if (b is not None and g.image.visible_fraction >= 0.5 and (1.0 if g.image.in_image_fraction is None else g.image.in_image_fraction) >= 0.5
                and max(b[2] - b[0], b[3] - b[1]) >= 16):
            out.add(g.object_id)
    return out


def _pick_threshold(det, frames: list[Scene]) -> float:
    """SVM score threshold maximising F1 of detections (IoU >= 0.4) on validation frames."""
    cache = [(det.score_windows(sc.image), sc) for sc in frames]
    best = (-1.0, 0.5)
    for thr in np.arange(0.0, 2.51, 0.125):
        tp = fp = fn = 0
        for (boxes, scores), sc in cache:
            d = det.detections_from_scores(boxes, scores, sc.image.shape[:2], threshold=thr)
            srcs = _match_detections(np.array([x.box_xyxy for x in d]).reshape(-1, 4), sc.truths)
            want = _detectable(sc.truths)
            hit = {s for s in srcs if s is not None}
            tp += len(hit & want)
            fp += sum(s is None for s in srcs)
            fn += len(want - hit)
        f1 = 2 * tp / max(2 * tp + fp + fn, 1)
        if f1 > best[0] + 1e-12:
            best = (f1, float(thr))
    return best[1]


def run_hog(n_scenes: int, seed: int, *, cfar="os", progress=False, train_episodes: int = 30,
            keep_examples=True, skip_cost=None, extension: dict | None = None, box_regression: bool = True) -> dict:
    """HOG run. ``extension``: the extension's ``{"cost", "skip_cost"}``; ``None`` (default) selects them from
    ``GP_GRID`` on the HOG detector's own validation frames (separately seeded, the frames that also choose
    its score threshold; never the reported scenes), since the HOG boxes' bottoms are far noisier than
    the truth detector's. ``box_regression``: refine every detection's square window to a vehicle box by
    the detector's learned bounding-box regression (:meth:`HOGVehicleDetector.fit_box_regressor`, trained on
    jittered windows of the training frames); detections are matched to vehicles by their windows either way."""
    from algorithms.detection.hog import HOGVehicleDetector, box_iou, square_box

    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 40, 2])
    sim = _Simulator(rng, cfar=cfar, render=True)
    det = HOGVehicleDetector()
    calib = calibrate(sim, rng, box_convention=None if box_regression else square_box)
    # training on scenes of their own seeds: fit, two rounds of hard-negative mining, then the
    # detection threshold that maximises F1 on held-out validation frames
    pos, neg, frames = hog_training_set(sim, det, train_episodes, rng, progress)
    n_val = len(frames) // 3
    train_frames, val_frames = frames[:-n_val], frames[-n_val:]
    det.fit(pos, neg)
    hard: list = []
    for _round in range(2):
        for scene in train_frames[_round::3]:
            allb = np.array([square_box(g.image.box_xyxy) for g in scene.truths
                             if g.image.box_xyxy is not None]).reshape(-1, 4)
            boxes, scores = det.score_windows(scene.image)
            cand = boxes[scores > -0.25]
            if allb.size and len(cand):
                cand = cand[box_iou(cand, allb).max(axis=1) < 0.3]
            for i in rng.permutation(len(cand))[:40]:
                hard.append(det.crop_for_training(scene.image, cand[i]))
        det.fit(pos, neg + hard)
    det.threshold = _pick_threshold(det, val_frames)
    if box_regression:
        _fit_box_regressor(det, train_frames, np.random.default_rng([seed, 40, 2, 1]))

    def boxes_of(scene):
        """(windows, boxes for association, sources) of one frame's detections."""
        win = np.array([d.box_xyxy for d in det.detect(scene.image)], dtype=float).reshape(-1, 4)
        return win, det.refine(scene.image, win), _match_detections(win, scene.truths)

    # with box regression the same detections are also scored with their unrefined square windows (own size
    # constant, calibrated on square boxes with its own random stream; own extension parameters)
    calib_win = (calibrate(sim, np.random.default_rng([seed, 40, 2, 2]), box_convention=square_box)
                 if box_regression else calib)
    ext_win = extension
    if extension is None:
        t1 = time.perf_counter()
        val = [(scene, *boxes_of(scene)) for scene in val_frames]

        def select(samples, const):
            # the amplitude cue's prior from the HOG boxes themselves (HOG boxes misstate heights)
            grid = _GridScore(fit_rcs_prior(samples, sim.camera.intrinsics.fy))
            for scene, vb, srcs in samples:
                grid.add(scene, vb, srcs, const, sim.camera.intrinsics, sim.camera.extrinsics,
                         sim.radar_spec.position_m)
            return grid.best(f"{len(val_frames)} HOG validation frames (separately seeded training episodes, "
                             "not the reported scenes)", len(val_frames), time.perf_counter() - t1)

        extension = select([(sc, vb, srcs) for sc, _, vb, srcs in val], calib["size_constant_px2_m2"])
        if box_regression:
            ext_win = select([(sc, win, srcs) for sc, win, _, srcs in val], calib_win["size_constant_px2_m2"])
    t_train = time.perf_counter() - t0
    sim._pending = {k: 0 for k in SCENE_TYPES}  # test episodes start afresh
    k = sim.camera.intrinsics
    tallies = {s: _Tally() for s in SCENE_TYPES}
    tp = fp = fn = matched = n_dets = 0
    examples = {}
    t_detect = 0.0
    bottom_err: dict[str, list] = {"window": [], "refined": []}
    tallies_win = {s_: _Tally() for s_ in SCENE_TYPES}
    for st in _progress(_scene_type_cycle(n_scenes), n_scenes, "radar-vision (hog)", progress):
        scene = sim.next_scene(st)
        t1 = time.perf_counter()
        windows, boxes, srcs = boxes_of(scene)
        t_detect += time.perf_counter() - t1
        dets = windows
        truth_box = {g.object_id: g.image.box_xyxy for g in scene.truths}
        for i, s_ in enumerate(srcs):
            if s_ is not None:
                bottom_err["window"].append(abs(windows[i, 3] - truth_box[s_][3]))
                bottom_err["refined"].append(abs(boxes[i, 3] - truth_box[s_][3]))
        want = _detectable(scene.truths)
        hit = {s for s in srcs if s is not None}
        n_match = len(hit)
        matched += n_match
        n_dets += len(dets)
        tp += len(hit & want)
        fp += sum(s is None for s in srcs)
        fn += len(want - hit)
        tally, info = score_scene(scene, boxes, srcs, calib["size_constant_px2_m2"], k, sim.camera.extrinsics,
                                   sim.radar_spec.position_m, skip_cost, extension)
        tallies[st].merge(tally)
        if box_regression:
            tallies_win[st].merge(score_scene(scene, windows, srcs, calib_win["size_constant_px2_m2"], k,
                                              sim.camera.extrinsics, sim.radar_spec.position_m, skip_cost,
                                              ext_win)[0])
        if keep_examples and st not in examples and n_match >= 2:
            examples[st] = (scene, boxes, srcs, info)
    sim.close()
    if keep_examples:
        _ARTEFACTS["hog"] = {"examples": examples, "seed": seed, "detector": det}
    vision = {"detections": n_dets, "matched_detections": matched, "false_positives": fp,
              "box_regression": bool(box_regression),
              "median_bottom_error_px": {k: (float(np.median(v)) if v else None) for k, v in bottom_err.items()},
              "detectable_found": tp, "missed": fn,
              "precision": float(matched / n_dets) if n_dets else None,
              "recall": float(tp / (tp + fn)) if tp + fn else None,
              "threshold": det.threshold,
              "training_crops": {"positive": len(pos), "negative": len(neg) + len(hard)},
              "training_seconds": round(t_train, 2), "detect_seconds_per_frame": round(t_detect / max(n_scenes, 1), 3)}
    extra = {"vision": vision, "cfar": cfar, "skip_cost_m2": skip_cost, "extension": _extension_info(extension)}
    if box_regression:
        w = _summarise(tallies_win, 0.0, calib_win, "hog")
        extra["unrefined_windows"] = {
            "accuracy": w["accuracy"], "by_scene_type": {st: b["accuracy"] for st, b in w["by_scene_type"].items()},
            "size_constant_px2_m2": calib_win["size_constant_px2_m2"],
            "extension": {k_: ext_win.get(k_) for k_ in GP_KEYS}}
    return _summarise(tallies, time.perf_counter() - t0, calib, "hog", extra)


def fluctuation_check(n_scenes: int, n_calibration: int, seed: int, *, cfar="os", progress=False, skip_cost=None,
                      radar_scans: int = 1, **truth_kw) -> dict:
    """The truth-detector run again with Swerling-1 radar returns (Rayleigh amplitude per scan) instead of the
    rig's constant class-mean RCS: the extension re-selected from ``GP_GRID`` on its calibration scenes (same
    streams, fluctuating radar) and scored on ``n_scenes`` scenes. Measures how much of the amplitude cue's gain
    survives realistic RCS fluctuation. With ``radar_scans`` > 1 each return's power is integrated over that
    many consecutive scans (``integrate_amplitudes``), which Swerling-1's scan-to-scan independence rewards.
    Returns ``{"swerling", "radar_scans", "scenes", "extension", "accuracy", "by_scene_type": {type: accuracy},
    "best_calibration_accuracy": {family: accuracy}}``."""
    ext = select_extension(n_calibration, seed, cfar=cfar, progress=progress, swerling=1, radar_scans=radar_scans,
                           **truth_kw)
    r = run_truth(n_scenes, seed, cfar=cfar, progress=progress, keep_examples=False, skip_cost=skip_cost,
                  extension=ext, swerling=1, radar_scans=radar_scans, **truth_kw)
    fams = {"log_or_squared": lambda g: g["cost"] in ("log", "squared"),
            "normalized": lambda g: g["cost"] == "normalized" and not g.get("amp_weight"),
            "normalized_with_amplitude": lambda g: bool(g.get("amp_weight"))}
    best = {k: max((g["accuracy"] for g in ext["grid"] if f(g) and g["accuracy"] is not None), default=None)
            for k, f in fams.items()}
    return {"swerling": 1, "radar_scans": radar_scans, "scenes": r["scenes"], "detected_vehicles": r["detected_vehicles"],
            "extension": {**{k: ext[k] for k in GP_KEYS}, "rcs_prior": ext.get("rcs_prior")}, "accuracy": r["accuracy"],
            "by_scene_type": {st: b["accuracy"] for st, b in r["by_scene_type"].items()},
            "best_calibration_accuracy": best}


def run(config: Config, progress: bool = True) -> dict:
    seed, det, cfar, n = config.seed, config.detector, config.cfar, config.scenes
    truth_kw = dict(box_noise_px=config.box_noise_px, miss_rate=config.miss_rate,
                    false_alarm_rate=config.false_alarm_rate)
    skip = config.skip_cost
    n_cal = config.gp_calibration_scenes
    hog_ext = select_extension(0, seed) if n_cal == 0 else None  # None: selected on HOG validation frames
    if det == "hog":
        return run_hog(n or 100, seed, cfar=cfar, progress=progress, skip_cost=skip, extension=hog_ext)
    scans, n_int = config.radar_scans, config.fluctuation_integration_scans
    ext = select_extension(n_cal, seed, cfar=cfar, progress=progress, radar_scans=scans, **truth_kw)
    result = run_truth(n or 1000, seed, cfar=cfar, progress=progress, skip_cost=skip, extension=ext,
                       radar_scans=scans, **truth_kw)
    n_fl = config.fluctuation_check_scenes
    n_fl = (n or 1000) if n_fl is None else n_fl
    if n_fl > 0 and n_cal > 0:
        result["fluctuation_check"] = fluctuation_check(n_fl, n_cal, seed, cfar=cfar, progress=progress,
                                                        skip_cost=skip, radar_scans=scans, **truth_kw)
        if n_int > 1:
            result["fluctuation_check_integrated"] = fluctuation_check(
                n_fl, n_cal, seed, cfar=cfar, progress=progress, skip_cost=skip, radar_scans=n_int, **truth_kw)
    if det is None:
        n_hog = config.hog_scenes
        if n_hog and n_hog > 0:
            result["hog"] = run_hog(n_hog, seed, cfar=cfar, progress=progress, skip_cost=skip, extension=hog_ext)
    return result


# ---------------------------------------------------------------------------
# report


def summary(result: dict) -> str:
    lines = [f"radar-vision ({result['detector']} detector, {result['scenes']} scenes, "
             f"{result['detected_vehicles']} detected vehicles)"]

    def block(r, indent=""):
        acc, rej, pe = r["accuracy"], r["false_return_rejection"], r["position_error_m"]
        def three(d, fmt=_pct):
            return " / ".join(fmt(d.get(m)) for m in METHODS)

        out = [f"{indent}(rank-constrained Eq. 29 / Hungarian / ground-plane extension)",
               f"{indent}accuracy: {three(acc)}",
               f"{indent}false-return rejection: {three(rej)}; median 3-D position error {three(pe, _m)}"]
        for st, m in r["by_scene_type"].items():
            out.append(f"{indent}  {st:18s} {three(m['accuracy'])}"
                       f"  ({m['scenes']} scenes, {m['detected_vehicles']} vehicles)")
        e = r.get("extension")
        if e:
            out.append(f"{indent}extension variant: {_cue(e)}, rank order {_rank_name(e)}, {_cost_name(e)} cost, "
                       f"gate {_gate(e)}")
        return out

    lines += block(result, "  ")
    if "hog" in result:
        h = result["hog"]
        v = h["vision"]
        lines.append(f"HOG detector ({h['scenes']} rendered scenes): precision {_pct(v['precision'])}, "
                     f"recall {_pct(v['recall'])}")
        lines += block(h, "  ")
    return "\n".join(lines)


def _pct(x) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} %"


def _m(x) -> str:
    return "n/a" if x is None else f"{x:.2f} m"


def _gate(par: dict) -> str:
    """Human-readable gate of an extension parameter set."""
    lam = par.get("skip_cost")
    if lam is None:
        return "none (min(n, m) pairs)"
    if par.get("cost") == "normalized":
        return f"{math.sqrt(lam):g} sigma"
    if par.get("cost") == "log":
        return f"ln({math.exp(math.sqrt(lam)):.2f})^2 (relative error > {100 * (math.exp(math.sqrt(lam)) - 1):.0f} %)"
    return f"{lam:g} m^2 (range and depth more than {math.sqrt(lam):.1f} m apart)"


def _cost_name(par: dict) -> str:
    """Human-readable cost of an extension parameter set."""
    if par.get("cost") != "normalized":
        return str(par.get("cost"))
    out = (f"normalized, sigma = {par.get('sigma_px'):g} px z^2/(f h) + {par.get('sigma_0_m'):g} m")
    if par.get("amp_weight"):
        out += f", + amplitude cue x {par['amp_weight']:g}"
    return out


def _cue(par: dict) -> str:
    return ("predicted range (nearest point of the box-bottom road segment)" if par.get("cue") == "range"
            else "bottom-centre road point")


def _rank_name(par: dict) -> str:
    return "predicted-range order" if par.get("rank_by") == "depth" else "box bottoms (Eq. 29)"


def _variant_bests(ext: dict) -> str:
    """Best calibration accuracy of each (cue, rank order) variant over its costs and gates, e.g. for the text."""
    parts = []
    for cue, rank_by in GP_CUES:
        accs = [g["accuracy"] for g in ext.get("grid", []) if g.get("cue", "depth") == cue
                and g.get("rank_by", "bottom") == rank_by and g["accuracy"] is not None]
        if accs:
            parts.append(f"{_cue({'cue': cue})} with rank order {_rank_name({'rank_by': rank_by})} "
                         f"{_pct(max(accs))}")
    return "; ".join(parts)


HOG_MODEL_FILE = "radar_vision_hog_detector.npz"


def _save_hog_model(result: dict, outdir: Path) -> str | None:
    """The HOG run's trained detector (SVM + box regression) as ``.npz`` beside the report, for
    ``depthfusion associate --hog-model``; ``None`` when this process did not train one for ``result``."""
    import io

    from sensors.atomic import atomic_write_bytes

    det = (_ARTEFACTS.get("hog") or {}).get("detector")
    if det is None or "hog" not in result:
        return None
    buf = io.BytesIO()
    det.save(buf)
    atomic_write_bytes(outdir / HOG_MODEL_FILE, buf.getvalue())
    return HOG_MODEL_FILE


def report(result: dict, outdir) -> str:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figs = _plots(result, outdir)
    model_file = _save_hog_model(result, outdir)
    r = result
    by = r["by_scene_type"]

    def cells(d: dict, fmt=None) -> str:
        fmt = fmt or _pct
        return " | ".join(fmt(d.get(m)) for m in METHODS)

    ext = r.get("extension") or {}
    lines = [
        "## radar-vision",
        "",
        "Section 4: associating single-element radar ranges with camera detections on highway traffic "
        "(highway-env vehicles -- cars, vans, trucks, buses -- a forward camera and a 76.5 GHz / 1 GHz "
        f"radar range profile with {r.get('cfar', 'os').upper()}-CFAR). Relative depth from box size (Eq. 28, v = sqrt(const/size)) "
        "and the rank order of box bottoms (Eq. 29); baseline: unconstrained Hungarian on the same costs.",
        "",
        "Three methods: **rank-constrained** is the dissertation's Eq. 29 as written (box-area size law, squared "
        "cost, exactly min(detections, returns) pairs), solved exactly by dynamic programming; **Hungarian** is "
        "the unconstrained baseline on the same costs; **ground-plane (our extension, not the dissertation's "
        "method)** keeps Eq. 29's exact order-preserving DP but takes each detection's depth from where its box "
        "bottom meets the flat road (the camera's known height and pitch) -- either the distance from the radar to "
        "the road point under the bottom centre, or a predicted radar range (horizontal distance from the radar to "
        "the nearest point of the road segment under the box's bottom edge, as the radar's nearest-point echo) -- "
        "with the rank order either from the box bottoms or from the predicted ranges, a log-ratio or metric cost "
        "and a gate that leaves a detection unassigned when no return is near it; all four are selected together "
        "on separate calibration scenes"
        + (f" (selected: {_cue(ext)}, rank order {_rank_name(ext)}, {_cost_name(ext)} cost, gate {_gate(ext)}; chosen "
           f"on {ext.get('selected_on', '?')})." if ext else "."),
        "",
        *_verdict_lines(r),
        "| | dissertation (Fig. 30, 4 test images) | testbed, rank-constrained (Eq. 29) | testbed, Hungarian "
        "| testbed, ground-plane (our extension) |",
        "| --- | --- | --- | --- | --- |",
        f"| all scenes ({r['scenes']}, {r['detected_vehicles']} detected vehicles, {r['detector']} detector) "
        f"| all correct | {cells(r['accuracy'])} |",
    ]
    diss = {"same_size_cars": "correct (Fig. 30a)", "mixed_cars_trucks": "correct (Fig. 30c, d)",
            "occluded_vehicle": "correct, hidden car's return discarded (Fig. 30b)", "radar_miss": "not tested"}
    for st in SCENE_TYPES:
        if st in by:
            m = by[st]
            lines.append(f"| {st} ({m['scenes']} scenes) | {diss[st]} | {cells(m['accuracy'])} |")
    lines += [
        f"| false-return rejection ({r['extra_returns']} returns of no detected vehicle) | the occluded car's "
        f"return discarded | {cells(r['false_return_rejection'])} |",
        f"| median 3-D position error | not reported | {cells(r['position_error_m'], _m)} |",
    ]
    mixed = by.get("mixed_cars_trucks")
    if mixed and mixed["staged_vehicles"]:
        lines.append(f"| staged pair: a car and a bigger vehicle just behind it ({mixed['staged_vehicles']} vehicles) "
                     f"| correct | {cells(mixed['staged_accuracy'])} |")
    h = r.get("hog")
    if h:
        lines += [
            f"| **HOG + linear SVM detector** ({h['scenes']} rendered scenes, {h['detected_vehicles']} matched "
            f"detections) | HOG used, not scored | {cells(h['accuracy'])} |",
        ]
        for st in SCENE_TYPES:
            if st in h["by_scene_type"]:
                m = h["by_scene_type"][st]
                lines.append(f"| HOG, {st} | | {cells(m['accuracy'])} |")
        lines += [f"| HOG, false-return rejection | | {cells(h['false_return_rejection'])} |",
                  f"| HOG, median 3-D position error | | {cells(h['position_error_m'], _m)} |"]
        uw = h.get("unrefined_windows")
        if uw:
            lines += [f"| HOG without box regression (the same detections' square windows) | | "
                      f"{cells(uw['accuracy'])} |",
                      f"| HOG without box regression, mixed_cars_trucks | | "
                      f"{cells(uw['by_scene_type'].get('mixed_cars_trucks', {}))} |"]
    if ext.get("grid"):
        best = max(g["accuracy"] or 0.0 for g in ext["grid"])
        lines += ["", f"Extension parameters, selected on {ext['calibration_scenes']} calibration scenes "
                      f"({ext['calibration_vehicles']} detected vehicles) of their own random stream, never the "
                      "scenes reported above; accuracy there per candidate (log gate ln(1 + x)^2 rejects a "
                      "relative depth error above x):", "",
                  "| cue | rank order | cost | gate | calibration accuracy |", "| --- | --- | --- | --- | --- |"]
        dflt = {**GP_FIXED, **GP_DEFAULTS}
        sel = tuple(ext.get(k, dflt[k]) for k in GP_KEYS)
        fam: dict = {}  # the best candidate of each (cue, rank order, cost family), then the selected one
        for g in ext["grid"]:
            key = (g.get("cue"), g.get("rank_by"), g.get("cost"), bool(g.get("amp_weight")))
            if key not in fam or (g["accuracy"] or 0.0) > (fam[key]["accuracy"] or 0.0):
                fam[key] = g
        rows = list(fam.values())
        rows += [g for g in ext["grid"] if tuple(g.get(k, dflt[k]) for k in GP_KEYS) == sel and g not in rows]
        if len(rows) < len(ext["grid"]):
            lines[-4] = lines[-4].rstrip(":") + (
                f" (all {len(ext['grid'])} candidates are in the JSON; the table shows the best gate and sigma of "
                "each cue, rank order and cost -- log, metric, range-normalized with sigma = sigma_px z^2 / (f h) "
                "+ sigma_0 and the gate in sigmas, the same plus the amplitude cue -- and the selected one):")
        for g in rows:
            mark = " (selected)" if tuple(g.get(k, dflt[k]) for k in GP_KEYS) == sel else ""
            lines.append(f"| {_cue(g)} | {_rank_name(g)} | {_cost_name(g)} | {_gate(g)}{mark} | "
                         f"{_pct(g['accuracy'])} |")
    cal = r["calibration"]
    lines += [
        "",
        f"Size-law calibration (Figs. 27-28): an average car's rear at {len(cal['ranges_m'])} ranges "
        f"{cal['ranges_m'][0]:.0f}-{cal['ranges_m'][-1]:.0f} m; size x range^2 = {cal['size_constant_px2_m2']:.3g} "
        f"px^2 m^2 with a coefficient of variation of {100 * cal['size_x_range2_cv']:.1f} % "
        "(the dissertation: 'almost a constant with a very small standard deviation').",
        "",
    ]
    if h:
        v = h["vision"]
        lines.append(
            f"HOG detector (cv2.HOGDescriptor 32x32 window, 4-px cells, LinearSVC, pyramid + NMS), trained on "
            f"{v['training_crops']['positive']} positive / {v['training_crops']['negative']} negative crops from "
            f"separately seeded rendered scenes: precision {_pct(v['precision'])}, recall {_pct(v['recall'])} "
            f"of vehicles at least half visible, {v['detect_seconds_per_frame']:.2f} s per 640x480 frame. "
            + (f"Each detection's square window is refined by a learned bounding-box regression (ridge regression "
               f"from its HOG descriptor to the four edge offsets, trained on jittered windows of the training "
               f"frames): median |box bottom - true bottom| {v['median_bottom_error_px']['window']:.1f} px for the "
               f"windows, {v['median_bottom_error_px']['refined']:.1f} px refined (matched test detections); the "
               "table's 'without box regression' rows score the same detections' windows. "
               if v.get("box_regression") and v.get("median_bottom_error_px", {}).get("window") is not None else "")
            + (f"The trained detector is saved as `{model_file}` (`depthfusion associate DATASET --hog-model "
               f"{model_file}` runs it on a dataset's images). " if model_file else "")
            + "Accuracy there counts only detections matched to a vehicle (IoU >= 0.4); false detections "
            f"({v['false_positives']}) are scored separately (assigned a range: "
            f"{_pct(h['false_alarm_assigned']['rank_constrained'])} rank-constrained).")
        he = h.get("extension")
        if he:
            lines[-1] += (f" The ground-plane extension's parameters for HOG ({_cue(he)}, rank order "
                          f"{_rank_name(he)}, {he['cost']} cost, gate {_gate(he)}) were "
                          f"selected on {he.get('selected_on', 'separate scenes')}"
                          + (f", {he['calibration_vehicles']} matched detections (best per variant: "
                             f"{_variant_bests(he)})" if he.get("grid") else "") + ".")
        lines.append("")
    lines += ["**Discussion.**", ""] + [f"- {p}" for p in _comment(r)] + [""]
    for title, name in figs:
        lines.append(f"![{title}]({name})")
        lines.append("")
    lines.append(f"Run time: truth-detector run {r['seconds']:.0f} s" + (f", HOG run {h['seconds']:.0f} s" if h else "")
                 + (f", extension calibration {ext['seconds']:.0f} s." if ext.get("seconds") is not None else "."))
    return "\n".join(lines) + "\n"


def _verdict_lines(r: dict) -> list[str]:
    """The issue's targets, each with the measured figure and met / not met, as report lines."""
    by = r["by_scene_type"]

    def mixed(res, m=EXTENSION):
        return ((res or {}).get("by_scene_type", {}).get("mixed_cars_trucks") or {})

    m = (by.get("mixed_cars_trucks") or {}).get("accuracy") or {}
    if m.get("rank_constrained") is None:
        return []

    def verdict(x):
        return "**met**" if x is not None and x >= 0.98 else "**not met**"

    out = ["**Targets** (truth detector, mixed_cars_trucks):", "",
           f"- >= 98 % correct: Eq. 29 as written {_pct(m['rank_constrained'])} ({verdict(m['rank_constrained'])}); "
           f"the ground-plane extension (ours, Eq. 29's rank constraint and exact DP kept, its parameters and RCS "
           f"prior learned on calibration scenes) {_pct(m.get(EXTENSION))} ({verdict(m.get(EXTENSION))}) with the "
           "issue's radar model (class-mean RCS, no fluctuation)."]
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = r.get(key)
        if fc:
            x = fc["by_scene_type"].get("mixed_cars_trucks", {}).get(EXTENSION)
            k = fc.get("radar_scans", 1)
            out.append("- Robustness (beyond the issue's radar model), Swerling-1 fluctuating returns, "
                       + ("one scan" if k <= 1 else f"{k} consecutive scans' powers integrated")
                       + f": the ground-plane extension {_pct(x)} ({verdict(x)}); Eq. 29 "
                       f"{_pct(fc['by_scene_type'].get('mixed_cars_trucks', {}).get('rank_constrained'))}.")
    better = m["rank_constrained"] > m["hungarian"]
    out.append(f"- Strictly better than Hungarian: {_pct(m['rank_constrained'])} vs {_pct(m['hungarian'])} "
               f"({'**met**' if better else '**not met**'}).")
    h = r.get("hog")
    if h and (h.get("by_scene_type") or {}).get("mixed_cars_trucks"):
        hm = h["by_scene_type"]["mixed_cars_trucks"]["accuracy"]
        out.append(f"- HOG pipeline, reported as measured: Eq. 29 {_pct(hm['rank_constrained'])}, Hungarian "
                   f"{_pct(hm['hungarian'])}, extension {_pct(hm.get(EXTENSION))} on mixed_cars_trucks "
                   f"({_pct(h['accuracy']['rank_constrained'])} / {_pct(h['accuracy']['hungarian'])} / "
                   f"{_pct(h['accuracy'].get(EXTENSION))} over all scene types).")
    return out + [""]


def _comment(r: dict) -> list[str]:
    by = r["by_scene_type"]
    parts = []
    m = by.get("mixed_cars_trucks")
    if m and m["accuracy"]["rank_constrained"] is not None:
        a, b = m["accuracy"]["rank_constrained"], m["accuracy"]["hungarian"]
        verdict = "meets" if a >= 0.98 else "misses"
        parts.append(f"On mixed traffic the rank constraint is what makes the association work: {_pct(a)} against "
                     f"{_pct(b)} for plain Hungarian, whose size-only depth puts a distant truck or bus nearer than the "
                     f"car in front of it (staged pairs: {_pct(m['staged_accuracy']['rank_constrained'])} vs "
                     f"{_pct(m['staged_accuracy']['hungarian'])}). Eq. 29 as written {verdict} the 98 % target.")
    err = r.get("rank_constrained_errors")
    if err and sum(err.values()):
        n = sum(err.values())
        parts.append(
            f"Of the {n} wrong rank-constrained associations over all scenes, {err['vehicle_gave_no_return']} are "
            f"detections whose vehicle gave no return (radar_miss: the min(n, m) rule of Eq. 29 must still pair "
            f"every return, so the silent vehicle's detection takes a neighbour's range), "
            f"{err['box_order_contradicts_ranges']} come from scenes where the box-bottom order contradicts the "
            f"true range order (a bottom edge measures depth, not range: vehicles in other lanes at nearly the "
            f"same depth, 1 px box noise at 50+ m), {err['undetected_return_nearer']} from a return of an "
            f"undetected vehicle (beside the ego, half out of the image) nearer than every detection, which the "
            f"nearest detection -- often a truck whose size says it is nearer still -- takes, and "
            f"{err['other']} others (size estimates far off: trucks, buses, partly hidden vehicles, so a spare "
            f"return fits better). Eq. 29 discards spare returns for free, so any return nearer to a detection's "
            f"size estimate than its own, and in rank order, wins.")
    parts += _extension_comment(r)
    s = by.get("same_size_cars")
    if s and s["accuracy"]["rank_constrained"] is not None:
        parts.append(f"With cars of one size Eq. 29 and Hungarian nearly agree ({_pct(s['accuracy']['rank_constrained'])}"
                     f" vs {_pct(s['accuracy']['hungarian'])}), as the dissertation found on Fig. 30(a).")
    o = by.get("occluded_vehicle")
    if o and o["false_return_rejection"]["rank_constrained"] is not None:
        parts.append(f"In occluded_vehicle scenes the returns that belong to no detected vehicle (the hidden car "
                     f"and others) are discarded {_pct(o['false_return_rejection']['rank_constrained'])} of the time "
                     f"by Eq. 29 ({_pct(o['false_return_rejection'].get(EXTENSION))} by the ground-plane extension); "
                     "the dissertation's single Fig. 30(b) case was right.")
    h = r.get("hog")
    if h and h["accuracy"]["rank_constrained"] is not None:
        v = h["vision"]
        parts.append(f"With the HOG detector (precision {_pct(v['precision'])}, recall {_pct(v['recall'])}) the "
                     f"association accuracy is {_pct(h['accuracy']['rank_constrained'])} (Hungarian "
                     f"{_pct(h['accuracy']['hungarian'])}, ground-plane extension "
                     f"{_pct(h['accuracy'].get(EXTENSION))}): missed vehicles leave spare returns, false detections take "
                     "returns, and HOG boxes misstate sizes and bottoms."
                     + (f" Without the box regression (the same detections' square windows) it is "
                        f"{_pct(h['unrefined_windows']['accuracy']['rank_constrained'])} / "
                        f"{_pct(h['unrefined_windows']['accuracy']['hungarian'])} / "
                        f"{_pct(h['unrefined_windows']['accuracy'].get(EXTENSION))}"
                        + _regression_effect(h) if h.get("unrefined_windows") else "")
                     + " That is the honest figure for the complete pipeline on these synthetic images; the "
                     "dissertation reports no detector statistics.")
    parts.append("The scenes are synthetic (box-shaped vehicles, a flat straight road, a noise-only radar with "
                 "class-mean RCS (Swerling 0 unless stated) and no multipath; vehicles ahead are placed at least 3 m apart in distance), so the "
                 "figures describe the method under controlled conditions, not real roads.")
    return parts


def _regression_effect(h: dict) -> str:
    """What the box regression changed for Eq. 29 and for the extension, from the measured accuracies."""
    ref, win = h["accuracy"], h["unrefined_windows"]["accuracy"]

    def verb(m):
        a, b = ref.get(m), win.get(m)
        if a is None or b is None:
            return "n/a"
        return "helps" if a > b + 0.005 else "hurts" if a < b - 0.005 else "does not change"

    return (f": the regression {verb(EXTENSION)} the ground-plane extension (it reads depth off the box bottom) "
            f"and {verb('rank_constrained')} Eq. 29 (size law on box area).")


def _cost_family_comment(ext: dict) -> str:
    """Best calibration accuracy per cost family (log/metric, range-normalized, + amplitude cue) and what the
    selected one means, for the text."""
    grid = [g for g in ext.get("grid", []) if g.get("accuracy") is not None]
    if not grid:
        return ""

    def best(pred):
        a = [g["accuracy"] for g in grid if pred(g)]
        return _pct(max(a)) if a else "n/a"

    out = (" Cost families on the calibration scenes (best over cue, rank order, sigma and gate): log-ratio or metric "
           f"cost {best(lambda g: g['cost'] in ('log', 'squared'))}; range-normalized cost (residual over its "
           "expected st. dev. sigma(z) = sigma_px z^2 / (f h) + sigma_0, f h from the intrinsics and the camera "
           f"height, gate in sigmas) {best(lambda g: g['cost'] == 'normalized' and not g.get('amp_weight'))}; "
           "range-normalized plus the amplitude cue (apparent RCS amplitude^2 R^4 by the radar equation against the "
           "RCS expected of the box's physical height at that range, a log-RCS residual with a weight) "
           f"{best(lambda g: bool(g.get('amp_weight')))}.")
    prior = ext.get("rcs_prior")
    if ext.get("amp_weight") and prior:
        out += (f" The amplitude cue's height-to-RCS relation is learned, not given: isotonic regression of the "
                f"apparent RCS on the physical height over the calibration scenes' {prior['n_samples']} labelled "
                f"returns ({_rcs_prior_summary(prior)}; residual st. dev. {prior['sigma_db']:.1f} dB). It is "
                "informative because the simulated radar gives each class one mean RCS without fluctuation "
                "(Swerling 0, as the issue's radar model states: car 10 m^2, truck 100 m^2), so a return's "
                "apparent RCS tells a car from a truck almost exactly; real rear-view RCS varies by about +-10 dB "
                "with aspect, which the Swerling-1 check below imitates.")
    return out


def _rcs_prior_summary(prior: dict) -> str:
    """The learned prior at van and truck heights relative to car height (dB), for the text."""
    h, d = np.asarray(prior["heights_m"], dtype=float), np.asarray(prior["rcs_db"], dtype=float)
    car, van, truck = (float(np.interp(x, h, d)) for x in (1.5, 2.0, 3.5))
    return (f"against a 1.5 m tall vehicle, a 2.0 m one {van - car:+.1f} dB and a 3.5 m one {truck - car:+.1f} dB; "
            "the simulator's class table, never read by the method: van +3.0 dB, truck +10.0 dB")


def _fluctuation_comment(r: dict) -> list[str]:
    out = []
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = r.get(key)
        if not fc:
            continue
        b = fc["best_calibration_accuracy"]
        e = fc["extension"]
        mix = fc["by_scene_type"].get("mixed_cars_trucks", {})
        k = fc.get("radar_scans", 1)
        head = (f" Robustness check with fluctuating returns (Swerling 1, Rayleigh amplitude per scan; {fc['scenes']} "
                "scenes, the extension and its RCS prior re-learned on fluctuating calibration scenes)"
                if k <= 1 else
                f" The same check with each return's power integrated over {k} consecutive scans "
                f"({(k - 1) * 50} ms at 20 Hz, returns followed in range from scan to scan; the vehicles move between "
                "scans; Swerling 1 makes every scan's fluctuation independent, so a slowly decorrelating real echo "
                "would gain less)")
        out.append(head.strip() + f": best calibration accuracy log/metric {_pct(b['log_or_squared'])}, range-normalized "
                f"{_pct(b['normalized'])}, with the amplitude cue {_pct(b['normalized_with_amplitude'])}"
                + (f" (the learned prior's residual st. dev. {e['rcs_prior']['sigma_db']:.1f} dB)"
                   if e.get("rcs_prior") else "")
                + f"; selected {_cost_name(e)}, gate {_gate(e)}; mixed_cars_trucks Eq. 29 "
                f"{_pct(mix.get('rank_constrained'))}, Hungarian {_pct(mix.get('hungarian'))}, extension "
                f"{_pct(mix.get(EXTENSION))}; all scenes extension {_pct(fc['accuracy'].get(EXTENSION))}"
                + ((" -- the 98 % target is " + ("met." if mix[EXTENSION] >= 0.98 else "not met."))
                   if mix.get(EXTENSION) is not None else "."))
    return out


def _extension_comment(r: dict) -> list[str]:
    """Why Eq. 29 alone falls short, what the ground-plane extension changes, and who meets the target: one
    string per point (a bullet of the report)."""
    by = r["by_scene_type"]

    def acc(st, m):
        return by.get(st, {}).get("accuracy", {}).get(m)

    out = ["Why Eq. 29 alone falls short: its only depth cue is box size, and a truck or bus is calibrated as if it "
           "were an average car, so a distant truck looks near (and a car seen obliquely in another lane too); the "
           "rank order repairs the order of the pairs but not the depths, so a spare return that happens to sit "
           "nearer a wrong size estimate wins. And Eq. 29 must make min(n, m) pairs: when a visible vehicle gives no "
           "return (radar_miss) some detection is forced onto another vehicle's or a hidden vehicle's return, and "
           "the errors cascade along the rank order."]
    e_mix, e_miss = acc("mixed_cars_trucks", EXTENSION), acc("radar_miss", EXTENSION)
    if e_mix is None:
        return out
    ext = r.get("extension") or {}
    out.append(f"The ground-plane extension (ours) removes the size bias -- a box bottom on a flat road gives depth "
            f"whatever the vehicle's size -- and its gate ({_gate(ext) if ext else 'selected separately'}) lets a "
            f"detection stay unassigned: mixed_cars_trucks {_pct(acc('mixed_cars_trucks', 'rank_constrained'))} -> "
            f"{_pct(e_mix)}, occluded_vehicle {_pct(acc('occluded_vehicle', 'rank_constrained'))} -> "
            f"{_pct(acc('occluded_vehicle', EXTENSION))}, radar_miss {_pct(acc('radar_miss', 'rank_constrained'))} -> "
            f"{_pct(e_miss)}, same_size_cars {_pct(acc('same_size_cars', 'rank_constrained'))} -> "
            f"{_pct(acc('same_size_cars', EXTENSION))}.")
    out += [x.strip() for x in (_cost_family_comment(ext), *_fluctuation_comment(r)) if x]
    diag = r.get("extension_diagnostics") or {}
    bands = diag.get("cue_error_by_range") or {}
    near, mid, far = (bands.get(k, {}) for k in ("below_20m", "20_to_40m", "40m_and_beyond"))
    if ext:
        best = _variant_bests(ext)
        out.append(f"Selected variant: {_cue(ext)}, rank order {_rank_name(ext)}"
                   + (f" (best calibration accuracy per variant over its costs and gates: {best}; a tie keeps the "
                      "first version)." if best else "."))
    if far.get("vehicles"):
        def err(b, c, key="median_abs_error_m"):
            return _m(b.get(c, {}).get(key))

        out.append("Predicted radar range (nearest point of the box-bottom road segment, horizontal) against the "
                "first version's bottom-centre road point, median |cue - true radar range| below 20 m / 20-40 m / "
                f">= 40 m: {err(near, 'range')} / {err(mid, 'range')} / {err(far, 'range')} against "
                f"{err(near, 'depth')} / {err(mid, 'depth')} / {err(far, 'depth')} (the two cues differ by a median "
                f"{_m(near.get('median_abs_cue_difference_m'))} below 20 m, "
                f"{_m(far.get('median_abs_cue_difference_m'))} beyond 40 m). So the geometry was not what limits "
                f"the extension: box-bottom noise is (90th percentile of the range cue's error at >= 40 m: "
                f"{err(far, 'range', 'p90_abs_error_m')}), as one pixel of box bottom is z^2 / (f h) metres -- "
                "several metres at 50-75 m -- while vehicles ahead are only >= 3 m apart in range; of its "
                f"{diag['wrong_with_return']} wrong associations of vehicles that did return, "
                f"{diag['wrong_at_40m_and_beyond']} are at 40 m or beyond (median true range "
                f"{_m(diag.get('wrong_median_range_m'))}).")
        ek = diag.get("errors") or {}
        if sum(ek.values()):
            out.append(f"Its {sum(ek.values())} wrong associations by kind: took the return of a vehicle no detection "
                    f"belongs to (hidden, too small to detect, out of the image) {ek['took_undetected_vehicles_return']}, "
                    f"another detected vehicle's {ek['took_another_detected_vehicles_return']}, a return of nobody "
                    f"{ek['took_unowned_return']}; left unassigned although its vehicle returned "
                    f"{ek['left_unassigned_despite_own_return']}; a silent vehicle's detection took a return "
                    f"{ek['silent_vehicle_took_a_return']}.")
    meets = [name for name, m in (("Eq. 29 (rank-constrained)", "rank_constrained"), ("Hungarian", "hungarian"),
                                  ("the ground-plane extension", EXTENSION))
             if acc("mixed_cars_trucks", m) is not None and acc("mixed_cars_trucks", m) >= 0.98]
    if "the ground-plane extension" in meets and ext.get("amp_weight"):
        def mixed(key):
            return (r.get(key) or {}).get("by_scene_type", {}).get("mixed_cars_trucks", {}).get(EXTENSION)

        fc, fi = mixed("fluctuation_check"), mixed("fluctuation_check_integrated")
        k = (r.get("fluctuation_check_integrated") or {}).get("radar_scans")
        out.append("The 98 % is reached with the amplitude cue (its prior learned on the calibration scenes; "
                   "without it the best calibration accuracy is the range-normalized cost's, above), which is this "
                   "clean only with the issue's non-fluctuating class-mean RCS"
                + (f"; with Swerling-1 returns the extension reaches {_pct(fc)} from one scan" if fc is not None
                   else "")
                + (f" and {_pct(fi)} with {k} scans integrated (checks above)." if fi is not None else "."))
    return out


# ---------------------------------------------------------------------------
# figures


def _plot_rcs_priors(result: dict, plt, save) -> None:
    """Apparent RCS against physical height on the calibration scenes, with the learned prior, per radar model."""
    from algorithms.association.radar_vision import RcsPrior

    samples = _ARTEFACTS.get("rcs_samples") or {}
    panels = [("Swerling 0 (class-mean RCS), one scan", result.get("extension"), 0, result.get("radar_scans", 1))]
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = result.get(key)
        if fc:
            k = fc.get("radar_scans", 1)
            panels.append((f"Swerling 1, {'one scan' if k <= 1 else f'{k} scans integrated'}", fc.get("extension"),
                           1, k))
    panels = [(t, e["rcs_prior"], samples[(sw, k)]) for t, e, sw, k in panels
              if e and e.get("rcs_prior") and (sw, k) in samples]
    if not panels:
        return
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), sharey=True, squeeze=False)
    hh = np.linspace(1.0, 4.2, 200)
    for ax, (title, prior, (h, d)) in zip(axes[0], panels):
        p = RcsPrior.from_dict(prior)
        ref = float(p.predict(1.5))
        ax.plot(h, d - ref, ".", ms=3, alpha=0.4, label="labelled returns")
        ax.plot(hh, p.predict(hh) - ref, "k-", lw=2, label="learned prior (isotonic)")
        ax.fill_between(hh, p.predict(hh) - ref - p.sigma_db_, p.predict(hh) - ref + p.sigma_db_, color="k",
                        alpha=0.12, label=f"+-1 sigma ({p.sigma_db_:.1f} dB)")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("physical height from box and range (m)")
        ax.set_ylim(-20, 25)
        ax.legend(fontsize=7, loc="upper left")
    axes[0][0].set_ylabel("apparent RCS, dB re a 1.5 m tall vehicle")
    save(fig, "radar_vision_rcs_prior.png", "Amplitude cue: apparent RCS against height, learned priors")


def _plots(result: dict, outdir: Path) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sensors.atomic import atomic_write_bytes

    figs = []

    def save(fig, name, title):
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        atomic_write_bytes(outdir / name, buf.getvalue())
        figs.append((title, name))

    cal = result["calibration"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    r_, s_ = np.array(cal["ranges_m"]), np.array(cal["sizes_px2"])
    ax[0].plot(r_, s_, "o-")
    rr = np.linspace(r_.min(), r_.max(), 100)
    ax[0].plot(rr, cal["size_constant_px2_m2"] / rr**2, "--", label="const / range$^2$")
    ax[0].set_xlabel("range (m)")
    ax[0].set_ylabel("size (px$^2$)")
    ax[0].set_title("Size versus distance (cf. Fig. 27)")
    ax[0].legend()
    ax[1].plot(np.arange(len(r_)), s_ * r_**2, "o-")
    ax[1].axhline(cal["size_constant_px2_m2"], ls="--", color="k")
    ax[1].set_ylim(0, 1.3 * np.max(s_ * r_**2))
    ax[1].set_xlabel("observation number")
    ax[1].set_ylabel("size x range$^2$ (px$^2$ m$^2$)")
    ax[1].set_title("Size x distance$^2$ = constant (cf. Fig. 28)")
    save(fig, "radar_vision_calibration.png", "Size-law calibration")

    _plot_rcs_priors(result, plt, save)

    art = _ARTEFACTS.get("truth")
    if not art or not art.get("examples"):
        return figs
    examples = art["examples"]
    try:
        from sim.highway.camera import ForwardCamera
        from sim.highway.config import default_rig

        cam = ForwardCamera(default_rig().camera[0])
        order = [st for st in ("same_size_cars", "occluded_vehicle", "mixed_cars_trucks", "radar_miss") if st in examples]
        fig, axes = plt.subplots(2, 2, figsize=(13, 10))
        for ax, st in zip(axes.ravel(), order):
            scene, boxes, srcs, info = examples[st]
            img = scene.image if scene.image is not None else cam.render(scene.truths, scene.ego_pose, scene.t,
                                                                         scene.lanes).image
            _annotate(ax, img, scene, boxes, srcs, info, "rank_constrained")
            ax.set_title(st.replace("_", " "))
        for ax in axes.ravel()[len(order):]:
            ax.axis("off")
        fig.suptitle("Truth-box detections with their rank-constrained radar distances (cf. Figs. 29-30); "
                     "magenta: vehicles not detected", fontsize=10)
        save(fig, "radar_vision_scenes.png", "Annotated scenes, truth detector")
        rows = [st for st in ("mixed_cars_trucks", "radar_miss") if st in examples]
        if rows:
            titles = {"rank_constrained": "rank-constrained (Eq. 29)", "hungarian": "Hungarian",
                      EXTENSION: "ground-plane (our extension)"}
            fig, axes = plt.subplots(len(rows), len(METHODS), figsize=(6.5 * len(METHODS), 5 * len(rows)),
                                     squeeze=False)
            for row, st in zip(axes, rows):
                scene, boxes, srcs, info = examples[st]
                img = cam.render(scene.truths, scene.ego_pose, scene.t, scene.lanes).image
                for ax, m in zip(row, METHODS):
                    if m in info["assoc"]:
                        _annotate(ax, img, scene, boxes, srcs, info, m)
                    else:
                        ax.axis("off")
                    ax.set_title(f"{st.replace('_', ' ')}: {titles[m]}")
            fig.suptitle("Rank-constrained (Eq. 29) versus plain Hungarian versus the ground-plane extension "
                         "(green = right range, red = wrong)", fontsize=10)
            save(fig, "radar_vision_mixed_vs_hungarian.png",
                 "Rank-constrained versus Hungarian versus the ground-plane extension")
        hog = _ARTEFACTS.get("hog", {}).get("examples") if result.get("hog") else None
        if hog:
            order = [st for st in SCENE_TYPES if st in hog]
            fig, axes = plt.subplots(2, 2, figsize=(13, 10))
            for ax, st in zip(axes.ravel(), order):
                scene, boxes, srcs, info = hog[st]
                _annotate(ax, scene.image, scene, boxes, srcs, info, "rank_constrained")
                ax.set_title(f"HOG: {st.replace('_', ' ')}")
            for ax in axes.ravel()[len(order):]:
                ax.axis("off")
            save(fig, "radar_vision_hog_scenes.png", "Annotated scenes, HOG detector")
        cam.close()
    except Exception as exc:  # plots are illustrations; the metrics stand without them
        import warnings

        warnings.warn(f"radar-vision: scene figures not drawn ({type(exc).__name__}: {exc})")
    # range profiles (Fig. 31)
    order = [st for st in ("same_size_cars", "occluded_vehicle", "mixed_cars_trucks", "radar_miss") if st in examples]
    from algorithms.detection.cfar import CFARDetector
    from sim.physics.radar import RadarModel, RadarParams
    from sim.highway.config import default_rig

    model = RadarModel(RadarParams.from_dict(default_rig().radar[0].params))
    cfar = CFARDetector(method=result.get("cfar", "ca"), **model.cfar_params())
    fig, axes = plt.subplots(len(order), 1, figsize=(10, 2.6 * len(order)), squeeze=False)
    for ax, st in zip(axes[:, 0], order):
        scene = examples[st][0]
        sc = scene.scan
        db = 20 * np.log10(np.maximum(sc.profile, 1e-3))
        ax.plot(sc.range_bins_m, db, lw=0.6, label="range profile")
        ax.plot(sc.range_bins_m, 20 * np.log10(np.maximum(cfar.threshold(sc.profile), 1e-3)), lw=0.8,
                label=f"{cfar.method.upper()}-CFAR threshold")
        dr = np.array([d.range_m for d in sc.detections])
        da = np.array([d.amplitude for d in sc.detections])
        if dr.size:
            ax.plot(dr, 20 * np.log10(da), "v", color="r", label="detections")
        for r0 in scene.radar_true_ranges_m:
            ax.axvline(r0, color="0.6", lw=0.5, ls=":")
        ax.set_xlim(0, min(120, sc.range_bins_m[-1]))
        ax.set_ylabel("magnitude (dB)")
        ax.set_title(st.replace("_", " ") + " (dotted: true vehicle ranges)", fontsize=9)
    axes[-1, 0].set_xlabel("range (m)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    save(fig, "radar_vision_range_profiles.png", "Radar range profiles with CFAR (cf. Fig. 31)")
    return figs


def _annotate(ax, img, scene: Scene, boxes, srcs, info, method: str) -> None:
    import matplotlib.patches as mpatches

    ax.imshow(img)
    ax.axis("off")
    assoc = info["assoc"][method]
    d2r = np.asarray(assoc.detection_to_return, dtype=int).reshape(-1)
    owners = info["owners"]
    owner_of = {o: k for k, o in enumerate(owners) if o is not None}
    for i, b in enumerate(boxes):
        ok = srcs[i] is not None and d2r[i] == owner_of.get(srcs[i], -1)
        col = "lime" if ok else "red"
        ax.add_patch(mpatches.Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, ec=col, lw=1.2))
        txt = f"{info['ranges'][d2r[i]]:.1f} m" if d2r[i] >= 0 else "unassigned"
        ax.text(b[0], b[1] - 2, txt, color=col, fontsize=7, va="bottom",
                bbox=dict(facecolor="black", alpha=0.5, pad=0.5, lw=0))
    detected = {s for s in srcs if s is not None}
    for g in scene.truths:
        b = g.image.box_xyxy
        if b is None or g.object_id in detected or g.image.depth_m > 150:
            continue
        if g.object_id in scene.radar_ids:
            ax.add_patch(mpatches.Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, ec="magenta",
                                            lw=0.8, ls="--"))
