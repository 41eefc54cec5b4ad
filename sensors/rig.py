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
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pydantic

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose
from sensors.validation import StrictModel, read_toml, validate

Vec3 = tuple[float, float, float]


class IRSensorModel(StrictModel):
    """Physics of the Sharp GP2Y0A710K0F (section 2.2); see :mod:`sim.physics.sharp_ir` for the model.

    Ranges in metres, voltages in volts, rates in hertz.
    """

    min_range_m: float = pydantic.Field(1.0, gt=0)
    max_range_m: float = pydantic.Field(5.5, gt=0)
    beam_width_deg: float = pydantic.Field(3.5, gt=0, lt=90)
    rays_per_beam: int = pydantic.Field(13, ge=1, le=200)
    max_ray_length_m: float = pydantic.Field(12.0, gt=0)
    voltage_noise_v: float = pydantic.Field(0.006, ge=0)
    adc_bits: int = pydantic.Field(10, ge=1, le=24)
    adc_vref_v: float = pydantic.Field(5.0, gt=0)
    spurious_probability: float = pydantic.Field(0.01, ge=0, le=1)
    sample_rate_hz: float = pydantic.Field(10.0, gt=0)
    no_return_voltage_v: float = pydantic.Field(1.25, ge=0)

    @pydantic.model_validator(mode="after")
    def _ranges_ordered(self):
        if self.min_range_m >= self.max_range_m:
            raise ValueError(f"min_range_m ({self.min_range_m}) must be below max_range_m ({self.max_range_m})")
        return self


class IRSensorSpec(StrictModel):
    """One IR sensor: ``position_m`` in the rig frame (m), ``yaw_deg`` about rig +z."""

    name: str = pydantic.Field(min_length=1)
    position_m: Vec3
    yaw_deg: float = 0.0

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
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    width: int = pydantic.Field(640, gt=0)
    height: int = pydantic.Field(480, gt=0)
    hfov_deg: float = pydantic.Field(70.0, gt=0, lt=180)
    vfov_deg: float | None = pydantic.Field(None, gt=0, lt=180)
    min_range_m: float = pydantic.Field(0.5, ge=0)
    max_range_m: float = pydantic.Field(4.5, gt=0)
    params: dict[str, Any] = {}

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
    yaw_deg: float = 0.0
    params: dict[str, Any] = {}


class Rig(StrictModel):
    """Every sensor of a platform, and the platform's pose in the world.

    ``pose_m``/``yaw_deg`` place the rig frame's origin in the world frame.
    """

    name: str = "rig"
    pose_m: Vec3 = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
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
