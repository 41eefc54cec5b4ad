"""The HOG + linear SVM vehicle detector of the HOG run: trained on rendered scenes of its own seeds.

:func:`train_hog_detector` fits :class:`algorithms.detection.hog.HOGVehicleDetector` on crops of separately
seeded rendered training episodes (:func:`hog_training_set`), with two rounds of hard-negative mining, picks
its score threshold for F1 on held-out validation frames (:func:`pick_threshold`) and learns its
bounding-box regression (:func:`fit_box_regressor`). Detections are matched to vehicles by their square
windows (:func:`match_windows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from algorithms.detection.hog import HOGVehicleDetector, square_box
from algorithms.metrics.association import match_detections
from algorithms.metrics.boxes import box_iou
from scenarios.experiments.radar_vision.harness import progress_bar, scene_type_cycle
from sensors.records import GroundTruth
from sim.highway.scenes import Scene, SceneSimulator

MIN_TRAINING_SIDE_PX = 14
"""Vehicles whose box is smaller than this (px, larger side) give no positive crop."""
MIN_TRAINING_VISIBLE = 0.8
"""Vehicles less visible than this give no positive crop (their crop would show the occluder)."""


def match_windows(boxes: np.ndarray, truths: list[GroundTruth]) -> list[str | None]:
    """Source vehicle of each square detection window (``match_detections`` against square truth boxes)."""
    return match_detections(boxes, truths, truth_box=square_box)


def _trainable(g: GroundTruth) -> bool:
    b = g.image.box_xyxy
    return not (b is None or g.image.visible_fraction < MIN_TRAINING_VISIBLE
                or max(b[2] - b[0], b[3] - b[1]) < MIN_TRAINING_SIDE_PX)


def hog_training_set(sim: SceneSimulator, detector: HOGVehicleDetector, n_episodes: int, rng: np.random.Generator,
                     progress=False):
    """Rendered frames of training episodes (separate seeds) -> positive and negative crops, and the frames."""
    pos, neg, frames = [], [], []
    types = scene_type_cycle(n_episodes * 3)
    for st in progress_bar(types, len(types), "hog training frames", progress):
        scene = sim.next_scene(st)
        frames.append(scene)
        boxes = [g.image.box_xyxy for g in scene.truths if g.image.box_xyxy is not None]
        allb = np.array([square_box(b) for b in boxes]).reshape(-1, 4)
        for g in scene.truths:
            if not _trainable(g):
                continue
            c = detector.crop_for_training(scene.image, g.image.box_xyxy)
            pos += [c, np.ascontiguousarray(c[:, ::-1])]
        w, h = sim.camera.intrinsics.width, sim.camera.intrinsics.height
        side = np.exp(rng.uniform(math.log(16), math.log(260), 60))
        xy = rng.uniform(0, 1, (60, 2)) * (np.array([w, h]) - side[:, None] * 0.5)
        cand = np.c_[xy, xy + side[:, None]]
        if allb.size:
            cand = cand[box_iou(cand, allb).max(axis=1) < 0.2]
        neg += [detector.crop_for_training(scene.image, b) for b in cand]
    return pos, neg, frames


def fit_box_regressor(det: HOGVehicleDetector, frames: list[Scene], rng: np.random.Generator,
                      per_vehicle: int = 8) -> None:
    """Train ``det``'s bounding-box regression on ``frames``: for every vehicle at least 80 % visible and
    >= 14 px, ``per_vehicle`` square windows around its box, shifted by up to 15 % of the side and scaled by
    0.85-1.18 (the pyramid's quantisation and a bit more), each paired with the true box."""
    crops, windows, boxes = [], [], []
    for scene in frames:
        for g in scene.truths:
            if not _trainable(g):
                continue
            b = g.image.box_xyxy
            x0, y0, x1, y1 = square_box(b)
            side = x1 - x0
            for _ in range(per_vehicle):
                s2 = side * math.exp(rng.uniform(math.log(0.85), math.log(1.18)))
                cx, cy = (x0 + x1) / 2 + rng.uniform(-0.15, 0.15) * side, (y0 + y1) / 2 + rng.uniform(-0.15, 0.15) * side
                w = (cx - s2 / 2, cy - s2 / 2, cx + s2 / 2, cy + s2 / 2)
                crops.append(det.crop_for_training(scene.image, w))
                windows.append(w)
                boxes.append(b)
    if len(crops) >= 2:
        det.fit_box_regressor(crops, windows, boxes)


def detectable(truths: list[GroundTruth]) -> set[str]:
    """Vehicles a detector should find: at least half visible and half inside the image, >= 16 px."""
    out = set()
    for g in truths:
        b = g.image.box_xyxy
        if (b is not None and g.image.visible_fraction >= 0.5
                and (1.0 if g.image.in_image_fraction is None else g.image.in_image_fraction) >= 0.5
                and max(b[2] - b[0], b[3] - b[1]) >= 16):
            out.add(g.object_id)
    return out


def pick_threshold(det: HOGVehicleDetector, frames: list[Scene]) -> float:
    """SVM score threshold maximising F1 of detections (matched by :func:`match_windows`) on validation frames."""
    cache = [(det.score_windows(sc.image), sc) for sc in frames]
    best = (-1.0, 0.5)
    for thr in np.arange(0.0, 2.51, 0.125):
        tp = fp = fn = 0
        for (boxes, scores), sc in cache:
            d = det.detections_from_scores(boxes, scores, sc.image.shape[:2], threshold=thr)
            srcs = match_windows(np.array([x.box_xyxy for x in d]).reshape(-1, 4), sc.truths)
            want = detectable(sc.truths)
            hit = {s for s in srcs if s is not None}
            tp += len(hit & want)
            fp += sum(s is None for s in srcs)
            fn += len(want - hit)
        f1 = 2 * tp / max(2 * tp + fp + fn, 1)
        if f1 > best[0] + 1e-12:
            best = (f1, float(thr))
    return best[1]


@dataclass
class TrainedDetector:
    """A trained detector with the frames it was trained and validated on and its crop counts."""

    detector: HOGVehicleDetector
    train_frames: list
    val_frames: list
    positives: int
    negatives: int


def train_hog_detector(sim: SceneSimulator, rng: np.random.Generator, seed: int, *, train_episodes: int = 30,
                       box_regression: bool = True, progress=False) -> TrainedDetector:
    """Fit on ``train_episodes`` rendered episodes of ``sim`` (its generator ``rng``), two rounds of hard-negative
    mining, the threshold that maximises F1 on the last third of the frames (held out), and -- with
    ``box_regression`` -- the box regression on jittered windows (its own stream ``[seed, 40, 2, 1]``)."""
    det = HOGVehicleDetector()
    pos, neg, frames = hog_training_set(sim, det, train_episodes, rng, progress)
    n_val = len(frames) // 3
    train_frames, val_frames = frames[:-n_val], frames[-n_val:]
    det.fit(pos, neg)
    hard: list = []
    for _round in range(2):
        for scene in train_frames[_round::3]:
            allb = np.array([square_box(g.image.box_xyxy) for g in scene.truths
                             if g.image.box_xyxy is not None]).reshape(-1, 4)
            boxes, scores = det.score_windows(scene.image)
            cand = boxes[scores > -0.25]
            if allb.size and len(cand):
                cand = cand[box_iou(cand, allb).max(axis=1) < 0.3]
            for i in rng.permutation(len(cand))[:40]:
                hard.append(det.crop_for_training(scene.image, cand[i]))
        det.fit(pos, neg + hard)
    det.threshold = pick_threshold(det, val_frames)
    if box_regression:
        fit_box_regressor(det, train_frames, np.random.default_rng([seed, 40, 2, 1]))
    return TrainedDetector(det, train_frames, val_frames, len(pos), len(neg) + len(hard))
