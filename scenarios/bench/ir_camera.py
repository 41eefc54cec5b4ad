"""``ir_camera_tracker_frame``: frames per second of the section 2.5 fused IR-camera tracker on one core.

The inputs are synthetic and made before the clock starts: the shipped section 2.5 rig
(``scenarios/rigs/sec2_5.toml``: 5 IR sensors, a 640x480 camera), 640x480 colour frames at 30 Hz of a
textured background with a striped box "person" walking a zig-zag at about 3 m and a differently dressed
one crossing in front of it (so the lost-state search and a restart are timed too), and 10 Hz readings of
the 5 IR sensors ray-cast against the two people (2 cm noise). Only ``update`` is timed, with OpenCV on one
thread. Ratio = frames/s / 30 Hz (the camera's rate): above 1 the tracker keeps up in real time.
"""

from __future__ import annotations

import time

import numpy as np

TARGET_FPS = 30.0
IR_HZ = 10.0
FPS = 30.0
IR_HZ = 10.0


def _path(t: np.ndarray, rows) -> np.ndarray:
    rows = np.asarray(rows, dtype=float)
    return np.column_stack([np.interp(t, rows[:, 0], rows[:, 1]), np.interp(t, rows[:, 0], rows[:, 2])])


def _people(t: np.ndarray) -> list[tuple[np.ndarray, tuple, tuple]]:
    """``(positions (T, 2) (x_right, y_forward) m, shirt RGB, trousers RGB)`` of the target and the crosser."""
    target = _path(t, [(0.0, -0.3, 3.0), (1.5, 0.2, 3.0), (3.0, -0.4, 2.8), (4.5, 0.2, 3.0), (6.0, -0.2, 3.2)])
    crosser = _path(t, [(0.0, -2.5, 1.8), (5.0, 2.5, 1.8), (6.0, 3.5, 1.8)])
    return [(target, (200, 40, 40), (30, 40, 120)), (crosser, (40, 160, 60), (120, 120, 120))]


def _box(cam, xy, radius=0.22, height=1.7):
    from algorithms.geometry.ir_projection import project_pinhole, rig_to_optical

    x, y = xy
    pts = np.array([[x - radius, y, 0.0], [x + radius, y, height]])
    (u0, v0), (u1, v1) = project_pinhole(rig_to_optical(pts, cam.extrinsics), cam.intrinsics)
    return min(u0, u1), min(v0, v1), max(u0, u1), max(v0, v1)


def _render(cam, people, k: int, bg: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    img = bg.copy()
    for pos, shirt, trousers in sorted(people, key=lambda p: -p[0][k, 1]):
        x0, y0, x1, y1 = (int(round(v)) for v in _box(cam, pos[k]))
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, cam.width), min(y1, cam.height)
        if x1 > x0 and y1 > y0:
            rel = (np.arange(y0, y1) - y0) / (y1 - y0)
            rows = np.where((rel < 0.5)[:, None], np.array(shirt), np.array(trousers)) * \
                np.where((rel * 14) % 1 < 0.5, 0.6, 1.0)[:, None]
            img[y0:y1, x0:x1] = rows[:, None, :]
    return np.clip(img + rng.normal(0, 4, img.shape), 0, 255).astype(np.uint8)


def _readings(rig, people, times: np.ndarray, rng: np.random.Generator):
    from sensors.records import IRReading

    out = []
    for k in range(int(FPS / IR_HZ), len(times), int(FPS / IR_HZ)):      # every third frame: 10 Hz
        for s in rig.ir_sensor:
            p, d = np.array(s.position_m[:2]), np.array(s.direction[:2])
            best = 6.5
            for pos, _, _ in people:
                b = d @ (p - pos[k])
                disc = b * b - (np.sum((p - pos[k]) ** 2) - 0.22 ** 2)
                if disc >= 0 and -b - np.sqrt(disc) > 0:
                    best = min(best, -b - np.sqrt(disc) + rng.normal(0, 0.02))
            out.append(IRReading(float(times[k]), s.name, float(best)))
    return out


def synthetic_inputs(n_frames: int = 180, seed: int = 0):
    """``(rig, frames, per-frame readings, initial box, initial point)`` of the benchmark's sequence."""
    from scenarios import load_rig
    from sensors.records import CameraFrame

    rig = load_rig("sec2_5")
    cam = next(c for c in rig.camera if c.name == "c920")
    rng = np.random.default_rng(seed)
    blocks = rng.integers(60, 200, (cam.height // 16 + 1, cam.width // 16 + 1, 3))
    bg = np.repeat(np.repeat(blocks, 16, axis=0), 16, axis=1)[:cam.height, :cam.width].astype(float)
    times = np.round(np.arange(n_frames) / FPS, 6)
    people = _people(times)
    frames = [CameraFrame(float(t), cam.name, _render(cam, people, k, bg, rng), cam.intrinsics, cam.extrinsics)
              for k, t in enumerate(times)]
    readings = _readings(rig, people, times, rng)
    per_frame = [[r for r in readings if prev < r.t <= t] for prev, t in zip(times[:-1], times[1:])]
    return rig, frames, per_frame, _box(cam, people[0][0][0]), tuple(people[0][0][0])


def ir_camera_tracker_frame(n_frames: int = 180, repeats: int = 3) -> dict:
    from sim.indoor.frames import opencv_threads
    from algorithms.tracking.ir_camera import IRCameraTracker

    rig, frames, readings, box, point = synthetic_inputs(n_frames)
    with opencv_threads(1):
        best, modes = float("inf"), []
        for r in range(repeats):
            tr = IRCameraTracker(rig, "c920", seed=r).init(frames[0], box, point)
            t0 = time.perf_counter()
            modes = [tr.update(f, ir).mode for f, ir in zip(frames[1:], readings)]
            best = min(best, time.perf_counter() - t0)
    fps = (len(frames) - 1) / best
    share = {m: modes.count(m) for m in sorted(set(modes))}
    return {
        "value": fps,
        "unit": "frames/s",
        "target": f">= {TARGET_FPS:g}",
        "meets_target": fps >= TARGET_FPS,
        "ratio": fps / TARGET_FPS,
        "note": f"640x480 colour + 5 IR sensors at 10 Hz, {len(frames) - 1} frames with an occlusion (modes {share}), "
                f"best of {repeats}, 1 OpenCV thread; ratio = fps / 30 Hz (the camera's real time)",
    }


BENCHMARKS = {"ir_camera_tracker_frame": ir_camera_tracker_frame}
