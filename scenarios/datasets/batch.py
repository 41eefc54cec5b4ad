"""Many datasets at once (``depthfusion generate --batch FILE``): scenario files x seeds, on this machine's
cores or on a Dask cluster, resumable.

A batch file (TOML) lists scenario files (paths or glob patterns, relative to the batch file) and the seeds
to simulate each with::

    [batch]
    name = "{stem}-seed{seed}"        # dataset directory under --out (default)

    [[batch.scenarios]]
    paths = ["xz/*.toml"]             # files or glob patterns
    seeds = {start = 0, count = 10}   # or seeds = [0, 1, 2]

    [[batch.scenarios]]
    paths = ["ir/away.toml"]
    seeds = [3]

Every (scenario, seed) is one independent task: :func:`generate_task` calls
:func:`scenarios.datasets.generate.generate`, which writes the dataset into a
temporary directory beside its final place and renames it in only when complete
-- on a cluster, the worker that made a dataset writes it, so ``--out`` must be a
directory every worker sees (a shared file system). A dataset already in place
that was made from the same scenario text, seed and simulator source is kept and
not made again, so an interrupted batch resumes where it stopped; one that was
made from something else is an error unless ``--overwrite``. The datasets are the
same whatever the executor, the number of workers or the order tasks finish in.
"""

from __future__ import annotations

import glob
import time
from dataclasses import dataclass
from pathlib import Path

import pydantic

from scenarios.sweep.spec import seeds_from
from sensors.errors import InputError
from sensors.validation import StrictModel, read_toml, validate

DEFAULT_NAME = "{stem}-seed{seed}"
"""A dataset's directory name under ``--out``: ``{stem}`` is the scenario file's name without ``.toml``."""


def _has_magic(pattern: str) -> bool:
    """Whether ``pattern`` is a glob pattern rather than one file name."""
    return any(c in pattern for c in "*?[")


class _Entry(StrictModel):
    paths: tuple[str, ...] = pydantic.Field(min_length=1)
    seeds: tuple[int, ...]

    @pydantic.field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return seeds_from(v)


class _BatchSection(StrictModel):
    name: str = DEFAULT_NAME
    scenarios: tuple[_Entry, ...] = pydantic.Field(min_length=1)

    @pydantic.field_validator("name")
    @classmethod
    def _name(cls, v):
        try:
            probe = v.format(stem="s", seed=0)
        except (KeyError, IndexError, ValueError) as exc:
            raise ValueError(f"expected a name pattern using only {{stem}} and {{seed}} ({exc})") from None
        if "{seed}" not in v or not probe or "/" in probe or probe in (".", ".."):
            raise ValueError("expected a plain directory name containing {seed}, e.g. '{stem}-seed{seed}'")
        return v


class _BatchFile(StrictModel):
    batch: _BatchSection


@dataclass(frozen=True)
class Task:
    """One dataset of a batch: scenario file, seed, and the directory name under ``--out``."""

    scenario: Path
    seed: int
    name: str


def load_batch(path: str | Path) -> list[Task]:
    """Read and validate a batch file into its tasks (file order, then seed order); every problem is a
    one-line :class:`InputError` naming the file and field."""
    path = Path(path)
    where = str(path)
    spec = validate(_BatchFile, read_toml(path), where).batch
    tasks: list[Task] = []
    seen: dict[str, str] = {}
    for i, entry in enumerate(spec.scenarios):
        for j, pattern in enumerate(entry.paths):
            field = f"batch.scenarios[{i}].paths[{j}]"
            full = pattern if Path(pattern).is_absolute() else str(path.parent / pattern)
            matches = sorted(Path(p) for p in glob.glob(full)) if _has_magic(pattern) else [Path(full)]
            matches = [m for m in matches if m.suffix == ".toml"] if _has_magic(pattern) else matches
            if not matches:
                raise InputError(where, field, f"no scenario file matches {pattern!r}")
            for m in matches:
                if not m.is_file():
                    raise InputError(where, field, f"no such scenario file: {m}")
                for seed in entry.seeds:
                    name = spec.name.format(stem=m.stem, seed=seed)
                    key = f"{m.resolve()}@{seed}"
                    if name in seen and seen[name] != key:
                        raise InputError(where, field, f"two datasets would be called {name!r} ({seen[name]} and "
                                                       f"{key}); put {{stem}} in [batch].name or rename a file")
                    if name not in seen:
                        seen[name] = key
                        tasks.append(Task(m, int(seed), name))
    return tasks


def check_scenarios(tasks: list[Task]) -> None:
    """Validate every scenario file of the batch before anything runs (one bad file stops the batch)."""
    from scenarios.datasets.highway import is_highway_scenario
    from scenarios.datasets.loader import load_scenario

    for path in sorted({t.scenario for t in tasks}):
        if is_highway_scenario(path):
            from sim.highway.config import load_scenario as load_highway

            load_highway(path)
        else:
            load_scenario(path)


def dataset_matches(ds_dir: Path, scenario: Path, seed: int) -> bool:
    """Whether ``ds_dir`` holds a complete dataset of ``scenario``'s text at ``seed`` by this simulator."""
    from scenarios.datasets.loader import cached_dataset_matches

    try:
        text = Path(scenario).read_text(encoding="utf-8")
    except OSError:
        return False
    return cached_dataset_matches(ds_dir, text, seed)


def generate_task(scenario: str, seed: int, out: str, overwrite: bool, max_gib: float | None = None) -> dict:
    """Make one dataset (a worker's task; plain data in and out; :func:`run_batch` has already kept what an
    earlier run finished). Returns ``{"status": "made", "seconds"}``, or ``{"input_error": [where, field,
    message]}`` for bad input found on the worker."""
    from scenarios.datasets.generate import generate

    t0 = time.perf_counter()
    try:
        generate(scenario, out, seed, overwrite=overwrite, progress=False, workers=1,
                 **({} if max_gib is None else {"max_gib": max_gib}))
    except InputError as exc:
        return {"input_error": [exc.where, exc.field, exc.message]}
    except FileExistsError:                 # made meanwhile by someone else: the batch does not overwrite it
        return {"input_error": [out, None, "appeared while the batch ran; use --overwrite"]}
    return {"status": "made", "seconds": round(time.perf_counter() - t0, 3)}


def run_batch(tasks: list[Task], out: str | Path, *, workers: int = 1, scheduler: str | None = None,
              overwrite: bool = False, progress: bool = True, max_gib: float | None = None) -> dict:
    """Make every dataset of ``tasks`` under ``out``; the first bad one stops the rest (fail fast).

    ``scheduler``: a Dask scheduler address, or ``"local"`` for a ``LocalCluster`` of ``workers`` processes
    here; otherwise the project's process pool of ``workers`` processes (1: in this process). Returns the
    batch's index (also written as ``out/batch.json``): per dataset its scenario, seed, status and seconds,
    and the executor and wall time. ``max_gib``: each dataset's size budget (GiB).
    """
    from scenarios.parallel import dask_map, parallel_map
    from sensors.atomic import atomic_write_text
    from sensors.validation import dumps_strict

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: list[dict | None] = [None] * len(tasks)
    for k, t in enumerate(tasks):     # resume: what an earlier run finished is kept, checked here before any work
        target = out / t.name
        if target.exists() and not overwrite:
            if not dataset_matches(target, t.scenario, t.seed):
                raise InputError(str(target), None, "exists and is not this scenario's dataset at this seed (made "
                                                    "from another scenario text, seed or simulator); use --overwrite")
            results[k] = {"status": "kept", "seconds": 0.0}
    todo = [k for k, r in enumerate(results) if r is None]
    payload = [(str(tasks[k].scenario), tasks[k].seed, str(out / tasks[k].name), overwrite, max_gib) for k in todo]

    def accept(j: int, res: dict) -> None:
        if "input_error" in res:
            w, f, msg = res["input_error"]
            raise InputError(w, f, f"{msg} (batch dataset {tasks[todo[j]].name})")
        results[todo[j]] = res

    t0 = time.perf_counter()
    if not payload:
        executor = {"kind": "none", "workers": 0}
    elif scheduler:
        _, executor = dask_map(generate_task, payload, scheduler=scheduler, workers=workers, progress=progress,
                               desc="generate", unit="dataset", on_result=accept)
    else:
        n = max(1, min(int(workers), len(payload)))
        parallel_map(generate_task, payload, workers=n, progress=progress, desc="generate", unit="dataset",
                     on_result=accept, retries=2)
        executor = {"kind": "in-process" if n == 1 else "process-pool", "workers": n}
    index = {"datasets": [{"name": t.name, "scenario": str(t.scenario), "seed": t.seed, **r}
                          for t, r in zip(tasks, results)],
             "executor": executor, "wall_seconds": round(time.perf_counter() - t0, 3)}
    atomic_write_text(out / "batch.json", dumps_strict(index, indent=2) + "\n")
    return index
