"""The rig description: which sensors, where, with which parameters.

A rig file is TOML::

    name = "sec2.3"
    [ir_model]                 # optional; shared by every IR sensor
    min_range_m = 1.0
    [[ir_sensor]]
    name = "ir0"
    position_m = [0.1524, 0.0, 0.7376]   # rig frame: x right, y forward, z up
    yaw_deg = 0.0                        # 0 faces +y, positive = counter-clockwise

Cameras (``[[camera]]``) and radars (``[[radar]]``) are described the same way.
The rig travels with every dataset in its manifest.

Physical limits (every number must also be finite; the limits are the ``Field`` bounds below):

* IR model: ``min_range_m`` in [0.3, 10] m (Eq. (1) has its pole at 0.244 m), ``max_range_m`` in
  (``min_range_m``, 20] m, ``max_ray_length_m`` in (0, 100] m, ``sample_rate_hz`` in [0.1, 1000] Hz,
  ``voltage_noise_v`` in [0, 1] V, ``adc_vref_v`` in (0, 50] V and at least the sensor's highest output
  voltage (``V(min_range_m)`` of Eq. (1), and ``no_return_voltage_v``), else every reading clips.
* Camera: ``width``/``height`` 1..:data:`MAX_IMAGE_SIDE_PX` px and at most :data:`MAX_IMAGE_PIXELS`
  pixels, horizontal and vertical field of view (given or implied by the aspect ratio) in
  [:data:`MIN_FOV_DEG`, :data:`MAX_FOV_DEG`] deg (a pinhole image is meaningless beyond), ``min_range_m``
  < ``max_range_m`` <= 1000 m, ``pitch_deg`` in [-90, 90].
* Every angle (``yaw_deg``, and a scenario's headings and turns) lies in [-720, 720] deg; booleans are never
  accepted where a number is expected.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import pydantic

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose
from sensors.sharp import V0, range_to_voltage_v
from sensors.validation import StrictModel, finite_tree, read_toml, validate

Vec3 = tuple[float, float, float]
Angle = Annotated[float, pydantic.Field(ge=-720, le=720, description="deg")]

MAX_IMAGE_SIDE_PX = 4096
"""Largest camera image width or height (px)."""
MAX_IMAGE_PIXELS = 4096 * 2048
"""Largest camera image (width x height, px): 4K UHD fits; PyBullet's renderer crashes far above."""
MIN_FOV_DEG, MAX_FOV_DEG = 1.0, 150.0
"""Range of a camera's horizontal and vertical field of view (deg)."""


class IRSensorModel(StrictModel):
    """Physics of the Sharp GP2Y0A710K0F (section 2.2); see :mod:`sim.physics.sharp_ir` for the model.

    Ranges in metres, voltages in volts, rates in hertz.
    """

    min_range_m: float = pydantic.Field(1.0, ge=0.3, le=10)
    max_range_m: float = pydantic.Field(5.5, gt=0, le=20)
    beam_width_deg: float = pydantic.Field(3.5, gt=0, lt=90)
    rays_per_beam: int = pydantic.Field(13, ge=1, le=200)
    max_ray_length_m: float = pydantic.Field(12.0, gt=0, le=100)
    voltage_noise_v: float = pydantic.Field(0.006, ge=0, le=1)
    adc_bits: int = pydantic.Field(10, ge=1, le=24)
    adc_vref_v: float = pydantic.Field(5.0, gt=0, le=50)
    spurious_probability: float = pydantic.Field(0.01, ge=0, le=1)
    sample_rate_hz: float = pydantic.Field(10.0, ge=0.1, le=1000)
    no_return_voltage_v: float = pydantic.Field(1.25, ge=0, le=50)

    @pydantic.model_validator(mode="after")
    def _ranges_ordered(self):
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m ({self.min_range_m}) must be below max_range_m ({self.max_range_m})")
        v_top = max(float(range_to_voltage_v(self.min_range_m)), self.no_return_voltage_v)
        if self.adc_vref_v < v_top:
            raise ValueError(f"adc_vref_v ({self.adc_vref_v} V) is below the sensor's highest output voltage "
                             f"({v_top:.3f} V at min_range_m = {self.min_range_m} m, or no_return_voltage_v): "
                             f"every reading would clip")
        lsb = self.adc_vref_v / 2**self.adc_bits
        if math.floor(V0 / lsb) + 1 > 2**self.adc_bits - 1:
            raise ValueError(f"adc_bits = {self.adc_bits} over adc_vref_v = {self.adc_vref_v} V leaves no ADC code "
                             f"above the 1.155 V asymptote of Eq. (1): every range would be the same")
        return self


class IRSensorSpec(StrictModel):
    """One IR sensor: ``position_m`` in the rig frame (m), ``yaw_deg`` about rig +z."""

    name: str = pydantic.Field(min_length=1)
    position_m: Vec3
    yaw_deg: Angle = 0.0

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)

    @property
    def pose(self) -> Pose:
        """Sensor -> rig. The sensor's beam is its +y axis."""
        return Pose.from_yaw(self.position_m, self.yaw_rad)

    @property
    def direction(self) -> tuple[float, float, float]:
        """Unit beam direction in the rig frame."""
        return (-math.sin(self.yaw_rad), math.cos(self.yaw_rad), 0.0)


class CameraSpec(StrictModel):
    """A colour or RGB-D camera: pose of its optical frame in the rig frame.

    ``yaw_deg``/``pitch_deg`` orient the optical axis (+z optical) from rig +y;
    FOV in degrees; ranges in metres.
    """

    name: str = pydantic.Field(min_length=1)
    kind: str = pydantic.Field("rgb", pattern="^(rgb|rgbd)$")
    position_m: Vec3
    yaw_deg: Angle = 0.0
    pitch_deg: float = pydantic.Field(0.0, ge=-90, le=90)
    width: int = pydantic.Field(640, ge=1, le=MAX_IMAGE_SIDE_PX)
    height: int = pydantic.Field(480, ge=1, le=MAX_IMAGE_SIDE_PX)
    hfov_deg: float = pydantic.Field(70.0, ge=MIN_FOV_DEG, le=MAX_FOV_DEG)
    vfov_deg: float | None = pydantic.Field(None, ge=MIN_FOV_DEG, le=MAX_FOV_DEG)
    min_range_m: float = pydantic.Field(0.5, ge=0, le=1000)
    max_range_m: float = pydantic.Field(4.5, gt=0, le=1000)
    params: dict[str, Any] = {}

    @pydantic.field_validator("params")
    @classmethod
    def _finite_params(cls, v):
        return finite_tree(v, "params")

    @pydantic.model_validator(mode="after")
    def _physical(self):
        if self.width * self.height > MAX_IMAGE_PIXELS:
            raise ValueError(f"width x height = {self.width} x {self.height} px is above the limit of "
                             f"{MAX_IMAGE_PIXELS} pixels")
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m ({self.min_range_m}) must be below max_range_m ({self.max_range_m})")
        k = self.intrinsics
        vfov = math.degrees(2 * math.atan(self.height / 2 / k.fy))
        if not MIN_FOV_DEG <= vfov <= MAX_FOV_DEG:
            raise ValueError(f"the vertical field of view ({vfov:.4g} deg, from hfov_deg {self.hfov_deg} and "
                             f"{self.width} x {self.height} px) must lie in [{MIN_FOV_DEG}, {MAX_FOV_DEG}] deg")
        return self

    @property
    def intrinsics(self) -> CameraIntrinsics:
        v = None if self.vfov_deg is None else math.radians(self.vfov_deg)
        return CameraIntrinsics.from_fov(self.width, self.height, math.radians(self.hfov_deg), v)

    @property
    def extrinsics(self) -> Pose:
        """Camera optical (x right, y down, z forward) -> rig."""
        yaw, pitch = math.radians(self.yaw_deg), math.radians(self.pitch_deg)
        # optical axes expressed in the rig frame for zero yaw/pitch
        import numpy as np

        base = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # columns: x_o, y_o, z_o
        cp, sp = math.cos(pitch), math.sin(pitch)
        r_pitch = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
        cy, sy = math.cos(yaw), math.sin(yaw)
        r_yaw = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        rot = r_yaw @ r_pitch @ base
        return Pose(tuple(self.position_m), tuple(tuple(r) for r in rot.tolist()))


class RadarSpec(StrictModel):
    """A range-only radar: pose in the rig frame and its waveform parameters."""

    name: str = pydantic.Field(min_length=1)
    position_m: Vec3
    yaw_deg: Angle = 0.0
    params: dict[str, Any] = {}

    @pydantic.field_validator("params")
    @classmethod
    def _finite_params(cls, v):
        return finite_tree(v, "params")


class Rig(StrictModel):
    """Every sensor of a platform, and the platform's pose in the world.

    ``pose_m``/``yaw_deg`` place the rig frame's origin in the world frame.
    """

    name: str = "rig"
    pose_m: Vec3 = (0.0, 0.0, 0.0)
    yaw_deg: Angle = 0.0
    ir_model: IRSensorModel = IRSensorModel()
    ir_sensor: tuple[IRSensorSpec, ...] = ()
    camera: tuple[CameraSpec, ...] = ()
    radar: tuple[RadarSpec, ...] = ()

    @pydantic.model_validator(mode="after")
    def _unique_names(self):
        seen: set[str] = set()
        for spec in (*self.ir_sensor, *self.camera, *self.radar):
            if spec.name in seen:
                raise ValueError(f"sensor name {spec.name!r} is used twice")
            seen.add(spec.name)
        return self

    # --- convenience -----------------------------------------------------
    @property
    def pose(self) -> Pose:
        """Rig -> world."""
        return Pose.from_yaw(self.pose_m, math.radians(self.yaw_deg))

    @property
    def ir_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.ir_sensor)

    def ir(self, name: str) -> IRSensorSpec:
        for s in self.ir_sensor:
            if s.name == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict:
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, data: dict, where: str = "rig") -> "Rig":
        return validate(cls, data, where)

    @classmethod
    def load(cls, path: str | Path) -> "Rig":
        """Read and validate a rig TOML file (errors are one-line :class:`InputError`)."""
        rig = cls.from_dict(read_toml(path), where=str(path))
        if not (rig.ir_sensor or rig.camera or rig.radar):
            raise InputError(str(path), None, "the rig describes no sensor ([[ir_sensor]], [[camera]] or [[radar]])")
        return rig
