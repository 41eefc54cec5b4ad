"""``xz_tracker_frame``: frames per second of the §3 x-z tracker at 512x424 on one core.

The frames are the numpy synthetic RGB-D scene of :mod:`sim.synthetic.xz_scene`
(a Kinect-v2-sized 512x424 frame, a floor, a back wall, a target walking
behind a nearer occluder: partial, full occlusion and reappearance), rendered
before the clock starts, so only the tracker is timed. OpenCV is limited to
one thread for the run. Ratio = frames/s / 30 Hz (the Kinect's frame rate):
above 1 the tracker keeps up with the sensor in real time.
"""

from __future__ import annotations

import time

import numpy as np

TARGET_FPS = 30.0


def xz_tracker_frame(n_frames: int = 90, repeats: int = 3) -> dict:
    from sim.indoor.frames import opencv_threads
    from sim.synthetic.xz_scene import occlusion_sequence
    from algorithms.tracking.xz import XZTracker

    frames, truth = occlusion_sequence(n_frames, rng=np.random.default_rng(0))
    box0 = truth[0][0].image.box_xyxy
    with opencv_threads(1):
        best = float("inf")
        for r in range(repeats):
            tr = XZTracker(seed=r).init(frames[0], box0)
            t0 = time.perf_counter()
            for f in frames[1:]:
                tr.update(f)
            best = min(best, time.perf_counter() - t0)
    fps = (len(frames) - 1) / best
    return {
        "value": fps,
        "unit": "frames/s",
        "target": f">= {TARGET_FPS:g}",
        "meets_target": fps >= TARGET_FPS,
        "ratio": fps / TARGET_FPS,
        "note": f"512x424 RGB-D, {len(frames) - 1} frames with an occlusion, best of {repeats}, 1 OpenCV thread; "
                "ratio = fps / 30 Hz (real time for a Kinect)",
    }


BENCHMARKS = {"xz_tracker_frame": xz_tracker_frame}
