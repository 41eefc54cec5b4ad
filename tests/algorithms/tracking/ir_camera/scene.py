"""A numpy scene for the section 2.5 tracker tests: a textured background, box "people" walking on the floor
(piecewise-linear paths, so turns are sudden), drawn far to near (a nearer person occludes), colour frames
through the rig's camera, and IR readings ray-cast from the rig's sensor poses with noise and drop-outs.

Rig frame: x right, y forward, z up (m); the platform is static, so the world is the rig frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from algorithms.geometry.ir_projection import project_pinhole, rig_to_optical
from sensors.records import CameraFrame, IRReading
from sensors.rig import Rig

NO_RETURN_M = 6.5
"""What a sensor reports when nothing is in its beam: a range outside the valid 1-5.5 m."""


def make_rig(camera_behind_m: float = 0.5) -> Rig:
    """Section 2.5's rig: three forward IR sensors 18 cm apart, two turned +-70 deg, 0.7315 m up; a 640x480
    camera 42 cm above them and ``camera_behind_m`` behind."""
    z = 0.7315
    ir = [("ir_left70", -0.18, 70.0), ("ir_left", -0.18, 0.0), ("ir_center", 0.0, 0.0), ("ir_right", 0.18, 0.0),
          ("ir_right70", 0.18, -70.0)]
    return Rig.from_dict({
        "name": "test-sec2.5",
        "ir_sensor": [{"name": n, "position_m": [x, 0.0, z], "yaw_deg": yaw} for n, x, yaw in ir],
        "camera": [{"name": "c920", "kind": "rgb", "position_m": [0.0, -camera_behind_m, z + 0.42],
                    "width": 640, "height": 480, "hfov_deg": 55.9, "vfov_deg": 43.3}],
    })


@dataclass(frozen=True)
class Walker:
    """A person: ``path`` rows (t s, x_right m, y_forward m), linear between rows; clothes RGB colours."""

    name: str
    path: tuple[tuple[float, float, float], ...]
    shirt: tuple[int, int, int] = (200, 40, 40)
    trousers: tuple[int, int, int] = (30, 40, 120)
    radius_m: float = 0.22
    height_m: float = 1.7

    def position(self, t: float) -> tuple[float, float]:
        p = np.asarray(self.path, dtype=float)
        return float(np.interp(t, p[:, 0], p[:, 1])), float(np.interp(t, p[:, 0], p[:, 2]))


def background(width: int = 640, height: int = 480, seed: int = 7) -> np.ndarray:
    """A textured background: random grey-green blocks with fine noise (uint8 RGB)."""
    rng = np.random.default_rng(seed)
    blocks = rng.integers(60, 200, (height // 16 + 1, width // 16 + 1, 3))
    img = np.repeat(np.repeat(blocks, 16, axis=0), 16, axis=1)[:height, :width]
    img = img * np.array([0.8, 1.0, 0.7]) + rng.normal(0, 12, (height, width, 3))
    return np.clip(img, 0, 255).astype(np.uint8)


def person_box(rig: Rig, walker: Walker, t: float) -> tuple[float, float, float, float] | None:
    """The person's full image box (px) at time ``t``: its upright bounding cylinder's extent."""
    cam = rig.camera[0]
    x, y = walker.position(t)
    r = walker.radius_m
    corners = np.array([[x - r, y, 0.0], [x + r, y, 0.0], [x - r, y, walker.height_m], [x + r, y, walker.height_m]])
    px = project_pinhole(rig_to_optical(corners, cam.extrinsics), cam.intrinsics)
    if not np.all(np.isfinite(px)):
        return None
    return float(px[:, 0].min()), float(px[:, 1].min()), float(px[:, 0].max()), float(px[:, 1].max())


def _draw(img: np.ndarray, box, walker: Walker) -> None:
    h, w = img.shape[:2]
    x0, y0, x1, y1 = box
    c0, c1 = int(max(0, math.floor(x0 + 0.5))), int(min(w, math.floor(x1 + 0.5)))
    r0, r1 = int(max(0, math.floor(y0 + 0.5))), int(min(h, math.floor(y1 + 0.5)))
    if c1 <= c0 or r1 <= r0:
        return
    rel = (np.arange(r0, r1) - y0) / max(y1 - y0, 1.0)                      # 0 at the head, 1 at the feet
    colors = np.where((rel < 0.5)[:, None], np.array(walker.shirt), np.array(walker.trousers)).astype(float)
    stripes = ((rel * 14) % 1.0 < 0.5) & (rel > 0.14) & (rel < 0.5)
    colors[stripes] *= 0.55
    colors[rel < 0.13] = (210, 170, 140)                                     # head
    patch = np.broadcast_to(colors[:, None, :], (r1 - r0, c1 - c0, 3)).copy()
    head = rel < 0.13
    mid = 0.5 * (x0 + x1)
    cols = np.arange(c0, c1)
    narrow = np.abs(cols - mid) > 0.3 * (x1 - x0)
    patch[np.ix_(head, narrow)] = img[r0:r1, c0:c1][np.ix_(head, narrow)]
    img[r0:r1, c0:c1] = patch


def render(rig: Rig, walkers, times, rng: np.random.Generator, noise: float = 4.0, target: str = "target"):
    """``(frames, boxes (T, 4) of the target, visible fraction (T,))``; NaN boxes when it is out of view."""
    cam = rig.camera[0]
    bg = background(cam.width, cam.height)
    frames, boxes, visible = [], [], []
    for t in times:
        img = bg.copy()
        placed = sorted(((w.position(t)[1], w, person_box(rig, w, t)) for w in walkers), key=lambda e: -e[0])
        for _, w, box in placed:
            if box is not None:
                _draw(img, box, w)
        img = np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8)
        frames.append(CameraFrame(float(t), cam.name, img, cam.intrinsics, cam.extrinsics))
        tbox = next(b for _, w, b in placed if w.name == target)
        boxes.append(tbox if tbox is not None else (np.nan,) * 4)
        visible.append(_visible_fraction(placed, target))
    return frames, np.array(boxes, dtype=float), np.array(visible)


def _visible_fraction(placed, target: str) -> float:
    depth, _, box = next(e for e in placed if e[1].name == target)
    if box is None:
        return 0.0
    hidden = 0.0
    for d, _, b in placed:
        if b is not None and d < depth:
            hidden = max(hidden, max(0.0, min(box[2], b[2]) - max(box[0], b[0])) / (box[2] - box[0]))
    return 1.0 - hidden


def ir_readings(rig: Rig, walkers, t_end: float, rng: np.random.Generator, *, rate_hz: float = 10.0,
                noise_m: float = 0.03, dropout: float = 0.1, t_start: float = 0.0) -> list[IRReading]:
    """Readings of every IR sensor at ``rate_hz``: the nearest person's range along the beam (a ray at the IR
    plane against each person's circle) plus N(0, ``noise_m``), :data:`NO_RETURN_M` when the beam hits nobody,
    and with probability ``dropout`` an invalid range (0.3 m or :data:`NO_RETURN_M`) instead."""
    out = []
    for t in np.arange(t_start + 1.0 / rate_hz, t_end + 1e-9, 1.0 / rate_hz):
        for s in rig.ir_sensor:
            pos, d = np.array(s.position_m[:2]), np.array(s.direction[:2])
            best = NO_RETURN_M
            for w in walkers:
                c = np.array(w.position(float(t)))
                b = d @ (pos - c)
                disc = b * b - (np.sum((pos - c) ** 2) - w.radius_m ** 2)
                if disc >= 0 and -b - math.sqrt(disc) > 0:
                    best = min(best, -b - math.sqrt(disc) + rng.normal(0, noise_m))
            if rng.random() < dropout:
                best = 0.3 if rng.random() < 0.5 else NO_RETURN_M
            out.append(IRReading(round(float(t), 6), s.name, float(best)))
    return out


def between(readings, t0: float, t1: float) -> list[IRReading]:
    """The readings with ``t0 < t <= t1``."""
    return [r for r in readings if t0 < r.t <= t1]


def run(tracker, frames, readings) -> list:
    """Feed ``frames[1:]`` with their readings to an initialised tracker; the states."""
    out, prev = [], frames[0].t
    for f in frames[1:]:
        out.append(tracker.update(f, between(readings, prev, f.t)))
        prev = f.t
    return out


def centre_errors(states, boxes: np.ndarray) -> np.ndarray:
    """``(T,)`` centre distance (px) between each state's box and the true box (NaN where either is missing)."""
    est = np.array([s.box_xyxy if s.box_xyxy is not None else (np.nan,) * 4 for s in states], dtype=float)
    ce = 0.5 * (est[:, :2] + est[:, 2:])
    ct = 0.5 * (boxes[:, :2] + boxes[:, 2:])
    return np.hypot(*(ce - ct).T)
