"""``run(config)``: every follower on every seeded episode of every scenario kind, and the summary."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenarios import DATA_DIR
from scenarios.experiments.base import heldout_stage
from scenarios.experiments.person_following.config import (
    NAME,
    SELECT_SEED_OFFSET,
    OCCLUSION_KINDS,
    TARGET_SUCCESS,
    Config,
    episode_seed,
)
from scenarios.experiments.person_following.policy import FEED_FORWARD, FEED_FORWARDS, IR_POINT, Follower
from sensors.errors import InputError

SCENARIO_DIR = DATA_DIR / "envs" / "person_following"


def scenario_path(kind: str) -> Path:
    path = SCENARIO_DIR / f"{kind}.toml"
    if not path.exists():
        have = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
        raise InputError("--kinds", None, f"unknown scenario kind {kind!r}; have: {have}")
    return path


def run_episode(kind: str, follower: str, seed: int, image_width: int, max_steps: int | None = None,
                ir_point: str | None = None, feed_forward_s: float | None = None) -> dict:
    """One closed-loop episode of ``follower`` on scenario ``kind`` from ``reset(seed=seed)``: success (the
    episode ran to its time limit without a collision or contact and the target was never lost), collision,
    contact, lost, mean |distance - follow distance| (m), time out of view (s) and steps. ``ir_point``: the
    follower's IR-point mode, ``feed_forward_s`` its feed-forward (s) (``None``: :data:`policy.IR_POINT`'s,
    :data:`policy.FEED_FORWARD`'s)."""
    import cv2

    from sim.envs.person_following import PersonFollowingEnv

    cv2.setNumThreads(1)
    width = int(image_width)
    # the IR-only follower reads no image: its episodes do not render one (the IR noise is the same either way)
    env = PersonFollowingEnv(scenario=scenario_path(kind), image=follower != "ir_only",
                             image_size=(width, width * 3 // 4))
    try:
        obs, info = env.reset(seed=seed)
        rec = env.records
        target = next(g for g in rec["truth"] if g.target)
        box = target.image.box_xyxy
        if box is None:
            raise RuntimeError(f"{kind} seed {seed}: the target starts out of view")
        pol = Follower(follower, env.rig, env.cam.camera.name, (env.robot.min_speed_mps, env.robot.max_speed_mps,
                                                                 env.robot.max_yaw_rate_rad_s),
                       env.task.follow_distance_m, seed=seed, ir_point=ir_point, feed_forward_s=feed_forward_s)
        pol.start(rec["t"], rec["frame"], box, tuple(float(v) for v in info["target_rig_m"]))
        errors, unseen, lost, hit, touch, steps = [], 0, False, "", "", 0
        limit = env.max_steps if max_steps is None else min(env.max_steps, int(max_steps))
        for _ in range(limit):
            rec = env.records
            v, w = pol.act(rec["t"], rec["frame"], rec["ir"])
            obs, reward, term, trunc, info = env.step(np.array([v, w], np.float32))
            steps += 1
            errors.append(abs(info["target_distance_m"] - env.task.follow_distance_m))
            unseen += 0 if info["target_visible"] else 1
            lost |= info["target_lost"]
            if term:
                hit, touch = info["collision"], info["contact"]
            if term or trunc:
                break
        return {"kind": kind, "follower": follower, "ir_point": pol.ir_point_mode,
                "feed_forward_s": pol.feed_forward_s, "seed": int(seed),
                "success": bool(not hit and not touch and not lost), "collision": hit, "contact": touch,
                "lost": bool(lost), "mean_distance_error_m": float(np.mean(errors)),
                "out_of_view_s": float(unseen * env.dt), "steps": steps, "duration_s": float(steps * env.dt)}
    finally:
        env.close()


def run(config: Config, progress: bool = True) -> dict:
    """Every ``(kind, follower, episode)`` of the config, in ``config.workers`` processes. All of it -- the
    selection on development episodes and the reported episodes -- is an evaluation over generated episodes: one
    held-out stage (:func:`~scenarios.experiments.base.heldout_stage`)."""
    for k in config.kinds:
        scenario_path(k)
    with heldout_stage():
        return _run(config, progress)


def _run(config: Config, progress: bool) -> dict:
    from scenarios.parallel import parallel_map

    selection = select_settings(config, progress)
    chosen = selection["chosen"] if selection else {}
    settings = {f: (chosen[f]["ir_point"], chosen[f]["feed_forward_s"]) if f in chosen else default_setting(config, f)
                for f in config.followers}
    jobs = [(k, f, episode_seed(config.seed, i), config.image_width, config.max_steps, *settings[f])
            for k in config.kinds for i in range(config.episodes) for f in config.followers]
    results = parallel_map(run_episode, jobs, workers=config.workers, progress=progress, desc=NAME, unit="episode")
    out = {"seed": config.seed, "episodes": config.episodes, "kinds": list(config.kinds),
           "followers": list(config.followers), "image_width": config.image_width,
           "ir_point": config.ir_point, "ir_points": {f: m for f, (m, _) in settings.items()},
           "feed_forward": {f: ff for f, (_, ff) in settings.items()}, "selection": selection,
           "options": config.options(), "runs": results}
    out["summary"] = summarise(results, config)
    return out


SELECT_CANDIDATES = {"fused": ("tracker", "carried", "ray"), "ir_only": ("tracker", "carried"),
                     "camera_only": (None,)}
"""The IR-point modes each follower is selected from (``camera_only`` uses no IR: ``None``)."""


def select_seed(seed: int) -> int:
    """The seed of the development episodes of a run seeded ``seed``: their episode seeds never meet the
    reported ones (:func:`episode_seed` keeps runs of different seeds apart)."""
    return int(seed) + SELECT_SEED_OFFSET


def _given(config: Config, follower: str) -> tuple[str | None, float | None]:
    """``(IR-point mode, feed-forward s)`` as ``config`` fixes them for ``follower``; ``None`` = left to
    selection (``camera_only``'s mode is always ``None``: it has no IR point)."""
    mode = None if config.ir_point == "selected" or follower == "camera_only" else config.ir_point
    return mode, None if config.feed_forward_s is None else float(config.feed_forward_s)


def candidates(config: Config, follower: str) -> list[tuple[str | None, float]]:
    """The ``(IR-point mode, feed-forward s)`` settings ``follower`` may run with under ``config``: every
    candidate of a setting left to selection, times the one given of the other."""
    mode, ff = _given(config, follower)
    modes = SELECT_CANDIDATES[follower] if mode is None else (mode,)
    return [(m, f) for m in modes for f in (FEED_FORWARDS if ff is None else (ff,))]


def default_setting(config: Config, follower: str) -> tuple[str | None, float]:
    """``follower``'s setting without a selection: what ``config`` gives, else the reference run's choice."""
    mode, ff = _given(config, follower)
    return (IR_POINT[follower] if mode is None else mode), (FEED_FORWARD[follower] if ff is None else ff)


def setting_label(mode: str | None, feed_forward_s: float) -> str:
    """A setting's name in the JSON and the report: ``"ray, feed-forward 1 s"``, ``"no feed-forward"``."""
    ff = f"feed-forward {feed_forward_s:g} s" if feed_forward_s > 0 else "no feed-forward"
    return ff if mode is None else f"{mode}, {ff}"


def select_settings(config: Config, progress: bool = True) -> dict | None:
    """Each follower's setting (:func:`candidates`), chosen by one rule on development episodes: most
    successes over ``config.select_episodes`` episodes of each of ``config.select_kinds`` from
    :func:`select_seed`, then the smaller mean distance error, then the earlier candidate (in the order of
    :func:`candidates`: the modes of :data:`SELECT_CANDIDATES` in turn, each without the feed-forward
    first). Followers with one candidate run none; ``None`` when no follower has two, or with ``select_episodes = 0`` (then :func:`default_setting` applies)."""
    from scenarios.parallel import parallel_map

    n = config.select_episodes
    cands = {f: candidates(config, f) for f in config.followers}
    cands = {f: c for f, c in cands.items() if len(c) > 1}
    if not n or not cands:
        return None
    seed = select_seed(config.seed)
    jobs = [(k, f, episode_seed(seed, i), config.image_width, config.max_steps, m, ff)
            for f, sets in cands.items() for m, ff in sets for k in config.select_kinds for i in range(n)]
    runs = parallel_map(run_episode, jobs, workers=config.workers, progress=progress, desc=f"{NAME} select",
                        unit="episode")
    by: dict = {}
    for (_, f, _, _, _, m, ff), r in zip(jobs, runs):
        by.setdefault((f, m, ff), []).append(r)
    scores = {f: {setting_label(m, ff): {"ir_point": m, "feed_forward_s": ff,
                                         "successes": sum(bool(r["success"]) for r in by[f, m, ff]),
                                         "episodes": len(by[f, m, ff]),
                                         "mean_distance_error_m": _mean([r["mean_distance_error_m"]
                                                                         for r in by[f, m, ff]])}
                  for m, ff in sets} for f, sets in cands.items()}

    def rank(f: str, i: int) -> tuple:
        v = scores[f][setting_label(*cands[f][i])]
        err = v["mean_distance_error_m"]
        return -v["successes"], math.inf if err is None else err, i

    best = {f: cands[f][min(range(len(sets)), key=lambda i: rank(f, i))] for f, sets in cands.items()}
    chosen = {f: {"ir_point": m, "feed_forward_s": ff} for f, (m, ff) in best.items()}
    return {"seed": seed, "episodes": n, "kinds": list(config.select_kinds), "scores": scores, "chosen": chosen}


def _mean(v) -> float | None:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return round(float(np.mean(v)), 4) if v else None


def summarise(results: list[dict], config: Config) -> dict:
    """Per kind and follower: success rate (with its Wilson 95 % interval over episodes), collisions, losses,
    mean distance error (m), mean time out of view (s); and the targets (fused success on the unoccluded kinds,
    fused best on the occlusion kinds)."""
    from algorithms.metrics.intervals import as_list, wilson

    table: dict = {}
    for k in config.kinds:
        table[k] = {}
        for f in config.followers:
            rs = [r for r in results if r["kind"] == k and r["follower"] == f]
            wins = sum(bool(r["success"]) for r in rs)
            table[k][f] = {"episodes": len(rs), "success": _mean([float(r["success"]) for r in rs]),
                           "success_interval": as_list(wilson(wins, len(rs))),
                           "collisions": sum(bool(r["collision"]) for r in rs),
                           "contacts": sum(bool(r.get("contact")) for r in rs), "lost": sum(r["lost"] for r in rs),
                           "mean_distance_error_m": _mean([r["mean_distance_error_m"] for r in rs]),
                           "out_of_view_s": _mean([r["out_of_view_s"] for r in rs])}
    out: dict = {"table": table, "targets": {}}
    if "fused" in config.followers:
        clear = [k for k in config.kinds if k not in OCCLUSION_KINDS]
        if clear:
            rs = [r for r in results if r["follower"] == "fused" and r["kind"] in clear]
            rate = _mean([float(r["success"]) for r in rs])
            out["fused_success_unoccluded"] = rate
            out["fused_success_unoccluded_count"] = [sum(bool(r["success"]) for r in rs), len(rs)]
            out["fused_success_unoccluded_interval"] = as_list(wilson(*out["fused_success_unoccluded_count"]))
            out["targets"]["fused_success_unoccluded_>=90pct"] = bool(rate is not None and rate >= TARGET_SUCCESS)
        occl = [k for k in config.kinds if k in OCCLUSION_KINDS]
        others = [f for f in ("ir_only", "camera_only") if f in config.followers]
        if occl and others:
            out["fused_minus_single_success"] = {k: {o: _paired_difference(results, k, o) for o in others}
                                                 for k in occl}
            out["fused_minus_single_distance_error_m"] = {
                k: {o: _paired_difference(results, k, o, "mean_distance_error_m") for o in others} for k in occl}
            better = {k: all(_better(table[k]["fused"], table[k][o]) for o in others) for k in occl}
            out["fused_beats_single_sensor_on"] = better
            out["targets"]["fused_beats_both_on_occlusion_kinds"] = bool(all(better.values()))
    return out


def _paired_difference(results: list[dict], kind: str, other: str, field: str = "success") -> dict:
    """Fused minus ``other`` mean of ``field`` (``success``, or ``mean_distance_error_m`` in m) on ``kind``,
    paired by episode seed (both drove the same seeds), with the seeded percentile-bootstrap 95 % interval of
    the mean per-seed difference."""
    from algorithms.metrics.intervals import as_list, bootstrap_mean

    by = {(r["follower"], r["seed"]): float(r[field]) for r in results if r["kind"] == kind}
    d = [by[("fused", s)] - by[(other, s)] for (f, s) in sorted(by) if f == "fused" and (other, s) in by]
    return {"difference": _mean(d), "interval": as_list(bootstrap_mean(d)) if d else None, "episodes": len(d)}


def _better(a: dict, b: dict) -> bool:
    """``a`` beats ``b``: a higher success rate, or the same and a smaller mean distance error."""
    if a["success"] != b["success"]:
        return (a["success"] or 0) > (b["success"] or 0)
    return (a["mean_distance_error_m"] or math.inf) < (b["mean_distance_error_m"] or math.inf)
