"""Rendering the section 3 occlusion scenarios (Figs. 19-25) into RGB-D frames and ground truth.

An RGB-D scenario is an :class:`sim.indoor.config.IndoorScenario` whose rig
holds a camera of ``kind = "rgbd"``; the person with id ``"target"``
(:data:`TARGET_ID`) is the one to track, every other person and every static
occluder a potential occluder. Lighting changes are part of the camera's
``params.lighting`` (see :mod:`sim.physics.lighting`).

:class:`RGBDRenderer` is one PyBullet client with the scene and the Kinect-like
camera; :func:`render_chunk` and :func:`write_chunk` render a list of frames
in a worker process (keeping the worker's renderer between chunks of the same
job); :func:`renderer_for` gives a renderer for frames rendered in this
process. Fanning chunks out over processes and assembling datasets is the
application's job (:mod:`scenarios.datasets.rgbd`).

Frames are at ``t_k = k / fps`` (s) for ``t_k < duration_s``. Ground truth: one
:class:`sensors.GroundTruth` per person and static occluder per frame, at the
frame's ``t``, with the camera's :class:`sensors.ImageTruth` in ``image`` (see
:mod:`sim.indoor.kinect`), ``target = True`` on the target and ``frame`` = k.

Determinism: frame ``k``'s noise comes from
``numpy.random.default_rng(SeedSequence([seed, k]))`` (:mod:`sim.indoor.frames`),
so the output is the same bit for bit whatever the number of worker processes.
"""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Iterator

import numpy as np

from sensors.errors import InputError
from sensors.records import GroundTruth, RGBDFrame
from sensors.rig import CameraSpec, Rig
from sim.indoor.config import IndoorScenario
from sim.indoor.frames import cached_renderer, frame_rng, frame_times, job_key, select_frames  # noqa: F401

TARGET_ID = "target"


def check_rgbd_scenario(sc: IndoorScenario, rig: Rig, where: str) -> None:
    """An ``InputError`` unless the rig has an RGB-D camera with valid ``params`` and a person is the target."""
    if not any(c.kind == "rgbd" for c in rig.camera):
        raise InputError(where, "rig.camera", "the rig has no camera of kind 'rgbd'")
    if TARGET_ID not in {p.id for p in sc.person}:
        raise InputError(where, "person", f"no person with id {TARGET_ID!r} (the target to track)")
    from sim.indoor.kinect import KinectCamera

    for i, spec in enumerate(rig.camera):
        if spec.kind == "rgbd":
            try:  # validates params (names, fps, lighting) without rendering anything
                KinectCamera(spec, rig.pose)
            except InputError as exc:
                raise InputError(where, f"rig.camera[{i}].{exc.field or 'params'}", exc.message) from None


def rgbd_camera(rig: Rig, name: str | None = None) -> CameraSpec:
    for c in rig.camera:
        if c.kind == "rgbd" and (name is None or c.name == name):
            return c
    raise InputError(rig.name, "camera", f"no rgbd camera{' ' + repr(name) if name else ''} in the rig")


class RGBDRenderer:
    """A private PyBullet client with the scenario's scene and the camera, in one process."""

    def __init__(self, scenario: IndoorScenario, rig: Rig, camera: str | None, camera_params: dict):
        from sim._pybullet import p
        from sim.indoor.scene import Scene
        from sim.indoor.kinect import KinectCamera

        self.p = p
        self.client = p.connect(p.DIRECT)
        try:
            self.scene = Scene(scenario, self.client)
            self.cam = KinectCamera(rgbd_camera(rig, camera), rig.pose, **camera_params)
            self.cam.annotate_scene(self.scene)
        except BaseException:
            p.disconnect(physicsClientId=self.client)
            raise
        self.objects = [(h.id, h.body, "person", h) for h in self.scene.humans]
        names = self.scene.body_names
        self.objects += [(names[b], b, "occluder", None) for _, b in self.scene.occluders]

    def plan(self, times) -> None:
        if hasattr(self.scene, "plan"):
            self.scene.plan(np.asarray(times, dtype=float))

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.client)
        except Exception:
            pass

    def frame(self, index: int, t: float, seed: int) -> tuple[RGBDFrame, list[GroundTruth]]:
        self.scene.pose_at(t)
        r = self.cam.render(self.client)
        frame = self.cam.frame(t, r, frame_rng(seed, index))
        truth = []
        for oid, body, cls, human in self.objects:
            kw = {}
            if human is not None and human.state is not None:
                _, vel, hdg, _ = human.state
                kw = {"velocity_mps": (float(vel[0]), float(vel[1]), 0.0), "heading_rad": hdg}
            elif human is None:
                kw = {"velocity_mps": (0.0, 0.0, 0.0)}
            g = self.cam.ground_truth(self.client, t, oid, body, r, cls, **kw)
            truth.append(dataclasses.replace(g, target=oid == TARGET_ID, frame=int(index)))
        return frame, truth


# --- worker-process entry points (module level, so they can be pickled) -----------------------------
@contextlib.contextmanager
def renderer_for(scenario, rig, camera, camera_params, items, cache: bool) -> Iterator[RGBDRenderer]:
    """A renderer planned for the ``(index, t)`` frames ``items``: a fresh one, closed on exit
    (``cache=False``), or the worker process's cached one, rebuilt only when the job changes
    (building the PyBullet scene costs more than rendering a chunk of frames)."""
    args = (scenario, rig, camera, camera_params)
    with cached_renderer(RGBDRenderer, args, job_key(RGBDRenderer, scenario, rig, camera, camera_params),
                         items, cache) as r:
        yield r


def render_chunk(scenario, rig, camera, camera_params, seed, items, cache=False):
    """``[(index, RGBDFrame, [GroundTruth, ...]), ...]`` of the ``(index, t)`` frames ``items``."""
    with renderer_for(scenario, rig, camera, camera_params, items, cache) as r:
        return [(i, *r.frame(i, t, seed)) for i, t in items]


def write_chunk(scenario, rig, camera, camera_params, seed, items, out_dir, sensor, cache=False):
    """Render the ``(index, t)`` frames ``items`` and write their images into ``out_dir``'s stream ``sensor``;
    returns ``([(index, t, [GroundTruth, ...]), ...], intrinsics, extrinsics)`` for the stream's index."""
    from sensors.formats.rgbd import RGBDStreamWriter

    w = RGBDStreamWriter(out_dir, sensor)
    out = []
    with renderer_for(scenario, rig, camera, camera_params, items, cache) as r:
        for i, t in items:
            f, truth = r.frame(i, t, seed)
            w.write_at(i, f)
            out.append((i, f.t, truth))
        return out, r.cam.intrinsics, r.cam.extrinsics


def plan_frames(scenario: IndoorScenario, rig: Rig, camera, camera_params, frames) -> list[tuple[int, float]]:
    """The ``(index, t)`` (t in s) of the frames to render: all (``frames=None``), the first ``frames``
    (an int) or the listed indices, at the camera's ``fps``."""
    spec = rgbd_camera(rig, camera)
    fps = float({**spec.params, **camera_params}.get("fps", 30.0))
    return select_frames(frame_times(scenario.scenario.duration_s, fps), frames)
