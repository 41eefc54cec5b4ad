"""The experiment's runs: the truth-detector run, the HOG run, the Swerling-1 check, and :func:`run` that
does them all, in parallel processes.

Without ``--detector`` both detectors run: the truth detector on ``--scenes`` (default 1,000) scenes -- its
metrics are the top-level keys -- and HOG on ``--hog-scenes`` (default 100) rendered scenes, reported under
``hog`` with the same keys (plus ``vision``: precision, recall, threshold, timings). Every run cycles through
the four scene types. What the report draws but the JSON does not hold (example scenes, the trained
detector, the RCS prior's samples) travels with the result as :attr:`RunResult.artefacts`.
"""

from __future__ import annotations

import time

import numpy as np

from algorithms.metrics.intervals import spread
from scenarios.experiments.radar_vision.config import (
    GP_CALIBRATION_STREAM,
    GP_KEYS,
    GP_REFERENCE,
    HOG_STREAM,
    METHODS,
    REFERENCE_COMMAND,
    SCENE_TYPES,
    TRUTH_STREAM,
    Config,
)
from scenarios.experiments.radar_vision.harness import (
    make_simulator,
    progress_bar,
    scene_fingerprint,
    scene_type_cycle,
)
from scenarios.experiments.radar_vision.heldout import run_heldout
from scenarios.experiments.radar_vision.hog_runs import run_hog
from scenarios.experiments.radar_vision.scoring import EpisodeLabels, score_scene
from scenarios.experiments.radar_vision.selection import calibrate, extension_info, select_extension
from scenarios.experiments.radar_vision.tally import Tally, summarise
from sim.highway.scenes import Scene
from sim.highway.truth_detector import TruthBoxDetector


class RunResult(dict):
    """The run's metrics (this dict, JSON-able) and, as ``artefacts``, what only the report needs: example
    scenes (``"truth"``, ``"hog"``), the trained HOG detector, the RCS prior's labelled returns. Pickled or
    copied it is the plain metrics."""

    def __init__(self, metrics: dict, artefacts: dict | None = None):
        super().__init__(metrics)
        self.artefacts = artefacts if artefacts is not None else {}

    def __reduce__(self):
        return dict, (dict(self),)


def interesting(scene: Scene, srcs, tally: Tally) -> bool:
    """A good example for the annotated figure: several detections, staged vehicles seen."""
    n = sum(s is not None for s in srcs)
    if scene.scene_type == "mixed_cars_trucks":
        return tally.staged_total == 2 and n >= 3
    if scene.scene_type == "occluded_vehicle":
        hidden = [g for g in scene.truths if g.staged == "hidden"]
        return bool(hidden) and hidden[0].object_id in scene.radar_ids and n >= 2
    return n >= 3


def run_truth(n_scenes: int, seed: int, *, box_noise_px=1.0, miss_rate=0.0, false_alarm_rate=0.0, cfar="os",
              progress=False, keep_examples=True, skip_cost=None, extension: dict | None = None,
              gp_calibration_scenes: int = 300, swerling: int | None = None, radar_scans: int = 1,
              artefacts: dict | None = None, scene_seeds: int = 5) -> dict:
    """Truth-detector run on ``n_scenes`` scenes in ``scene_seeds`` scene seeds: seed ``k`` draws its share of
    the scenes (the scene types in turn) and its own size-law calibration from stream ``[seed, 40, 1, k]``.
    ``extension``: the extension's parameters (e.g. from :func:`select_extension`); ``None`` selects them here
    on ``gp_calibration_scenes`` separate scenes. With ``keep_examples``, ``artefacts["truth"]`` receives an
    example scene per type. Adds ``per_seed`` (accuracy per scene seed, overall and per type, and its spread)."""
    if extension is None:
        extension = select_extension(gp_calibration_scenes, seed, box_noise_px=box_noise_px, miss_rate=miss_rate,
                                     false_alarm_rate=false_alarm_rate, cfar=cfar, progress=progress,
                                     swerling=swerling, radar_scans=radar_scans, artefacts=artefacts)
    t0 = time.perf_counter()
    tallies = {s: Tally() for s in SCENE_TYPES}
    per_seed: list[dict[str, Tally]] = []
    examples: dict = {}
    prints: set = set()
    calib = None
    truth_kw = dict(box_noise_px=box_noise_px, miss_rate=miss_rate, false_alarm_rate=false_alarm_rate)
    bar = progress_bar(range(n_scenes), n_scenes, "radar-vision (truth)", progress)
    steps = iter(bar)
    for k_seed in range(scene_seeds):
        n_k = n_scenes // scene_seeds + (1 if k_seed < n_scenes % scene_seeds else 0)
        rng = np.random.default_rng([seed, 40, TRUTH_STREAM, k_seed])
        sim = make_simulator(rng, cfar=cfar, swerling=swerling, radar_scans=radar_scans)
        cal_k = calibrate(sim, rng)
        calib = calib or {**cal_k, "per_seed_size_constant_px2_m2": []}
        calib["per_seed_size_constant_px2_m2"].append(cal_k["size_constant_px2_m2"])
        det = TruthBoxDetector(rng=rng, **truth_kw)
        mine = {s: Tally() for s in SCENE_TYPES}
        episode = EpisodeLabels()
        for st in scene_type_cycle(n_k):
            next(steps, None)
            scene = sim.next_scene(st)
            kk = sim.camera.intrinsics
            dets, srcs = det.detect_with_sources(scene.truths, (kk.width, kk.height))
            boxes = np.array([d.box_xyxy for d in dets], dtype=float).reshape(-1, 4)
            tally, info = score_scene(scene, boxes, srcs, cal_k["size_constant_px2_m2"], kk, sim.camera.extrinsics,
                                      sim.radar_spec.position_m, skip_cost, extension,
                                      cluster=(k_seed, *episode.label(scene)))
            tallies[st].merge(tally)
            mine[st].merge(tally)
            prints.add(scene_fingerprint(scene))
            if keep_examples and st not in examples and interesting(scene, srcs, tally):
                examples[st] = (scene, boxes, srcs, info)
        sim.close()
        per_seed.append(mine)
    if artefacts is not None:
        artefacts.setdefault("fingerprints", {})[("reported", int(swerling or 0), int(radar_scans))] = prints
    if keep_examples and artefacts is not None:
        artefacts["truth"] = {"examples": examples, "calibration": calib, "seed": seed}
    out = summarise(tallies, time.perf_counter() - t0, calib, "truth",
                    {"truth_detector": truth_kw, "cfar": cfar, "radar_scans": radar_scans,
                     "skip_cost_m2": skip_cost, "extension": extension_info(extension)})
    out["per_seed"] = seed_spread(per_seed)
    return out


def seed_spread(per_seed: list[dict[str, Tally]]) -> dict:
    """Accuracy of every method per scene seed, overall and per scene type, with its spread
    (:func:`algorithms.metrics.intervals.spread`): ``{"seeds", "accuracy": {m: [..]}, "spread": {m: {..}},
    "by_scene_type": {type: {"accuracy": {m: [..]}, "spread": {m: {..}}}}}``."""
    def block(tallies: list[Tally]) -> dict:
        acc = {m: [float(t.correct[m] / t.detected) if t.detected else None for t in tallies] for m in METHODS}
        return {"accuracy": acc, "spread": {m: spread([v for v in acc[m] if v is not None]) for m in METHODS}}

    merged = []
    for mine in per_seed:
        t = Tally()
        for x in mine.values():
            t.merge(x)
        merged.append(t)
    return {"seeds": len(per_seed), **block(merged),
            "by_scene_type": {st: block([mine[st] for mine in per_seed]) for st in SCENE_TYPES}}


def fluctuation_check(n_scenes: int, n_calibration: int, seed: int, *, cfar="os", progress=False, skip_cost=None,
                      radar_scans: int = 1, artefacts: dict | None = None, scene_seeds: int = 5, **truth_kw) -> dict:
    """The truth-detector run again with Swerling-1 radar returns (Rayleigh amplitude per scan) instead of the
    rig's constant class-mean RCS: the extension re-selected from ``GP_GRID`` on its calibration scenes (same
    streams, fluctuating radar) and scored on ``n_scenes`` scenes. Measures how much of the amplitude cue's gain
    survives realistic RCS fluctuation. With ``radar_scans`` > 1 each return's power is integrated over that
    many consecutive scans (``integrate_amplitudes``), which Swerling-1's scan-to-scan independence rewards.
    Returns ``{"swerling", "radar_scans", "scenes", "extension", "accuracy", "by_scene_type": {type: accuracy},
    "best_calibration_accuracy": {family: accuracy}}``."""
    ext = select_extension(n_calibration, seed, cfar=cfar, progress=progress, swerling=1, radar_scans=radar_scans,
                           artefacts=artefacts, **truth_kw)
    r = run_truth(n_scenes, seed, cfar=cfar, progress=progress, keep_examples=False, skip_cost=skip_cost,
                  extension=ext, swerling=1, radar_scans=radar_scans, scene_seeds=scene_seeds, **truth_kw)
    fams = {"log_or_squared": lambda g: g["cost"] in ("log", "squared"),
            "normalized": lambda g: g["cost"] == "normalized" and not g.get("amp_weight"),
            "normalized_with_amplitude": lambda g: bool(g.get("amp_weight"))}
    best = {k: max((g["accuracy"] for g in ext["grid"] if f(g) and g["accuracy"] is not None), default=None)
            for k, f in fams.items()}
    return {"swerling": 1, "radar_scans": radar_scans, "scenes": r["scenes"], "detected_vehicles": r["detected_vehicles"],
            "extension": {**{k: ext[k] for k in GP_KEYS}, "rcs_prior": ext.get("rcs_prior")}, "accuracy": r["accuracy"],
            "by_scene_type": {st: b["accuracy"] for st, b in r["by_scene_type"].items()},
            "accuracy_interval": r["accuracy_interval"],
            "by_scene_type_interval": {st: b["accuracy_interval"] for st, b in r["by_scene_type"].items()},
            "per_seed": r["per_seed"],
            "best_calibration_accuracy": best}


def split_check(art: dict, n_cal: int, n_reported: int, radar_scans: int, scene_seeds: int) -> dict:
    """The calibration (tuning) and reported scenes of the shipped-type run, and how many scenes they share
    (identical traffic, :func:`.harness.scene_fingerprint`; 0 unless two streams drew the same episode)."""
    fp = art.get("fingerprints", {})
    cal, rep = fp.get(("calibration", 0, radar_scans), set()), fp.get(("reported", 0, radar_scans), set())
    return {"calibration": {"stream": f"[seed, 40, {GP_CALIBRATION_STREAM}]", "scenes": n_cal},
            "reported": {"stream": f"[seed, 40, {TRUTH_STREAM}, k], k = 0..{scene_seeds - 1}", "scenes": n_reported},
            "hog": {"stream": f"[seed, 40, {HOG_STREAM}]",
                    "note": "training, validation and reported episodes drawn one after another"},
            "shared_scenes": len(cal & rep)}


def select_only(config: Config, truth_kw: dict, progress: bool) -> dict:
    """``--select-only``: the selections alone (``REFERENCE_COMMAND``) -- the extension on the shipped scene
    types' calibration scenes against ``GP_REFERENCE``, and the held-out run's tuning-split selections."""
    ext = select_extension(config.gp_calibration_scenes, config.seed, cfar=config.cfar, progress=progress,
                           radar_scans=config.radar_scans, **truth_kw)
    chosen = {k: ext[k] for k in GP_KEYS}
    out = {"mode": "select_only", "command": REFERENCE_COMMAND, "extension": chosen,
           "calibration_scenes": ext["calibration_scenes"], "calibration_vehicles": ext["calibration_vehicles"],
           "calibration_accuracy": max((g["accuracy"] or 0.0) for g in ext["grid"]) if ext["grid"] else None,
           "gp_reference": dict(GP_REFERENCE), "matches_gp_reference": chosen == GP_REFERENCE}
    if config.heldout_scenes > 0:
        from scenarios.experiments.radar_vision.heldout import select_on_tuning
        from scenarios.authoring.generate_highway import as_scenario, generate_split

        tuning = [as_scenario(d) for d in generate_split(config.seed, "tuning", config.tuning_scenes, 0)]
        sel = select_on_tuning(tuning, config.frames_per_scene, cfar=config.cfar, truth_kw=truth_kw,
                               radar_scans=config.radar_scans, progress=progress)
        out["heldout_tuning"] = {"extension": {k: sel["extension"][k] for k in GP_KEYS},
                                 "gates": {m: g["skip_cost_m2"] for m, g in sel["gates"].items()},
                                 "tuning_scenarios": len(tuning), "tuning_vehicles": sel["tuning_vehicles"]}
    return out


def run(config: Config, progress: bool = True) -> RunResult:
    """The experiment: extension selection, the truth-detector run, the Swerling-1 checks, the held-out run and
    the HOG run. Without ``--detector`` these independent blocks (each draws from its own random streams)
    run in ``config.workers`` processes, the longest first; the result does not depend on how many."""
    from scenarios.parallel import parallel_map

    seed, det, cfar = config.seed, config.detector, config.cfar
    truth_kw = dict(box_noise_px=config.box_noise_px, miss_rate=config.miss_rate,
                    false_alarm_rate=config.false_alarm_rate)
    skip = config.skip_cost
    n_cal = config.gp_calibration_scenes
    if config.select_only:
        return RunResult(select_only(config, truth_kw, progress))
    hog_ext = select_extension(0, seed) if n_cal == 0 else None  # None: selected on HOG validation frames
    if det == "hog":
        art: dict = {}
        return RunResult(run_hog(config.scenes or 100, seed, cfar=cfar, progress=progress, skip_cost=skip,
                                 extension=hog_ext, artefacts=art), art)
    scans, n_int, n_fl = config.radar_scans, config.fluctuation_integration_scans, config.fluctuation_scenes
    common = dict(cfar=cfar, skip_cost=skip)
    blocks = [("truth", dict(n_scenes=config.truth_scenes, n_cal=n_cal, seed=seed, radar_scans=scans,
                             scene_seeds=config.scene_seeds, truth_kw=truth_kw, **common))]
    if n_fl > 0 and n_cal > 0:
        fl = dict(n_scenes=n_fl, n_calibration=n_cal, seed=seed, scene_seeds=config.scene_seeds, **common, **truth_kw)
        blocks.append(("fluctuation_check", {**fl, "radar_scans": scans}))
        if n_int > 1:
            blocks.append(("fluctuation_check_integrated", {**fl, "radar_scans": n_int}))
    if config.heldout_scenes > 0:
        blocks.append(("heldout", dict(seed=seed, n_heldout=config.heldout_scenes, n_tuning=config.tuning_scenes,
                                       seeds=config.heldout_seeds, frames=config.frames_per_scene, cfar=cfar,
                                       truth_kw=truth_kw, radar_scans=scans)))
    if det is None and config.hog_scenes > 0:
        blocks.append(("hog", dict(n_scenes=config.hog_scenes, seed=seed, extension=hog_ext, **common)))
    order = sorted(range(len(blocks)), key=lambda i: -BLOCK_COST[blocks[i][0]])
    inner = progress and config.workers <= 1
    done = parallel_map(_block, [(blocks[i][0], blocks[i][1], inner) for i in order], workers=config.workers,
                        progress=progress and not inner, desc="radar-vision", unit="block")
    by_name = {blocks[i][0]: r for i, r in zip(order, done)}
    result, art = by_name.pop("truth")
    result["splits"] = split_check(art, n_cal, config.truth_scenes, scans, config.scene_seeds)
    for name, _ in blocks[1:]:                      # the JSON's key order of the serial run
        metrics, block_art = by_name[name]
        result[name] = metrics
        for k, v in block_art.items():
            if isinstance(v, dict) and isinstance(art.get(k), dict):
                art[k].update(v)
            else:
                art[k] = v
    return RunResult(result, art)


BLOCK_COST = {"heldout": 5, "hog": 4, "fluctuation_check_integrated": 3, "truth": 2, "fluctuation_check": 1}
"""The blocks' relative run times (measured: held-out and HOG the longest), so the longest start first."""


def _block(name: str, kw: dict, progress: bool) -> tuple[dict, dict]:
    """One block of :func:`run` (a worker's task): ``(its metrics, its artefacts)``."""
    art: dict = {}
    kw = dict(kw)
    if name == "truth":
        n_cal, truth_kw = kw.pop("n_cal"), kw.pop("truth_kw")
        ext = select_extension(n_cal, kw["seed"], cfar=kw["cfar"], progress=progress, radar_scans=kw["radar_scans"],
                               artefacts=art, **truth_kw)
        return run_truth(progress=progress, extension=ext, artefacts=art, **kw, **truth_kw), art
    if name.startswith("fluctuation_check"):
        return fluctuation_check(progress=progress, artefacts=art, **kw), art
    if name == "heldout":
        return run_heldout(progress=progress, **kw), art
    return run_hog(progress=progress, artefacts=art, **kw), art
