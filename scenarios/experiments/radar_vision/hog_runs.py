"""The HOG run: the complete pipeline on rendered images, a trained HOG + linear SVM detector instead of
the truth boxes.

:func:`run_hog` trains the detector on separately seeded episodes (:mod:`.hog_training`), selects the
extension's parameters on its validation frames (HOG boxes' bottoms are far noisier than the truth
detector's), and scores the three methods on ``n_scenes`` further rendered scenes -- each detection's box
refined by the box regression, and once more with the unrefined square windows. Accuracy counts only
detections matched to a vehicle; false detections are scored separately.
"""

from __future__ import annotations

import time

import numpy as np

from algorithms.detection.hog import HOGVehicleDetector, square_box
from scenarios.experiments.radar_vision.config import GP_KEYS, HOG_STREAM, SCENE_TYPES
from scenarios.experiments.radar_vision.harness import make_simulator, progress_bar, scene_type_cycle
from scenarios.experiments.radar_vision.hog_training import detectable, match_windows, train_hog_detector
from scenarios.experiments.radar_vision.scoring import EpisodeLabels, score_scene
from scenarios.experiments.radar_vision.selection import GridScore, calibrate, extension_info, fit_rcs_prior
from scenarios.experiments.radar_vision.tally import Tally, summarise
from sim.highway.scenes import Scene, SceneSimulator


def detect_boxes(det: HOGVehicleDetector, scene: Scene):
    """``(windows, boxes for association, sources)`` of one frame's detections (n, 4) px: the square windows,
    the boxes refined by the detector's regression, and each window's vehicle."""
    win = np.array([d.box_xyxy for d in det.detect(scene.image)], dtype=float).reshape(-1, 4)
    return win, det.refine(scene.image, win), match_windows(win, scene.truths)


def _select_on_validation(sim: SceneSimulator, det, val_frames, const: float, const_win: float,
                          box_regression: bool):
    """The extension's parameters selected from ``GP_GRID`` on the validation frames: for the refined boxes
    (size constant ``const``) and, with box regression, for the unrefined windows (``const_win``)."""
    t1 = time.perf_counter()
    val = [(scene, *detect_boxes(det, scene)) for scene in val_frames]

    def select(samples, c):
        # the amplitude cue's prior from the HOG boxes themselves (HOG boxes misstate heights)
        grid = GridScore(fit_rcs_prior(samples, sim.camera.intrinsics.fy))
        for scene, vb, srcs in samples:
            grid.add(scene, vb, srcs, c, sim.camera.intrinsics, sim.camera.extrinsics, sim.radar_spec.position_m)
        return grid.best(f"{len(val_frames)} HOG validation frames (separately seeded training episodes, "
                         "not the reported scenes)", len(val_frames), time.perf_counter() - t1)

    ext = select([(sc, vb, srcs) for sc, _, vb, srcs in val], const)
    ext_win = select([(sc, win, srcs) for sc, win, _, srcs in val], const_win) if box_regression else None
    return ext, ext_win


class _VisionCounts:
    """Detection statistics of the test frames: matched and false detections, detectable vehicles found and
    missed, box-bottom errors (px) of the windows and the refined boxes."""

    def __init__(self):
        self.tp = self.fp = self.fn = self.matched = self.n_dets = 0
        self.bottom_err: dict[str, list] = {"window": [], "refined": []}

    def add(self, scene: Scene, windows, boxes, srcs) -> int:
        truth_box = {g.object_id: g.image.box_xyxy for g in scene.truths}
        for i, s_ in enumerate(srcs):
            if s_ is not None:
                self.bottom_err["window"].append(abs(windows[i, 3] - truth_box[s_][3]))
                self.bottom_err["refined"].append(abs(boxes[i, 3] - truth_box[s_][3]))
        want = detectable(scene.truths)
        hit = {s for s in srcs if s is not None}
        self.matched += len(hit)
        self.n_dets += len(windows)
        self.tp += len(hit & want)
        self.fp += sum(s is None for s in srcs)
        self.fn += len(want - hit)
        return len(hit)

    def metrics(self, det, trained, box_regression, t_train, t_detect, n_scenes) -> dict:
        return {"detections": self.n_dets, "matched_detections": self.matched, "false_positives": self.fp,
                "box_regression": bool(box_regression),
                "median_bottom_error_px": {k: (float(np.median(v)) if v else None) for k, v in self.bottom_err.items()},
                "detectable_found": self.tp, "missed": self.fn,
                "precision": float(self.matched / self.n_dets) if self.n_dets else None,
                "recall": float(self.tp / (self.tp + self.fn)) if self.tp + self.fn else None,
                "threshold": det.threshold,
                "training_crops": {"positive": trained.positives, "negative": trained.negatives},
                "training_seconds": round(t_train, 2),
                "detect_seconds_per_frame": round(t_detect / max(n_scenes, 1), 3)}


def run_hog(n_scenes: int, seed: int, *, cfar="os", progress=False, train_episodes: int = 30,
            keep_examples=True, skip_cost=None, extension: dict | None = None, box_regression: bool = True,
            artefacts: dict | None = None) -> dict:
    """HOG run on stream ``[seed, 40, 2]``. ``extension``: the extension's parameters; ``None`` (default)
    selects them from ``GP_GRID`` on the HOG detector's own validation frames (separately seeded, the frames
    that also choose its score threshold; never the reported scenes). ``box_regression``: refine every
    detection's square window to a vehicle box by the detector's learned bounding-box regression; detections
    are matched to vehicles by their windows either way. With ``keep_examples``, ``artefacts["hog"]``
    receives an example scene per type and the trained detector."""
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 40, HOG_STREAM])
    sim = make_simulator(rng, cfar=cfar, render=True)
    calib = calibrate(sim, rng, box_convention=None if box_regression else square_box)
    trained = train_hog_detector(sim, rng, seed, train_episodes=train_episodes, box_regression=box_regression,
                                 progress=progress)
    det = trained.detector
    # with box regression the same detections are also scored with their unrefined square windows (own size
    # constant, calibrated on square boxes with its own random stream; own extension parameters)
    calib_win = (calibrate(sim, np.random.default_rng([seed, 40, 2, 2]), box_convention=square_box)
                 if box_regression else calib)
    ext_win = extension
    if extension is None:
        extension, ext_win = _select_on_validation(sim, det, trained.val_frames, calib["size_constant_px2_m2"],
                                                   calib_win["size_constant_px2_m2"], box_regression)
    t_train = time.perf_counter() - t0
    sim.restart_episodes()  # test episodes start afresh
    k = sim.camera.intrinsics
    tallies = {s: Tally() for s in SCENE_TYPES}
    tallies_win = {s_: Tally() for s_ in SCENE_TYPES}
    counts = _VisionCounts()
    examples = {}
    t_detect = 0.0
    episode = EpisodeLabels()
    for st in progress_bar(scene_type_cycle(n_scenes), n_scenes, "radar-vision (hog)", progress):
        scene = sim.next_scene(st)
        t1 = time.perf_counter()
        windows, boxes, srcs = detect_boxes(det, scene)
        t_detect += time.perf_counter() - t1
        n_match = counts.add(scene, windows, boxes, srcs)
        label = episode.label(scene)
        tally, info = score_scene(scene, boxes, srcs, calib["size_constant_px2_m2"], k, sim.camera.extrinsics,
                                  sim.radar_spec.position_m, skip_cost, extension, cluster=label)
        tallies[st].merge(tally)
        if box_regression:
            tallies_win[st].merge(score_scene(scene, windows, srcs, calib_win["size_constant_px2_m2"], k,
                                              sim.camera.extrinsics, sim.radar_spec.position_m, skip_cost,
                                              ext_win, cluster=label)[0])
        if keep_examples and st not in examples and n_match >= 2:
            examples[st] = (scene, boxes, srcs, info)
    sim.close()
    if keep_examples and artefacts is not None:
        artefacts["hog"] = {"examples": examples, "seed": seed, "detector": det}
    extra = {"vision": counts.metrics(det, trained, box_regression, t_train, t_detect, n_scenes), "cfar": cfar,
             "skip_cost_m2": skip_cost, "extension": extension_info(extension)}
    if box_regression:
        w = _summarise_windows(tallies_win, calib_win)
        extra["unrefined_windows"] = {**w, "extension": {k_: ext_win.get(k_) for k_ in GP_KEYS}}
    return summarise(tallies, time.perf_counter() - t0, calib, "hog", extra)


def _summarise_windows(tallies_win: dict, calib_win: dict) -> dict:
    w = summarise(tallies_win, 0.0, calib_win, "hog")
    return {"accuracy": w["accuracy"], "by_scene_type": {st: b["accuracy"] for st, b in w["by_scene_type"].items()},
            "size_constant_px2_m2": calib_win["size_constant_px2_m2"]}
