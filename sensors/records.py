"""Record types: what every sensor, simulated or real, emits.

All quantities are SI (metres, seconds, radians, volts) and every record has
``t``, seconds on the run's single clock. Images are numpy arrays; records are
frozen so a stream can be shared between consumers safely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Union

import numpy as np


@dataclass(frozen=True)
class Pose:
    """A rigid transform ``child -> parent``: ``p_parent = R @ p_child + t``.

    ``position_m`` is the child origin in the parent frame (m); ``rotation`` a
    3x3 orthonormal matrix whose columns are the child axes in the parent frame.
    """

    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

    @classmethod
    def from_yaw(cls, position_m, yaw_rad: float = 0.0) -> "Pose":
        """A pose turned ``yaw_rad`` counter-clockwise (seen from above) about +z."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        rot = ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))
        return cls(tuple(float(v) for v in position_m), rot)

    @classmethod
    def from_matrix(cls, matrix) -> "Pose":
        """From a 4x4 homogeneous matrix."""
        m = np.asarray(matrix, dtype=float)
        return cls(tuple(m[:3, 3].tolist()), tuple(tuple(r) for r in m[:3, :3].tolist()))

    @property
    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix of this transform."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position_m
        return m

    @property
    def yaw_rad(self) -> float:
        """Heading of the child x axis about the parent +z (rad)."""
        return math.atan2(self.rotation[1][0], self.rotation[0][0])

    def apply(self, points_child) -> np.ndarray:
        """Map ``(..., 3)`` points from the child frame to the parent frame."""
        p = np.asarray(points_child, dtype=float)
        return p @ np.asarray(self.rotation).T + np.asarray(self.position_m)

    def inverse(self) -> "Pose":
        return Pose.from_matrix(np.linalg.inv(self.matrix))

    def compose(self, other: "Pose") -> "Pose":
        """``self @ other``: first ``other`` (grandchild -> child), then ``self``."""
        return Pose.from_matrix(self.matrix @ other.matrix)


@dataclass(frozen=True)
class IRReading:
    """One sample of a Sharp-style IR range sensor.

    ``voltage_v`` is the analogue output (V, NaN if the log had none);
    ``range_m`` the range converted with Eq. (1) (m, along the sensor's +y).
    A reading whose range lies outside the sensor's valid interval is still
    reported -- filtering it is the algorithm's job, as on the real sensor.
    """

    t: float
    sensor: str
    range_m: float
    voltage_v: float = math.nan


Box = tuple[float, float, float, float]
"""An image box ``(x0, y0, x1, y1)`` in pixels; pixel ``i`` spans ``[i - 0.5, i + 0.5]``."""


@dataclass(frozen=True)
class ImageTruth:
    """What one camera truly sees of an object (pixels of that camera's intrinsics).

    ``box_xyxy`` the box of its whole silhouette, hidden parts included (``None``:
    not in view); ``visible_box_xyxy`` the box of its visible pixels (``None``:
    nothing visible); ``visible_fraction`` visible / whole silhouette (0..1);
    ``in_image_fraction`` the share of the silhouette inside the image (0..1);
    ``occlusion`` ``"none"``, ``"partial"``, ``"full"`` or ``"out_of_view"``;
    ``visible_pixels`` / ``full_pixels`` pixel counts; ``in_view`` whether any of
    it projects into the image; ``depth_m`` optical-axis depth of its nearest
    point (m); ``xz_m`` its vertical axis in the optical frame, (x right, z
    forward) m; ``camera_xyz_m`` its centre in the optical frame (m). A field a
    simulator or log does not provide is ``None``.
    """

    camera: str | None = None
    box_xyxy: Box | None = None
    visible_box_xyxy: Box | None = None
    visible_fraction: float | None = None
    in_image_fraction: float | None = None
    occlusion: str | None = None
    in_view: bool | None = None
    visible_pixels: int | None = None
    full_pixels: int | None = None
    depth_m: float | None = None
    xz_m: tuple[float, float] | None = None
    camera_xyz_m: tuple[float, float, float] | None = None

    def visible(self, default: float = 0.0) -> float:
        """``visible_fraction``, or ``default`` when it is unknown."""
        return default if self.visible_fraction is None else float(self.visible_fraction)


@dataclass(frozen=True)
class RadarTruth:
    """What the radar truly sees of an object.

    ``range_m`` the distance from the radar to the object's nearest point (m);
    ``azimuth_rad`` that point's angle off boresight (rad, positive left);
    ``returns`` whether the object gives the radar an echo (out of the beam, too
    close, or a scene that removes it: ``False``).
    """

    range_m: float | None = None
    azimuth_rad: float | None = None
    returns: bool = True


@dataclass(frozen=True)
class GroundTruth:
    """Where one object truly is at time ``t``.

    ``position_m`` is the object's ground-contact centre in the world frame;
    ``position_rig_m`` the same point in the rig frame; ``heading_rad`` its
    direction of travel/facing about world +z (0 = world +x);
    ``velocity_mps`` world-frame velocity; ``size_m`` its (length, width,
    height) box; ``bbox_min_m``/``bbox_max_m`` the world axis-aligned box.

    Sensor-specific truth: ``image`` (one camera's view), ``radar`` (the
    radar's), ``ir_share`` (per IR sensor, the share of its last reading's
    returned power that came from this object, 0..1; sensors it missed are
    absent). Scene facts: ``lane`` (highway lane index, -1 = off-road),
    ``staged`` (the role a highway scene gave it, e.g. ``"hidden"``),
    ``distance_walked_m`` (m along its trajectory), ``target`` (the object a
    tracking scenario is about), ``frame`` (the camera frame index this record
    belongs to). ``extra`` keeps any other key a recorded log carries.
    """

    t: float
    object_id: str
    cls: str
    position_m: tuple[float, float, float]
    heading_rad: float
    velocity_mps: tuple[float, float, float]
    size_m: tuple[float, float, float]
    position_rig_m: tuple[float, float, float] | None = None
    bbox_min_m: tuple[float, float, float] | None = None
    bbox_max_m: tuple[float, float, float] | None = None
    image: ImageTruth | None = None
    radar: RadarTruth | None = None
    ir_share: Mapping[str, float] | None = None
    lane: int | None = None
    staged: str | None = None
    distance_walked_m: float | None = None
    target: bool | None = None
    frame: int | None = None
    extra: Mapping[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics: focal lengths and principal point in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_rad: float, vfov_rad: float | None = None) -> "CameraIntrinsics":
        fx = (width / 2.0) / math.tan(hfov_rad / 2.0)
        fy = fx if vfov_rad is None else (height / 2.0) / math.tan(vfov_rad / 2.0)
        return cls(width, height, fx, fy, (width - 1) / 2.0, (height - 1) / 2.0)


@dataclass(frozen=True)
class Detection:
    """A detection in an image: ``box_xyxy`` in pixels (x0, y0, x1, y1)."""

    box_xyxy: tuple[float, float, float, float]
    score: float = 1.0
    label: str = "object"


@dataclass(frozen=True)
class CameraFrame:
    """A colour frame: ``image`` HxWx3 uint8 RGB; ``extrinsics`` camera optical -> rig."""

    t: float
    sensor: str
    image: np.ndarray
    intrinsics: CameraIntrinsics
    extrinsics: Pose
    detections: tuple[Detection, ...] | None = None


@dataclass(frozen=True)
class RGBDFrame:
    """A registered RGB-D frame.

    ``color`` HxWx3 uint8 RGB; ``depth_m`` HxW float32 metres along the optical
    axis, 0 = invalid; ``extrinsics`` camera optical -> rig.
    """

    t: float
    sensor: str
    color: np.ndarray
    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    extrinsics: Pose


@dataclass(frozen=True)
class RadarDetection:
    """One detected radar return: range (m) and linear amplitude."""

    range_m: float
    amplitude: float


@dataclass(frozen=True)
class RadarScan:
    """A single-element (range-only) radar scan.

    ``range_bins_m`` the centre range of each profile bin (m); ``profile`` the
    pulse-compressed magnitude per bin (linear); ``detections`` the returns a
    detector (e.g. CFAR) declared.
    """

    t: float
    sensor: str
    range_bins_m: np.ndarray
    profile: np.ndarray
    detections: tuple[RadarDetection, ...] = ()


Record = Union[IRReading, GroundTruth, CameraFrame, RGBDFrame, RadarScan]
