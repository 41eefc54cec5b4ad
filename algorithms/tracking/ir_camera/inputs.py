"""Input checks and conversions of the section 2.5 trackers: the rig's IR sensors and camera, the user's box
and point, the frames and the IR readings. Bad input is a one-line :class:`sensors.errors.InputError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from algorithms.geometry.ir_projection import ir_points_rig
from sensors.errors import InputError
from sensors.records import CameraFrame, IRReading
from sensors.rig import CameraSpec, Rig

WHERE = "IRCameraTracker"


@dataclass(frozen=True)
class IRSensors:
    """The rig's IR sensors as arrays: ``names``, ``positions_m`` ``(S, 3)`` (rig frame, m), ``yaws_rad``
    ``(S,)``, the valid range interval [``min_range_m``, ``max_range_m``] (m) and ``plane_z_m``, the IR plane's
    height in the rig frame (m, the sensors' mean height)."""

    names: tuple[str, ...]
    positions_m: np.ndarray
    yaws_rad: np.ndarray
    min_range_m: float
    max_range_m: float

    @property
    def plane_z_m(self) -> float:
        return float(self.positions_m[:, 2].mean())

    @classmethod
    def of(cls, rig: Rig) -> "IRSensors":
        if not rig.ir_sensor:
            raise InputError(WHERE, "rig.ir_sensor", f"rig {rig.name!r} has no IR sensors")
        pos = np.array([s.position_m for s in rig.ir_sensor], dtype=float)
        yaw = np.array([s.yaw_rad for s in rig.ir_sensor], dtype=float)
        return cls(rig.ir_names, pos, yaw, float(rig.ir_model.min_range_m), float(rig.ir_model.max_range_m))

    def parse(self, readings: Sequence[IRReading]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times (K,), sensor indices (K,), points (K, 2))`` of all readings, sorted by time; a reading outside
        [min, max] range (the sensor's "no return") has a NaN point. Points are ``(x_right, y_forward)`` in the
        rig frame (m). A reading of a sensor the rig does not have raises :class:`InputError`."""
        if not readings:
            return np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros((0, 2))
        index = {n: i for i, n in enumerate(self.names)}
        try:
            idx = np.array([index[r.sensor] for r in readings], dtype=np.int64)
        except KeyError as exc:
            raise InputError(WHERE, "ir", f"reading of sensor {exc.args[0]!r}, which the rig does not have "
                                          f"(it has {', '.join(self.names)})") from None
        t = np.array([r.t for r in readings], dtype=float)
        rng = np.array([r.range_m for r in readings], dtype=float)
        ok = np.isfinite(rng) & (rng >= self.min_range_m) & (rng <= self.max_range_m)
        pts = ir_points_rig(self.positions_m[idx], self.yaws_rad[idx], np.where(ok, rng, 0.0))[:, :2]
        pts[~ok] = np.nan
        order = np.argsort(t, kind="stable")
        return t[order], idx[order], pts[order]

    def points(self, readings: Sequence[IRReading]) -> tuple[np.ndarray, np.ndarray]:
        """``(times (K,), points (K, 2))`` of the valid readings only (see :meth:`parse`)."""
        t, _, pts = self.parse(readings)
        ok = np.isfinite(t) & np.isfinite(pts[:, 0])
        return t[ok], pts[ok]


def camera_spec(rig: Rig, name: str) -> CameraSpec:
    """The rig's camera ``name`` (:class:`InputError` if it has none of that name)."""
    for c in rig.camera:
        if c.name == name:
            return c
    have = ", ".join(c.name for c in rig.camera) or "none"
    raise InputError(WHERE, "camera", f"rig {rig.name!r} has no camera {name!r} (cameras: {have})")


def check_frame(frame: CameraFrame, camera: str) -> tuple[int, int]:
    """``(width, height)`` of a colour frame of camera ``camera`` (:class:`InputError` otherwise)."""
    img = getattr(frame, "image", None)
    if not isinstance(img, np.ndarray) or img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InputError(WHERE, "frame.image", "expected an HxWx3 uint8 RGB image")
    if frame.sensor != camera:
        raise InputError(WHERE, "frame.sensor", f"frame of camera {frame.sensor!r}, the tracker follows {camera!r}")
    h, w = img.shape[:2]
    if (frame.intrinsics.width, frame.intrinsics.height) != (w, h):
        raise InputError(WHERE, "frame.intrinsics", f"intrinsics of a {frame.intrinsics.width}x"
                                                    f"{frame.intrinsics.height} image for a {w}x{h} image")
    return w, h


def check_box(box_xyxy, width: int, height: int, min_side_px: int) -> tuple[float, float, float, float]:
    """The user's initial box ``(x0, y0, x1, y1)`` (px), inside the image and at least ``min_side_px`` wide and
    high (pixel ``i`` spans ``[i - 0.5, i + 0.5]``, half a pixel of slack on every side)."""
    try:
        x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    except (TypeError, ValueError):
        raise InputError(WHERE, "box_xyxy", f"expected (x0, y0, x1, y1) in px, got {box_xyxy!r}") from None
    if not all(math.isfinite(v) for v in (x0, y0, x1, y1)) or x1 - x0 < min_side_px or y1 - y0 < min_side_px:
        raise InputError(WHERE, "box_xyxy", f"expected a box at least {min_side_px} px wide and high, "
                                            f"got {box_xyxy!r}")
    if x0 < -1.0 or y0 < -1.0 or x1 > width + 0.0 or y1 > height + 0.0:
        raise InputError(WHERE, "box_xyxy", f"box {box_xyxy!r} lies outside the {width}x{height} image")
    return x0, y0, x1, y1


def check_point(point_rig_m) -> tuple[float, float]:
    """The user's initial point ``(x_right, y_forward)`` (m, rig frame)."""
    try:
        x, y = (float(v) for v in point_rig_m)
    except (TypeError, ValueError):
        raise InputError(WHERE, "point_rig_m", f"expected (x_right_m, y_forward_m), got {point_rig_m!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(WHERE, "point_rig_m", f"expected finite metres, got {point_rig_m!r}")
    return x, y
