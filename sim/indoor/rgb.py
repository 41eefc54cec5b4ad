"""Rendering colour-camera scenarios (section 2.5) into camera frames and ground truth.

A colour-camera scenario is an :class:`sim.indoor.config.IndoorScenario` whose
rig holds a camera of ``kind = "rgb"`` (:class:`sim.indoor.color_camera.ColorCamera`),
usually on a robot platform (``[platform]``, :mod:`sim.indoor.platform`). The
person with id ``"target"`` (:data:`TARGET_ID`), if there is one, is the one to
track. Lighting changes are the camera's ``params.lighting``.

:class:`ColorRenderer` is one PyBullet client with the scene, the camera and the
rig's motion; :func:`render_chunk` and :func:`write_chunk` render a list of
frames in a worker process (keeping the worker's renderer between chunks of the
same job, :mod:`sim.indoor.frames`). Fanning chunks out over processes and
assembling the dataset is the application's job (:mod:`scenarios.datasets.ir_camera`).

Frames are at ``t_k = k / fps`` (s) for ``t_k < duration_s``. Before frame ``k``
the people are posed and the camera is placed at the rig's pose of ``t_k``
(platform motion and its jitter, the same function of time the IR array
uses). Ground truth per frame, at the frame's ``t``: one
:class:`sensors.GroundTruth` per person (static occluders hide people but get
no record of their own) with the camera's
:class:`sensors.ImageTruth` in ``image`` (full and visible box, visible
fraction, occlusion; see :mod:`sim.indoor.camera_base`), ``position_m`` in the
world, ``position_rig_m`` in the rig frame of that moment, ``target = True`` on
the target, ``frame = k``; then the platform's own record
(``object_id = "platform"``, ``cls = "robot"``, :meth:`sim.indoor.platform.RigMotion.truth`).

Determinism: frame ``k``'s pixel noise comes from ``default_rng(SeedSequence([seed, k]))``
and the platform jitter is a closed-form function of time seeded by ``seed``, so
the output is the same bit for bit whatever the number of worker processes.
"""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Iterator

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraFrame, GroundTruth
from sensors.rig import CameraSpec, Rig
from sim.indoor.config import IndoorScenario
from sim.indoor.frames import cached_renderer, frame_rng, frame_times, job_key, select_frames
from sim.indoor.rgbd import TARGET_ID


def rgb_camera(rig: Rig, name: str | None = None) -> CameraSpec:
    """The rig's colour camera ``name`` (default: the first of kind ``"rgb"``)."""
    for c in rig.camera:
        if c.kind == "rgb" and (name is None or c.name == name):
            return c
    raise InputError(rig.name, "camera", f"no rgb camera{' ' + repr(name) if name else ''} in the rig")


def check_rgb_scenario(sc: IndoorScenario, rig: Rig, where: str) -> None:
    """An ``InputError`` unless the rig has a colour camera whose ``params`` are valid and the platform
    path (if any) stays in the room."""
    from sim.indoor.color_camera import ColorCamera
    from sim.indoor.platform import check_platform

    if not any(c.kind == "rgb" for c in rig.camera):
        raise InputError(where, "rig.camera", "the rig has no camera of kind 'rgb'")
    for i, spec in enumerate(rig.camera):
        if spec.kind == "rgb":
            try:  # validates params (names, fps, lighting) without rendering anything
                ColorCamera(spec, rig.pose)
            except InputError as exc:
                raise InputError(where, f"rig.camera[{i}].{exc.field or 'params'}", exc.message) from None
    check_platform(sc, rig, where)


class ColorRenderer:
    """A private PyBullet client with the scenario's scene, the colour camera and the rig's motion."""

    def __init__(self, scenario: IndoorScenario, rig: Rig, camera: str | None, camera_params: dict, seed: int):
        from sim._pybullet import p
        from sim.indoor.color_camera import ColorCamera
        from sim.indoor.platform import RigMotion
        from sim.indoor.scene import Scene

        self.p = p
        self.client = p.connect(p.DIRECT)
        try:
            self.scene = Scene(scenario, self.client)
            self.cam = ColorCamera(rgb_camera(rig, camera), rig.pose, **camera_params)
            self.cam.annotate_scene(self.scene)
        except BaseException:
            p.disconnect(physicsClientId=self.client)
            raise
        self.motion = RigMotion(rig, scenario.platform, seed)
        # ground truth for the people only: the furniture stands still (and may still hide them)
        self.objects = [(h.id, h.body, h) for h in self.scene.humans]

    def plan(self, times) -> None:
        self.scene.plan(np.asarray(times, dtype=float))

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.client)
        except Exception:
            pass

    def frame(self, index: int, t: float, seed: int) -> tuple[CameraFrame, list[GroundTruth]]:
        """Frame ``index`` at ``t`` (s): the camera frame and every object's ground truth, the platform's last."""
        self.scene.pose_at(t)
        rig_pose = self.motion.rig_pose(t)
        if self.motion.moving:
            self.cam.set_rig_pose(rig_pose)
        r = self.cam.render(self.client)
        frame = self.cam.frame(t, r, frame_rng(seed, index))
        truth = []
        for oid, body, human in self.objects:
            _, vel, hdg, _ = human.state
            g = self.cam.ground_truth(self.client, t, oid, body, r, "person",
                                      velocity_mps=(float(vel[0]), float(vel[1]), 0.0), heading_rad=hdg)
            truth.append(dataclasses.replace(g, target=oid == TARGET_ID, frame=int(index)))
        truth.append(self.motion.truth(t, rig_pose, frame=int(index)))
        return frame, truth


# --- worker-process entry points (module level, so they can be pickled) -----------------------------
@contextlib.contextmanager
def renderer_for(scenario, rig, camera, camera_params, seed, items, cache: bool) -> Iterator[ColorRenderer]:
    """A :class:`ColorRenderer` planned for the ``(index, t)`` frames ``items`` (see
    :func:`sim.indoor.frames.cached_renderer`)."""
    args = (scenario, rig, camera, camera_params, int(seed))
    with cached_renderer(ColorRenderer, args, job_key(ColorRenderer, scenario, rig, camera, camera_params, seed),
                         items, cache) as r:
        yield r


def render_chunk(scenario, rig, camera, camera_params, seed, items, cache=False):
    """``[(index, CameraFrame, [GroundTruth, ...]), ...]`` of the ``(index, t)`` frames ``items``."""
    with renderer_for(scenario, rig, camera, camera_params, seed, items, cache) as r:
        return [(i, *r.frame(i, t, seed)) for i, t in items]


def write_chunk(scenario, rig, camera, camera_params, seed, items, out_dir, sensor, cache=False):
    """Render the ``(index, t)`` frames ``items`` and write their PNGs into ``out_dir``'s stream ``sensor``;
    returns ``([(index, t, [GroundTruth, ...]), ...], intrinsics, extrinsics)`` for the stream's index."""
    from sensors.formats.camera import CameraStreamWriter

    w = CameraStreamWriter(out_dir, sensor)
    out = []
    with renderer_for(scenario, rig, camera, camera_params, seed, items, cache) as r:
        for i, t in items:
            f, truth = r.frame(i, t, seed)
            w.write_at(i, f)
            out.append((i, f.t, truth))
        return out, r.cam.intrinsics, r.cam.extrinsics


def plan_frames(scenario: IndoorScenario, rig: Rig, camera, camera_params, frames) -> list[tuple[int, float]]:
    """The ``(index, t)`` (t in s) of the frames to render: all (``frames=None``), the first ``frames``
    (an int) or the listed indices, at the camera's ``fps``."""
    from sim.indoor.color_camera import DEFAULT_PARAMS

    spec = rgb_camera(rig, camera)
    fps = float({**DEFAULT_PARAMS, **spec.params, **camera_params}["fps"])
    return select_frames(frame_times(scenario.scenario.duration_s, fps), frames)
