"""``run(config)``: every scenario's dataset, every tracker on it, the metrics and the targets."""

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
    """Render (or reuse) every selected scenario's dataset and run every selected tracker on it."""
    from tqdm import tqdm

    paths = scenario_paths(config.scenarios)
    trackers = list(config.trackers)
    seed = config.seed
    out = {"seed": seed, "trackers": trackers, "full_occlusion_fraction": FULL_OCCLUSION_FRACTION,
           "scenarios": {}, "per_frame": {}}
    bar = tqdm(total=len(paths) * len(trackers), desc=NAME, unit="run", disable=not progress)
    try:
        for p in paths:
            bar.set_postfix_str(f"{p.stem}: dataset")
            ds = dataset_for(p, seed, Path(config.datasets), config.workers, progress=False, frames=config.frames)
            res, per = _run_scenario(ds, trackers, seed, config.frames, bar, p.stem)
            out["scenarios"][p.stem] = res
            out["per_frame"][p.stem] = per
    finally:
        bar.close()
    # speed is machine-dependent: it stays out of the (deterministic) result; see the xz_tracker_frame benchmark
    out["targets_met"] = targets_met(out["scenarios"])
    return out


def _run_scenario(ds: Path, trackers, seed: int, frames: int | None, bar, name: str) -> tuple[dict, dict]:
    """``(metrics by tracker, per-frame outputs by tracker plus "truth")`` of one dataset."""
    fr, truth = load_sequence(ds, frames)
    res, per = {}, {}
    for tracker in trackers:
        bar.set_postfix_str(f"{name}: {tracker}")
        ev = run_tracker(tracker, fr, truth, seed)
        res[tracker] = {k: ev[k] for k in SUMMARY_KEYS}
        per[tracker] = {k: ev[k] for k in PER_FRAME_KEYS}
        bar.update(1)
    tgt = [t.get(TARGET_ID) or ImageTruth() for t in truth]
    per["truth"] = {"box_xyxy": [e.box_xyxy for e in tgt],
                    "visible_fraction": [e.visible_fraction for e in tgt],
                    "occluders": occluder_boxes(truth),
                    "dataset": str(ds)}
    return res, per


def targets_met(scenarios: dict) -> dict:
    """Whether the x-z tracker met its targets in every scenario it ran in."""
    xz = [r["xz"] for r in scenarios.values() if "xz" in r]
    return {
        f"xz_success_ge_{TARGET_SUCCESS}_everywhere": all(r["success"] >= TARGET_SUCCESS for r in xz),
        "xz_zero_switches_everywhere": all(r["switches"] == 0 for r in xz),
    }
