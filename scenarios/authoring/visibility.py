"""Each person's visible fraction in each camera over time, from geometry: a cheap low-resolution pass.

:func:`visibility_timeline` rasterises, per camera frame time, the projected outlines of
:mod:`scenarios.authoring.bodies` (each part's convex hull) into a label image at
:data:`PREVIEW_SCALE` of the camera's resolution (at most :data:`MAX_WIDTH_PX` wide): objects are
painted farthest first (a person by the distance to its centre line, an occluder by the distance to
its footprint's nearest point), so nearer ones overwrite them. A person's *visible fraction* is its
pixels left in that image over the pixels of its outline painted alone, both inside the image -- the
definition of the rendered ground truth (:mod:`sim.indoor.camera_base`), whose thresholds it uses:
``full`` below :data:`~sim.indoor.camera_base.FULL_OCCLUSION_BELOW`, ``partial`` below
:data:`~sim.indoor.camera_base.PARTIAL_OCCLUSION_BELOW`. Walls and floor hide nobody (a person
outside the room is a warning of :mod:`scenarios.authoring.checks` instead).

The camera follows the rig, on a platform if the scenario has one (:class:`sim.indoor.platform.RigMotion`,
jitter included). Times are the frame times ``k / fps`` of the renderers (:func:`sim.indoor.frames.frame_times`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import cv2
import numpy as np

from scenarios.authoring.bodies import PersonTrack, occluder_distance, occluder_points
from sensors.rig import CameraSpec, Rig
from sim.indoor.config import IndoorScenario
from sim.indoor.frames import frame_times
from sim.indoor.platform import RigMotion

FULL_OCCLUSION_BELOW = 0.10
"""Visible fraction under which a person counts as fully occluded (the value of
:data:`sim.indoor.camera_base.FULL_OCCLUSION_BELOW`, repeated so the preview need not load PyBullet;
a test checks they agree)."""
PARTIAL_OCCLUSION_BELOW = 0.95
"""Visible fraction under which a person counts as partly occluded (as :data:`sim.indoor.camera_base.PARTIAL_OCCLUSION_BELOW`)."""
PREVIEW_SCALE = 0.5
"""Resolution of the visibility pass as a share of the camera's."""
MAX_WIDTH_PX = 320
"""Widest visibility image (px); a wider camera is scaled down further."""
MAX_FPS = 30.0
"""Frame rate of the visibility pass at most (Hz): 1/30 s resolves an occlusion's start to well under 0.1 s."""
NEAR_M = 0.05
"""Points nearer the image plane than this (m) are dropped from an outline."""
SHIFT = 4
"""Sub-pixel bits of the polygon fill."""


@dataclass
class CameraTimeline:
    """One camera's view over time: ``t`` (T,) s; per person id ``fraction`` (T,) visible fraction 0..1 and
    ``in_view`` (T,) bool (some of its outline inside the image); ``size_px`` the pass's image size."""

    camera: str
    t: np.ndarray
    fraction: dict = field(default_factory=dict)
    in_view: dict = field(default_factory=dict)
    size_px: tuple = (0, 0)

    def level(self, pid: str) -> np.ndarray:
        """Per time ``"none"``, ``"partial"``, ``"full"`` or ``"out_of_view"`` (as the rendered truth's ``occlusion``)."""
        f, v = self.fraction[pid], self.in_view[pid]
        out = np.where(f < FULL_OCCLUSION_BELOW, "full", np.where(f < PARTIAL_OCCLUSION_BELOW, "partial", "none"))
        return np.where(v, out, "out_of_view")

    def intervals(self, pid: str, level: str = "full") -> list[tuple[float, float]]:
        """``[(start_s, end_s), ...]`` of the runs of frames at ``level``; ``end_s`` is the first frame after
        the run (or the last frame time plus one frame period)."""
        return runs(self.t, self.level(pid) == level)


def runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Intervals ``(start, end)`` (s) of the ``True`` runs of ``mask`` over the sample times ``t``."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    edges = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(float(t[a]), float(t[b]) if b < len(t) else float(t[-1] + dt)) for a, b in zip(starts, ends)]


def pass_size(spec: CameraSpec) -> tuple[float, int, int]:
    """``(scale, width, height)`` of the visibility pass for a camera."""
    scale = min(PREVIEW_SCALE, MAX_WIDTH_PX / spec.width)
    return scale, max(1, round(spec.width * scale)), max(1, round(spec.height * scale))


def camera_times(scenario: IndoorScenario, spec: CameraSpec) -> np.ndarray:
    """The pass's sample times (s): the camera's frame times, thinned to at most :data:`MAX_FPS`."""
    fps = float(spec.params.get("fps", 30.0))
    return frame_times(scenario.scenario.duration_s, min(fps, MAX_FPS))


def world_to_optical(rig: Rig, motion: RigMotion, spec: CameraSpec, t: np.ndarray) -> np.ndarray:
    """``(T, 4, 4)`` world -> optical transforms of the camera at the times ``t`` (s)."""
    ext = spec.extrinsics
    if not motion.moving:
        m = np.linalg.inv(rig.pose.compose(ext).matrix)
        return np.broadcast_to(m, (len(t), 4, 4))
    return np.stack([np.linalg.inv(motion.rig_pose(float(tt)).compose(ext).matrix) for tt in t])


def _project(points: np.ndarray, m: np.ndarray, spec: CameraSpec, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (of the scaled image) and depths of world points ``(T, K, 3)`` under ``m`` (T, 4, 4)."""
    k = spec.intrinsics
    pc = np.einsum("tij,tkj->tki", m[:, :3, :3], points) + m[:, None, :3, 3]
    z = pc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (k.fx * pc[..., 0] / z + k.cx + 0.5) * scale - 0.5
        v = (k.fy * pc[..., 1] / z + k.cy + 0.5) * scale - 0.5
    return np.stack([u, v], axis=-1), z


def _fill(img: np.ndarray, uv: np.ndarray, z: np.ndarray, value: int) -> None:
    """Paint the convex hull of the points in front of the camera with ``value``."""
    pts = uv[z > NEAR_M]
    if len(pts) < 3:
        return
    hull = cv2.convexHull(np.clip(pts, -1e5, 1e5).astype(np.float32))
    cv2.fillConvexPoly(img, np.round(hull.reshape(-1, 2) * (1 << SHIFT)).astype(np.int32), int(value),
                       lineType=cv2.LINE_8, shift=SHIFT)


def _boxes(parts, w: int, h: int) -> np.ndarray:
    """``(T, 4)`` pixel bounds ``(u0, v0, u1, v1)`` of an object's points in front of the camera, clipped to the
    image; an empty box (``u0 > u1``) when none of it can show."""
    uv = np.concatenate([p[0] for p in parts], axis=1)
    ok = np.concatenate([p[1] for p in parts], axis=1) > NEAR_M
    u = np.where(ok, uv[..., 0], np.nan)
    v = np.where(ok, uv[..., 1], np.nan)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an object wholly behind the camera: all NaN
        box = np.stack([np.nanmin(u, axis=1), np.nanmin(v, axis=1), np.nanmax(u, axis=1), np.nanmax(v, axis=1)], axis=1)
    box = np.nan_to_num(box, nan=-1.0)
    box[:, :2] = np.maximum(box[:, :2], -1.0)
    box[:, 2] = np.minimum(box[:, 2], w)
    box[:, 3] = np.minimum(box[:, 3], h)
    empty = (box[:, 2] < 0) | (box[:, 3] < 0) | (box[:, 0] > w) | (box[:, 1] > h) | ~ok.any(axis=1)
    box[empty] = (1.0, 1.0, 0.0, 0.0)
    return box


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(a[0] <= a[2] and b[0] <= b[2] and a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3])


def visibility_timeline(scenario: IndoorScenario, rig: Rig, spec: CameraSpec, tracks: list[PersonTrack],
                        seed: int | None = None) -> CameraTimeline:
    """The visible fraction of every person of ``tracks`` (sampled at :func:`camera_times`) in camera ``spec``.

    Objects whose outline cannot reach the image are skipped, and a person's outline is painted alone (for
    its full silhouette) only when a nearer object's box overlaps its box: otherwise all of it is visible."""
    t = tracks[0].t if tracks else camera_times(scenario, spec)
    scale, w, h = pass_size(spec)
    motion = RigMotion(rig, scenario.platform, scenario.scenario.seed if seed is None else seed)
    m = world_to_optical(rig, motion, spec, t)
    cam_xy = np.linalg.inv(m)[:, :2, 3]
    objects = [[_project(p, m, spec, scale) for p in tr.parts] for tr in tracks]
    objects += [[_project(np.broadcast_to(occluder_points(o), (len(t),) + occluder_points(o).shape), m, spec, scale)]
                for o in scenario.occluder]
    boxes = [_boxes(parts, w, h) for parts in objects]
    n = len(tracks)
    visible = np.zeros((len(t), n))
    full = np.zeros((len(t), n))
    labels = np.zeros((h, w), dtype=np.int32)
    alone = np.zeros((h, w), dtype=np.uint8)
    for k in range(len(t)):
        labels[:] = 0
        dist = [(float(np.hypot(*(tr.xy[k] - cam_xy[k]))), i) for i, tr in enumerate(tracks)]
        dist += [(occluder_distance(o, cam_xy[k]), n + j) for j, o in enumerate(scenario.occluder)]
        order = [i for _, i in sorted(dist, reverse=True) if boxes[i][k, 0] <= boxes[i][k, 2]]  # farthest first
        for i in order:
            for uv, z in objects[i]:
                _fill(labels, uv[k], z[k], i + 1)
        counts = np.bincount(labels.ravel(), minlength=len(objects) + 1)[1:]
        visible[k] = counts[:n]
        for pos, i in enumerate(order):
            if i >= n:
                continue
            if not any(_overlap(boxes[i][k], boxes[j][k]) for j in order[pos + 1:]):
                full[k, i] = counts[i]
                continue
            alone[:] = 0
            for uv, z in objects[i]:
                _fill(alone, uv[k], z[k], 1)
            full[k, i] = np.count_nonzero(alone)
    frac = np.where(full > 0, np.minimum(visible / np.maximum(full, 1), 1.0), 0.0)
    out = CameraTimeline(spec.name, t, size_px=(w, h))
    for i, tr in enumerate(tracks):
        out.fraction[tr.id] = frac[:, i]
        out.in_view[tr.id] = full[:, i] > 0
    return out
