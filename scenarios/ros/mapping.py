"""The topic mapping of ``depthfusion import rosbag``: which bag topic feeds which sensor of the rig.

A mapping is a small TOML file (or the same given as flags, :func:`mapping_from_flags`)::

    rig_frame = "base_link"      # the frame the rig's poses are in (tf is searched from each sensor's frame to it)
    rig_axes = "rep103"          # its axes: "rep103" (x forward, y left, z up) or "depthfusion" (x right, y forward)
    time_origin = "bag_start"    # t = 0 at the bag's first message, whole seconds ("zero": t = stamp)

    [[ir]]                       # sensor_msgs/msg/Range, or a [range_m, voltage_v] Float64MultiArray
    sensor = "ir_left"
    topic = "/ir/left/range"

    [[camera]]                   # colour: sensor_msgs/msg/Image or CompressedImage
    sensor = "c920"
    topic = "/c920/image_raw"
    info_topic = "/c920/camera_info"

    [[rgbd]]                     # colour + registered depth, paired by stamp within sync_tolerance_s
    sensor = "kinect"
    color_topic = "/kinect/color/image_raw"
    depth_topic = "/kinect/depth/image_raw"
    info_topic = "/kinect/color/camera_info"

    [[radar]]                    # Float64MultiArray profiles / detections (layouts in scenarios.ros)
    sensor = "radar"
    profile_topic = "/radar/profile"
    detections_topic = "/radar/detections"

``groundtruth = "/depthfusion/groundtruth"`` names a ground-truth topic (std_msgs/String, CSV rows).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic

from sensors.errors import InputError
from sensors.validation import StrictModel, read_toml, validate

SYNC_TOLERANCE_S = 0.010
"""Default largest stamp difference (s) between an RGB-D stream's colour and depth images of one frame."""


class IRTopic(StrictModel):
    sensor: str = pydantic.Field(min_length=1)
    topic: str = pydantic.Field(min_length=1)
    frame_id: str | None = None
    """tf frame of the sensor when its messages carry none (a Float64MultiArray has no header)."""


class CameraTopic(StrictModel):
    sensor: str = pydantic.Field(min_length=1)
    topic: str = pydantic.Field(min_length=1)
    info_topic: str | None = None
    detections_topic: str | None = None
    """depthfusion's detections layout (std_msgs/String JSON); optional."""


class RGBDTopic(StrictModel):
    sensor: str = pydantic.Field(min_length=1)
    color_topic: str = pydantic.Field(min_length=1)
    depth_topic: str = pydantic.Field(min_length=1)
    info_topic: str | None = None
    sync_tolerance_s: float = pydantic.Field(SYNC_TOLERANCE_S, ge=0)


class RadarTopic(StrictModel):
    sensor: str = pydantic.Field(min_length=1)
    profile_topic: str = pydantic.Field(min_length=1)
    detections_topic: str | None = None
    frame_id: str | None = None


class Mapping(StrictModel):
    """Which topics feed which rig sensors (see the module docstring)."""

    rig_frame: str = "base_link"
    rig_axes: Literal["rep103", "depthfusion"] = "rep103"
    time_origin: Literal["bag_start", "zero"] = "bag_start"
    ir: tuple[IRTopic, ...] = ()
    camera: tuple[CameraTopic, ...] = ()
    rgbd: tuple[RGBDTopic, ...] = ()
    radar: tuple[RadarTopic, ...] = ()
    groundtruth: str | None = None

    @pydantic.model_validator(mode="after")
    def _one_entry_per_sensor(self):
        seen: set[str] = set()
        for e in (*self.ir, *self.camera, *self.rgbd, *self.radar):
            if e.sensor in seen:
                raise ValueError(f"sensor {e.sensor!r} is mapped twice")
            seen.add(e.sensor)
        return self

    def topics(self) -> list[str]:
        """Every topic the mapping reads."""
        out = [e.topic for e in (*self.ir, *self.camera)]
        out += [t for e in self.camera for t in (e.info_topic, e.detections_topic) if t]
        out += [t for e in self.rgbd for t in (e.color_topic, e.depth_topic, e.info_topic) if t]
        out += [t for e in self.radar for t in (e.profile_topic, e.detections_topic) if t]
        return out + ([self.groundtruth] if self.groundtruth else [])

    def is_empty(self) -> bool:
        return not (self.ir or self.camera or self.rgbd or self.radar or self.groundtruth)


def load_mapping(path: str | Path) -> Mapping:
    """Read and validate a mapping TOML file (errors are one-line :class:`InputError`)."""
    return validate(Mapping, read_toml(path), str(path))


def _pairs(values: list[str] | None, flag: str, parts: tuple[int, int]) -> list[tuple[str, list[str]]]:
    """``SENSOR=A[,B...]`` flag values as (sensor, [A, B, ...]) with ``parts`` = (fewest, most) topics."""
    out = []
    for v in values or ():
        sensor, eq, rest = v.partition("=")
        topics = [t.strip() for t in rest.split(",")] if eq else []
        if not sensor.strip() or not (parts[0] <= len(topics) <= parts[1]) or not all(topics):
            want = " ".join(["SENSOR=TOPIC", *(["[,TOPIC]"] * (parts[1] - 1))]) if parts[0] == 1 else \
                "SENSOR=COLOR_TOPIC,DEPTH_TOPIC[,INFO_TOPIC]"
            raise InputError(flag, None, f"expected {want}, got {v!r}")
        out.append((sensor.strip(), topics))
    return out


def mapping_from_flags(base: Mapping | None, *, ir=None, camera=None, rgbd=None, radar=None,
                       rig_frame: str | None = None, rig_axes: str | None = None,
                       time_origin: str | None = None) -> Mapping:
    """``base`` (or an empty mapping) with the entries and settings the command-line flags add."""
    data = (base or Mapping()).model_dump()
    data["ir"] = [*data["ir"], *({"sensor": s, "topic": t[0]} for s, t in _pairs(ir, "--ir", (1, 1)))]
    data["camera"] = [*data["camera"], *({"sensor": s, "topic": t[0], "info_topic": t[1] if len(t) > 1 else None}
                                         for s, t in _pairs(camera, "--camera", (1, 2)))]
    data["rgbd"] = [*data["rgbd"], *({"sensor": s, "color_topic": t[0], "depth_topic": t[1],
                                      "info_topic": t[2] if len(t) > 2 else None}
                                     for s, t in _pairs(rgbd, "--rgbd", (2, 3)))]
    data["radar"] = [*data["radar"], *({"sensor": s, "profile_topic": t[0],
                                        "detections_topic": t[1] if len(t) > 1 else None}
                                       for s, t in _pairs(radar, "--radar", (1, 2)))]
    for key, value in (("rig_frame", rig_frame), ("rig_axes", rig_axes), ("time_origin", time_origin)):
        if value is not None:
            data[key] = value
    return validate(Mapping, data, "command line")
