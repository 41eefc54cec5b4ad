"""Held-out randomised highway scenes: every selected parameter chosen on a tuning split of generated
scenarios, the methods scored on a disjoint held-out split (:mod:`scenarios.authoring.generate_highway`).

* **Tuning split**: ``tuning_scenes`` scenarios of stream ``[seed, 41, 0, 0]``. On their frames the extension's
  (cue, rank order, cost, gate) and its RCS prior are selected from ``GP_GRID`` (:class:`.selection.GridScore`),
  and -- so that the baselines are tuned by the same procedure on the same data -- a gate (``GATES_M2``) for
  each of Eq. 29 and Hungarian.
* **Held-out split**: ``heldout_scenes`` scenarios in ``seeds`` blocks ("scene seeds"), block ``k`` from
  stream ``[seed, 41, 1, k]``; never seen by any selection. Each scenario has its own lanes, density, vehicle
  mix, staged pair, missing return, camera height and pitch; ``frames`` frames each (new traffic episodes
  as they end), simulated from the scenario's own ``seed``.

Where truth enters: the truth detector's boxes (true boxes + ``box_noise_px`` noise, misses and false
alarms as configured); the per-scenario size-law calibration (a car at known ranges, Figs. 27-28); the
camera's height and pitch (the rig, a calibration); the tuning split's labels (which return is whose) for the
selection and the RCS prior. It does not enter any method on the held-out split: there the labels only score.

Metrics: pooled accuracy per method (``HELDOUT_METHODS``) with a 95 % Wilson interval over detected
vehicles and a cluster bootstrap over scenarios; the accuracy of each scene seed and their spread; the
per-scenario distribution (mean, 10th percentile, worst); each method's paired difference from Eq. 29 as
written with its cluster-bootstrap interval.
"""

from __future__ import annotations

import time

import numpy as np

from algorithms.association.hungarian import associate_hungarian
from algorithms.association.rank_constrained import associate_rank_constrained
from algorithms.metrics.association import return_owners
from algorithms.metrics.intervals import spread
from scenarios.authoring.generate_highway import GENERATOR_STREAM, SPLITS, as_scenario, generate_split
from scenarios.experiments.radar_vision.config import EXTENSION, GP_KEYS
from scenarios.experiments.radar_vision.harness import make_scenario_simulator, progress_bar
from scenarios.experiments.radar_vision.scoring import score_scene
from scenarios.experiments.radar_vision.selection import GridScore, calibrate, extension_info, fit_rcs_prior
from scenarios.experiments.radar_vision.tally import cluster_bootstrap, paired_difference, wilson_interval
from sim.highway.truth_detector import TruthBoxDetector

GATED = {"rank_constrained_gated": associate_rank_constrained, "hungarian_gated": associate_hungarian}
"""Baselines with a gate selected on the tuning split (Eq. 29's and Hungarian's size-law squared cost)."""
HELDOUT_METHODS = ("rank_constrained", "hungarian", *GATED, EXTENSION)
METHOD_NAMES = {"rank_constrained": "dissertation's Eq. 29 as written",
                "hungarian": "Hungarian baseline",
                "rank_constrained_gated": "Eq. 29 + gate tuned on the tuning split (baseline)",
                "hungarian_gated": "Hungarian baseline + gate tuned on the tuning split",
                EXTENSION: f"our extension ({EXTENSION})"}
GATES_M2 = (None, 1.0, 4.0, 9.0, 16.0, 25.0, 49.0, 100.0, 225.0, 400.0, 900.0)
"""Gate candidates (m^2 of the squared size-law cost; ``None`` = no gate, Eq. 29's min(n, m) pairs)."""
SIM_STREAM = 40
"""A generated scenario's scenes come from ``default_rng([scenario seed, 40])``."""


def scenario_frames(sc, frames: int, *, cfar: str, truth_kw: dict, radar_scans: int = 1):
    """``(samples, geometry)`` of one scenario: ``frames`` truth-detector frames ``(scene, boxes, sources)``
    and ``(size constant px^2 m^2, intrinsics, extrinsics, radar position m)`` from its own calibration."""
    rng = np.random.default_rng([sc.scenario.seed, SIM_STREAM])
    sim = make_scenario_simulator(sc, rng, cfar=cfar, radar_scans=radar_scans)
    const = calibrate(sim, rng)["size_constant_px2_m2"]
    k = sim.camera.intrinsics
    det = TruthBoxDetector(rng=rng, **truth_kw)
    samples = []
    for _ in range(frames):
        scene = sim.next_scene(sc.scenario.name)
        dets, srcs = det.detect_with_sources(scene.truths, (k.width, k.height))
        samples.append((scene, np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4), srcs))
    geometry = (const, k, sim.camera.extrinsics, sim.radar_spec.position_m)
    sim.close()
    return samples, geometry


def _want(scene, srcs):
    """Each detection's correct return index (-1: none) and which detections are real vehicles."""
    ranges = np.array([d.range_m for d in scene.scan.detections], dtype=float)
    owners = return_owners(ranges, scene.radar_true_ranges_m, scene.radar_ids)
    owner_of = {o: j for j, o in enumerate(owners) if o is not None}
    want = np.array([owner_of.get(s, -1) for s in srcs], dtype=int)
    return ranges, want, np.array([s is not None for s in srcs], dtype=bool)


def _gated_correct(method: str, gate, scene, boxes, srcs, const) -> int:
    ranges, want, real = _want(scene, srcs)
    a = GATED[method](ranges, boxes, const, skip_cost=gate)
    return int(np.sum((np.asarray(a.detection_to_return, dtype=int).reshape(-1) == want) & real))


def select_on_tuning(scenarios: list, frames: int, *, cfar: str, truth_kw: dict, radar_scans: int = 1,
                     progress: bool = False) -> dict:
    """The extension (``GP_GRID``) and the two baselines' gates (``GATES_M2``) selected on the tuning split."""
    t0 = time.perf_counter()
    data = [scenario_frames(sc, frames, cfar=cfar, truth_kw=truth_kw, radar_scans=radar_scans)
            for sc in progress_bar(scenarios, len(scenarios), "radar-vision (held-out: tuning split)", progress)]
    fy = data[0][1][1].fy if data else 1.0
    grid = GridScore(fit_rcs_prior([s for samples, _ in data for s in samples], fy))
    gate_ok = {m: np.zeros(len(GATES_M2), dtype=int) for m in GATED}
    vehicles = 0
    for samples, (const, k, ext, radar_pos) in data:
        for scene, boxes, srcs in samples:
            grid.add(scene, boxes, srcs, const, k, ext, radar_pos)
            vehicles += sum(s is not None for s in srcs)
            for m in GATED:
                gate_ok[m] += [_gated_correct(m, g, scene, boxes, srcs, const) for g in GATES_M2]
    n = len(scenarios)
    ext = grid.best(f"the tuning split: {n} generated scenarios x {frames} frames, stream [seed, {GENERATOR_STREAM}, "
                    "0, 0] (never the held-out split)", n * frames, time.perf_counter() - t0)
    gates = {}
    for m, ok in gate_ok.items():
        b = int(np.argmax(ok))  # first maximum: no gate wins a tie
        gates[m] = {"skip_cost_m2": GATES_M2[b], "tuning_accuracy": float(ok[b] / vehicles) if vehicles else None,
                    "candidates": [{"skip_cost_m2": g, "accuracy": float(c / vehicles) if vehicles else None}
                                   for g, c in zip(GATES_M2, ok)]}
    return {"extension": ext, "gates": gates, "tuning_vehicles": vehicles, "seconds": round(time.perf_counter() - t0, 2)}


def score_heldout_scenario(sc, block: int, frames: int, selected: dict, *, cfar: str, truth_kw: dict,
                           radar_scans: int = 1) -> dict:
    """One held-out scenario's counts: detected vehicles and correct ones per ``HELDOUT_METHODS``."""
    samples, (const, k, ext_pose, radar_pos) = scenario_frames(sc, frames, cfar=cfar, truth_kw=truth_kw,
                                                               radar_scans=radar_scans)
    correct = {m: 0 for m in HELDOUT_METHODS}
    detected = 0
    for scene, boxes, srcs in samples:
        tally, _ = score_scene(scene, boxes, srcs, const, k, ext_pose, radar_pos, None, selected["extension"])
        detected += tally.detected
        for m in ("rank_constrained", "hungarian", EXTENSION):
            correct[m] += tally.correct[m]
        for m in GATED:
            correct[m] += _gated_correct(m, selected["gates"][m]["skip_cost_m2"], scene, boxes, srcs, const)
    t = sc.traffic
    cam = sc.sensor_rig.camera[0]
    return {"name": sc.scenario.name, "seed_block": block, "frames": frames, "detected": detected,
            "correct": correct, "lanes": sc.road.lanes, "density_per_km_lane": t.density_per_km_lane,
            "staged": t.staged, "cars_only": set(t.class_mix) == {"car"},
            "missing_returns": sc.radar.missing_returns, "camera_height_m": cam.position_m[2],
            "camera_pitch_deg": cam.pitch_deg}


def heldout_metrics(records: list[dict], seeds: int) -> dict:
    """Pooled accuracy with intervals, per-seed accuracy and spread, per-scenario distribution, differences."""
    n = np.array([r["detected"] for r in records], dtype=float)
    c = {m: np.array([r["correct"][m] for r in records], dtype=float) for m in HELDOUT_METHODS}
    tot = int(n.sum())
    acc = {m: float(c[m].sum() / tot) if tot else None for m in HELDOUT_METHODS}
    intervals = {m: {"wilson": wilson_interval(int(c[m].sum()), tot), "cluster_bootstrap": cluster_bootstrap(c[m], n),
                     "clusters": len(records)} for m in HELDOUT_METHODS}
    blocks = [b for b in range(seeds) if any(r["seed_block"] == b for r in records)]
    per_seed = {}
    for m in HELDOUT_METHODS:
        vals = []
        for b in blocks:
            sel = [r for r in records if r["seed_block"] == b]
            d = sum(r["detected"] for r in sel)
            vals.append(float(sum(r["correct"][m] for r in sel) / d) if d else None)
        per_seed[m] = vals
    per_scene = {m: spread([c[m][i] / n[i] for i in range(len(records)) if n[i] > 0]) for m in HELDOUT_METHODS}
    diff = {m: paired_difference(c[m], c["rank_constrained"], n) for m in HELDOUT_METHODS[1:]}
    return {"accuracy": acc, "accuracy_interval": intervals, "per_seed_accuracy": per_seed,
            "per_seed_spread": {m: spread([v for v in per_seed[m] if v is not None]) for m in HELDOUT_METHODS},
            "per_scenario": {m: {k: per_scene[m][k] for k in ("n", "mean", "p10", "min")} for m in HELDOUT_METHODS},
            "difference_vs_eq29": diff}


def run_heldout(seed: int, n_heldout: int, n_tuning: int, seeds: int, frames: int, *, cfar: str = "os",
                truth_kw: dict | None = None, radar_scans: int = 1, progress: bool = False) -> dict:
    """Select on the tuning split, score on the held-out split (module docstring); the JSON block ``heldout``."""
    t0 = time.perf_counter()
    truth_kw = dict(truth_kw or {})
    tuning = [as_scenario(d) for d in generate_split(seed, "tuning", n_tuning, 0)]
    per_block = [n_heldout // seeds + (1 if b < n_heldout % seeds else 0) for b in range(seeds)]
    held = [(b, as_scenario(d)) for b in range(seeds) for d in generate_split(seed, "heldout", per_block[b], b)]
    shared = {s.scenario.seed for s in tuning} & {s.scenario.seed for _, s in held}
    if shared:  # a shared scenario seed would simulate the same scenes in both splits
        raise RuntimeError(f"tuning and held-out splits share scenario seeds {sorted(shared)}")
    selected = select_on_tuning(tuning, frames, cfar=cfar, truth_kw=truth_kw, radar_scans=radar_scans,
                                progress=progress)
    records = [score_heldout_scenario(sc, b, frames, selected, cfar=cfar, truth_kw=truth_kw, radar_scans=radar_scans)
               for b, sc in progress_bar(held, len(held), "radar-vision (held-out split)", progress)]
    out = {"scenarios": len(records), "frames_per_scenario": frames, "seeds": seeds,
           "detected_vehicles": int(sum(r["detected"] for r in records)), "methods": dict(METHOD_NAMES),
           "splits": {"tuning": {"stream": f"[seed, {GENERATOR_STREAM}, {SPLITS.index('tuning')}, 0]",
                                 "scenarios": len(tuning), "vehicles": selected["tuning_vehicles"]},
                      "heldout": {"streams": f"[seed, {GENERATOR_STREAM}, {SPLITS.index('heldout')}, k], "
                                             f"k = 0..{seeds - 1}", "scenarios": len(records)},
                      "shared_scenario_seeds": 0},
           "extension": {**{k: selected["extension"][k] for k in GP_KEYS},
                         **{k: v for k, v in extension_info(selected["extension"]).items() if k != "grid"},
                         "tuning_accuracy": max((g["accuracy"] or 0.0) for g in selected["extension"]["grid"])},
           "gates": selected["gates"], "tuning_seconds": selected["seconds"],
           **heldout_metrics(records, seeds), "scenes": records}
    out["seconds"] = round(time.perf_counter() - t0, 2)
    return out
