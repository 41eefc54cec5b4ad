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
  client, an application that embeds depthfusion, OpenCV's native pool --
  the pool starts with ``forkserver`` instead, whose workers fork from a clean single-threaded
  server. Either way the function and its arguments must be picklable
  (module-level functions).
* **Determinism**: every task must draw its randomness from its own
  arguments (a seed per task), so results never depend on ``workers`` or on
  completion order; results come back in the order of ``items``.
* **Failure**: the first task that raises cancels the rest and the
  exception propagates unchanged (an ``InputError`` stays one line). A
  worker *process* that dies (killed, out of memory) breaks the pool; with
  ``retries`` the unfinished tasks run again in a new pool, each at most
  ``retries`` more times, and the finished ones are kept.
* **No orphans**: a worker dies with the process that made its pool
  (Linux ``PR_SET_PDEATHSIG``, or a watchdog thread elsewhere), so killing a
  run -- even with SIGKILL -- leaves no worker computing for nobody; workers
  take SIGTERM's default action (exit) whatever the parent's handler is.

``workers <= 1`` runs everything in this process, with the same progress bar.
"""

from __future__ import annotations

import concurrent.futures as cf
import concurrent.futures.process  # noqa: F401  (so cf.process.BrokenProcessPool resolves even before a pool is made)
import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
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


def _fork_unsafe() -> bool:
    """Whether a fork now could copy a lock another thread holds: other Python threads run, or OpenCV is
    loaded -- its native thread pool (started by its first parallel call, invisible to ``threading``) is
    not fork-safe, and a forked worker that calls OpenCV then waits forever on the pool's copied lock."""
    return threading.active_count() > 1 or "cv2" in sys.modules


def mp_context(fresh: bool = False, preload: Sequence[str] = ()):
    """The multiprocessing context of the next pool (see the module docstring); ``fresh``: always the
    forkserver, whose workers fork from a server that has run nothing but imports (``PRELOAD`` and
    ``preload``)."""
    methods = mp.get_all_start_methods()
    if "fork" not in methods:  # pragma: no cover - Windows
        return mp.get_context("spawn")
    if (fresh or _fork_unsafe()) and "forkserver" in methods:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload([*PRELOAD, *preload])
        return ctx
    if fresh:  # pragma: no cover - a platform with fork but no forkserver
        return mp.get_context("spawn")
    return mp.get_context("fork")


def _call(fn, item):
    return fn(*item)


_PR_SET_PDEATHSIG = 1


def _worker_init(parent_pid: int) -> None:
    """In each worker: exit on SIGTERM, and die when the parent process does."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl")
    except (OSError, AttributeError):                          # not Linux: poll for the parent instead
        threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    if os.getppid() != parent_pid and os.getppid() == 1:       # the parent died before the signal was armed
        os._exit(1)


def _watch_parent(ppid: int) -> None:  # pragma: no cover - only where prctl is missing
    while os.getppid() == ppid:
        time.sleep(0.5)
    os._exit(1)


def parallel_map(fn: Callable[..., R], items: Iterable[Sequence], *, workers: int = 1, progress: bool = False,
                 desc: str | None = None, unit: str = "task", weights: Sequence[int] | None = None,
                 on_result: Callable[[int, R], None] | None = None, retries: int = 0, fresh: bool = False) -> list[R]:
    """``[fn(*item) for item in items]``, in up to ``workers`` processes.

    ``items`` are argument tuples; ``weights`` (one per item, default 1) is how
    far each finished item moves the progress bar (e.g. the frames of a chunk);
    ``on_result(index, result)`` is called as each item finishes (in completion
    order), e.g. to check the first result early or to save it -- an exception
    it raises cancels the rest like a failing task. ``retries``: how many more
    times an item may run after a worker process died under it (0: the pool's
    ``BrokenProcessPool`` propagates). ``fresh``: every item runs in a process of its own, forked from a
    server that has only imported modules -- even with ``workers=1`` -- for tasks whose libraries keep
    hidden state from one call to the next (OpenCV's MIL tracker gives a different track the second time it
    runs in a process, whatever ``cv2.setRNGSeed`` says), so that a result depends on its item alone, not
    on the worker count or on what ran before it.
    """
    from tqdm import tqdm

    items = [tuple(i) for i in items]
    weights = [1] * len(items) if weights is None else [int(w) for w in weights]
    if len(weights) != len(items):
        raise ValueError(f"{len(weights)} weights for {len(items)} items")
    bar = tqdm(total=sum(weights), desc=desc, unit=unit, disable=not progress, leave=False, dynamic_ncols=True)
    try:
        if workers <= 1 and not fresh:
            out = []
            for k, (item, w) in enumerate(zip(items, weights)):
                out.append(fn(*item))
                if on_result is not None:
                    on_result(k, out[-1])
                bar.update(w)
            return out
        results: list = [None] * len(items)
        todo = list(range(len(items)))
        runs = [0] * len(items)
        while todo:
            try:
                _pool_pass(fn, items, todo, results, max(1, workers), on_result, lambda k: bar.update(weights[k]),
                           fresh)
                todo = []
            except cf.process.BrokenProcessPool:
                todo = [k for k in todo if not _done(results, k)]
                for k in todo:
                    runs[k] += 1
                if not todo or max(runs[k] for k in todo) > retries:
                    raise
                print(f"depthfusion: a worker process died; running the {len(todo)} unfinished task(s) again "
                      f"(retry {max(runs[k] for k in todo)} of {retries})", file=sys.stderr, flush=True)
        return results
    finally:
        bar.close()


_PENDING = object()


def _done(results: list, k: int) -> bool:
    return results[k] is not _PENDING


def _pool_pass(fn, items, todo, results, workers, on_result, advance, fresh: bool = False) -> None:
    """Run the items ``todo`` in one pool; each finished result lands in ``results`` at once."""
    for k in todo:
        results[k] = _PENDING
    ctx = mp_context(fresh=True, preload=(fn.__module__,)) if fresh else mp_context()
    extra = {"max_tasks_per_child": 1} if fresh else {}
    with cf.ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx, initializer=_worker_init,
                                initargs=(os.getpid(),), **extra) as ex:
        futs = {ex.submit(_call, fn, items[k]): k for k in todo}
        try:
            for fu in cf.as_completed(futs):
                k = futs[fu]
                value = fu.result()
                results[k] = value
                if on_result is not None:
                    on_result(k, value)
                advance(k)
        except BaseException as exc:
            for fu in futs:
                fu.cancel()
            if isinstance(exc, KeyboardInterrupt):     # interrupted: stop the running tasks too
                for proc in list(getattr(ex, "_processes", {}).values()):
                    proc.terminate()
            raise


@contextlib.contextmanager
def local_cluster(workers: int):
    """A Dask ``LocalCluster`` of ``workers`` single-threaded worker processes on this machine, closed on exit.

    Four of Dask's defaults are undone. Its nannies write their pre-spawn environment into the process that
    starts them -- this one -- so every later subprocess (a benchmark's fresh interpreter, a worker pool)
    inherited it; the environment is put back as it was. And that environment's ``MALLOC_TRIM_THRESHOLD_``
    (65536, to hand memory back to the OS) switches off glibc's adaptive mmap threshold: every frame-sized
    array then costs a fresh mmap and its page faults, and generating RGB-D frames ran 2.5x slower with it
    (17 against 45 frames/s in one process); our workers go without it. And each worker's statistical profiler
    (a thread sampling the task's stack every 10 ms) is off: its profiles are only shown on the dashboard,
    which this cluster does not start, and with every core running a task the sampler takes its time from
    them. And the event loops' latency probe (``tick``, a warning when a loop was blocked for 3 s) wakes every
    second instead of every 20 ms: in this process, which runs the scheduler, it was 40 % of the CPU the
    cluster's bookkeeping took while a batch of datasets ran."""
    import dask
    from dask.distributed import LocalCluster

    saved = dict(os.environ)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                              "distributed.worker.profile.enabled": False,
                              "distributed.admin.tick.interval": "1s"}):
            cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
    finally:
        _restore_environ(saved)
    try:
        yield cluster
    finally:
        cluster.close()
        _restore_environ(saved)   # a nanny that restarted its worker wrote the environment again


def _restore_environ(saved: dict) -> None:
    for k in [k for k in os.environ if k not in saved]:
        del os.environ[k]
    os.environ.update(saved)


DASK_CONNECT_TIMEOUT = "10s"
"""How long to try to reach a remote Dask scheduler before giving up."""


def dask_map(fn: Callable[..., R], items: Iterable[Sequence], *, scheduler: str, workers: int = 1,
             progress: bool = False, desc: str | None = None, unit: str = "task",
             on_result: Callable[[int, R], None] | None = None) -> tuple[list[R], dict]:
    """``[fn(*item) for item in items]`` on a Dask cluster: ``scheduler`` is a scheduler address, or
    ``"local"`` for a ``LocalCluster`` of ``workers`` single-threaded worker processes on this machine.

    ``on_result(index, result)`` is called as each item finishes (completion order); an exception it raises
    cancels the rest. Returns the results in item order and ``{"kind": "dask", "scheduler", "workers"}``.
    A scheduler that cannot be reached is an :class:`sensors.errors.InputError` naming ``--scheduler``.
    """
    from sensors.errors import InputError

    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise InputError("--scheduler", None, f"Dask distributed is not installed ({exc})") from None
    from tqdm import tqdm

    items = [tuple(i) for i in items]
    results: list = [None] * len(items)
    with local_cluster(workers) if scheduler == "local" else contextlib.nullcontext() as cluster:
        address = cluster.scheduler_address if cluster is not None else scheduler
        try:
            client = Client(cluster if cluster is not None else address, timeout=DASK_CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError("--scheduler", None, f"cannot connect to a Dask scheduler at {address!r}: {exc}") from None
        try:
            n_workers = len(client.scheduler_info().get("workers", {}))
            futs = [client.submit(fn, *item, pure=False) for item in items]
            index = {f.key: k for k, f in enumerate(futs)}
            try:
                for fut in tqdm(as_completed(futs), total=len(futs), desc=desc, unit=unit, disable=not progress,
                                leave=False, dynamic_ncols=True):
                    k = index[fut.key]
                    results[k] = fut.result()
                    if on_result is not None:
                        on_result(k, results[k])
            except BaseException:
                client.cancel(futs)
                raise
        finally:
            client.close()
    return results, {"kind": "dask", "scheduler": "local" if cluster is not None else scheduler,
                     "workers": n_workers}
