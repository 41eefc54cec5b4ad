"""A tiny numpy RGB-D scene for unit tests and benchmarks (no simulator).

A static Kinect-v2-like camera (512x424, 70.6 x 60 deg) at ``camera_height_m``
above a flat floor, looking horizontally; a back wall at ``wall_z_m``; people
are fronto-parallel boxes (two colours: shirt above, trousers below) moving on
straight lines in the camera's x-z plane; the nearest surface wins. Depth gets
Gaussian noise growing with z^2 and is quantised to 1 mm. Ground truth per
frame and object: the full image box, the visible box, the visible fraction
and the x-z position, as the simulator's :class:`sensors.ImageTruth`.

Coordinates: camera optical frame (x right, y down, z forward), metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sensors.records import CameraIntrinsics, GroundTruth, ImageTruth, Pose, RGBDFrame

KINECT = CameraIntrinsics.from_fov(512, 424, math.radians(70.6), math.radians(60.0))


@dataclass(frozen=True)
class SynthPerson:
    """A box person: centre ``x0, z0`` (m) at t=0, velocity ``vx, vz`` (m/s), size (m), colours (RGB 0..255)."""

    object_id: str
    x0: float
    z0: float
    vx: float = 0.0
    vz: float = 0.0
    width_m: float = 0.45
    height_m: float = 1.7
    shirt: tuple = (200, 40, 40)
    trousers: tuple = (40, 40, 120)
    t_start: float = 0.0
    t_stop: float = 1e9

    def xz(self, t):
        tt = min(max(t, self.t_start), self.t_stop) - self.t_start
        return self.x0 + self.vx * tt, self.z0 + self.vz * tt


def render_scene(people: list[SynthPerson], n_frames: int, *, fps: float = 30.0, rng: np.random.Generator | None = None,
                 intrinsics: CameraIntrinsics = KINECT, camera_height_m: float = 0.8, wall_z_m: float = 4.3,
                 depth_noise_k: float = 0.0015, light_scale=None) -> tuple[list[RGBDFrame], list[list[GroundTruth]]]:
    """Render ``n_frames`` frames; returns ``(frames, truth)``, ``truth[i]`` one GroundTruth per person.

    ``light_scale(i) -> float`` optionally scales the colour image of frame ``i`` (lighting change).
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    K = intrinsics
    W, H = K.width, K.height
    u = (np.arange(W, dtype=np.float32) - K.cx) / K.fx
    v = (np.arange(H, dtype=np.float32) - K.cy) / K.fy
    rx = np.broadcast_to(u[None, :], (H, W))
    ry = np.broadcast_to(v[:, None], (H, W))
    # floor (y = +h) and wall
    with np.errstate(divide="ignore"):
        z_floor = np.where(ry > 1e-6, camera_height_m / np.maximum(ry, 1e-6), np.inf)
    z_bg = np.minimum(z_floor, wall_z_m).astype(np.float32)
    floor_col = np.array([120, 110, 100], np.float32)
    wall_col = np.array([170, 170, 160], np.float32)
    bg_col = np.where((z_floor < wall_z_m)[..., None], floor_col, wall_col)
    tex = rng.normal(0, 6, (H, W, 1)).astype(np.float32)
    frames, truth = [], []
    for i in range(n_frames):
        t = i / fps
        depth = z_bg.copy()
        col = bg_col.copy()
        owner = np.full((H, W), -1, np.int16)
        boxes = []
        order = sorted(range(len(people)), key=lambda k: -people[k].xz(t)[1])  # far to near
        for k in order:
            p = people[k]
            x, z = p.xz(t)
            x0, x1 = x - p.width_m / 2, x + p.width_m / 2
            y0, y1 = camera_height_m - p.height_m, camera_height_m
            u0, u1 = K.fx * x0 / z + K.cx, K.fx * x1 / z + K.cx
            v0, v1 = K.fy * y0 / z + K.cy, K.fy * y1 / z + K.cy
            boxes.append((u0, v0, u1, v1))
            X, Y = rx * z, ry * z
            hit = (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1) & (z < depth)
            depth[hit] = z
            owner[hit] = k
            ymid = y0 + 0.45 * p.height_m
            shirt = hit & (Y < ymid)
            col[shirt] = p.shirt
            col[hit & ~shirt] = p.trousers
        img = col + tex
        if light_scale is not None:
            img = img * float(light_scale(i))
        img = np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8)
        noisy = depth + rng.normal(0, 1, depth.shape).astype(np.float32) * depth_noise_k * depth * depth
        noisy = np.round(noisy * 1000) / 1000
        noisy[(depth < 0.5) | (depth > 4.5)] = 0.0
        frames.append(RGBDFrame(t=t, sensor="kinect", color=img, depth_m=noisy.astype(np.float32), intrinsics=K,
                                extrinsics=Pose()))
        truth.append([_truth(p, t, boxes[order.index(k)], owner == k, W, H) for k, p in enumerate(people)])
    return frames, truth


def _truth(p: SynthPerson, t: float, box, mine: np.ndarray, W: int, H: int) -> GroundTruth:
    """Ground truth of person ``p`` at ``t`` (s): ``box`` its full image box (px), ``mine`` its visible pixels."""
    x, z = p.xz(t)
    u0, v0, u1, v1 = box
    cu0, cv0, cu1, cv1 = max(u0, 0), max(v0, 0), min(u1, W - 1), min(v1, H - 1)
    area = max(cu1 - cu0, 0) * max(cv1 - cv0, 0)
    n_vis = int(mine.sum())
    frac = float(min(1.0, n_vis / area)) if area > 0 else 0.0
    if n_vis:
        ys, xs = np.nonzero(mine)
        vis = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
    else:
        vis = None
    return GroundTruth(t=t, object_id=p.object_id, cls="person", position_m=(x, z, 0.0), heading_rad=0.0,
                       velocity_mps=(p.vx, p.vz, 0.0), size_m=(p.width_m, p.width_m, p.height_m),
                       image=ImageTruth(camera="kinect", box_xyxy=(float(cu0), float(cv0), float(cu1), float(cv1)),
                                        visible_box_xyxy=vis, visible_fraction=frac, xz_m=(x, z)))


def occlusion_sequence(n_frames: int = 60, *, rng=None, same_colour: bool = False):
    """The test sequence: the target walks left to right at 2.5 m, an occluder walks right to left at 1.6 m.

    The target is fully hidden for a few frames in the middle. Returns ``(frames, truth)``.
    """
    occ_col = ((200, 40, 40), (40, 40, 120)) if same_colour else ((40, 160, 60), (90, 70, 40))
    people = [
        SynthPerson("target", x0=-0.9, z0=2.5, vx=0.9, vz=0.0),
        SynthPerson("occluder", x0=0.7, z0=1.6, vx=-0.6, vz=0.0, shirt=occ_col[0], trousers=occ_col[1]),
    ]
    return render_scene(people, n_frames, rng=rng)
