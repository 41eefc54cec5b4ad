"""Schema of an indoor scenario file (TOML), validated with pydantic.

World frame: x to the rig's right, y forward (away from the rig), z up,
metres; the rig frame coincides with it unless the rig file moves it.
Headings are about +z, 0 = +x (left to right as the rig sees it),
90 = +y (walking away from the rig), counter-clockwise positive, degrees.

Example::

    [scenario]
    name = "away"
    duration_s = 10.0
    rig = "../rigs/sec2_3.toml"     # relative to this file; or an inline [rig] table

    [room]
    x_min_m = -3.0
    x_max_m = 3.0
    y_max_m = 3.81                  # the wall in front of the rig (12.5 ft)

    [platform]                      # optional: the rig drives (sim.indoor.platform)
    points_m = [[0.0, 0.0], [0.0, 2.0]]
    speeds_mps = [0.5]

    [[occluder]]
    kind = "box"
    position_m = [1.0, 2.5]
    size_m = [0.5, 0.5, 1.0]

    [[person]]
    id = "p1"
    height_m = 1.75
    [person.trajectory]
    kind = "straight"
    start_m = [0.3, 1.2]
    heading_deg = 90
    speed_mps = 1.2
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

import pydantic

from sensors.rig import Rig
from sensors.validation import StrictModel
from sim.physics.platform_jitter import PlatformJitter

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
RGB = Annotated[tuple[float, float, float], pydantic.AfterValidator(lambda c: _check_rgb(c))]
Speed = Annotated[float, pydantic.Field(ge=0, le=10, description="m/s")]
Angle = Annotated[float, pydantic.Field(ge=-720, le=720, description="deg")]


def _check_rgb(c):
    if not all(0.0 <= v <= 1.0 for v in c):
        raise ValueError("colour components must lie in [0, 1]")
    return c


class ScenarioMeta(StrictModel):
    name: str = pydantic.Field(min_length=1)
    description: str = ""
    duration_s: float = pydantic.Field(10.0, gt=0, le=3600)
    seed: int = pydantic.Field(0, ge=0)
    label: str | None = None           # the motion class, for labelled scenarios
    rig: str | None = None             # path to a rig TOML, relative to the scenario file
    physics_hz: float = pydantic.Field(100.0, gt=0, le=1000)


ROOM_LIMIT_M = 500.0
"""Largest room bound (m, in absolute value): an indoor scene, not a landscape."""


class Room(StrictModel):
    """An axis-aligned room; walls are planes at its bounds (m, within +-``ROOM_LIMIT_M``; height <= 50 m)."""

    x_min_m: float = pydantic.Field(-4.0, ge=-ROOM_LIMIT_M, le=ROOM_LIMIT_M)
    x_max_m: float = pydantic.Field(4.0, ge=-ROOM_LIMIT_M, le=ROOM_LIMIT_M)
    y_min_m: float = pydantic.Field(-1.0, ge=-ROOM_LIMIT_M, le=ROOM_LIMIT_M)
    y_max_m: float = pydantic.Field(6.0, ge=-ROOM_LIMIT_M, le=ROOM_LIMIT_M)
    height_m: float = pydantic.Field(2.6, gt=0, le=50)
    walls: bool = True
    wall_color: RGB = (0.85, 0.85, 0.8)
    floor_color: RGB = (0.55, 0.5, 0.45)

    @pydantic.model_validator(mode="after")
    def _ordered(self):
        if self.x_min_m >= self.x_max_m:
            raise ValueError(f"x_min_m ({self.x_min_m}) must be below x_max_m ({self.x_max_m})")
        if self.y_min_m >= self.y_max_m:
            raise ValueError(f"y_min_m ({self.y_min_m}) must be below y_max_m ({self.y_max_m})")
        return self


class Occluder(StrictModel):
    """A static obstacle. ``box``: ``size_m`` = (x, y, z) extents; ``pillar``:
    a cylinder of ``radius_m`` and height ``size_m[2]``. ``position_m`` is
    its footprint centre on the floor."""

    kind: Literal["box", "pillar"] = "box"
    id: str | None = None
    position_m: Vec2
    size_m: Annotated[Vec3, pydantic.AfterValidator(lambda v: _positive(v, "size_m"))] = (0.5, 0.5, 1.0)
    radius_m: float = pydantic.Field(0.2, gt=0, le=50)
    yaw_deg: Angle = 0.0
    color: RGB = (0.4, 0.3, 0.2)


def _positive(v, name):
    if not all(0 < x <= 100 for x in v):
        raise ValueError(f"every component of {name} must be > 0 and <= 100 (m)")
    return v


class _TrajBase(StrictModel):
    start_time_s: float = pydantic.Field(0.0, ge=0, description="stands still at its start until then")


class Stationary(_TrajBase):
    kind: Literal["stationary"]
    position_m: Vec2
    heading_deg: Angle = -90.0


class Straight(_TrajBase):
    """Constant-velocity walk; ``distance_m`` (optional) stops it after that far."""

    kind: Literal["straight"]
    start_m: Vec2
    heading_deg: Angle
    speed_mps: Speed
    distance_m: float | None = pydantic.Field(None, gt=0)


class Waypoints(_TrajBase):
    """Walk through ``points_m``; ``speeds_mps`` one per segment (or one for all);
    ``pauses_s`` optional dwell at each point (one per point)."""

    kind: Literal["waypoints"]
    points_m: list[Vec2] = pydantic.Field(min_length=2)
    speeds_mps: list[Speed] = pydantic.Field(min_length=1)
    pauses_s: list[Annotated[float, pydantic.Field(ge=0)]] | None = None

    @pydantic.model_validator(mode="after")
    def _lengths(self):
        n = len(self.points_m)
        if len(self.speeds_mps) not in (1, n - 1):
            raise ValueError(f"speeds_mps needs 1 or {n - 1} values (one per segment), got {len(self.speeds_mps)}")
        if self.pauses_s is not None and len(self.pauses_s) != n:
            raise ValueError(f"pauses_s needs {n} values (one per point), got {len(self.pauses_s)}")
        return self


class ZigZag(_TrajBase):
    """Walk along ``heading_deg`` swerving +-``amplitude_m`` sideways every ``wavelength_m``."""

    kind: Literal["zigzag"]
    start_m: Vec2
    heading_deg: Angle
    speed_mps: Speed
    amplitude_m: float = pydantic.Field(0.5, gt=0)
    wavelength_m: float = pydantic.Field(2.0, gt=0)


class StopAndGo(_TrajBase):
    """Walk ``walk_s``, stand ``stop_s``, repeat."""

    kind: Literal["stop_and_go"]
    start_m: Vec2
    heading_deg: Angle
    speed_mps: Speed
    walk_s: float = pydantic.Field(1.5, gt=0)
    stop_s: float = pydantic.Field(1.0, gt=0)


class RandomWalk(_TrajBase):
    """Erratic walking: straight legs of random duration (uniform in ``leg_s``, s), each at a random speed
    (uniform in ``speed_mps``, m/s), turning by a random angle (uniform in +-``max_turn_deg``) between
    legs, from ``start_m`` along ``heading_deg``; the legs stay inside ``bounds_m`` (``[[x_min, x_max],
    [y_min, y_max]]``, m) when given. ``seed`` makes the walk; it stands still after ``duration_s``."""

    kind: Literal["random_walk"]
    start_m: Vec2
    heading_deg: Angle = 90.0
    speed_mps: tuple[Speed, Speed] = (0.4, 1.2)
    leg_s: tuple[float, float] = (0.6, 2.0)
    max_turn_deg: float = pydantic.Field(135.0, gt=0, le=180)
    bounds_m: tuple[Vec2, Vec2] | None = None
    duration_s: float = pydantic.Field(60.0, gt=0, le=3600)
    seed: int = pydantic.Field(0, ge=0)

    @pydantic.model_validator(mode="after")
    def _ranges(self):
        if self.speed_mps[0] > self.speed_mps[1]:
            raise ValueError(f"speed_mps must be [low, high] with low <= high, got {list(self.speed_mps)}")
        if not 0 < self.leg_s[0] <= self.leg_s[1]:
            raise ValueError(f"leg_s must be [low, high] with 0 < low <= high (s), got {list(self.leg_s)}")
        if self.bounds_m is not None:
            (x0, x1), (y0, y1) = self.bounds_m
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"bounds_m must be [[x_min, x_max], [y_min, y_max]] with min < max, got "
                                 f"{[list(b) for b in self.bounds_m]}")
            if not (x0 <= self.start_m[0] <= x1 and y0 <= self.start_m[1] <= y1):
                raise ValueError(f"start_m {list(self.start_m)} lies outside bounds_m")
        return self


class SuddenTurn(_TrajBase):
    """Walk along ``heading_deg``, turn by ``turn_deg`` after ``turn_after_s`` of walking."""

    kind: Literal["sudden_turn"]
    start_m: Vec2
    heading_deg: Angle
    speed_mps: Speed
    turn_after_s: float = pydantic.Field(2.0, gt=0)
    turn_deg: Angle = 90.0


Trajectory = Annotated[
    Union[Stationary, Straight, Waypoints, ZigZag, StopAndGo, SuddenTurn, RandomWalk],
    pydantic.Field(discriminator="kind"),
]


class Person(StrictModel):
    """A walking human: articulated head, torso, arms, legs (m); colours RGB in [0, 1]."""

    id: str = pydantic.Field(min_length=1)
    height_m: float = pydantic.Field(1.75, ge=0.5, le=2.5)
    shoulder_width_m: float = pydantic.Field(0.45, ge=0.2, le=1.0)
    torso_depth_m: float = pydantic.Field(0.25, ge=0.1, le=0.8)
    shirt_color: RGB = (0.2, 0.3, 0.7)
    pants_color: RGB = (0.15, 0.15, 0.2)
    skin_color: RGB = (0.85, 0.68, 0.55)
    trajectory: Trajectory


Drive = Annotated[float, pydantic.Field(gt=0, le=3, description="m/s")]
Dwell = Annotated[float, pydantic.Field(ge=0, le=3600, description="s")]


class Platform(StrictModel):
    """A robot carrying the rig through the room (see :mod:`sim.indoor.platform`).

    It drives straight legs between ``points_m`` (world frame, m) at
    ``speeds_mps`` (one per leg, or one for all; 0 < v <= 3 m/s), dwells
    ``pauses_s[i]`` (s) at point ``i``, turns on the spot at ``turn_rate_deg_s``
    to face each new leg (the rig's +y axis is the direction of travel),
    and starts at ``start_time_s``. ``radius_m`` is its footprint, kept
    clear of the walls and occluders; ``jitter`` the vibration model
    (:class:`sim.physics.platform_jitter.PlatformJitter`).
    """

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    points_m: list[Vec2] = pydantic.Field(min_length=2)
    speeds_mps: list[Drive] = pydantic.Field(min_length=1)
    pauses_s: list[Dwell] | None = None
    start_time_s: float = pydantic.Field(0.0, ge=0, le=3600)
    turn_rate_deg_s: float = pydantic.Field(90.0, gt=0, le=720)
    radius_m: float = pydantic.Field(0.3, gt=0, le=2)
    jitter: PlatformJitter = PlatformJitter()

    @pydantic.model_validator(mode="after")
    def _lengths(self):
        n = len(self.points_m)
        if len(self.speeds_mps) not in (1, n - 1):
            raise ValueError(f"speeds_mps needs 1 or {n - 1} values (one per leg), got {len(self.speeds_mps)}")
        if self.pauses_s is not None and len(self.pauses_s) != n:
            raise ValueError(f"pauses_s needs {n} values (one per point), got {len(self.pauses_s)}")
        if all(tuple(q) == tuple(self.points_m[0]) for q in self.points_m):
            raise ValueError("points_m are all the same point: the platform would never move")
        return self


PLATFORM_ID = "platform"
"""The ground-truth object id of the robot platform (class ``"robot"``); no person or occluder may use it."""


class IndoorScenario(StrictModel):
    """A whole indoor scenario file."""

    scenario: ScenarioMeta
    rig: Rig | None = None             # inline rig (else scenario.rig names a file)
    room: Room = Room()
    platform: Platform | None = None   # the rig drives through the room (else it stands at rig.pose_m)
    occluder: list[Occluder] = []
    person: list[Person] = []

    @pydantic.model_validator(mode="after")
    def _unique_ids(self):
        ids = [p.id for p in self.person] + [o.id for o in self.occluder if o.id]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"object id {sorted(dup)[0]!r} is used twice")
        if PLATFORM_ID in ids:
            raise ValueError(f"object id {PLATFORM_ID!r} is reserved for the robot platform")
        return self
