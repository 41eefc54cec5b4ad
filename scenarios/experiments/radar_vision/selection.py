"""Calibration and selection: the size constant of Eq. 28 (Figs. 27-28), the amplitude cue's learned RCS prior,
and the choice of the extension's parameters from ``GP_GRID`` on scenes never reported.

* :func:`calibrate` -- an average car's rear straight ahead at ``CALIBRATION_RANGES_M``; its box area
  (px^2) against the radar-measured range gives the size constant (px^2 m^2);
* :func:`fit_rcs_prior` -- :class:`algorithms.association.rcs_prior.RcsPrior` learned from labelled scenes;
* :class:`GridScore` / :func:`select_extension` -- the accuracy of every candidate on calibration scenes
  (their own random stream), the first best kept;
* :func:`extension_info` -- the chosen parameters and how they were chosen, for the JSON.
"""

from __future__ import annotations

import math
import time

import numpy as np

from algorithms.association.rank_constrained import associate_rank_constrained
from algorithms.association.rcs_prior import RcsPrior, apparent_rcs_db
from algorithms.association.size_law import size_constant_from_calibration
from algorithms.metrics.association import return_owners
from scenarios.experiments.radar_vision.config import (
    CALIBRATION_BOX_NOISE_PX,
    CALIBRATION_RANGES_M,
    EXTENSION,
    GP_CALIBRATION_STREAM,
    GP_CUES,
    GP_DEFAULTS,
    GP_FIXED,
    GP_GRID,
)
from scenarios.experiments.radar_vision.harness import (
    make_simulator,
    progress_bar,
    scene_fingerprint,
    scene_returns,
    scene_type_cycle,
)
from scenarios.experiments.radar_vision.scoring import extension_kwargs, ground_plane_depths
from sensors.records import GroundTruth, Pose
from sim.highway.scenes import Scene, SceneSimulator
from sim.highway.truth_detector import TruthBoxDetector
from sim.highway.vehicles import CLASS_SPECS


def calibrate(sim: SceneSimulator, rng: np.random.Generator, box_convention=None) -> dict:
    """Average car straight ahead at ``CALIBRATION_RANGES_M``; sizes (px^2) vs radar-measured range (m).
    ``box_convention`` maps the measured box to the one the detector reports (e.g. a square window)."""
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
        box = np.array(obs.image.box_xyxy) + rng.normal(0.0, CALIBRATION_BOX_NOISE_PX, 4)
        if box_convention is not None:
            box = np.array(box_convention(box))
        sizes.append(float((box[2] - box[0]) * (box[3] - box[1])))
        _, r, az, rcs = sim.radar_targets([obs], ego)
        scan = sim.radar.scan(r, rcs, rng, detector=sim.detector, azimuth_rad=az)
        rr = np.array([x.range_m for x in scan.detections])
        measured.append(float(rr[np.argmin(np.abs(rr - r[0]))]) if rr.size else float(r[0]))
    sizes_a, ranges_a = np.array(sizes), np.array(measured)
    const = float(size_constant_from_calibration(sizes_a, ranges_a))
    prod = sizes_a * ranges_a**2
    return {"size_constant_px2_m2": const, "ranges_m": ranges_a.tolist(), "sizes_px2": sizes_a.tolist(),
            "size_x_range2_cv": float(np.std(prod) / np.mean(prod))}


def rcs_samples(samples, fy: float) -> tuple[np.ndarray, np.ndarray]:
    """``(heights_m, rcs_db)`` of every detected vehicle in ``samples`` (``(scene, boxes, sources)`` triples
    with ground truth) that has its own return: physical height ``box height x own return's range / fy`` (m;
    ``fy`` px) and that return's apparent RCS (dB, ``apparent_rcs_db``; integrated amplitudes when the scene has
    several scans)."""
    heights, rcs = [], []
    for scene, boxes, srcs in samples:
        ranges, amps = scene_returns(scene)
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


def fit_rcs_prior(samples, fy: float) -> RcsPrior | None:
    """:class:`RcsPrior` learned from labelled scenes ``samples`` -- ``(scene, boxes, sources)`` triples with
    ground truth -- on every detected vehicle that has its own return (:func:`rcs_samples`). ``None`` when
    fewer than 2 such pairs exist (then the amplitude-cue candidates are not offered)."""
    heights, rcs = rcs_samples(samples, fy)
    if len(heights) < 2:
        return None
    return RcsPrior().fit(heights, rcs)


class GridScore:
    """Accuracy of every ``GP_GRID`` candidate over the scenes added; :meth:`best` picks the first maximum.
    ``rcs_prior``: the amplitude cue's learned prior (``None``: amplitude-cue candidates are skipped)."""

    def __init__(self, rcs_prior=None):
        self.rcs_prior = rcs_prior
        self.grid = [par for par in GP_GRID if rcs_prior is not None or not par.get("amp_weight")]
        self.correct = np.zeros(len(self.grid), dtype=int)
        self.vehicles = 0

    def add(self, scene: Scene, boxes, srcs, size_const, intrinsics, extrinsics, radar_position_m) -> None:
        """Score every candidate on one scene: ``boxes`` (n, 4) px from vehicles ``srcs`` (``None``: false
        alarm), ``size_const`` px^2 m^2, the camera's intrinsics and extrinsics, the radar's position (m, rig)."""
        boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
        ranges = np.array([d.range_m for d in scene.scan.detections], dtype=float)
        owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
        owner_of = {o: j for j, o in enumerate(owners) if o is not None}
        want = np.array([owner_of.get(s_, -1) for s_ in srcs], dtype=int)
        real = np.array([s_ is not None for s_ in srcs], dtype=bool)
        self.vehicles += int(real.sum())
        gp = {c: ground_plane_depths(boxes, size_const, intrinsics, extrinsics, radar_position_m, c)
              for c in {c for c, _ in GP_CUES}}
        returns = scene_returns(scene)
        memo: dict = {}                       # what the candidates share on this scene (see extension_kwargs)
        for g, par in enumerate(self.grid):
            a = associate_rank_constrained(ranges, boxes, None, **extension_kwargs(
                {**GP_DEFAULTS, **par}, gp[par["cue"]], boxes, returns, intrinsics, extrinsics, self.rcs_prior,
                memo))
            self.correct[g] += int(np.sum((np.asarray(a.detection_to_return, dtype=int) == want) & real))

    def best(self, selected_on: str, n_scenes: int, seconds: float) -> dict:
        """The first best candidate with the learned prior, how it was selected and every candidate's accuracy."""
        b = int(np.argmax(self.correct))  # first maximum
        v = self.vehicles
        grid = [{**par, "accuracy": float(c / v) if v else None} for par, c in zip(self.grid, self.correct)]
        prior = None if self.rcs_prior is None else self.rcs_prior.to_dict()
        return {**GP_DEFAULTS, **self.grid[b], "rcs_prior": prior, "selected_on": selected_on,
                "calibration_scenes": n_scenes, "calibration_vehicles": v, "seconds": round(seconds, 2), "grid": grid}


def select_extension(n_scenes: int, seed: int, *, box_noise_px=1.0, miss_rate=0.0, false_alarm_rate=0.0,
                     cfar="os", progress=False, swerling: int | None = None, radar_scans: int = 1,
                     artefacts: dict | None = None) -> dict:
    """Choose the extension's (cue, rank order, cost, gate) from ``GP_GRID`` on calibration scenes of their own seed.

    ``n_scenes`` truth-detector scenes (the four types in turn) are drawn from
    ``default_rng([seed, 40, GP_CALIBRATION_STREAM])`` -- different traffic episodes, box noise and radar
    noise from the reported scenes -- and the grid entry with the highest accuracy over all detected
    vehicles is kept (ties: the first in ``GP_GRID``). ``n_scenes == 0`` returns ``GP_FIXED`` unselected.
    Returns ``{"cue", "rank_by", "cost", "skip_cost", ..., "rcs_prior", "selected_on", "calibration_scenes",
    "calibration_vehicles", "grid"}``. ``artefacts["rcs_samples"][(swerling, radar_scans)]`` receives the
    labelled returns the prior was learned on (for the report's figure).
    """
    if n_scenes <= 0:
        return {**GP_FIXED, "selected_on": "fixed a priori (log cost, 25 % relative gate)",
                "calibration_scenes": 0, "calibration_vehicles": 0, "grid": []}
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 40, GP_CALIBRATION_STREAM])
    sim = make_simulator(rng, cfar=cfar, swerling=swerling, radar_scans=radar_scans)
    calib = calibrate(sim, rng)
    k = sim.camera.intrinsics
    det = TruthBoxDetector(box_noise_px=box_noise_px, miss_rate=miss_rate, false_alarm_rate=false_alarm_rate, rng=rng)
    samples = []
    for st in progress_bar(scene_type_cycle(n_scenes), n_scenes, "radar-vision (extension calibration)", progress):
        scene = sim.next_scene(st)
        dets, srcs = det.detect_with_sources(scene.truths, (k.width, k.height))
        samples.append((scene, np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4), srcs))
    sim.close()
    grid = GridScore(fit_rcs_prior(samples, k.fy))
    if artefacts is not None:
        artefacts.setdefault("fingerprints", {})[("calibration", int(swerling or 0), int(radar_scans))] = {
            scene_fingerprint(sc) for sc, _, _ in samples}
        artefacts.setdefault("rcs_samples", {})[(int(swerling or 0), int(radar_scans))] = rcs_samples(samples, k.fy)
    for scene, boxes, srcs in samples:
        grid.add(scene, boxes, srcs, calib["size_constant_px2_m2"], k, sim.camera.extrinsics, sim.radar_spec.position_m)
    return grid.best(f"{n_scenes} calibration scenes, rng stream [seed, 40, {GP_CALIBRATION_STREAM}] "
                     "(not the reported scenes)", n_scenes, time.perf_counter() - t0)


def extension_info(extension: dict) -> dict:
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
