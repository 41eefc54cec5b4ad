"""Declarative ablations: run one experiment over a grid of its options and several seeds.

A sweep file (TOML) names an experiment of :mod:`scenarios.experiments`, the
seeds, the metrics to collect (dotted paths into the experiment's result JSON,
list items by index, e.g. ``error_vs_coefficient.0.error_m``), the options
held constant (``[fixed]``) and the options varied (``[grid]``, the cartesian
product of its lists). Option names are the experiment's argparse ``dest``
names (``box_noise_px`` for ``--box-noise-px``); values are converted with the
experiment's own argparse ``type`` and checked against its ``choices``::

    [sweep]
    experiment = "ir-feedback-pf"
    seeds = [0, 1, 2]                 # or seeds = {start = 0, count = 5}
    metrics = ["error_vs_coefficient.0.error_m", "fixed_model_error_m"]
    [fixed]
    runs = 10
    walks = 0
    [grid]
    coefficients = ["0.3", "0.6", "0.9"]

Every (grid point, seed) is one independent task, :func:`run_task` -- a
picklable top-level function of plain data (experiment name, option dict,
seed, metric paths) that drives the experiment through its public contract
(``add_arguments`` -> Namespace -> ``run(args, progress=False)``). The tasks
run in this process (``workers=1``), in a local process pool (forkserver
start method: no PyBullet state is ever inherited by a fork), or on a Dask
distributed cluster. A task's metrics depend only on (experiment, options,
seed), never on the executor or on the order in which tasks finish; rows
are reported in task order.

Units: metric values are whatever unit the experiment reports (its result
keys say, e.g. ``_m`` for metres); wall times are seconds.
"""

from __future__ import annotations

import argparse
import csv
import difflib
import io
import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pydantic

from sensors.errors import InputError
from sensors.validation import StrictModel, read_toml, validate

CONNECT_TIMEOUT = "10s"
"""How long to try to reach a remote Dask scheduler before giving up."""
RESERVED = {"seed": "set the seeds in [sweep].seeds", "json": "not an experiment option",
            "out": "use 'depthfusion sweep --out DIR'"}


# ---------------------------------------------------------------------------
# the sweep file schema


class _SweepSection(StrictModel):
    experiment: str
    seeds: tuple[int, ...]
    metrics: tuple[str, ...] = pydantic.Field(min_length=1)

    @pydantic.field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        bad = ValueError("expected a list of integer seeds or {start = S, count = N}")
        if isinstance(v, dict):
            if set(v) - {"start", "count"} or "count" not in v:
                raise bad
            start, count = v.get("start", 0), v["count"]
            if not all(isinstance(x, int) and not isinstance(x, bool) for x in (start, count)) or count < 1:
                raise ValueError("expected {start = S, count = N} with integers S and N >= 1")
            return tuple(range(start, start + count))
        if not isinstance(v, (list, tuple)) or not v:
            raise bad
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in v):
            raise ValueError("expected integer seeds")
        if len(set(v)) != len(v):
            raise ValueError("expected distinct seeds")
        if any(x < 0 for x in v):
            raise ValueError("expected seeds >= 0")
        return tuple(v)

    @pydantic.field_validator("metrics")
    @classmethod
    def _metrics(cls, v):
        if any(not m.strip() or any(not p for p in m.split(".")) for m in v):
            raise ValueError("expected non-empty dotted paths such as 'accuracy.rank_constrained'")
        if len(set(v)) != len(v):
            raise ValueError("expected distinct metric paths")
        return v


class _SweepFile(StrictModel):
    sweep: _SweepSection
    fixed: dict[str, Any] = {}
    grid: dict[str, list[Any]] = {}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. ``points`` are the grid points (raw option values, grid order)."""

    path: str
    text: str
    experiment: str
    seeds: tuple[int, ...]
    metrics: tuple[str, ...]
    fixed: dict
    grid: dict
    points: list[dict] = field(default_factory=list)

    @property
    def axes(self) -> list[str]:
        return list(self.grid)

    def tasks(self) -> list[tuple[int, int]]:
        """``(point index, seed)`` of every task, in report order."""
        return [(i, s) for i in range(len(self.points)) for s in self.seeds]

    def options(self, point: int) -> dict:
        """The raw option overrides of one task (fixed + grid point)."""
        return {**self.fixed, **self.points[point]}


# ---------------------------------------------------------------------------
# options: check against the experiment's parser, convert with its own types


class _RaisingParser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError("experiment defaults", None, message)


_PARSERS: dict[str, argparse.ArgumentParser] = {}


def _modules() -> dict:
    from scenarios import experiments as registry

    return registry.experiments()


def experiment_parser(name: str) -> argparse.ArgumentParser:
    """The parser of experiment ``name``'s own options (cached per process)."""
    if name not in _PARSERS:
        mod = _modules()[name]
        p = _RaisingParser(prog=name, add_help=False)
        mod.add_arguments(p)
        _PARSERS[name] = p
    return _PARSERS[name]


def _actions(parser) -> dict:
    return {a.dest: a for a in parser._actions if a.dest not in (argparse.SUPPRESS, "help")}


def _type_name(t) -> str:
    return {int: "an integer", float: "a number", str: "a string"}.get(t, getattr(t, "__name__", repr(t)))


def _scalar(action, value, where: str, fld: str):
    opt = action.option_strings[0] if action.option_strings else action.dest
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        want = _type_name(action.type or str)
        raise InputError(where, fld, f"{opt} expects {want}, got {value!r}")
    conv = action.type or str
    text = value if isinstance(value, str) else repr(value)
    try:
        out = conv(text)
    except InputError as exc:
        raise InputError(where, fld, exc.message) from None
    except (ValueError, TypeError, argparse.ArgumentTypeError):
        raise InputError(where, fld, f"{opt} expects {_type_name(conv)}, got {value!r}") from None
    if action.choices is not None and out not in action.choices:
        raise InputError(where, fld, f"{opt} expects one of {', '.join(map(repr, action.choices))}, got {value!r}")
    return out


def convert_option(action: argparse.Action, value, where: str, fld: str):
    """Convert a TOML value for ``action`` the way argparse would convert it from the command line."""
    opt = action.option_strings[0] if action.option_strings else action.dest
    if action.nargs == 0:
        if isinstance(action, argparse._CountAction):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InputError(where, fld, f"{opt} expects a count >= 0, got {value!r}")
            return value
        if not isinstance(value, bool):
            raise InputError(where, fld, f"{opt} is a flag: expected true or false, got {value!r}")
        if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
            return value
        return action.const if value else action.default
    many = action.nargs in ("*", "+") or isinstance(action.nargs, int) or isinstance(action, argparse._AppendAction)
    if many:
        items = value if isinstance(value, list) else [value]
        if action.nargs == "+" and not items:
            raise InputError(where, fld, f"{opt} expects at least one value")
        if isinstance(action.nargs, int) and len(items) != action.nargs:
            raise InputError(where, fld, f"{opt} expects {action.nargs} values, got {len(items)}")
        return [_scalar(action, v, where, f"{fld}[{i}]") for i, v in enumerate(items)]
    return _scalar(action, value, where, fld)


def _check_name(name: str, actions: dict, where: str, fld: str, experiment: str) -> None:
    if name in RESERVED:
        raise InputError(where, fld, f"{name!r} cannot be swept here: {RESERVED[name]}")
    if name not in actions:
        hint = ""
        guess = difflib.get_close_matches(name.replace("-", "_").lstrip("_"), list(actions), n=1)
        if guess:
            hint = f" (did you mean {guess[0]!r}?)"
        raise InputError(where, fld, f"experiment {experiment!r} has no option {name!r}{hint}; "
                                     f"its options: {', '.join(actions) or '(none)'}")


def namespace(experiment: str, options: dict, seed: int, where: str = "sweep") -> argparse.Namespace:
    """The experiment's defaults with ``options`` (raw values, dest names) applied, and ``seed``."""
    parser = experiment_parser(experiment)
    actions = _actions(parser)
    args = parser.parse_args([])
    for name, value in options.items():
        _check_name(name, actions, where, name, experiment)
        setattr(args, name, convert_option(actions[name], value, where, name))
    args.seed = int(seed)
    args.json = False
    args.out = None
    return args


def _jsonable(v):
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return str(v)


def resolved_options(sweep: Sweep, point: int) -> dict:
    """Every option of the experiment for one grid point (defaults + overrides), JSON-able."""
    args = namespace(sweep.experiment, sweep.options(point), 0, sweep.path)
    return {k: _jsonable(v) for k, v in vars(args).items() if k not in ("seed", "json", "out")}


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every problem is a one-line :class:`InputError`."""
    path = Path(path)
    where = str(path)
    data = read_toml(path)
    text = path.read_text(encoding="utf-8")
    spec = validate(_SweepFile, data, where)
    mods = _modules()
    name = spec.sweep.experiment
    if name not in mods:
        raise InputError(where, "sweep.experiment", f"unknown experiment {name!r}; known: {', '.join(mods)}")
    actions = _actions(experiment_parser(name))
    for table in ("fixed", "grid"):
        for opt, value in getattr(spec, table).items():
            _check_name(opt, actions, where, f"{table}.{opt}", name)
            if table == "fixed":
                convert_option(actions[opt], value, where, f"fixed.{opt}")
            else:
                if not value:
                    raise InputError(where, f"grid.{opt}", "expected a non-empty list of values")
                for i, v in enumerate(value):
                    convert_option(actions[opt], v, where, f"grid.{opt}[{i}]")
    both = sorted(set(spec.fixed) & set(spec.grid))
    if both:
        raise InputError(where, f"grid.{both[0]}", "is also in [fixed]; give each option in one table only")
    axes = list(spec.grid)
    points = [dict(zip(axes, combo)) for combo in itertools.product(*(spec.grid[a] for a in axes))]
    return Sweep(path=where, text=text, experiment=name, seeds=spec.sweep.seeds, metrics=spec.sweep.metrics,
                 fixed=dict(spec.fixed), grid={a: list(spec.grid[a]) for a in axes}, points=points)


# ---------------------------------------------------------------------------
# one task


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
        args = namespace(experiment, options, seed)
        result = _modules()[experiment].run(args, progress=False)
    except InputError as exc:
        return {"input_error": [exc.where, exc.field, exc.message]}
    values, missing = {}, {}
    for m in metrics:
        try:
            values[m] = _number(extract(result, m), m)
        except KeyError as exc:
            missing[m] = exc.args[0]
    return {"values": values, "missing": missing, "seconds": time.perf_counter() - t0}


# ---------------------------------------------------------------------------
# executors


@dataclass
class SweepResult:
    """``values[k][m]``: metric ``m`` of task ``k`` (task order of :meth:`Sweep.tasks`)."""

    tasks: list[tuple[int, int]]
    values: list[dict]
    executor: dict
    wall_seconds: float
    task_seconds: list[float]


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


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def _mp_context():
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


def run_sweep(sweep: Sweep, *, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True) -> SweepResult:
    """Run every task of ``sweep``; the first result is checked for the metrics (fail fast).

    ``workers=1`` (and no scheduler): in this process, one task after another. ``workers>1``: a
    local process pool. ``scheduler``: a Dask scheduler address, or ``"local"`` for a
    ``LocalCluster`` of ``workers`` single-threaded worker processes on this machine.
    """
    from tqdm import tqdm

    tasks = sweep.tasks()
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise InputError("--workers", None, f"expected at least 1 worker, got {workers}")
    results: list[dict | None] = [None] * len(tasks)
    checked = False
    t0 = time.perf_counter()

    def accept(k: int, out: dict) -> None:
        nonlocal checked
        _check(sweep, tasks[k], out)
        checked = True
        results[k] = out
        bar.update()

    payload = [(sweep.experiment, sweep.options(i), s, list(sweep.metrics)) for i, s in tasks]
    with tqdm(total=len(tasks), desc=f"sweep {sweep.experiment}", unit="task", disable=not progress,
              dynamic_ncols=True) as bar:
        if scheduler:
            executor = _run_dask(payload, accept, scheduler, workers)
        elif workers == 1 or len(tasks) == 1:
            executor = {"kind": "in-process", "workers": 1}
            for k, p in enumerate(payload):
                accept(k, run_task(*p))
        else:
            executor = _run_pool(payload, accept, min(workers, len(tasks)))
    assert checked or not tasks
    wall = time.perf_counter() - t0
    return SweepResult(tasks=tasks, values=[r["values"] for r in results], executor=executor, wall_seconds=wall,
                       task_seconds=[r["seconds"] for r in results])


def _run_pool(payload, accept, workers: int) -> dict:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = _mp_context()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        futs = {pool.submit(run_task, *p): k for k, p in enumerate(payload)}
        for fut in as_completed(futs):
            accept(futs[fut], fut.result())
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return {"kind": "process-pool", "workers": workers, "start_method": ctx.get_start_method()}


def _run_dask(payload, accept, scheduler: str, workers: int) -> dict:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise InputError("--scheduler", None, f"Dask distributed is not installed ({exc})") from None
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        address = cluster.scheduler_address
    else:
        address = scheduler
    try:
        try:
            client = Client(cluster if cluster is not None else address, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError("--scheduler", None, f"cannot connect to a Dask scheduler at {address!r}: {exc}") from None
        try:
            n_workers = len(client.scheduler_info().get("workers", {}))
            futs = [client.submit(run_task, *p, pure=False) for p in payload]
            index = {f.key: k for k, f in enumerate(futs)}
            try:
                for fut in as_completed(futs):
                    accept(index[fut.key], fut.result())
            except BaseException:
                client.cancel(futs)
                raise
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
    return {"kind": "dask", "scheduler": scheduler if cluster is None else "local", "workers": n_workers}


# ---------------------------------------------------------------------------
# tables, plots, output directory


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return " ".join(_cell(x) for x in v)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _fmt(v: float) -> str:
    return repr(float(v))


def _csv(header: list[str], rows: list[list[str]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def summarise(sweep: Sweep, result: SweepResult) -> list[dict]:
    """Per grid point: ``{"point": {...}, "n": seeds, metric: {"mean","std","min","max"}}``.

    ``std`` is the sample standard deviation over seeds (ddof 1; NaN for a single seed).
    """
    import numpy as np

    out = []
    for i, point in enumerate(sweep.points):
        ks = [k for k, (pi, _) in enumerate(result.tasks) if pi == i]
        row = {"point": point, "n": len(ks)}
        for m in sweep.metrics:
            v = np.array([result.values[k][m] for k in ks], dtype=float)
            row[m] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else math.nan,
                      "min": float(v.min()), "max": float(v.max())}
        out.append(row)
    return out


def results_csv(sweep: Sweep, result: SweepResult) -> str:
    rows = [[_cell(sweep.points[i][a]) for a in sweep.axes] + [str(s)] + [_fmt(result.values[k][m]) for m in sweep.metrics]
            for k, (i, s) in enumerate(result.tasks)]
    return _csv([*sweep.axes, "seed", *sweep.metrics], rows)


def summary_csv(sweep: Sweep, summary: list[dict]) -> str:
    header = [*sweep.axes, "n_seeds"] + [f"{m}_{s}" for m in sweep.metrics for s in ("mean", "std", "min", "max")]
    rows = [[_cell(r["point"][a]) for a in sweep.axes] + [str(r["n"])]
            + [_fmt(r[m][s]) for m in sweep.metrics for s in ("mean", "std", "min", "max")] for r in summary]
    return _csv(header, rows)


def summary_text(sweep: Sweep, summary: list[dict]) -> str:
    """A plain-text table: one line per grid point, ``mean ± std [min, max]`` of every metric."""
    head = [*sweep.axes, "seeds", *sweep.metrics]
    rows = [[_cell(r["point"][a]) for a in sweep.axes] + [str(r["n"])]
            + [f"{r[m]['mean']:.4g} ± {r[m]['std']:.2g} [{r[m]['min']:.4g}, {r[m]['max']:.4g}]" for m in sweep.metrics]
            for r in summary]
    widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def _as_float(v):
    if isinstance(v, bool):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def plot_metric(sweep: Sweep, summary: list[dict], metric: str, path: Path) -> None:
    """``metric`` (mean, error bars = std over seeds) against the first grid axis; one line per
    combination of the other axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f, ax = plt.subplots(figsize=(6.4, 4.2))
    axes = sweep.axes
    if not axes:
        r = summary[0]
        ax.errorbar([0], [r[metric]["mean"]], yerr=[0 if math.isnan(r[metric]["std"]) else r[metric]["std"]],
                    fmt="o", capsize=4)
        ax.set_xticks([0], ["(no grid)"])
    else:
        first, rest = axes[0], axes[1:]
        xs_raw = list(dict.fromkeys(_cell(v) for v in sweep.grid[first]))
        nums = [_as_float(v) for v in sweep.grid[first]]
        numeric = all(n is not None for n in nums)
        groups: dict[tuple, list[dict]] = {}
        for r in summary:
            groups.setdefault(tuple(_cell(r["point"][a]) for a in rest), []).append(r)
        for key, rs in groups.items():
            if numeric:
                x = [float(_as_float(r["point"][first])) for r in rs]
            else:
                x = [xs_raw.index(_cell(r["point"][first])) for r in rs]
            order = sorted(range(len(rs)), key=lambda j: x[j])
            y = [rs[j][metric]["mean"] for j in order]
            e = [0.0 if math.isnan(rs[j][metric]["std"]) else rs[j][metric]["std"] for j in order]
            label = ", ".join(f"{a} = {v}" for a, v in zip(rest, key)) or None
            ax.errorbar([x[j] for j in order], y, yerr=e, marker="o", capsize=3, label=label)
        if not numeric:
            ax.set_xticks(range(len(xs_raw)), xs_raw)
        ax.set_xlabel(first)
        if rest:
            ax.legend(fontsize=7)
    ax.set_ylabel(metric)
    n = len(sweep.seeds)
    ax.set_title(f"{sweep.experiment}: mean ± std over {n} seed{'s' if n != 1 else ''}", fontsize=10)
    ax.grid(alpha=0.3)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def plot_name(metric: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in metric) + ".png"


def write_outputs(sweep: Sweep, result: SweepResult, out: str | Path, *, overwrite: bool = False) -> list[Path]:
    """Write results.csv, summary.csv, sweep.json and one plot per metric into ``out``, atomically."""
    from sensors.atomic import atomic_dir
    from sensors.provenance import package_version

    summary = summarise(sweep, result)
    meta = {
        "sweep_file": sweep.path,
        "sweep_text": sweep.text,
        "experiment": sweep.experiment,
        "seeds": list(sweep.seeds),
        "metrics": list(sweep.metrics),
        "fixed": sweep.fixed,
        "grid": sweep.grid,
        "options": [resolved_options(sweep, i) for i in range(len(sweep.points))],
        "package_version": package_version(),
        "tasks": len(result.tasks),
        "executor": result.executor,
        "wall_seconds": round(result.wall_seconds, 3),
        "task_seconds_total": round(sum(result.task_seconds), 3),
    }
    names = []
    with atomic_dir(out, overwrite=overwrite) as tmp:
        (tmp / "results.csv").write_text(results_csv(sweep, result), encoding="utf-8")
        (tmp / "summary.csv").write_text(summary_csv(sweep, summary), encoding="utf-8")
        (tmp / "sweep.json").write_text(json.dumps(meta, indent=2, default=str) + "\n", encoding="utf-8")
        for m in sweep.metrics:
            plot_metric(sweep, summary, m, tmp / plot_name(m))
        names = ["results.csv", "summary.csv", "sweep.json", *(plot_name(m) for m in sweep.metrics)]
    return [Path(out) / n for n in names]
