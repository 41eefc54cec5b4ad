"""Running a sweep's tasks: in this process, in the project's process pool, or on a Dask cluster.

Every (grid point, seed) is one independent task, :func:`run_task` -- a
picklable top-level function of plain data (experiment name, option dict,
seed, metric paths) that drives the experiment through its public contract
(``Config`` -> ``run(config, progress=False)``). A task's metrics depend only
on (experiment, options, seed), never on the executor or on the order in
which tasks finish; rows are reported in task order.

Units: metric values are whatever unit the experiment reports (its result
keys say, e.g. ``_m`` for metres); wall times are seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from scenarios.parallel import DASK_CONNECT_TIMEOUT as CONNECT_TIMEOUT
from scenarios.parallel import dask_map, default_workers, mp_context, parallel_map
from scenarios.sweep.spec import Sweep, experiment_modules, make_config
from sensors.errors import InputError

WORKER_RETRIES = 2
"""How many more times a task runs after the local worker process running it died (Dask: its own
``distributed.scheduler.allowed-failures``)."""


def extract(result: dict, dotted: str):
    """``result`` at a dotted path (list items by integer index); raises ``KeyError`` with the reason."""
    cur = result
    done = []
    for part in dotted.split("."):
        if isinstance(cur, dict) and part in cur:
            cur = cur[part]
        elif isinstance(cur, list) and part.lstrip("-").isdigit() and -len(cur) <= int(part) < len(cur):
            cur = cur[int(part)]
        else:
            at = ".".join(done) or "the top level"
            if isinstance(cur, dict):
                keys = ", ".join(list(cur)[:12]) + (", ..." if len(cur) > 12 else "")
                raise KeyError(f"no key {part!r} at {at} (keys there: {keys})")
            if isinstance(cur, list):
                raise KeyError(f"no item {part!r} at {at} (a list of {len(cur)})")
            raise KeyError(f"{at} is a value, not a table")
        done.append(part)
    return cur


def _number(v, dotted: str) -> float:
    if v is None:
        return math.nan
    if isinstance(v, (bool, int, float)):
        return float(v)
    kind = "a table" if isinstance(v, dict) else "a list" if isinstance(v, list) else type(v).__name__
    raise KeyError(f"is {kind}, not a number")


def run_task(experiment: str, options: dict, seed: int, metrics: list[str] | tuple[str, ...]) -> dict:
    """Run one (grid point, seed) of a sweep; plain data in, plain data out.

    Returns ``{"values": {metric: float}, "missing": {metric: reason}, "seconds": s}``;
    bad input found by the experiment comes back as ``{"input_error": [where, field, message]}``
    (an :class:`InputError` itself does not survive pickling across processes).
    """
    t0 = time.perf_counter()
    try:
        config = make_config(experiment, options, seed)
        result = experiment_modules()[experiment].run(config, progress=False)
    except InputError as exc:
        return {"input_error": [exc.where, exc.field, exc.message]}
    values, missing = {}, {}
    for m in metrics:
        try:
            values[m] = _number(extract(result, m), m)
        except KeyError as exc:
            missing[m] = exc.args[0]
    return {"values": values, "missing": missing, "seconds": time.perf_counter() - t0}


@dataclass
class SweepResult:
    """``values[k][m]``: metric ``m`` of task ``k`` (task order of :meth:`Sweep.tasks`)."""

    tasks: list[tuple[int, int]]
    values: list[dict]
    executor: dict
    wall_seconds: float
    task_seconds: list[float]
    skipped: int = 0
    """Tasks taken from the journal of an earlier, interrupted run instead of being run again."""


def _check(sweep: Sweep, task: tuple[int, int], out: dict) -> None:
    if "input_error" in out:
        w, f, msg = out["input_error"]
        opts = ", ".join(f"{k}={v!r}" for k, v in sweep.points[task[0]].items()) or "no grid"
        inner = f"{w}: {f}: {msg}" if f else f"{w}: {msg}"
        raise InputError(sweep.path, None, f"task ({opts}; seed {task[1]}) rejected its input: {inner}")
    if out["missing"]:
        m, why = next(iter(out["missing"].items()))
        i = sweep.metrics.index(m)
        raise InputError(sweep.path, f"sweep.metrics[{i}]",
                         f"{m!r} is not a number in the {sweep.experiment} result: {why}")


def run_sweep(sweep: Sweep, *, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True, journal=None) -> SweepResult:
    """Run every task of ``sweep``; each result is checked as it arrives (fail fast on the first bad one).

    ``workers=1`` (and no scheduler): in this process, one task after another. ``workers>1``: the
    project's process pool (:func:`scenarios.parallel.parallel_map`; a task whose worker process dies runs
    again, up to :data:`WORKER_RETRIES` times). ``scheduler``: a Dask scheduler address, or ``"local"`` for
    a ``LocalCluster`` of ``workers`` single-threaded worker processes here. ``journal``
    (:class:`scenarios.sweep.journal.Journal`): tasks it holds are not run again, and every task that
    finishes is saved in it at once.
    """
    tasks = sweep.tasks()
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InputError("--workers", None, f"expected at least 1 worker, got {workers}")
    done = journal.open() if journal is not None else {}
    results: list[dict | None] = [done.get(t) for t in tasks]
    todo = [k for k, r in enumerate(results) if r is None]
    t0 = time.perf_counter()

    def accept(j: int, out: dict) -> None:
        k = todo[j]
        _check(sweep, tasks[k], out)
        results[k] = out
        if journal is not None:
            journal.record(tasks[k], out)

    payload = [(sweep.experiment, sweep.options(tasks[k][0]), tasks[k][1], list(sweep.metrics)) for k in todo]
    n = min(workers, max(len(todo), 1))
    if scheduler:
        _, executor = dask_map(run_task, payload, scheduler=scheduler, workers=workers, progress=progress,
                               desc=f"sweep {sweep.experiment}", on_result=accept)
    else:
        parallel_map(run_task, payload, workers=n, progress=progress, desc=f"sweep {sweep.experiment}",
                     on_result=accept, retries=WORKER_RETRIES)
        executor = ({"kind": "in-process", "workers": 1} if n <= 1 else
                    {"kind": "process-pool", "workers": n, "start_method": mp_context().get_start_method()})
    wall = time.perf_counter() - t0
    return SweepResult(tasks=tasks, values=[r["values"] for r in results], executor=executor, wall_seconds=wall,
                       task_seconds=[r["seconds"] for r in results], skipped=len(tasks) - len(todo))
