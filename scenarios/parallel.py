"""The one process pool of depthfusion: :func:`parallel_map`.

Dataset generation, experiments and sweeps all fan work out through this
function, so there is one policy for worker processes:

* **Start method: ``fork``** (``spawn`` where the platform has no ``fork``).
  Workers inherit the modules this process has already imported -- numpy,
  PyBullet, the simulators -- so a pool starts in milliseconds; ``forkserver``
  and ``spawn`` import them again for every pool, which costs ~0.7 s per
  pool on the 2-core reference machine (a quarter of ``kinect_generate``'s
  48-frame run). What makes ``fork`` unsafe is another thread holding a lock
  at the moment of the fork. depthfusion starts no thread before a pool
  (tqdm's monitor thread is switched off below; numpy's BLAS threads are
  fork-aware); when the calling process does run other threads -- a Dask
  client, an application that embeds depthfusion -- the pool starts with
  ``forkserver`` instead, whose workers fork from a clean single-threaded
  server. Either way the function and its arguments must be picklable
  (module-level functions).
* **Determinism**: every task must draw its randomness from its own
  arguments (a seed per task), so results never depend on ``workers`` or on
  completion order; results come back in the order of ``items``.
* **Failure**: the first task that raises cancels the rest and the
  exception propagates unchanged (an ``InputError`` stays one line).

``workers <= 1`` runs everything in this process, with the same progress bar.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import threading
from typing import Callable, Iterable, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")

PRELOAD = ("numpy", "scipy.signal", "sensors", "sim.indoor.rgbd", "sim.indoor.rgb", "sim.indoor.simulation")
"""Modules the forkserver (the multi-threaded case) imports once, before it forks any worker."""


def quiet_threads() -> None:
    """Switch off tqdm's monitor thread (it only nudges stalled bars), so that progress bars open around a
    pool do not make the process multi-threaded when the pool forks."""
    import tqdm

    tqdm.tqdm.monitor_interval = 0


quiet_threads()


def default_workers() -> int:
    """One worker per core."""
    return max(1, os.cpu_count() or 1)


def mp_context():
    """The multiprocessing context of the next pool (see the module docstring)."""
    methods = mp.get_all_start_methods()
    if "fork" not in methods:  # pragma: no cover - Windows
        return mp.get_context("spawn")
    if threading.active_count() > 1 and "forkserver" in methods:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return mp.get_context("fork")


def _call(fn, item):
    return fn(*item)


def parallel_map(fn: Callable[..., R], items: Iterable[Sequence], *, workers: int = 1, progress: bool = False,
                 desc: str | None = None, unit: str = "task", weights: Sequence[int] | None = None,
                 on_result: Callable[[int, R], None] | None = None) -> list[R]:
    """``[fn(*item) for item in items]``, in up to ``workers`` processes.

    ``items`` are argument tuples; ``weights`` (one per item, default 1) is how
    far each finished item moves the progress bar (e.g. the frames of a chunk);
    ``on_result(index, result)`` is called as each item finishes (in completion
    order), e.g. to check the first result early -- an exception it raises
    cancels the rest like a failing task.
    """
    from tqdm import tqdm

    items = [tuple(i) for i in items]
    weights = [1] * len(items) if weights is None else [int(w) for w in weights]
    if len(weights) != len(items):
        raise ValueError(f"{len(weights)} weights for {len(items)} items")
    bar = tqdm(total=sum(weights), desc=desc, unit=unit, disable=not progress, leave=False, dynamic_ncols=True)
    try:
        if workers <= 1:
            out = []
            for k, (item, w) in enumerate(zip(items, weights)):
                out.append(fn(*item))
                if on_result is not None:
                    on_result(k, out[-1])
                bar.update(w)
            return out
        results: list = [None] * len(items)
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=mp_context()) as ex:
            futs = {ex.submit(_call, fn, item): k for k, item in enumerate(items)}
            try:
                for fu in cf.as_completed(futs):
                    k = futs[fu]
                    results[k] = fu.result()
                    if on_result is not None:
                        on_result(k, results[k])
                    bar.update(weights[k])
            except BaseException:
                for fu in futs:
                    fu.cancel()
                raise
        return results
    finally:
        bar.close()
