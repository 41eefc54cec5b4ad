"""Frame timing, per-frame seeding and the worker-process renderer cache shared by the camera scenes.

Both the RGB-D scenes (:mod:`sim.indoor.rgbd`) and the colour-camera scenes
(:mod:`sim.indoor.rgb`) render frames ``t_k = k / fps`` (s, every ``k`` with
``t_k < duration_s``) in chunks, possibly in worker processes; frame ``k``'s
noise comes from ``default_rng(SeedSequence([seed, k]))`` so the output does
not depend on how the frames are split between processes. Building a
PyBullet scene costs more than rendering a chunk, so a worker keeps its last
renderer (:func:`cached_renderer`) until the job changes.
"""

from __future__ import annotations

import contextlib
import json
from typing import Callable, Iterator

import numpy as np


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Frame times (s): ``k / fps`` for every ``k`` with ``k / fps < duration_s``."""
    n = int(np.ceil(duration_s * fps - 1e-9))
    return np.arange(n) / fps


def frame_rng(seed: int, index: int) -> np.random.Generator:
    """Frame ``index``'s own generator for run ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))


def select_frames(times: np.ndarray, frames) -> list[tuple[int, float]]:
    """``(index, t)`` of all frames (``frames=None``), the first ``frames`` (an int) or the listed indices."""
    if frames is None:
        idx = range(len(times))
    elif isinstance(frames, int):
        idx = range(min(frames, len(times)))
    else:
        idx = [int(i) for i in frames if 0 <= int(i) < len(times)]
    return [(i, float(times[i])) for i in idx]


_WORKER_RENDERER: dict = {}
"""In a worker process: the one renderer it keeps between chunks of the same job."""


def job_key(factory: Callable, scenario, rig, *rest) -> tuple:
    """What identifies a renderer: its class, the scenario, the rig and the other constructor arguments."""
    return (f"{factory.__module__}.{factory.__qualname__}", scenario.model_dump_json(), rig.model_dump_json(),
            *(json.dumps(r, sort_keys=True, default=str) for r in rest))


@contextlib.contextmanager
def cached_renderer(factory: Callable, args: tuple, key: tuple, items, cache: bool) -> Iterator:
    """``factory(*args)`` planned for the ``(index, t)`` frames ``items``: a fresh one, closed on exit
    (``cache=False``), or the worker process's cached one, rebuilt only when ``key`` changes; OpenCV runs
    single-threaded meanwhile (:func:`opencv_threads`)."""
    with opencv_threads(1):
        if not cache:
            r = factory(*args)
        else:
            if _WORKER_RENDERER.get("key") != key:
                if "r" in _WORKER_RENDERER:
                    _WORKER_RENDERER["r"].close()
                _WORKER_RENDERER.update(key=key, r=factory(*args))
            r = _WORKER_RENDERER["r"]
        try:
            r.plan([t for _, t in items])
            yield r
        finally:
            if not cache:
                r.close()


@contextlib.contextmanager
def opencv_threads(n: int) -> Iterator[None]:
    """OpenCV's native thread pool at ``n`` threads inside the block, as it was after it. A chunk of frames is
    one worker's task, and each worker is given one core: OpenCV's own pool (one thread per core by default)
    would run the frames' colour conversions on the cores the other workers are using -- on two busy cores
    it took 2-3 % of the CPU time a dataset worker spent. The results do not depend on the thread count."""
    import cv2

    before = cv2.getNumThreads()
    cv2.setNumThreads(int(n))
    try:
        yield
    finally:
        cv2.setNumThreads(before)
