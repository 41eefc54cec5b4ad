"""``generate_batch_speedup``: a batch of RGB-D datasets on a Dask cluster of 2 workers against 1.

Measured in one run on this machine: the same batch -- :data:`DATASETS`
(:data:`DURATION_S` s) copies of the section 3 scenario ``fig21_short_full`` at
different seeds, 512x424 RGB-D at 30 Hz -- made by
:func:`scenarios.datasets.batch.run_batch` on a ``LocalCluster`` of one
single-threaded worker process and then on one of two (:func:`scenarios.parallel.local_cluster`, as
``generate --scheduler local`` starts them). The clusters are started
before the clock starts (a user's cluster is already running); each worker
imports the simulator on its first task, in both runs alike. ``ratio`` = the
one-worker wall time over the two-worker one (the value); the datasets of the
two runs must be identical or the benchmark fails.
"""

from __future__ import annotations

import filecmp
import shutil
import tempfile
import time
from pathlib import Path

DATASETS = 4
"""Datasets in the batch (seeds 0..DATASETS-1)."""
DURATION_S = 5.0
"""Simulated seconds per dataset (150 RGB-D frames each: the scenario's own length). With the ray-cast camera a
1-s dataset was mostly fixed costs (building the scene, writing the manifest), not the generation a batch is for."""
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
        wall = {}
        for n in (1, 2):
            with local_cluster(n) as c:          # the project's workers, as `generate --scheduler local` starts them
                t0 = time.perf_counter()
                run_batch(tasks, tmp / f"w{n}", scheduler=c.scheduler_address, progress=False)
                wall[n] = time.perf_counter() - t0
        same = all(_same(tmp / "w1" / t.name, tmp / "w2" / t.name) for t in tasks)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ratio = wall[1] / wall[2]
    frames = DATASETS * DURATION_S * 30
    return {
        "value": float(ratio),
        "unit": "x",
        "target": f">= {TARGET}",
        "meets_target": bool(same and ratio >= TARGET),
        "ratio": float(ratio),
        "note": (f"{DATASETS} RGB-D datasets of {DURATION_S:g} s (512x424, {frames:.0f} frames): 1 Dask worker "
                 f"{wall[1]:.1f} s, 2 workers {wall[2]:.1f} s; datasets identical: {'yes' if same else 'NO'}"),
    }


BENCHMARKS = {"generate_batch_speedup": generate_batch_speedup}
