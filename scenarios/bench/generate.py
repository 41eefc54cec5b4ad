"""``generate_batch_speedup``: a batch of RGB-D datasets on a Dask cluster of 2 workers against 1.

Measured in one run on this machine: the same batch -- :data:`DATASETS`
(:data:`DURATION_S` s) copies of the section 3 scenario ``fig21_short_full`` at
different seeds, 512x424 RGB-D at 30 Hz -- made by
:func:`scenarios.datasets.batch.run_batch` on a ``LocalCluster`` of one
single-threaded worker process and on one of two (:func:`scenarios.parallel.local_cluster`, as
``generate --scheduler local`` starts them), in the order :data:`ORDER` (1, 2, 2, 1: a drift of the shared
machine's speed during the run weighs on both alike). The clusters are started
before the clock starts (a user's cluster is already running); each worker
imports the simulator on its first task, in every run alike. ``ratio`` = the
one-worker runs' total wall time over the two-worker runs' (the value); every
run's datasets must be identical to the first's or the benchmark fails.
"""

from __future__ import annotations

import filecmp
import shutil
import tempfile
import time
from pathlib import Path

DATASETS = 6
"""Datasets in the batch (seeds 0..DATASETS-1): three per worker of the two-worker cluster, so that one slow
dataset unbalances the two workers less than with two each."""
DURATION_S = 2.0
"""Simulated seconds per dataset (60 RGB-D frames each). The fixed costs of a dataset (building the scene,
writing the manifest) are a few per cent of it; with 1-s datasets they were most of it."""
ORDER = (1, 2, 2, 1)
"""The clusters' sizes, in the order they run."""
TARGET = 1.8


def _same(a: Path, b: Path) -> bool:
    """Whether two dataset trees hold the same files (manifest.json aside: it records the time it was made)."""
    cmp = filecmp.dircmp(a, b, ignore=["manifest.json"])

    def ok(c) -> bool:
        if c.left_only or c.right_only or c.diff_files or c.funny_files:
            return False
        return all(ok(sub) for sub in c.subdirs.values())

    return ok(cmp)


def generate_batch_speedup() -> dict:
    from scenarios import DATA_DIR
    from scenarios.datasets.batch import Task, run_batch
    from scenarios.parallel import local_cluster

    tmp = Path(tempfile.mkdtemp(prefix="df-bench-batch-"))
    try:
        text = (DATA_DIR / "xz" / "fig21_short_full.toml").read_text(encoding="utf-8")
        scen = tmp / "short.toml"
        scen.write_text(text.replace("duration_s = 5.0", f"duration_s = {DURATION_S}"), encoding="utf-8")
        tasks = [Task(scen, seed, f"short-seed{seed}") for seed in range(DATASETS)]
        wall: dict[int, list[float]] = {1: [], 2: []}
        same = True
        for k, n in enumerate(ORDER):
            with local_cluster(n) as c:          # the project's workers, as `generate --scheduler local` starts them
                t0 = time.perf_counter()
                run_batch(tasks, tmp / f"run{k}", scheduler=c.scheduler_address, progress=False)
                wall[n].append(time.perf_counter() - t0)
            if k:                                # compared with the first run's, then removed (~28 MB a dataset)
                same = same and all(_same(tmp / "run0" / t.name, tmp / f"run{k}" / t.name) for t in tasks)
                shutil.rmtree(tmp / f"run{k}", ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ratio = sum(wall[1]) / sum(wall[2])
    frames = DATASETS * DURATION_S * 30
    runs = "; ".join(f"{n} worker{'s' if n > 1 else ''} " + ", ".join(f"{w:.1f}" for w in wall[n]) + " s"
                     for n in (1, 2))
    return {
        "value": float(ratio),
        "unit": "x",
        "target": f">= {TARGET}",
        "meets_target": bool(same and ratio >= TARGET),
        "ratio": float(ratio),
        "note": (f"{DATASETS} RGB-D datasets of {DURATION_S:g} s (512x424, {frames:.0f} frames) on Dask clusters "
                 f"of {', '.join(map(str, ORDER))} workers in turn: {runs}; ratio = total one-worker time over "
                 f"total two-worker time; datasets identical: {'yes' if same else 'NO'}"),
    }


BENCHMARKS = {"generate_batch_speedup": generate_batch_speedup}
