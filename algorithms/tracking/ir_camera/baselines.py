"""The section 2.5 baselines, on the same inputs and with the same constructor, ``init`` and ``update`` as
:class:`~algorithms.tracking.ir_camera.fusion.IRCameraTracker`:

* :class:`IROnlyTracker` -- the IR tracker alone: the box (the initial box's size) is centred on the projected
  IR estimate carried to the box centre by the initial offset (mode ``"ir"``);
* :class:`CameraOnlyTracker` -- the camera tracker alone: Eq. 19 on every frame, no failure detection, no
  restart (mode ``"eq19"``; ``patch_matches`` is still reported);
* :class:`OpenCVCameraTracker` -- an OpenCV tracker of the headless build on the colour frames
  (:class:`algorithms.tracking.rgb.OpenCVTracker`, default MIL; mode ``"opencv"``).

The camera-only and OpenCV baselines ignore the IR readings (they are still checked against the rig) and the
user's point.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from algorithms.tracking.ir_camera.camera_tracker import CameraPF
from algorithms.tracking.ir_camera.common import IRCameraTrackerBase
from algorithms.tracking.ir_camera.features import Reference
from algorithms.tracking.ir_camera.params import IRCameraParams
from algorithms.tracking.ir_camera.state import IRCameraState
from algorithms.tracking.rgb import OpenCVTracker
from sensors.records import CameraFrame, IRReading, RGBDFrame
from sensors.rig import Rig


class IROnlyTracker(IRCameraTrackerBase):
    """IR-only baseline: the box follows the projected IR estimate (status ``"lost"`` when it has no image)."""

    def _start(self, frame: CameraFrame, box) -> None:
        return None

    def update(self, frame: CameraFrame, ir: Sequence[IRReading] = ()) -> IRCameraState:
        _, view = self._begin(frame, ir)
        if view.centre_px is None:
            return self._state(None, "lost", "ir", view)
        return self._state(self.layout.box(view.centre_px), "tracking", "ir", view)


class CameraOnlyTracker(IRCameraTrackerBase):
    """Camera-only baseline: the primary tracker with Eq. 19 always and no failure handling."""

    uses_ir = False

    def _start(self, frame: CameraFrame, box) -> None:
        self.reference = Reference.of_box(frame.image, box, self.layout)
        centre = np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])])
        self.cam = CameraPF(self.layout, self.reference, self.params, self.rng).start(centre)

    def update(self, frame: CameraFrame, ir: Sequence[IRReading] = ()) -> IRCameraState:
        dt, view = self._begin(frame, ir)
        self.cam.predict(dt)
        d_ref = self.cam.measure(frame.image)
        self.cam.weigh(None)
        centre = self.cam.resample_estimate()
        return self._state(self.layout.box(centre), "tracking", "eq19", view,
                           patch_matches=float(np.mean(d_ref < self.params.thresh_match_ref)))


class OpenCVCameraTracker(IRCameraTrackerBase):
    """An OpenCV tracker (``tracker``; ``None`` = :class:`algorithms.tracking.rgb.OpenCVTracker`'s default,
    MIL) on the colour frames, through that class (its RGB-D frame gets an all-invalid depth image).
    OpenCV's own generator is seeded from ``rng`` (or ``seed``)."""

    uses_ir = False

    def __init__(self, rig: Rig, camera: str = "c920", params: IRCameraParams | None = None, *,
                 rng: np.random.Generator | None = None, seed: int = 0, tracker: str | None = None):
        super().__init__(rig, camera, params, rng=rng, seed=seed)
        name = {} if tracker is None else {"name": tracker}
        self.opencv = OpenCVTracker(**name, seed=int(self.rng.integers(2 ** 31)))
        self._depth: np.ndarray | None = None

    def _rgbd(self, frame: CameraFrame) -> RGBDFrame:
        if self._depth is None or self._depth.shape != frame.image.shape[:2]:
            self._depth = np.zeros(frame.image.shape[:2], dtype=np.float32)
        return RGBDFrame(frame.t, frame.sensor, frame.image, self._depth, frame.intrinsics, frame.extrinsics)

    def _start(self, frame: CameraFrame, box) -> None:
        self.opencv.init(self._rgbd(frame), box)

    def update(self, frame: CameraFrame, ir: Sequence[IRReading] = ()) -> IRCameraState:
        _, view = self._begin(frame, ir)
        out = self.opencv.update(self._rgbd(frame))
        return self._state(out.box_xyxy, out.status, "opencv", view, patch_matches=math.nan)
