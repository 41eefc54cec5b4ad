"""Schema of a highway scenario file (TOML), validated with pydantic.

Example (``scenarios/highway/mixed_cars_trucks.toml``)::

    [scenario]
    name = "mixed_cars_trucks"
    seed = 0

    [road]
    lanes = 3                  # >= 1
    speed_limit_mps = 30.0

    [traffic]
    density_per_km_lane = 25.0 # vehicles per km per lane, > 0
    ahead_m = [8.0, 90.0]      # vehicles are placed this far ahead of the ego (m)
    warmup_steps = 3           # highway-env sub-steps (1/15 s) before the first frame
    frames = 3                 # frames taken per episode
    frame_interval_s = 0.4
    staged = "truck_behind_car"   # none | truck_behind_car | car_behind_truck
    min_range_separation_m = 3.0  # rear faces of vehicles ahead >= 3 m apart in distance, any lane
    [traffic.class_mix]        # relative weights, unknown class names are errors
    car = 0.55
    van = 0.1
    truck = 0.25
    bus = 0.1

    [radar]
    missing_returns = 0        # vehicles (seen by the camera) that give no radar return

The sensor rig (camera and radar poses) is the inline ``[rig]`` table (see
:mod:`sensors.rig`) or, when absent, :func:`default_rig`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import pydantic

from sensors.rig import CameraSpec, RadarSpec, Rig
from sensors.validation import StrictModel, read_toml, validate
from sim.highway.vehicles import CLASS_SPECS

class ScenarioMeta(StrictModel):
    """What a scene holds is set by ``[traffic]`` (``class_mix``, ``staged``, ...) and ``[radar]``; there is
    no scene-type label (the radar-vision experiment names its scene types after the shipped files)."""

    name: str = pydantic.Field(min_length=1)
    description: str = ""
    seed: int = pydantic.Field(0, ge=0)

    @pydantic.model_validator(mode="before")
    @classmethod
    def _no_scene_type(cls, data):
        if isinstance(data, dict) and "scene_type" in data:
            raise ValueError("scene_type is not a setting (it never changed what is generated): set the scene with "
                             "[traffic] class_mix / staged and [radar] missing_returns, and delete the line")
        return data


class RoadConfig(StrictModel):
    """A straight highway: ``lanes`` lanes of highway-env's 4 m width; speeds in m/s."""

    lanes: int = pydantic.Field(3, ge=1, le=8)
    speed_limit_mps: float = pydantic.Field(30.0, gt=0, le=70)


class TrafficConfig(StrictModel):
    """Traffic around the ego vehicle; distances in m, times in s, density per km per lane."""

    density_per_km_lane: float = pydantic.Field(25.0, gt=0, le=200)
    class_mix: dict[str, float] = {"car": 1.0}
    ahead_m: tuple[float, float] = (8.0, 90.0)
    speed_mps: tuple[float, float] = (22.0, 28.0)
    warmup_steps: int = pydantic.Field(3, ge=0, le=600)
    frames: int = pydantic.Field(3, ge=1, le=1000)
    frame_interval_s: float = pydantic.Field(0.4, gt=0, le=60)
    min_gap_m: float = pydantic.Field(4.0, ge=0, description="bumper-to-bumper gap at placement")
    min_range_separation_m: float = pydantic.Field(
        0.0, ge=0, le=50, description="vehicles ahead are placed with rear faces at least this far apart in "
                                      "distance, across all lanes (0 = off)")
    lane_changes: bool = True
    staged: Literal["none", "truck_behind_car", "car_behind_truck"] = "none"

    @pydantic.field_validator("class_mix")
    @classmethod
    def _known_classes(cls, mix):
        for name, weight in mix.items():
            if name not in CLASS_SPECS:
                raise ValueError(f"unknown vehicle class {name!r}; expected one of {sorted(CLASS_SPECS)}")
            if not weight >= 0:
                raise ValueError(f"weight of {name!r} must be >= 0, got {weight!r}")
        if not mix or sum(mix.values()) <= 0:
            raise ValueError("class_mix needs at least one class with a positive weight")
        return mix

    @pydantic.model_validator(mode="after")
    def _ordered(self):
        lo, hi = self.ahead_m
        if not 0 <= lo < hi:
            raise ValueError(f"ahead_m must be [min, max] with 0 <= min < max, got {list(self.ahead_m)}")
        if not 0 < self.speed_mps[0] <= self.speed_mps[1]:
            raise ValueError(f"speed_mps must be [min, max] with 0 < min <= max, got {list(self.speed_mps)}")
        return self


class RadarSceneConfig(StrictModel):
    """Scene-level radar effects: ``missing_returns`` camera-visible vehicles give no return."""

    missing_returns: int = pydantic.Field(0, ge=0, le=20)


class HighwayScenario(StrictModel):
    scenario: ScenarioMeta
    road: RoadConfig = RoadConfig()
    traffic: TrafficConfig = TrafficConfig()
    radar: RadarSceneConfig = RadarSceneConfig()
    rig: Rig | None = None

    @pydantic.model_validator(mode="after")
    def _rig_has_sensors(self):
        if self.rig is not None and (not self.rig.camera or not self.rig.radar):
            raise ValueError("rig needs one [[rig.camera]] and one [[rig.radar]]")
        return self

    @property
    def sensor_rig(self) -> Rig:
        return self.rig if self.rig is not None else default_rig()


def default_rig() -> Rig:
    """Forward camera (640x480, 60 deg HFOV, 1.3 m high, 1.5 m ahead of the ego centre) and a
    radar 0.5 m high at the same longitudinal station (so radar range and camera depth share an
    origin; ``params`` are :class:`sim.physics.radar.RadarParams` fields: a 60 deg beam like the camera's field of view, 150 m), both
    looking along rig +y."""
    return Rig(
        name="highway-ego",
        camera=(CameraSpec(name="front", kind="rgb", position_m=(0.0, 1.5, 1.3), width=640, height=480,
                           hfov_deg=60.0, min_range_m=0.5, max_range_m=200.0),),
        radar=(RadarSpec(name="radar", position_m=(0.0, 1.5, 0.5),
                         params={"azimuth_fov_deg": 60.0, "max_range_m": 150.0}),),
    )


def load_scenario(path: str | Path) -> HighwayScenario:
    """Read and validate a highway scenario TOML file (bad values -> one-line ``InputError``)."""
    return validate(HighwayScenario, read_toml(path), str(path))


def scenario_from_dict(data: dict, where: str = "highway scenario") -> HighwayScenario:
    return validate(HighwayScenario, data, where)
