"""Benchmark of section 4's HOG + linear SVM vehicle detector on 640x480 camera frames.

The frames are the radar-vision experiment's: its four highway scene types rendered by its scene simulator
(``make_simulator(render=True)``), the detector the shipped model (``config.HOG_MODEL``, which the
experiment's HOG run trains with seed 0). The detector runs as ``detect`` (sparse HOG over the pixels with a
gradient) and, in the same run on the same frames, as the per-level OpenCV computation it replaced
(``score_windows_reference``); the ratio is the reference's time over the detector's. Best of several
rounds (the machines are shared: the best round is the least disturbed one). A frame of uniform noise --
a gradient at every pixel, the detector's worst case -- is timed too and reported in the note.
"""

from __future__ import annotations

import time

import numpy as np

TARGET_S = 0.05
"""Seconds per 640x480 frame (issue 13)."""
SCENE_SEED = 13
"""Seed of the benchmark's scene generator (its own stream, not one of the experiment's)."""


def _frames(n: int) -> list[np.ndarray]:
    """``n`` rendered 640x480 RGB frames, the experiment's scene types in turn."""
    from scenarios.experiments.radar_vision.harness import make_simulator, scene_type_cycle

    sim = make_simulator(np.random.default_rng([SCENE_SEED, 40]), render=True)
    try:
        return [sim.next_scene(st).image for st in scene_type_cycle(n)]
    finally:
        sim.close()


def _seconds_per_frame(fn, frames, rounds: int, warm_up: bool = True) -> tuple[float, list]:
    """Best over ``rounds`` of the mean seconds ``fn(frame)`` takes over ``frames``, and the last round's results."""
    if warm_up:
        fn(frames[0])
    best, out = float("inf"), []
    for _ in range(rounds):
        t0 = time.perf_counter()
        out = [fn(f) for f in frames]
        best = min(best, (time.perf_counter() - t0) / len(frames))
    return best, out


def _boxes(dets) -> np.ndarray:
    return np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4)


def hog_detect_frame(n_frames: int = 4, rounds: int = 5, reference_rounds: int = 2) -> dict:
    """Seconds per 640x480 frame of ``HOGVehicleDetector.detect`` (pyramid, SVM scores, NMS)."""
    from algorithms.detection.hog import HOGVehicleDetector
    from scenarios.experiments.radar_vision.config import HOG_MODEL

    det = HOGVehicleDetector.load(HOG_MODEL)
    frames = _frames(n_frames)

    def reference(img):
        return det.detections_from_scores(*det.score_windows_reference(img), img.shape[:2])

    sec, fast = _seconds_per_frame(det.detect, frames, rounds)
    sec_ref, ref = _seconds_per_frame(reference, frames, reference_rounds)
    agree = all(np.allclose(_boxes(a), _boxes(b)) for a, b in zip(fast, ref))
    noise = [np.random.default_rng(0).integers(0, 256, frames[0].shape, dtype=np.uint8)]
    sec_noise, _ = _seconds_per_frame(det.detect, noise, 1, warm_up=False)
    h, w = frames[0].shape[:2]
    return {
        "value": float(sec),
        "unit": "s per frame",
        "target": f"<= {TARGET_S:g}",
        "meets_target": bool(sec <= TARGET_S),
        "ratio": float(sec_ref / sec),
        "reference_s_per_frame": float(sec_ref),
        "noise_frame_s": float(sec_noise),
        "detections_agree": bool(agree),
        "note": (f"ratio = per-level OpenCV reference's {sec_ref:.3f} s / detector's, same {n_frames} rendered "
                 f"{w}x{h} frames, same run; detections {'identical' if agree else 'DIFFER'}; a uniform-noise "
                 f"frame (every pixel a gradient): {sec_noise:.3f} s"),
    }


BENCHMARKS = {"hog_detect_frame": hog_detect_frame}
