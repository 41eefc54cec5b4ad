"""``run(config)``: the tuning, every scenario's dataset, every tracker on it, the metrics and the targets."""

from __future__ import annotations

import contextlib
import itertools
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from scenarios.experiments.ir_camera_fusion.config import (
    NAME,
    OCCLUSION_RECOVERY_S,
    SEED_TRACKERS,
    TARGET_RATIO_CAMERA,
    TARGET_SHARE_BETTER,
    TUNING_SCENARIOS,
    TUNING_SEED_OFFSET,
    TUNING_STAGES,
    Config,
    make_tracker,
)
from scenarios.experiments.ir_camera_fusion.data import Sequence, dataset_for, load_sequence, scenario_paths
from scenarios.experiments.ir_camera_fusion.scoring import error_curve, score

PER_FRAME_KEYS = ("boxes", "modes", "status", "ir_point_px", "error_curve")
"""The per-frame outputs of each tracker in ``result["per_frame"]`` (for the plots); the rest is its score."""


def run_tracker(name: str, seq: Sequence, params=None, seed: int = 0, init=None) -> dict:
    """One tracker on one sequence: its scores (when the sequence has truth) and per-frame outputs, from the
    start frame on. ``init``: ``(frame index, box_xyxy px, point (x, y) rig frame m)``; default: the target's
    truth box and point at ``seq.start()`` (the dissertation's user input)."""
    return run_trackers(seq, [(name, params, seed)], init)[0]


def run_trackers(seq: Sequence, specs, init=None) -> list[dict]:
    """Several trackers stepped together through one sequence, one frame at a time: ``specs`` are
    ``(name, params, seed)``, the outputs those of :func:`run_tracker` for each, in order. Stepped together,
    their patch features share each frame's integral images (:func:`~algorithms.tracking.ir_camera.features.
    shared_frames`), which gives the same features -- and so the same outputs -- as running them one by one,
    at a fraction of the cost. (OpenCV's MIL shares nothing, but its output depends on the MIL trackers run
    before it in the same process, stepped together or not: the experiment gives each sequence a fresh one.)"""
    from algorithms.tracking.ir_camera.features import shared_frames

    if init is None:
        k0 = seq.start()
        init = (k0, seq.images[k0].box_xyxy, seq.points[k0])
    k0, box0, point0 = init
    runs = [_Recorder(make_tracker(name, seq.rig, params, seed, seq.camera)) for name, params, seed in specs]
    with shared_frames() if len(runs) > 1 else contextlib.nullcontext():
        for r in runs:
            r.tracker.init(seq.frames[k0], box0, point_rig_m=point0)
        t_prev = seq.frames[k0].t
        for k in range(k0 + 1, len(seq.frames)):
            f = seq.frames[k]
            ir = seq.ir_between(t_prev, f.t)
            t_prev = f.t
            for r in runs:
                r.add(k, r.tracker.update(f, ir))
    images = seq.images[k0 + 1:]
    times = [f.t for f in seq.frames[k0 + 1:]]
    return [r.result(k0, images, times, seq.fps) for r in runs]


class _Recorder:
    """One tracker of :func:`run_trackers` and what it reported frame by frame."""

    def __init__(self, tracker):
        self.tracker = tracker
        self.boxes, self.modes, self.status, self.ir_px, self.failures, self.restarts = [], [], [], [], [], []
        self.prev_fail = self.prev_restart = 0

    def add(self, k: int, s) -> None:
        self.boxes.append(None if s.box_xyxy is None else [round(float(v), 2) for v in s.box_xyxy])
        self.modes.append(getattr(s, "mode", None))
        self.status.append(s.status)
        p = getattr(s, "ir_point_px", None)
        self.ir_px.append(None if p is None else [round(float(v), 1) for v in p])
        if getattr(s, "failures", 0) > self.prev_fail:
            self.failures.append(k)
        if getattr(s, "restarts", 0) > self.prev_restart:
            self.restarts.append(k)
        self.prev_fail, self.prev_restart = getattr(s, "failures", 0), getattr(s, "restarts", 0)

    def result(self, k0: int, images, times, fps: float) -> dict:
        out = score(self.boxes, self.status, images, times, fps, {"failures": self.failures,
                                                                   "restarts": self.restarts})
        out.update(start_frame=k0, boxes=self.boxes, modes=self.modes, status=self.status, ir_point_px=self.ir_px,
                   error_curve=error_curve(self.boxes, images, fps))
        return out


def tune(seed: int, root: Path, workers: int, progress: bool = False) -> dict:
    """The trackers' settings chosen stage by stage (:data:`TUNING_STAGES`): in each stage its tracker runs
    every combination of the stage's grid, with the earlier stages' choices in place, on the tuning scenarios
    rendered at ``seed + TUNING_SEED_OFFSET``; the lowest mean track error wins (the first of equals, in grid
    order). A stage's runs are spread over ``workers`` processes (each task one sequence and a share of the
    grid); every run depends on its settings and ``seed`` alone, so the choice does not depend on ``workers``."""
    from algorithms.tracking.ir_camera import IRCameraParams
    from scenarios.parallel import parallel_map

    paths = scenario_paths(TUNING_SCENARIOS)
    names = [p.stem for p in paths]
    dirs = [str(dataset_for(p, seed + TUNING_SEED_OFFSET, root, workers)) for p in paths]
    selected: dict = {}
    stages = []
    for tracker, grid in TUNING_STAGES:
        keys = list(grid)
        combos = list(itertools.product(*(grid[k] for k in keys)))
        params = [replace(IRCameraParams(), **selected, **dict(zip(keys, c))) for c in combos]
        shares = [range(len(combos))[j::max(1, workers)] for j in range(min(max(1, workers), len(combos)))]
        cells = [(q, share) for q in range(len(names)) for share in shares]
        runs = parallel_map(_tuning_errors, [(dirs[q], names[q], tracker, tuple(params[i] for i in share), seed)
                                             for q, share in cells],
                            workers=workers, progress=progress, desc=f"{NAME} tuning {tracker}", unit="task")
        errs = [[math.inf] * len(names) for _ in combos]
        for (q, share), res in zip(cells, runs):
            for i, e in zip(share, res):
                errs[i][q] = e if e is not None else math.inf
        table = [{**dict(zip(keys, c)), "mean_track_error_px": round(float(np.mean(e)), 3)} for c, e in zip(combos, errs)]
        best = min(table, key=lambda r: r["mean_track_error_px"])
        stage = {k: best[k] for k in keys}
        selected.update(stage)
        stages.append({"tracker": tracker, "selected": stage, "grid": table})
    return {"selected": selected, "stages": stages, "scenarios": list(TUNING_SCENARIOS),
            "seed": seed + TUNING_SEED_OFFSET, "selected_on": (
                f"{len(names)} tuning scenarios rendered with seed {seed + TUNING_SEED_OFFSET} (not the reported "
                "seed), lowest mean track error")}


def _tuning_errors(ds_dir: str, name: str, tracker: str, params: tuple, seed: int) -> list:
    """Mean track errors (px, ``None`` = no score) of ``tracker`` on one tuning sequence at each of ``params``
    (a worker's task)."""
    seq = load_sequence(Path(ds_dir), name)
    return [r["mean_track_error_px"] for r in run_trackers(seq, [(tracker, p, seed) for p in params])]


def run(config: Config, progress: bool = True) -> dict:
    """Tune (unless ``config.tune`` is off), render or reuse every selected scenario and run every tracker
    (each sequence in a fresh process, ``config.workers`` at a time)."""
    from algorithms.tracking.ir_camera import IRCameraParams
    from scenarios.parallel import parallel_map

    root = Path(config.datasets)
    tuning = tune(config.seed, root, config.workers, progress) if config.tune else None
    params = replace(IRCameraParams(), **(tuning["selected"] if tuning else {}))
    paths = scenario_paths(config.scenarios)
    out = {"seed": config.seed, "trackers": list(config.trackers), "params": _params_dict(params),
           "tuning": tuning, "sequences": {}, "per_frame": {}}
    datasets = {p.stem: dataset_for(p, config.seed, root, config.workers, progress) for p in paths}
    seeds = [config.seed + j for j in range(config.tracker_seeds)]
    seed_trackers = tuple(t for t in SEED_TRACKERS if t in config.trackers) if len(seeds) > 1 else ()
    # one fresh process per sequence: OpenCV's MIL carries hidden state from one run to the next in a process.
    # The same task reruns the seed trackers at the extra seeds, on the frames it has already read.
    runs = parallel_map(_sequence_runs, [(str(datasets[p.stem]), p.stem, tuple(config.trackers), params, config.seed,
                                          seed_trackers, tuple(seeds[1:])) for p in paths],
                        workers=config.workers, progress=progress, desc=NAME, unit="sequence", fresh=True)
    extra = {}
    for p, (res, per, more) in zip(paths, runs):
        out["sequences"][p.stem] = res
        out["per_frame"][p.stem] = per
        extra[p.stem] = more
    out["summary"] = summarise(out["sequences"])
    unseen = {n: r for n, r in out["sequences"].items() if n not in TUNING_SCENARIOS}
    if tuning and unseen and len(unseen) < len(out["sequences"]):
        out["summary_not_tuned_on"] = {**summarise(unseen), "names": sorted(unseen)}
    if seed_trackers:
        out["over_tracker_seeds"] = over_tracker_seeds(seed_trackers, seeds, out["sequences"], extra)
    return out


def _sequence_runs(ds_dir: str, name: str, trackers: tuple, params, seed: int, seed_trackers: tuple = (),
                   extra_seeds: tuple = ()) -> tuple[dict, dict, dict]:
    """Every tracker on one sequence (a worker's task): ``(scores by tracker, per-frame outputs by tracker and
    the truth, {tracker: {seed: (mean track error px, success)}} of ``seed_trackers`` at ``extra_seeds``)``, all
    of them stepped together (:func:`run_trackers`)."""
    seq = load_sequence(Path(ds_dir), name)
    res, per = {}, {}
    specs = [(t, params if t in ("fused", "camera_only", "ir_only") else None, seed) for t in trackers]
    reruns = [(t, params, s) for t in seed_trackers for s in extra_seeds]
    evs = run_trackers(seq, specs + reruns)
    for t, ev in zip(trackers, evs):
        per[t] = {**{k: ev.pop(k) for k in PER_FRAME_KEYS}, "start_frame": ev["start_frame"]}
        res[t] = ev
    per["truth"] = {"box_xyxy": [None if g is None or g.box_xyxy is None else list(g.box_xyxy) for g in seq.images],
                    "visible_fraction": [None if g is None else g.visible_fraction for g in seq.images],
                    "fps": seq.fps, "dataset": ds_dir}
    return res, per, _by_seed(seed_trackers, reruns, evs[len(specs):])


def seed_scores(seq: Sequence, trackers, params, seeds) -> dict:
    """``{tracker: {seed: (mean track error px, success)}}`` of ``trackers`` on ``seq`` at each of ``seeds``."""
    specs = [(t, params, s) for t in trackers for s in seeds]
    return _by_seed(trackers, specs, run_trackers(seq, specs))


def _by_seed(trackers, specs, evs) -> dict:
    out = {t: {} for t in trackers}
    for (t, _, s), ev in zip(specs, evs):
        out[t][s] = (ev["mean_track_error_px"], ev["success"])
    return out


def over_tracker_seeds(trackers, seeds: list, first: dict, extra: dict) -> dict:
    """The headline figures at every tracker seed: per seed, the trackers' mean error and success over sequences
    and the share of sequences where fused beats camera-only; their spread over seeds. ``first``: the sequences'
    scores at ``seeds[0]`` (``result["sequences"]``); ``extra``: :func:`seed_scores` of every sequence at the
    others."""
    from algorithms.metrics.intervals import spread

    names = list(first)
    runs = [extra[n] for n in names]
    per_seed = []
    for s in seeds:
        row = {"seed": s}
        table = {n: ({t: (first[n][t]["mean_track_error_px"], first[n][t]["success"]) for t in trackers}
                     if s == seeds[0] else {t: r[t][s] for t in trackers}) for n, r in zip(names, runs)}
        for t in trackers:
            row[f"{t}_mean_track_error_px"] = _mean([table[n][t][0] for n in names])
            row[f"{t}_success"] = _mean([table[n][t][1] for n in names])
        if {"fused", "camera_only"} <= set(trackers):
            pairs = [(table[n]["fused"][0], table[n]["camera_only"][0]) for n in names
                     if table[n]["fused"][0] is not None and table[n]["camera_only"][0] is not None]
            row["fused_better_than_camera_only_share"] = _round(float(np.mean([a < b for a, b in pairs]))) \
                if pairs else None
        per_seed.append(row)
    keys = [k for k in per_seed[0] if k != "seed"]
    return {"seeds": list(seeds), "per_seed": per_seed,
            "spread": {k: spread([math.nan if r[k] is None else r[k] for r in per_seed]) for k in keys}}


def _params_dict(params) -> dict:
    from dataclasses import asdict

    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(params).items()}


def summarise(sequences: dict) -> dict:
    """Across sequences: mean errors per tracker, the share where the fused tracker beats both single-sensor
    trackers, the fused / camera-only ratio, the occlusion recoveries and the targets."""
    names = sorted({t for r in sequences.values() for t in r})
    err = {t: [r[t]["mean_track_error_px"] for r in sequences.values() if t in r] for t in names}
    mean_err = {t: _mean(v) for t, v in err.items()}
    from algorithms.metrics.intervals import as_list, bootstrap_mean, wilson

    out = {"sequences": len(sequences), "mean_track_error_px": mean_err,
           "mean_track_error_px_interval": {t: as_list(bootstrap_mean([x for x in v if x is not None]), 4)
                                            for t, v in err.items()},
           "success_interval": {t: as_list(bootstrap_mean([r[t]["success"] for r in sequences.values()
                                                             if t in r and r[t]["success"] is not None]), 4)
                                for t in names},
           "success": {t: _mean([r[t]["success"] for r in sequences.values() if t in r]) for t in names},
           "restarts": {t: sum(len(r[t]["restarts"]) for r in sequences.values() if t in r) for t in names},
           "lost_while_visible": {t: sum(r[t]["lost_while_visible"] for r in sequences.values() if t in r)
                                  for t in names}}
    if {"fused", "camera_only", "ir_only"} <= set(names):
        better = [r["fused"]["mean_track_error_px"] < min(r["camera_only"]["mean_track_error_px"],
                                                          r["ir_only"]["mean_track_error_px"])
                  for r in sequences.values() if _finite(r["fused"], r["camera_only"], r["ir_only"])]
        ratios = [r["fused"]["mean_track_error_px"] / r["camera_only"]["mean_track_error_px"]
                  for r in sequences.values() if _finite(r["fused"], r["camera_only"])
                  and r["camera_only"]["mean_track_error_px"] > 0]
        share = float(np.mean(better)) if better else math.nan
        ratio = _mean(ratios)
        out.update(fused_better_than_both_share=_round(share), fused_over_camera_only_ratio=ratio,
                   fused_better_than_both_count=[int(sum(better)), len(better)],
                   fused_better_than_both_interval=as_list(wilson(int(sum(better)), len(better)), 4),
                   fused_over_camera_only_ratio_interval=as_list(bootstrap_mean(ratios), 4))
        out["targets"] = {"fused_better_than_both_on_90pct": bool(share >= TARGET_SHARE_BETTER),
                          "fused_at_most_0.6_of_camera_only": bool(ratio is not None and ratio <= TARGET_RATIO_CAMERA)}
    if {"fused", "camera_only"} <= set(names):
        failed = [n for n, r in sequences.items() if r["camera_only"]["off_target_spells_s"]
                  or any(s is None or s > OCCLUSION_RECOVERY_S for s in r["camera_only"]["recovery_s"])]
        detected = [n for n in failed if sequences[n]["fused"]["failures"]]
        out["camera_only_failed"] = failed
        out["camera_only_failures_detected_by_fused"] = detected
        out.setdefault("targets", {})["camera_only_failures_detected"] = bool(len(detected) == len(failed))
    if "fused" in names:
        rec = [(name, s) for name, r in sequences.items() for s in r["fused"]["recovery_s"]]
        out["fused_recoveries"] = [{"sequence": n, "seconds": s} for n, s in rec]
        out.setdefault("targets", {})["fused_back_within_1s_after_every_occlusion"] = bool(
            rec and all(s is not None and s <= OCCLUSION_RECOVERY_S for _, s in rec))
    return out


def _finite(*rs) -> bool:
    return all(r["mean_track_error_px"] is not None for r in rs)


def _mean(values) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return round(float(np.mean(v)), 3) if v else None


def _round(v) -> float | None:
    return None if v is None or not math.isfinite(v) else round(float(v), 4)
