"""Image geometry of the x-z tracker: the downsampled pixel grid, projections between it and the
camera's x-z plane, box overlap and the depth mode.

The tracker works on every ``s``-th pixel of the frame ("half-resolution" for
the default ``s = 2``). *Full* boxes are ``(x0, y0, x1, y1)`` floats in pixels
of the camera image; *half* boxes are integer pixel ranges ``[x0, x1) x [y0,
y1)`` of the downsampled images. ``x`` is lateral (right) and ``z`` depth
(forward) in the camera optical frame, metres.
"""

from __future__ import annotations

import numpy as np

from sensors.records import CameraIntrinsics

NEAR_M = 0.3
"""Depth (m) below which a position is projected as if it were at this depth (the pinhole law diverges)."""


class ImageGrid:
    """The downsampled pixel grid of camera ``intrinsics`` (every ``downsample``-th pixel).

    ``h2 x w2`` its shape; ``cols`` the ``(h2, w2)`` column index of every pixel;
    ``min_depth_m`` (m) the nearest depth the tracker considers.
    """

    def __init__(self, intrinsics: CameraIntrinsics, downsample: int, min_depth_m: float):
        self.K = intrinsics
        self.s = int(downsample)
        self.h2 = (intrinsics.height + self.s - 1) // self.s
        self.w2 = (intrinsics.width + self.s - 1) // self.s
        self.min_depth_m = min_depth_m
        self.cols = np.broadcast_to(np.arange(self.w2, dtype=np.float64), (self.h2, self.w2))

    def clip_half(self, box_full) -> np.ndarray | None:
        """The half box covering full box ``box_full``, clipped to the image; None if empty."""
        s = self.s
        b = np.array([np.floor(box_full[0] / s), np.floor(box_full[1] / s), np.ceil(box_full[2] / s),
                      np.ceil(box_full[3] / s)])
        b = np.clip(b, 0, [self.w2, self.h2, self.w2, self.h2]).astype(int)
        if b[2] - b[0] < 1 or b[3] - b[1] < 1:
            return None
        return b

    def x_of(self, u_half, z):
        """Lateral position (m) of half-resolution column ``u_half`` at depth ``z`` (m)."""
        return (u_half * self.s - self.K.cx) / self.K.fx * z

    def u_of(self, x, z) -> float:
        """Full-resolution column (px) of the point at lateral ``x`` and depth ``z`` (m)."""
        return self.K.fx * x / max(z, NEAR_M) + self.K.cx

    def roi(self, x_m, z_lo, z_hi, half_width_m):
        """Half-resolution column range ``(c0, c1)`` seeing lateral positions ``x_m +- half_width_m`` (m) at
        depths ``z_lo..z_hi`` (m); None if narrower than 4 columns."""
        zs = np.array([max(z_lo, self.min_depth_m), max(z_hi, self.min_depth_m)])
        us = np.concatenate([self.K.fx * (x_m - half_width_m) / zs, self.K.fx * (x_m + half_width_m) / zs]) + self.K.cx
        c0 = int(np.clip(np.floor(us.min() / self.s), 0, self.w2))
        c1 = int(np.clip(np.ceil(us.max() / self.s) + 1, 0, self.w2))
        return (c0, c1) if c1 - c0 >= 4 else None


def iou(a, b) -> float:
    """Intersection over union of two boxes ``(x0, y0, x1, y1)`` (any one unit)."""
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    u = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / u if u > 0 else 0.0


def mode_depth(vals, bin_m: float = 0.05) -> float:
    """Mode of depth values (m) on ``bin_m`` (m) bins, refined by the mean within one bin of it."""
    v = np.asarray(vals, dtype=np.float32)
    lo = float(v.min())
    idx = ((v - lo) / bin_m).astype(np.int64)
    k = int(np.argmax(np.bincount(idx)))
    sel = np.abs(idx - k) <= 1
    return float(v[sel].mean())
