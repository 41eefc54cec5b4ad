"""What the section 2.5 trackers share: the constructor, ``init`` (input checks, the IR tracker, the patch
layout, the IR-to-box-centre offset), the frame clock, the IR step with its projection, and the state record.

The IR estimate reaches the image in two ways (:class:`IRView`): ``point_px``, the Eqs. 8-11 projection of
the estimate at the IR-plane height (:mod:`algorithms.geometry.ir_projection`), and ``centre_px``, the same
estimate carried to the box centre by ``offset_rig_m`` -- the rig-frame vector from the user's point to the
initial box's centre at the point's depth (the box centre's pixel ray cut at that depth), measured once at
``init`` -- and projected the same way. The offset is metric, so the expected centre follows the person's
depth (a pixel offset would not). With ``ir_centre_offset = False`` the two coincide.

Intrinsics and extrinsics are the frames' (a recording's calibration travels with its camera stream); the
rig supplies the IR sensor poses and the camera's name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from algorithms.geometry.ir_projection import pixel_ray_optical, project_rectilinear, rig_to_optical
from algorithms.tracking.ir_camera.features import PatchLayout
from algorithms.tracking.ir_camera.inputs import WHERE, IRSensors, camera_spec, check_box, check_frame, check_point
from algorithms.tracking.ir_camera.ir_tracker import IRTracker
from algorithms.tracking.ir_camera.params import IRCameraParams
from algorithms.tracking.ir_camera.state import IRCameraState
from sensors.errors import InputError
from sensors.records import CameraFrame, IRReading
from sensors.rig import Rig


@dataclass(frozen=True)
class IRView:
    """The IR estimate of one frame: ``point_rig_m`` (x_right, y_forward) m; ``point_px`` and ``centre_px``
    (x, y) px or ``None`` (behind the camera); ``xz_m`` (x, z) m in the optical frame; ``fresh`` whether a
    point passed the IR gate within ``ir_stale_s`` (``None`` for a tracker without IR)."""

    point_rig_m: tuple[float, float] | None = None
    point_px: tuple[float, float] | None = None
    centre_px: tuple[float, float] | None = None
    xz_m: tuple[float, float] | None = None
    fresh: bool | None = None

    @property
    def guide_px(self) -> tuple[float, float] | None:
        """``centre_px`` when the estimate is fresh, else ``None``: the point the fusion may use."""
        return self.centre_px if self.fresh else None


def _pixel(p: np.ndarray) -> tuple[float, float] | None:
    return (float(p[0]), float(p[1])) if np.all(np.isfinite(p)) else None


class IRCameraTrackerBase:
    """Constructor and ``init`` of every section 2.5 tracker; subclasses implement ``_start`` and ``update``.

    ``rig`` the platform (its IR sensors and a camera named ``camera``); ``params`` (:class:`IRCameraParams`);
    ``rng`` the run's generator, or ``seed`` to make one. Raises :class:`InputError` for a rig without IR
    sensors or without the camera.
    """

    uses_ir = True

    def __init__(self, rig: Rig, camera: str = "c920", params: IRCameraParams | None = None, *,
                 rng: np.random.Generator | None = None, seed: int = 0):
        self.rig, self.camera = rig, str(camera)
        self.params = params if params is not None else IRCameraParams()
        self.spec = camera_spec(rig, self.camera)
        self.sensors = IRSensors.of(rig)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.ir: IRTracker | None = None
        self.layout: PatchLayout | None = None

    def init(self, frame: CameraFrame, box_xyxy, point_rig_m=None) -> "IRCameraTrackerBase":
        """Start on the user's box ``box_xyxy`` (px) in ``frame`` and point ``point_rig_m`` = (x_right,
        y_forward) (m, rig frame, at the IR plane); returns the tracker."""
        width, height = check_frame(frame, self.camera)
        p = self.params
        box = check_box(box_xyxy, width, height, max(2, *p.hog_cells, *p.color_cells))
        self.size = (width, height)
        self.intrinsics, self.extrinsics = frame.intrinsics, frame.extrinsics
        self.layout = PatchLayout.of_box(box, p)
        self.t = float(frame.t)
        if self.uses_ir:
            if point_rig_m is None:
                raise InputError(WHERE, "point_rig_m", "this tracker needs the user's initial point")
            point = check_point(point_rig_m)
            self.offset_rig_m = self._offset(box, point)
            self.ir = IRTracker(self.sensors, p, self.rng).init(point, frame.t)
        self._start(frame, box)
        return self

    def _start(self, frame: CameraFrame, box) -> None:
        raise NotImplementedError

    def _offset(self, box, point) -> np.ndarray:
        """Rig-frame vector (m) from the user's point (at the IR plane) to the box centre at its depth."""
        p_ir = np.array([point[0], point[1], self.sensors.plane_z_m])
        p_opt = rig_to_optical(p_ir, self.extrinsics)
        if not p_opt[2] > 0:
            raise InputError(WHERE, "point_rig_m", f"the point {point!r} is not in front of the camera")
        if not self.params.ir_centre_offset:
            return np.zeros(3)
        centre = np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])])
        c_opt = pixel_ray_optical(centre, self.intrinsics) * p_opt[2]
        return np.asarray(self.extrinsics.rotation, dtype=float) @ (c_opt - p_opt)

    def _begin(self, frame: CameraFrame, ir: Sequence[IRReading]) -> tuple[float, IRView]:
        """Check the frame, advance the clock and the IR tracker: ``(dt (s), the IR view)``."""
        if self.layout is None:
            raise RuntimeError("init() first")
        if check_frame(frame, self.camera) != self.size:
            raise InputError(WHERE, "frame.image", f"frame of another size than the first ({self.size})")
        self.intrinsics, self.extrinsics = frame.intrinsics, frame.extrinsics
        dt = float(frame.t) - self.t
        dt = dt if dt > 0 else self.params.default_dt_s
        self.t = float(frame.t)
        ir = tuple(ir)
        if not self.uses_ir:
            self.sensors.points(ir)                      # checks the sensor names only
            return dt, IRView()
        return dt, self._view(self.ir.update(ir), self.ir.fresh(self.t))

    def _view(self, estimate, fresh: bool) -> IRView:
        p = np.array([estimate[0], estimate[1], self.sensors.plane_z_m])
        pts = rig_to_optical(np.stack([p, p + self.offset_rig_m]), self.extrinsics)
        px = project_rectilinear(pts, self.intrinsics)
        xz = (float(pts[0, 0]), float(pts[0, 2])) if pts[0, 2] > 0 else None
        return IRView(tuple(estimate), _pixel(px[0]), _pixel(px[1]), xz, fresh)

    def _state(self, box, status: str, mode: str, view: IRView, **fields) -> IRCameraState:
        box = None if box is None else tuple(float(v) for v in box)
        return IRCameraState(box, view.xz_m, status, t=self.t, mode=mode, ir_point_rig_m=view.point_rig_m,
                             ir_point_px=view.point_px, ir_centre_px=view.centre_px, ir_fresh=view.fresh,
                             **fields)

    def _in_image(self, point_px) -> np.ndarray:
        """``point_px`` (x, y) clipped into the image (px)."""
        w, h = self.size
        return np.clip(np.asarray(point_px, dtype=float), [0.0, 0.0], [w - 1.0, h - 1.0])

