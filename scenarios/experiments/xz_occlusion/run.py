"""``run(config)``: every scenario's dataset, every tracker on it at every tracker seed, the metrics, the targets
and the held-out scenarios."""

from __future__ import annotations

from pathlib import Path

from scenarios.experiments.xz_occlusion.config import FULL_OCCLUSION_FRACTION, NAME, TARGET_ID, Config
from scenarios.experiments.xz_occlusion.data import dataset_for, load_sequence, occluder_boxes, scenario_paths
from scenarios.experiments.xz_occlusion.scoring import run_tracker
from sensors.records import ImageTruth

SUMMARY_KEYS = ("success", "precision", "rmse_m", "switches", "auc", "rmse_px", "frames", "hidden_frames",
                "hidden_frames_correct", "frames_on_occluder")
"""The per-scenario metrics of each tracker in ``result["scenarios"]``."""
PER_FRAME_KEYS = ("overlap", "centre_error_px", "xz_error_m", "boxes", "status", "occluder_boxes", "start_frame")
"""The per-frame outputs of each tracker in ``result["per_frame"]`` (for the plots)."""
TARGET_SUCCESS = 0.9
"""The x-z tracker's target: success at least this in every scenario, and no switch to an occluder."""


def run(config: Config, progress: bool = True) -> dict:
    """Render (or reuse) every selected scenario's dataset and run every selected tracker on it at every tracker
    seed; then the generated held-out scenarios (:mod:`.heldout`). With ``config.select``, only the parameter
    selection on the tuning split (:mod:`.select`)."""
    from scenarios.experiments.base import heldout_stage
    from scenarios.experiments.xz_occlusion.heldout import run_heldout

    if config.select:
        from scenarios.experiments.xz_occlusion.select import select

        return {"seed": config.seed, "trackers": list(config.trackers), "select": select(config, progress)}
    from scenarios.parallel import parallel_map

    paths = scenario_paths(config.scenarios) if config.shipped else []
    trackers, seeds = list(config.trackers), list(config.tracker_seeds)
    out = {"seed": config.seed, "trackers": trackers, "tracker_seeds": seeds,
           "full_occlusion_fraction": FULL_OCCLUSION_FRACTION, "scenarios": {}, "per_frame": {}}
    # one scenario per worker process (rendered there if not cached): the trackers are single-threaded
    tasks = [(str(p), config.seed, str(config.datasets), config.frames, trackers, seeds) for p in paths]
    # (fresh: each in a process of its own, because OpenCV's MIL carries hidden state from run to run)
    for p, (res, per) in zip(paths, parallel_map(scenario_task, tasks, workers=config.workers, progress=progress,
                                                 desc=NAME, unit="scenario", fresh=True)):
        out["scenarios"][p.stem] = res
        out["per_frame"][p.stem] = per
    # speed is machine-dependent: it stays out of the (deterministic) result; see the xz_tracker_frame benchmark
    out["targets_met"] = targets_met(out["scenarios"])
    out["over_seeds"] = over_seeds(out["scenarios"], trackers, seeds)
    if config.heldout:
        with heldout_stage():
            out["heldout"] = run_heldout(config, progress)
    return out


def scenario_task(path: str, scene_seed: int, root: str, frames: int | None, trackers, seeds) -> tuple[dict, dict]:
    """One shipped (or ``--scenarios``) scenario in a worker: its dataset (rendered in this process if not cached)
    and :func:`run_scenario` on it."""
    ds = dataset_for(Path(path), scene_seed, Path(root), 1, progress=False, frames=frames)
    return run_scenario(ds, trackers, seeds, frames)


def run_scenario(ds: Path, trackers, seeds, frames: int | None = None) -> tuple[dict, dict]:
    """``(metrics by tracker, per-frame outputs by tracker plus "truth")`` of one dataset: the metrics and
    per-frame outputs of the first tracker seed, and under ``"by_seed"`` each seed's success, switches, RMSE."""
    fr, truth = load_sequence(ds, frames)
    res, per = {}, {}
    for tracker in trackers:
        by_seed = {"success": [], "switches": [], "rmse_m": []}
        for i, s in enumerate(seeds):
            ev = run_tracker(tracker, fr, truth, s)
            if i == 0:
                res[tracker] = {k: ev[k] for k in SUMMARY_KEYS}
                per[tracker] = {k: ev[k] for k in PER_FRAME_KEYS}
            for k in by_seed:
                by_seed[k].append(ev[k])
        res[tracker]["by_seed"] = by_seed
    tgt = [t.get(TARGET_ID) or ImageTruth() for t in truth]
    per["truth"] = {"box_xyxy": [e.box_xyxy for e in tgt],
                    "visible_fraction": [e.visible_fraction for e in tgt],
                    "occluders": occluder_boxes(truth),
                    "dataset": str(ds)}
    return res, per


def over_seeds(scenarios: dict, trackers, seeds) -> dict:
    """Per tracker, over the tracker seeds: the spread (``algorithms.metrics.intervals.spread``) of the mean
    success over the scenarios, and per scenario the spread of its success and the worst seed's switches."""
    import numpy as np

    from algorithms.metrics.intervals import spread

    out = {}
    for t in trackers:
        rows = [r[t]["by_seed"] for r in scenarios.values() if t in r]
        if not rows:
            continue
        per_seed_mean = np.mean([r["success"] for r in rows], axis=0)
        out[t] = {"mean_success": spread(per_seed_mean),
                  "per_scenario": {sc: {"success": spread(r[t]["by_seed"]["success"]),
                                        "max_switches": int(max(r[t]["by_seed"]["switches"]))}
                                   for sc, r in scenarios.items() if t in r}}
    return out


def targets_met(scenarios: dict) -> dict:
    """Whether the x-z tracker met its targets in every scenario it ran in, at every tracker seed."""
    xz = [r["xz"]["by_seed"] for r in scenarios.values() if "xz" in r]
    return {
        f"xz_success_ge_{TARGET_SUCCESS}_everywhere": all(min(r["success"]) >= TARGET_SUCCESS for r in xz),
        "xz_zero_switches_everywhere": all(max(r["switches"]) == 0 for r in xz),
    }
