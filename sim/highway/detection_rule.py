"""When a vehicle in the forward camera's image counts as a detection: the one rule of the highway scenes.

A vehicle is a detection when all of these hold for its :class:`sensors.ImageTruth`:

* it has an image box (``box_xyxy`` is not ``None``);
* at least :data:`MIN_VISIBLE_FRACTION` of its silhouette's part inside the image is not hidden by a nearer
  vehicle (``visible_fraction``; the car behind the truck of Fig. 30(b) is not a detection);
* at least :data:`MIN_IN_IMAGE_FRACTION` of its silhouette lies inside the image (``in_image_fraction``):
  a vehicle cut by the image border, e.g. the sliver of one alongside the ego, is not a detection -- its box
  would misstate its size;
* its box is at least :data:`MIN_BOX_PX` wide or tall (px): smaller is too far for an image detector
  (HOG's smallest window is 16 px).

The dataset writer's ``detections.csv`` (:func:`sim.highway.camera.detections_from_truth`) and the simulated
detector of the experiments (:class:`sim.highway.truth_detector.TruthBoxDetector`, whose defaults these are)
apply it; ``depthfusion preview`` shows which vehicles pass it.
"""

from __future__ import annotations

from sensors.records import ImageTruth

MIN_VISIBLE_FRACTION = 0.5
"""Share of the in-image silhouette not hidden by nearer vehicles (0..1)."""
MIN_IN_IMAGE_FRACTION = 0.5
"""Share of the whole silhouette inside the image (0..1)."""
MIN_BOX_PX = 16.0
"""The larger side of the box at least this (px)."""


def rejection(image: ImageTruth | None, min_visible_fraction: float = MIN_VISIBLE_FRACTION,
              min_in_image_fraction: float = MIN_IN_IMAGE_FRACTION, min_box_px: float = MIN_BOX_PX) -> str | None:
    """Why a vehicle is not a detection -- ``"out_of_view"``, ``"hidden"``, ``"cut_by_border"``, ``"too_small"``
    -- or ``None`` when it is one."""
    if image is None or image.box_xyxy is None:
        return "out_of_view"
    if image.visible(1.0) < min_visible_fraction:
        return "hidden"
    if (1.0 if image.in_image_fraction is None else image.in_image_fraction) < min_in_image_fraction:
        return "cut_by_border"
    x0, y0, x1, y1 = image.box_xyxy
    if max(x1 - x0, y1 - y0) < min_box_px:
        return "too_small"
    return None


def is_detection(image: ImageTruth | None, **thresholds) -> bool:
    """``True`` when the vehicle passes the rule (``thresholds``: :func:`rejection`'s keyword arguments)."""
    return rejection(image, **thresholds) is None
