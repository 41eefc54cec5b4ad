"""A simulated vision detector: detections made from the ground truth's image boxes, with controlled noise.

:class:`TruthBoxDetector` stands in for an image detector in controlled ablations of section 4: each
vehicle that the camera sees well enough becomes a detection whose box edges carry Gaussian noise; some
are missed, and false detections appear at random. It reads :class:`sensors.GroundTruth` records (their
``image`` truth, from :class:`sim.highway.camera.ForwardCamera`) and makes :class:`sensors.Detection`
records. Pixels: x right, y down; boxes ``(x0, y0, x1, y1)``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from sensors.errors import InputError
from sensors.records import Detection, GroundTruth
from sim.highway import detection_rule


class TruthBoxDetector:
    """Detections from ground-truth image boxes, with controlled imperfections.

    ``box_noise_px``: standard deviation of independent Gaussian noise on each box
    edge (pixels); ``miss_rate``: probability a visible vehicle is not detected;
    ``false_alarm_rate``: expected false detections per image (Poisson), boxes of
    random size (``false_alarm_side_px`` range) and place; ``min_visible_fraction``:
    vehicles showing less than this share of their silhouette are never detected
    (the occluded vehicle of Fig. 30(b)); ``min_in_image_fraction``: vehicles cut by
    the image border to less than this share of their silhouette
    (``image.in_image_fraction``) are not detected -- their boxes misstate their
    size; ``min_box_px``: vehicles whose box is
    smaller than this in both width and height are never detected (too far for an
    image detector; HOG's smallest window is 16 px) -- the three defaults are the rule of
    :mod:`sim.highway.detection_rule`; ``rng``: a ``numpy.random.Generator``.
    The truth box is ``image.box_xyxy`` of each :class:`GroundTruth`
    (``None`` = not in view) and its visibility ``image.visible_fraction``.
    """

    def __init__(self, box_noise_px: float = 1.0, miss_rate: float = 0.0, false_alarm_rate: float = 0.0,
                 rng: np.random.Generator | None = None,
                 min_visible_fraction: float = detection_rule.MIN_VISIBLE_FRACTION,
                 false_alarm_side_px: tuple[float, float] = (15.0, 80.0),
                 min_box_px: float = detection_rule.MIN_BOX_PX,
                 min_in_image_fraction: float = detection_rule.MIN_IN_IMAGE_FRACTION):
        for name, val, hi in (("box_noise_px", box_noise_px, math.inf), ("miss_rate", miss_rate, 1.0),
                              ("false_alarm_rate", false_alarm_rate, math.inf),
                              ("min_visible_fraction", min_visible_fraction, 1.0), ("min_box_px", min_box_px, math.inf),
                              ("min_in_image_fraction", min_in_image_fraction, 1.0)):
            if not 0 <= val <= hi:
                raise InputError("TruthBoxDetector", name, f"expected a number in [0, {hi}], got {val!r}")
        self.box_noise_px, self.miss_rate, self.false_alarm_rate = float(box_noise_px), float(miss_rate), float(false_alarm_rate)
        self.min_visible_fraction = float(min_visible_fraction)
        self.min_box_px = float(min_box_px)
        self.min_in_image_fraction = float(min_in_image_fraction)
        self.false_alarm_side_px = tuple(float(v) for v in false_alarm_side_px)
        self.rng = rng if rng is not None else np.random.default_rng(0)

    def detect_with_sources(self, truths: Sequence[GroundTruth], image_size: tuple[int, int]
                            ) -> tuple[list[Detection], list[str | None]]:
        """Detections and, for each, the ``object_id`` it came from (``None`` = false alarm).
        ``image_size`` is ``(width, height)`` in pixels."""
        w, h = image_size
        cands = [g for g in truths if detection_rule.is_detection(
            g.image, min_visible_fraction=self.min_visible_fraction,
            min_in_image_fraction=self.min_in_image_fraction, min_box_px=self.min_box_px)]
        n = len(cands)
        dets: list[Detection] = []
        srcs: list[str | None] = []
        if n:
            boxes = np.array([g.image.box_xyxy for g in cands], dtype=float)
            keep = self.rng.random(n) >= self.miss_rate
            noisy = boxes + self.rng.normal(0.0, self.box_noise_px, size=boxes.shape)
            noisy[:, [0, 2]] = np.clip(noisy[:, [0, 2]], 0, w)
            noisy[:, [1, 3]] = np.clip(noisy[:, [1, 3]], 0, h)
            x0, x1 = np.minimum(noisy[:, 0], noisy[:, 2]), np.maximum(noisy[:, 0], noisy[:, 2])
            y0, y1 = np.minimum(noisy[:, 1], noisy[:, 3]), np.maximum(noisy[:, 1], noisy[:, 3])
            for i in np.flatnonzero(keep & (x1 - x0 >= 1) & (y1 - y0 >= 1)):
                dets.append(Detection((float(x0[i]), float(y0[i]), float(x1[i]), float(y1[i])), 1.0, cands[i].cls))
                srcs.append(cands[i].object_id)
        n_fa = int(self.rng.poisson(self.false_alarm_rate)) if self.false_alarm_rate > 0 else 0
        if n_fa:
            side = self.rng.uniform(*self.false_alarm_side_px, size=n_fa)
            fx = self.rng.uniform(0, np.maximum(w - side, 1))
            fy = self.rng.uniform(0, np.maximum(h - side, 1))
            for i in range(n_fa):
                dets.append(Detection((float(fx[i]), float(fy[i]), float(fx[i] + side[i]), float(fy[i] + side[i])),
                                      0.5, "false_alarm"))
                srcs.append(None)
        return dets, srcs

    def detect(self, truths: Sequence[GroundTruth], image_size: tuple[int, int]) -> list[Detection]:
        return self.detect_with_sources(truths, image_size)[0]
