"""Frame preparation of the x-z tracker: floor removal, downsampling, depth range, colour bins.

:class:`FramePreparer` fits the floor once (RANSAC, section 3.3.2: the camera
is static) and then turns every :class:`~sensors.records.RGBDFrame` into the
two downsampled images the tracker works on: depth ``D`` (float32 m, 0 =
invalid, floor or out of range) and the per-pixel rg-chromaticity bin ``C``
(int, -1 = too dark).
"""

from __future__ import annotations

import numpy as np

from algorithms.geometry.ground_plane import GroundPlaneRemover
from algorithms.tracking.xz.appearance import chroma_bins
from algorithms.tracking.xz.params import XZTrackerParams
from sensors.records import RGBDFrame


class FramePreparer:
    """``D, C = preparer(frame)`` after ``preparer.fit_floor(first_frame)``; ``rng`` draws the RANSAC samples."""

    def __init__(self, params: XZTrackerParams, rng: np.random.Generator):
        self.p = params
        self.s = int(params.downsample)
        self.ground = GroundPlaneRemover(threshold_m=params.ground_threshold_m, iterations=params.ground_iterations,
                                         rng=rng)

    def fit_floor(self, frame: RGBDFrame) -> bool:
        """Fit the floor plane on ``frame``; False (and no floor removal) if none is seen."""
        try:
            self.ground.fit(frame)
        except ValueError:
            return False
        return True

    def __call__(self, frame: RGBDFrame) -> tuple[np.ndarray, np.ndarray]:
        p, s = self.p, self.s
        d = np.ascontiguousarray(frame.depth_m[::s, ::s], dtype=np.float32)
        if self.ground.fitted:
            d = np.where(self.ground.floor_mask(d, frame.intrinsics, s), np.float32(0), d)
        d = np.where((d < p.min_depth_m) | (d > p.max_depth_m), np.float32(0), d)
        c = frame.color[::s, ::s]
        if p.gray_world:
            # grey-world normalisation: divide each channel by its frame mean, so a global change of the
            # light's intensity or tint (a diagonal colour transform) leaves the chromaticities unchanged
            c = c.astype(np.float32)
            m = c.reshape(-1, 3).mean(axis=0) + 1e-3
            c *= m.mean() / m
        return d, chroma_bins(c, p.color_bins)
