"""The size law of Eq. 28 and the rank order of Eq. 29 (section 4.3).

For a pinhole camera the projected *area* of a planar patch of fixed size at
depth ``z`` is ``size = const / z^2`` with ``const = alpha beta (l h - h^2
cot theta) / sin theta``. The dissertation takes "the area of the bounding box
surrounding each detected car" as its size, so here **size is the box area in
px^2** and ``const`` is in ``px^2 m^2``. :func:`size_constant_from_calibration`
fits ``const`` from a calibration (a fixed-size target at several known
ranges, Figs. 27-28); :func:`relative_depth` inverts the law, ``v = sqrt(const
/ size)`` (m) -- that car's depth when ``const`` was calibrated on an average
car, only a relative depth for other vehicles (a truck's big box makes it look
nearer than it is).

The rank order: a detection whose box bottom is lower in the image (larger
``y1``) is nearer on a flat road (:func:`rank_by_bottom`).

Boxes are ``(x0, y0, x1, y1)`` in pixels, image ``y`` pointing down.
"""

from __future__ import annotations

import numpy as np

from algorithms.association import validation as check
from sensors.errors import InputError


def box_area_px2(boxes_xyxy) -> np.ndarray:
    """Area of each box (px^2): the 'size' of Eq. 28."""
    b = check.boxes(boxes_xyxy, "box_area_px2")
    return (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])


def size_constant_from_calibration(sizes_px, ranges_m) -> float:
    """Fit ``const`` of Eq. 28, ``size = const / z^2``, from a calibration series.

    ``sizes_px`` are projected areas (px^2) of one fixed-size target,
    ``ranges_m`` its depths (m). The fit is least squares in log space,
    ``log size + 2 log z = log const``, i.e. ``const`` is the geometric mean
    of ``size * z^2`` (the quantity plotted in Fig. 28): every observation
    weighs the same relative error, near or far.
    """
    s = check.positive(sizes_px, "size_constant_from_calibration", "sizes_px")
    z = check.positive(ranges_m, "size_constant_from_calibration", "ranges_m")
    if s.shape != z.shape:
        raise InputError("size_constant_from_calibration", "ranges_m",
                         f"expected one range per size ({s.shape[0]}), got {z.shape[0]}")
    return float(np.exp(np.mean(np.log(s) + 2.0 * np.log(z))))


def fit_size_law(sizes_px, ranges_m) -> tuple[float, float]:
    """Free power-law fit ``size = const * z^-p`` (log-log least squares): ``(const, p)``.

    Eq. 28 predicts ``p = 2``; the calibration experiment checks it.
    """
    s = check.positive(sizes_px, "fit_size_law", "sizes_px")
    z = check.positive(ranges_m, "fit_size_law", "ranges_m")
    if s.shape != z.shape or s.size < 2:
        raise InputError("fit_size_law", "ranges_m", f"expected >= 2 (size, range) pairs of equal length, got {s.size} and {z.size}")
    slope, intercept = np.polyfit(np.log(z), np.log(s), 1)
    return float(np.exp(intercept)), float(-slope)


def relative_depth(sizes_px, const) -> np.ndarray:
    """``v = sqrt(const / size)`` (m when ``const`` was calibrated on an average vehicle)."""
    s = check.positive(sizes_px, "relative_depth", "sizes_px")
    return np.sqrt(check.size_const(const, "relative_depth") / s)


def rank_by_bottom(boxes_xyxy, tie_px: float = 0.0) -> np.ndarray:
    """Detection indices ordered nearest first: larger bottom ``y1`` = nearer.

    Bottoms within ``tie_px`` pixels of each other (chained: sorted bottoms
    whose successive gaps are all <= ``tie_px``) count as tied -- e.g. two
    vehicles side by side, whose order a pixel of box noise would flip. Tied
    detections are ordered by area, larger (nearer by Eq. 28) first; exact
    ties in ``y1`` are broken the same way at ``tie_px = 0``, then by index.
    """
    return rank_order(check.boxes(boxes_xyxy, "rank_by_bottom"), check.tie(tie_px, "rank_by_bottom"))


def rank_order(b: np.ndarray, tie_px: float = 0.0) -> np.ndarray:
    """:func:`rank_by_bottom` of already checked boxes ``b`` (n, 4) px."""
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    if tie_px <= 0:
        return np.lexsort((np.arange(b.shape[0]), -area, -b[:, 3]))
    by_bottom = np.argsort(-b[:, 3], kind="stable")
    gaps = -np.diff(b[by_bottom, 3])  # >= 0
    group = np.empty(b.shape[0], dtype=int)
    group[by_bottom] = np.concatenate([[0], np.cumsum(gaps > tie_px)])
    return np.lexsort((np.arange(b.shape[0]), -area, group))
