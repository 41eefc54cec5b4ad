"""Scenario files of ``depthfusion/PersonFollowing-v0``: an indoor scenario plus ``[robot]`` and ``[task]``.

The file is an ordinary indoor scenario (:class:`sim.indoor.config.IndoorScenario`: ``[scenario]``, a rig
inline or by path, ``[room]``, ``[[occluder]]``, ``[[person]]``; world frame x right, y forward, z up, m)
without a ``[platform]`` -- the agent drives the robot -- and with two more tables::

    [robot]                         # the differential-drive platform carrying the rig
    start_m = [0.0, 0.0]            # start position (m, world)
    heading_deg = 90.0              # start heading (deg about +z, 0 = +x; 90 = facing +y)
    max_speed_mps = 1.2             # action bounds: forward speed in [min_speed_mps, max_speed_mps] (m/s)
    min_speed_mps = -0.3
    max_yaw_rate_rad_s = 1.5        # yaw rate in [-max, +max] (rad/s, positive = turn left)

    [task]
    target_id = "target"            # the person to follow (must exist)
    follow_distance_m = 1.5         # the distance to keep (m, robot centre to target centre)
    time_limit_s = 30.0             # truncated after this (s; default: scenario.duration_s)

    [task.randomize]                # per-episode draws from reset(seed=...)
    start_m = 0.3                   # +- uniform shift of the target's start (m)

The person ``target_id`` is the one to follow; the others are distractors. Every person's trajectory
must exist in :mod:`sim.indoor.config` (``random_walk``, ``zigzag``, ``stop_and_go``, ``sudden_turn``,
``waypoints``, ``straight``, ``stationary``). :func:`load` reads a file; :func:`default_scenario` is the
scenario used when none is given (the section 2.5 rig in an open lab, a random-walking target).
"""

from __future__ import annotations

import math
from pathlib import Path

import pydantic

from sensors.errors import InputError
from sensors.rig import Rig
from sensors.validation import StrictModel, read_toml, validate
from sim.indoor import config
from sim.physics.platform_jitter import PlatformJitter

Vec2 = tuple[float, float]


class Robot(StrictModel):
    """The driven platform: start pose, footprint, the action limits and the wheels (m, m/s, rad/s).

    Differential drive: the commanded ``(v, w)`` gives wheel speeds ``v -/+ w * wheel_base_m / 2``; when one
    exceeds ``max_wheel_speed_mps`` both are scaled down together (the turn's curvature is kept)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    start_m: Vec2 = (0.0, 0.0)
    heading_deg: float = 90.0
    radius_m: float = pydantic.Field(0.3, gt=0, le=2)
    max_speed_mps: float = pydantic.Field(1.2, gt=0, le=3)
    min_speed_mps: float = pydantic.Field(-0.3, ge=-3, le=0)
    max_yaw_rate_rad_s: float = pydantic.Field(1.5, gt=0, le=2 * math.pi)
    wheel_base_m: float = pydantic.Field(0.4, gt=0, le=2)
    max_wheel_speed_mps: float = pydantic.Field(1.5, gt=0, le=5)
    jitter: PlatformJitter = PlatformJitter()


class Randomize(StrictModel):
    """Per-episode variation of the target's trajectory, drawn from the episode's generator: a uniform
    shift of its start within +-``start_m`` (m, each axis), of its heading within +-``heading_deg`` (deg),
    a speed factor uniform in ``speed_scale``, and (``walk_seed``) a fresh ``random_walk`` seed."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    start_m: float = pydantic.Field(0.3, ge=0, le=5)
    heading_deg: float = pydantic.Field(20.0, ge=0, le=180)
    speed_scale: tuple[float, float] = (0.85, 1.15)
    walk_seed: bool = True

    @pydantic.field_validator("speed_scale")
    @classmethod
    def _scale(cls, v):
        if not 0 < v[0] <= v[1] <= 3:
            raise ValueError(f"speed_scale must be [low, high] with 0 < low <= high <= 3, got {list(v)}")
        return v


class Task(StrictModel):
    """What the agent is asked to do and how it is scored (see :mod:`sim.envs.person_following`)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    target_id: str = "target"
    camera: str | None = None                     # the rig's colour camera (default: its first rgb camera)
    follow_distance_m: float = pydantic.Field(1.5, gt=0, le=10)
    distance_scale_m: float = pydantic.Field(1.0, gt=0)
    distance_weight: float = pydantic.Field(1.0, ge=0)
    centre_weight: float = pydantic.Field(0.5, ge=0)
    lost_penalty: float = pydantic.Field(1.0, ge=0)
    collision_penalty: float = pydantic.Field(10.0, ge=0)
    visible_fraction_min: float = pydantic.Field(0.1, ge=0, le=1)
    lost_after_s: float = pydantic.Field(1.0, ge=0)
    time_limit_s: float | None = pydantic.Field(None, gt=0, le=3600)
    randomize: Randomize = Randomize()


class FollowingScenario(config.IndoorScenario):
    """A whole PersonFollowing scenario file (see the module docstring)."""

    robot: Robot = Robot()
    task: Task = Task()

    @pydantic.model_validator(mode="after")
    def _target(self):
        if self.platform is not None:
            raise ValueError("a PersonFollowing scenario has no [platform]: the agent drives the robot ([robot])")
        return self


def check_scenario(sc: FollowingScenario, rig: Rig, where: str) -> None:
    """An ``InputError`` for a scenario without its target person, a rig without IR sensors or colour
    camera, or a robot that starts outside the room."""
    ids = [h.id for h in sc.person]
    if sc.task.target_id not in ids:
        raise InputError(where, "person", f"no person with id {sc.task.target_id!r} (task.target_id) to follow"
                                          f"{'; persons: ' + ', '.join(ids) if ids else ''}")
    if not rig.ir_sensor:
        raise InputError(where, "rig.ir_sensor", "the rig has no IR sensors")
    cams = [c.name for c in rig.camera if c.kind == "rgb"]
    if not cams:
        raise InputError(where, "rig.camera", "the rig has no camera of kind 'rgb'")
    if sc.task.camera is not None and sc.task.camera not in cams:
        raise InputError(where, "task.camera", f"no rgb camera {sc.task.camera!r} in the rig (has {', '.join(cams)})")
    room, r = sc.room, sc.robot.radius_m
    x, y = sc.robot.start_m
    if not (room.x_min_m + r <= x <= room.x_max_m - r and room.y_min_m + r <= y <= room.y_max_m - r):
        raise InputError(where, "robot.start_m", f"the robot's footprint (radius {r} m) at {list(sc.robot.start_m)}"
                                                 " does not fit inside the room")


def load(path: str | Path) -> tuple[FollowingScenario, Rig, str]:
    """Read and check a scenario file: ``(scenario, rig, file text)``; bad input is a one-line ``InputError``."""
    path = Path(path)
    data = read_toml(path)
    sc = validate(FollowingScenario, data, path)
    if sc.rig is not None and sc.scenario.rig is not None:
        raise InputError(str(path), "scenario.rig", "give the rig either inline ([rig]) or as a file path, not both")
    if sc.rig is not None:
        rig = sc.rig
    elif sc.scenario.rig is not None:
        rig_file = (path.parent / sc.scenario.rig).resolve()
        if not rig_file.exists():
            raise InputError(str(path), "scenario.rig", f"rig file {sc.scenario.rig!r} not found (looked at {rig_file})")
        rig = Rig.load(rig_file)
    else:
        raise InputError(str(path), "scenario.rig", "no rig: name a rig file (scenario.rig) or add a [rig] table")
    check_scenario(sc, rig, str(path))
    return sc, rig, path.read_text(encoding="utf-8")


SEC2_5_RIG = {
    "name": "sec2.5",
    "ir_model": {"min_range_m": 1.0, "max_range_m": 5.5, "sample_rate_hz": 10.0},
    "ir_sensor": [
        {"name": "ir_left70", "position_m": [-0.18, 0.0, 0.7315], "yaw_deg": 70.0},
        {"name": "ir_left", "position_m": [-0.18, 0.0, 0.7315], "yaw_deg": 0.0},
        {"name": "ir_center", "position_m": [0.0, 0.0, 0.7315], "yaw_deg": 0.0},
        {"name": "ir_right", "position_m": [0.18, 0.0, 0.7315], "yaw_deg": 0.0},
        {"name": "ir_right70", "position_m": [0.18, 0.0, 0.7315], "yaw_deg": -70.0},
    ],
    "camera": [{"name": "c920", "kind": "rgb", "position_m": [0.0, -0.5, 1.1515], "width": 640, "height": 480,
                "hfov_deg": 55.9, "vfov_deg": 43.3, "min_range_m": 0.3, "max_range_m": 30.0,
                "params": {"fps": 30.0}}],
}
"""The section 2.5 rig of ``scenarios/rigs/sec2_5.toml`` (``sim`` does not read the application's data
files; a test checks the two are the same rig)."""


def default_scenario() -> tuple[FollowingScenario, Rig, str]:
    """The scenario of ``PersonFollowing-v0`` without a ``scenario`` file: the section 2.5 rig in an open
    8 x 12 m lab, the target random-walking from 2 m ahead of the robot, 60 s."""
    data = {
        "scenario": {"name": "person_following_default", "duration_s": 60.0, "seed": 0},
        "rig": SEC2_5_RIG,
        "room": {"x_min_m": -4.0, "x_max_m": 4.0, "y_min_m": -2.0, "y_max_m": 10.0, "height_m": 2.8},
        "person": [{"id": "target", "shirt_color": [0.75, 0.15, 0.15], "pants_color": [0.15, 0.15, 0.35],
                    "trajectory": {"kind": "random_walk", "start_m": [0.0, 2.0], "heading_deg": 90.0,
                                   "speed_mps": [0.3, 0.9], "leg_s": [1.0, 3.0], "max_turn_deg": 90.0,
                                   "bounds_m": [[-3.0, 3.0], [1.0, 9.0]], "duration_s": 60.0}}],
    }
    sc = validate(FollowingScenario, data, "PersonFollowing-v0 default scenario")
    check_scenario(sc, sc.rig, "PersonFollowing-v0 default scenario")
    return sc, sc.rig, ""
