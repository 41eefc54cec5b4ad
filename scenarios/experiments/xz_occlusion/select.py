"""``--select``: every tracker's key parameters chosen by one procedure on the generated tuning split.

The first ``select_scenarios`` scenarios of the ``tune`` split (generator seeds from
``scenarios.authoring.generate_xz.SPLITS["tune"]``, disjoint from the held-out ones) are rendered at the
run's scene seed; every candidate of :data:`~.config.GRIDS` of every tracker runs on each of them (scenario
``i`` at tracker seed ``tracker_seeds[i mod n]``, started on the first fully visible ground-truth box as in
the report) and is scored by the report's :func:`~.scoring.score`. The chosen candidate has the highest mean
success over the tuning scenarios, fewer switches to an occluder breaking ties, then the current
:data:`~.config.SELECTED` (so a re-run that finds no better value keeps it), then grid order. The x-z
tracker and both baselines get the same scenarios, seeds, criterion and grid size.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from scenarios.experiments.xz_occlusion.config import GRIDS, SELECTED, TARGET_ID, Config, make_tracker
from scenarios.experiments.xz_occlusion.data import dataset_for, load_sequence, occluder_boxes, start_frame
from scenarios.experiments.xz_occlusion.heldout import generated_paths
from scenarios.experiments.xz_occlusion.scoring import score


def candidates(tracker: str) -> list[dict]:
    """Every combination of :data:`GRIDS` ``[tracker]``, in grid order."""
    names = list(GRIDS[tracker])
    return [dict(zip(names, vals)) for vals in itertools.product(*(GRIDS[tracker][n] for n in names))]


def run_with(tracker: str, params: dict, frames, truth, seed: int) -> tuple[float, int]:
    """``(success, switches)`` of ``tracker`` with ``params`` on one sequence, started and scored as in the report."""
    k0 = start_frame(truth, TARGET_ID)
    tr = make_tracker(tracker, seed, params)
    tr.init(frames[k0], truth[k0][TARGET_ID].box_xyxy)
    outs = [tr.update(f) for f in frames[k0 + 1:]]
    ev = score(outs, [t.get(TARGET_ID) for t in truth[k0 + 1:]], occluder_boxes(truth[k0 + 1:], TARGET_ID))
    return float(ev["success"]), int(ev["switches"])


def select_task(path: str, tracker_seed: int, scene_seed: int, root: str, frames: int | None, cands: dict) -> dict:
    """One tuning scenario in a worker: ``{tracker: [(success, switches) per candidate]}``."""
    ds = dataset_for(Path(path), scene_seed, Path(root), 1, progress=False, frames=frames)
    fr, truth = load_sequence(ds, frames)
    return {t: [run_with(t, c, fr, truth, tracker_seed) for c in cs] for t, cs in cands.items()}


def choose(rows: list[dict], current: dict) -> dict:
    """The best of ``rows`` (``{"params", "mean_success", "switches"}``) by the module docstring's rule."""
    return max(rows, key=lambda r: (round(r["mean_success"], 9), -r["switches"], r["params"] == current,
                                    -rows.index(r)))


def select(config: Config, progress: bool = True) -> dict:
    """``{"split", "n", "generator_seeds", "trackers": {name: {"candidates", "chosen", "current", "changed"}}}``."""
    from scenarios.authoring.generate_xz import split_seeds
    from scenarios.parallel import parallel_map

    paths = generated_paths("tune", config.select_scenarios, Path(config.datasets))
    seeds = list(config.tracker_seeds)
    cands = {t: candidates(t) for t in config.trackers}
    tasks = [(str(p), seeds[j % len(seeds)], config.seed, str(config.datasets), config.frames, cands)
             for j, p in enumerate(paths)]
    rows = parallel_map(select_task, tasks, workers=config.workers, progress=progress, desc="select", unit="scenario",
                        fresh=True)  # MIL carries hidden state from run to run in a process
    succ = {t: np.array([[r[t][i][0] for r in rows] for i in range(len(cands[t]))]) for t in cands}
    sw = {t: np.array([[r[t][i][1] for r in rows] for i in range(len(cands[t]))]) for t in cands}
    out = {}
    for t in config.trackers:
        rows = [{"params": c, "mean_success": float(succ[t][i].mean()), "min_success": float(succ[t][i].min()),
                 "switches": int(sw[t][i].sum())} for i, c in enumerate(cands[t])]
        best = choose(rows, SELECTED[t])
        out[t] = {"candidates": rows, "chosen": best["params"], "current": SELECTED[t],
                  "changed": best["params"] != SELECTED[t]}
    return {"split": "tune", "n": len(paths), "generator_seeds": split_seeds("tune", len(paths)),
            "tracker_seeds": seeds, "trackers": out}


def summary(sel: dict) -> str:
    """The console text of a selection."""
    lines = [f"xz-occlusion --select on {sel['n']} tuning scenarios (generator seeds {sel['generator_seeds'][0]}-"
             f"{sel['generator_seeds'][-1]}): mean success / min / switches per candidate"]
    for t, r in sel["trackers"].items():
        lines.append(f"{t}: chosen {r['chosen']}" + (f" (was {r['current']})" if r["changed"] else " (unchanged)"))
        for c in r["candidates"]:
            lines.append(f"  {c['params']}: {c['mean_success']:.3f} / {c['min_success']:.3f} / {c['switches']}")
    return "\n".join(lines)
