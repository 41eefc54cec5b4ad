"""The target's image size by depth (section 3.3.2) and its updates.

:class:`TargetSize` is a :class:`~algorithms.tracking.xz.appearance.SizeByDepth`
table (an average person, or one learnt with ``SizeByDepth.fit``) rescaled to
the target: its width and height scales are set from the user's box at
initialisation and then follow a running mean over its unoccluded patches; the
height of its box centre in the camera frame (``y_c``, m, optical y down) the
same way. Boxes are full-resolution pixels; depths metres.
"""

from __future__ import annotations

import numpy as np

from algorithms.tracking.xz.appearance import SizeByDepth
from algorithms.tracking.xz.geometry import NEAR_M
from sensors.records import CameraIntrinsics

INIT_SCALE_RANGE = (0.4, 2.5)
"""Bounds of the target's size relative to the table set from the initial box (a user's box can be sloppy)."""
SCALE_RANGE = (0.3, 3.0)
"""Bounds of one patch's size relative to the table in the running mean."""
BORDER_PX = (2, 3)
"""A patch within this many px of the image's (top/left, bottom/right) border is cut off: no size update."""


class TargetSize:
    """Height and width (px) of the target's box at depth ``z`` (m), and its box at ``(x, z)``."""

    def __init__(self, table: SizeByDepth, intrinsics: CameraIntrinsics):
        self.table = table
        self.K = intrinsics
        self.h_scale = self.w_scale = 1.0
        self.y_c = 0.0

    def at(self, z):
        """``(height_px, width_px)`` at depth(s) ``z`` (m)."""
        h, w = self.table.predict(z)
        return h * self.h_scale, w * self.w_scale

    def box_from_xz(self, x, z) -> np.ndarray:
        """Amodal full-resolution box (px) of the target at ``(x, z)`` (m)."""
        K = self.K
        z = max(float(z), NEAR_M)
        uc = K.fx * x / z + K.cx
        vc = K.fy * self.y_c / z + K.cy
        h, w = self.at(z)
        return np.array([uc - w / 2, vc - h / 2, uc + w / 2, vc + h / 2], float)

    def start(self, box, z0: float) -> None:
        """Scales and ``y_c`` from the initial box ``box`` (px) at depth ``z0`` (m); a box cut by the top or
        bottom of the image takes its width's scale for the height too."""
        K = self.K
        vc = 0.5 * (box[1] + box[3])
        self.y_c = (vc - K.cy) / K.fy * z0
        h_t, w_t = self.table.predict(z0)
        self.w_scale = float(np.clip((box[2] - box[0]) / w_t, *INIT_SCALE_RANGE))
        touches = box[1] <= 1 or box[3] >= K.height - 1
        self.h_scale = self.w_scale if touches else float(np.clip((box[3] - box[1]) / h_t, *INIT_SCALE_RANGE))

    def update(self, box, z: float, rate: float) -> None:
        """Running mean (``rate`` per call) of the scales and ``y_c`` from an unoccluded patch ``box`` (px) at
        depth ``z`` (m); patches touching the image border are skipped."""
        a = rate
        lo, hi = BORDER_PX
        if a <= 0 or box[0] <= lo or box[1] <= lo or box[2] >= self.K.width - hi or box[3] >= self.K.height - hi:
            return
        h_t, w_t = self.table.predict(z)
        self.w_scale = (1 - a) * self.w_scale + a * float(np.clip((box[2] - box[0]) / w_t, *SCALE_RANGE))
        self.h_scale = (1 - a) * self.h_scale + a * float(np.clip((box[3] - box[1]) / h_t, *SCALE_RANGE))
        vc = 0.5 * (box[1] + box[3])
        self.y_c = (1 - a) * self.y_c + a * (vc - self.K.cy) / self.K.fy * z
