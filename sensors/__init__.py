"""The common sensor interface of depthfusion.

Plain, typed records that simulators produce and recorded-log readers produce
alike, the rig description that travels with them, and the dataset format.
Nothing here imports a simulator: an algorithm fed from a recorded log cannot
tell it from a simulated one.

Frames (all right-handed, SI units):

* **world** -- x east/right, y north/forward, z up; metres.
* **rig** -- the sensor platform: x right, y forward (along the IR beams),
  z up; its pose in the world is ``Rig.pose``.
* **sensor** -- each IR sensor looks along its own +y; its pose in the rig
  frame is ``position_m`` and ``yaw_rad`` (0 faces rig +y, positive turns
  counter-clockwise seen from above).
* **camera optical** -- OpenCV's convention: x right, y down, z forward.

Every record carries ``t``: seconds on the run's single clock.
"""

from sensors.errors import InputError
from sensors.records import (
    Box,
    CameraFrame,
    CameraIntrinsics,
    Detection,
    GroundTruth,
    ImageTruth,
    IRReading,
    Pose,
    RadarDetection,
    RadarScan,
    RadarTruth,
    Record,
    RGBDFrame,
)
from sensors.rig import CameraSpec, IRSensorModel, IRSensorSpec, RadarSpec, Rig
from sensors.source import Source, SourceBase, iter_records

__all__ = [
    "Box",
    "CameraFrame",
    "CameraIntrinsics",
    "CameraSpec",
    "Dataset",
    "Detection",
    "GroundTruth",
    "ImageTruth",
    "IRReading",
    "IRSensorModel",
    "IRSensorSpec",
    "InputError",
    "Pose",
    "RGBDFrame",
    "RadarDetection",
    "RadarScan",
    "RadarSpec",
    "RadarTruth",
    "Record",
    "Rig",
    "Source",
    "SourceBase",
    "iter_records",
]


def __getattr__(name: str):
    """``sensors.Dataset`` without importing the dataset readers with every ``import sensors``."""
    if name == "Dataset":
        from sensors.formats.dataset import Dataset

        return Dataset
    raise AttributeError(f"module 'sensors' has no attribute {name!r}")
