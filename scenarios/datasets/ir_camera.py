"""Colour-camera scenario files (``scenarios/ir_camera/``, section 2.5) -> dataset directories.

:func:`generate_ir_camera_dataset` writes, atomically, a dataset that
``sensors.Dataset`` reads:

* ``camera/<camera>/`` -- ``index.csv`` + 8-bit PNG colour frames at the
  camera's ``fps`` (:class:`sensors.formats.camera.CameraStreamWriter`), no
  ``detections.csv``; the manifest's ``streams.camera.<camera>`` holds the
  intrinsics and the extrinsics (optical -> rig), ``fps`` and ``target``;
* ``ir.csv`` -- the rig's IR readings (10 Hz, rig frame -- the moving rig's on
  a platform), simulated in a separate pass with the same seed up to the
  last frame written (empty when the rig has no IR sensor);
* ``groundtruth.csv`` -- at every frame time one record per person with the
  camera's image truth, and the platform's
  (:mod:`sim.indoor.rgb`).

Frames are rendered in chunks by :func:`scenarios.parallel.parallel_map`; every
frame draws from its own seed, so the files are byte-identical for any number
of workers. :func:`target_frames` / :func:`target_coverage` check a scenario without
rendering: at which (how many) frame times the target stands in front of the
camera inside the image, within the IR sensors' range, and in an IR beam.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from scenarios import DATA_DIR
from scenarios.datasets.loader import LoadedScenario, load_scenario
from scenarios.datasets.rgbd import frame_chunks, write_chunks
from sensors.errors import InputError
from sensors.rig import Rig
from sim.indoor.color_camera import DEFAULT_PARAMS
from sim.indoor.config import IndoorScenario
from sim.indoor.rgb import TARGET_ID, check_rgb_scenario, plan_frames, rgb_camera, write_chunk

IR_CAMERA_DIR = DATA_DIR / "ir_camera"


def load_ir_camera_scenario(scenario) -> tuple[IndoorScenario, Rig, str, str]:
    """``(scenario, rig, source text, where)`` from a path, a name in ``scenarios/ir_camera``,
    a :class:`LoadedScenario` or an :class:`IndoorScenario` with an inline rig."""
    if isinstance(scenario, (str, Path)):
        path = Path(scenario)
        if not path.exists() and path.suffix != ".toml" and (IR_CAMERA_DIR / f"{path.name}.toml").exists():
            path = IR_CAMERA_DIR / f"{path.name}.toml"
        scenario = load_scenario(path)
    if isinstance(scenario, LoadedScenario):
        sc, rig, text, where = scenario.scenario, scenario.rig, scenario.text, str(scenario.path)
    elif isinstance(scenario, IndoorScenario):
        if scenario.rig is None:
            raise InputError(scenario.scenario.name, "rig", "an in-memory scenario needs an inline [rig]")
        sc, rig, text, where = scenario, scenario.rig, "", scenario.scenario.name
    else:
        raise TypeError(f"not a scenario: {type(scenario).__name__}")
    check_rgb_scenario(sc, rig, where)
    return sc, rig, text, where


def generate_ir_camera_dataset(scenario, out_dir: str | Path, seed: int | None = None, progress: bool = True, *,
                               workers: int = 1, frames: int | Sequence[int] | None = None,
                               camera: str | None = None, overwrite: bool = False, **camera_params) -> Path:
    """Write a colour-camera scenario as a dataset in ``out_dir`` (atomic; see the module docstring).

    ``seed`` defaults to the scenario's; ``frames`` all (default), the first N or listed indices;
    ``camera_params`` override the camera's ``params`` (e.g. ``noise=False``)."""
    from datetime import datetime, timezone

    from sensors.atomic import atomic_dir
    from sensors.formats.camera import CameraStreamWriter
    from sensors.formats.dataset import DatasetContents, write_dataset_files
    from sim import source_fingerprint

    sc, rig, text, _ = load_ir_camera_scenario(scenario)
    seed = sc.scenario.seed if seed is None else int(seed)
    spec = rgb_camera(rig, camera)
    items = plan_frames(sc, rig, camera, camera_params, frames)
    out_dir = Path(out_dir)
    with atomic_dir(out_dir, overwrite=overwrite) as tmp:
        chunks = [(sc, rig, camera, camera_params, seed, ch, tmp, spec.name, workers > 1)
                  for ch in frame_chunks(items, workers)]
        w = CameraStreamWriter(tmp, spec.name)
        n_truth = write_chunks(write_chunk, chunks, w, tmp, workers=workers, progress=progress,
                               desc=f"generate {sc.scenario.name}")
        entry = {**w.finish(), "target": TARGET_ID, "fps": float({**DEFAULT_PARAMS, **spec.params, **camera_params}["fps"])}
        ir = []
        if rig.ir_sensor:
            from sim.indoor.simulation import run_scenario

            t_last = max((t for _, t in items), default=0.0)
            ir = [r for r in run_scenario(sc, rig, seed)[0] if r.t <= t_last + 1e-9]
        contents = DatasetContents(
            rig=rig, seed=seed, scenario_text=text, scenario=sc.model_dump(mode="json"), truth_written=n_truth,
            ir=ir, created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            camera_streams={spec.name: {**entry, "camera_params": dict(camera_params)}},
            generator={"sim_source_sha256": source_fingerprint()},
        )
        write_dataset_files(tmp, contents)
    return out_dir


@dataclass(frozen=True)
class TargetFrames:
    """Per frame time, where a person stands for the trackers (geometry only: nobody and nothing hides it).

    ``times`` (N,) s are the camera's frame times; the boolean (N,) arrays say whether at that time the
    person is in the camera's view, within the IR range ahead of the rig, and crossed by an IR beam
    (see :func:`target_frames`); ``beams`` (N, S) says which of the rig's S IR sensors (rig order) cross it.
    """

    times: np.ndarray
    in_view: np.ndarray
    in_ir_range: np.ndarray
    beams: np.ndarray

    @property
    def in_beam(self) -> np.ndarray:
        """(N,) bool: some IR beam axis crosses the person's torso within the sensor's valid range."""
        return self.beams.any(axis=1)


@dataclass(frozen=True)
class Coverage:
    """How much of a scenario the target spends where the trackers can see it (counts of frames)."""

    frames: int
    in_view: int
    """The target's torso centre is in front of the camera and projects inside the image."""
    in_ir_range: int
    """The target is ahead of the rig at a horizontal distance within the IR sensors' range."""
    both: int
    in_beam: int = 0
    """An IR sensor's beam axis crosses the target's torso at the IR plane within the sensor's valid range."""

    @property
    def fraction(self) -> float:
        """Share of frames with the target both in view and in IR range."""
        return self.both / self.frames if self.frames else 0.0

    @property
    def view_fraction(self) -> float:
        """Share of frames with the target in the camera's view."""
        return self.in_view / self.frames if self.frames else 0.0

    @property
    def beam_fraction(self) -> float:
        """Share of frames with the target crossed by an IR beam."""
        return self.in_beam / self.frames if self.frames else 0.0


def target_frames(scenario, target: str = TARGET_ID) -> TargetFrames:
    """Where ``target`` is at every camera frame time of ``scenario`` (no rendering, no occlusion).

    The rig's pose is the one of that frame time (:class:`sim.indoor.platform.RigMotion`: the moving
    platform's, jitter included). *In view*: the torso centre (0.65 of the person's height) lies in
    front of the camera and its pinhole projection inside the image. *In IR range*: ahead of the rig
    (rig y > 0) at a horizontal distance (m) within ``ir_model`` ``[min_range_m, max_range_m]``.
    *In a beam*, per sensor: the torso -- a vertical cylinder of half the person's
    ``shoulder_width_m`` (m) radius -- at the sensor's height is crossed by the beam's axis (the
    sensor's +y, placed by the rig's sensor pose) and the axis meets the torso's near surface at a
    range within the valid range (what a reading of that person would say).
    """
    from sim.indoor.platform import RigMotion
    from sim.indoor.trajectory import compile_trajectory

    sc, rig, _, where = load_ir_camera_scenario(scenario)
    person = next((q for q in sc.person if q.id == target), None)
    if person is None:
        raise InputError(where, "person", f"no person with id {target!r}")
    spec = rgb_camera(rig)
    times = np.asarray([t for _, t in plan_frames(sc, rig, None, {}, None)], dtype=float)
    xy = compile_trajectory(person.trajectory).position(times).reshape(-1, 2)
    motion = RigMotion(rig, sc.platform, sc.scenario.seed)
    k, cam = spec.intrinsics, spec.extrinsics
    lo, hi = rig.ir_model.min_range_m, rig.ir_model.max_range_m
    radius = 0.5 * person.shoulder_width_m
    sensors = [s.pose for s in rig.ir_sensor]                      # sensor -> rig; the beam is +y
    n = len(times)
    in_view, in_range = np.zeros(n, bool), np.zeros(n, bool)
    beams = np.zeros((n, len(sensors)), bool)
    for i, (t, (x, y)) in enumerate(zip(times, xy)):
        pose = motion.rig_pose(float(t))
        rig_pt = pose.inverse().apply([x, y, 0.65 * person.height_m])
        c = cam.inverse().apply(rig_pt)
        in_view[i] = c[2] > 0.1 and -0.5 <= k.fx * c[0] / c[2] + k.cx <= k.width - 0.5 \
            and -0.5 <= k.fy * c[1] / c[2] + k.cy <= k.height - 0.5
        in_range[i] = rig_pt[1] > 0 and lo <= math.hypot(rig_pt[0], rig_pt[1]) <= hi
        for j, s in enumerate(sensors):
            to_world = pose.compose(s)
            local = to_world.inverse().apply([x, y, to_world.position_m[2]])   # the torso axis at its height
            perp = abs(float(local[0]))
            near = float(local[1]) - math.sqrt(max(radius ** 2 - perp ** 2, 0.0))
            beams[i, j] = perp <= radius and lo <= near <= hi
    return TargetFrames(times, in_view, in_range, beams)


def target_coverage(scenario, target: str = TARGET_ID) -> Coverage:
    """Count the frames of :func:`target_frames` at which ``target`` is in the camera's view, in the IR
    range (and both), and crossed by an IR beam."""
    f = target_frames(scenario, target)
    return Coverage(len(f.times), int(f.in_view.sum()), int(f.in_ir_range.sum()),
                    int((f.in_view & f.in_ir_range).sum()), int(f.in_beam.sum()))
