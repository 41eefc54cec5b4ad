"""The generated held-out scenarios: their files, every tracker on them, the success distribution over them.

Scenario ``i`` of a split is :func:`scenarios.authoring.generate_xz.scenario_text` of generator seed
``SPLITS[split] + i``, written to ``<datasets>/generated/<split>_<seed>.toml`` and rendered (cached) like a
shipped one at the run's scene seed. Each tracker starts on the target's ground-truth box in the first frame
where it is fully in view (the only place truth enters a tracker) and runs at tracker seed
``tracker_seeds[i % len(tracker_seeds)]``, so the distribution over scenarios also spans the tracker seeds.
The ``heldout`` split is never used to choose a parameter: every tracker's key parameters were selected on the
``tune`` split (:mod:`.select`); the x-z tracker's other thresholds were set by hand on the shipped scenarios.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from scenarios.experiments.xz_occlusion.config import Config
from scenarios.experiments.xz_occlusion.data import dataset_for, load_sequence
from scenarios.experiments.xz_occlusion.scoring import run_tracker

HELDOUT_KEYS = ("success", "precision", "auc", "rmse_m", "switches", "frames", "hidden_frames",
                "hidden_frames_correct")
"""The per-scenario metrics kept for each tracker."""


def generated_paths(split: str, n: int, root: Path) -> list[Path]:
    """The first ``n`` scenario files of ``split``, written under ``<root>/generated/`` if missing or changed."""
    from scenarios.authoring.generate_xz import write_split

    return write_split(split, n, Path(root) / "generated")


def layout_of(path: Path) -> str:
    """The generator's layout name, from the file's first comment line ('' if not a generated file)."""
    m = re.search(r"layout (\w+)", Path(path).read_text().splitlines()[0])
    return m.group(1) if m else ""


def heldout_task(path: str, tracker_seed: int, scene_seed: int, root: str, frames: int | None, trackers) -> dict:
    """One generated scenario in a worker: its dataset (rendered here if not cached), its layout and tracker
    seed, and each tracker's :data:`HELDOUT_KEYS`."""
    ds = dataset_for(Path(path), scene_seed, Path(root), 1, progress=False, frames=frames)
    fr, truth = load_sequence(ds, frames)
    from sensors.errors import InputError

    row = {"layout": layout_of(Path(path)), "tracker_seed": int(tracker_seed)}
    for t in trackers:
        try:
            ev = run_tracker(t, fr, truth, tracker_seed)
        except InputError as exc:
            # a tracker that cannot start on a scene (e.g. no depth it accepts in the first box) fails that
            # scene: success 0, counted and named in the report, rather than stopping the evaluation
            row[t] = {"success": 0.0, "precision": 0.0, "auc": 0.0, "rmse_m": None, "switches": 0,
                      "frames": len(truth) - 1, "hidden_frames": 0, "hidden_frames_correct": 0,
                      "start_failed": str(exc)}
            continue
        row[t] = {k: ev[k] for k in HELDOUT_KEYS}
    return row


def run_split(config: Config, split: str, n: int, progress: bool = True) -> dict:
    """Per generated scenario of ``split`` (one per worker process): its layout, tracker seed and each tracker's
    :data:`HELDOUT_KEYS`."""
    from scenarios.parallel import parallel_map

    paths = generated_paths(split, n, Path(config.datasets))
    seeds = list(config.tracker_seeds)
    tasks = [(str(p), seeds[i % len(seeds)], config.seed, str(config.datasets), config.frames,
              list(config.trackers)) for i, p in enumerate(paths)]
    rows = parallel_map(heldout_task, tasks, workers=config.workers, progress=progress, desc=f"{split} scenarios",
                        unit="scenario", fresh=True)  # MIL carries hidden state from run to run in a process
    return {p.stem: r for p, r in zip(paths, rows)}


def distribution(per_scenario: dict, tracker: str) -> dict:
    """The success distribution of ``tracker`` over scenarios: ``mean`` with its 95 % bootstrap interval
    ``mean_ci95`` (over scenarios), ``median``, ``std``, ``p10``, ``worst`` (and which scenario), ``best``;
    switches to an occluder in total and the scenarios with any; hidden frames answered with no box."""
    from algorithms.metrics.intervals import bootstrap_mean, spread

    rows = {sc: r[tracker] for sc, r in per_scenario.items() if tracker in r}
    if not rows:
        return {"n": 0}
    succ = np.array([r["success"] for r in rows.values()], dtype=float)
    sp = spread(succ)
    lo, hi = bootstrap_mean(succ)
    return {"n": sp["n"], "mean": sp["mean"], "mean_ci95": [lo, hi], "median": sp["median"], "std": sp["std"],
            "p10": sp["p10"], "worst": sp["min"], "worst_scenario": min(rows, key=lambda s: rows[s]["success"]),
            "best": sp["max"],
            "switches": int(sum(r["switches"] for r in rows.values())),
            "scenarios_with_switch": int(sum(r["switches"] > 0 for r in rows.values())),
            "hidden_frames": int(sum(r["hidden_frames"] for r in rows.values())),
            "hidden_frames_correct": int(sum(r["hidden_frames_correct"] for r in rows.values())),
            "start_failures": sorted(sc for sc, r in rows.items() if r.get("start_failed"))}


def by_layout(per_scenario: dict, tracker: str) -> dict:
    """Mean success of ``tracker`` per generator layout (``{layout: {"n", "mean"}}``)."""
    out: dict[str, list] = {}
    for r in per_scenario.values():
        if tracker in r:
            out.setdefault(r["layout"], []).append(r[tracker]["success"])
    return {k: {"n": len(v), "mean": float(np.mean(v))} for k, v in sorted(out.items())}


def run_heldout(config: Config, progress: bool = True) -> dict:
    """``{tracker: distribution, ..., "n", "split", "generator_seeds", "by_layout", "per_scenario"}`` of the
    first ``config.heldout`` held-out scenarios."""
    from scenarios.authoring.generate_xz import split_seeds

    per = run_split(config, "heldout", config.heldout, progress)
    out = {t: distribution(per, t) for t in config.trackers}
    out.update(n=len(per), split="heldout", generator_seeds=split_seeds("heldout", config.heldout),
               by_layout={t: by_layout(per, t) for t in config.trackers}, per_scenario=per)
    return out
