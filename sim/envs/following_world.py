"""The pieces of ``PersonFollowing-v0``'s world that need no PyBullet: the differential drive, collisions,
the rig's pose on the vibrating platform and the per-episode variation of the target's walk.

Frames: world x right, y forward, z up (m); the robot's pose is ``(x, y, heading)`` with heading about +z,
0 = world +x; its rig frame has +y along the heading (the rig of :mod:`sim.indoor.platform`).
"""

from __future__ import annotations

import math

import numpy as np

from sensors.records import Pose
from sim.envs.following_config import FollowingScenario, Randomize, Robot
from sim.indoor import config
from sim.indoor.trajectory import compile_trajectory as compile_path
from sim.physics.platform_jitter import JitterModel

__all__ = ["JitterModel", "collision", "compile_path", "drive", "person_radius_m", "randomized_trajectory",
           "rig_pose", "wheel_limited"]


def wheel_limited(v: float, w: float, robot: Robot) -> tuple[float, float]:
    """The ``(v m/s, w rad/s)`` the wheels achieve: both wheel speeds ``v -/+ w b/2`` scaled down together
    when one exceeds ``max_wheel_speed_mps``."""
    half = 0.5 * robot.wheel_base_m * w
    peak = max(abs(v - half), abs(v + half))
    if peak > robot.max_wheel_speed_mps:
        k = robot.max_wheel_speed_mps / peak
        return v * k, w * k
    return v, w


def drive(x: float, y: float, heading: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """The pose after driving ``v`` (m/s) and turning ``w`` (rad/s) for ``dt`` (s): the exact unicycle arc."""
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(heading), y + v * dt * math.sin(heading), heading
    h1 = heading + w * dt
    r = v / w
    return x + r * (math.sin(h1) - math.sin(heading)), y - r * (math.cos(h1) - math.cos(heading)), \
        math.atan2(math.sin(h1), math.cos(h1))


def collision(sc: FollowingScenario, xy, people_xy: np.ndarray, people_r: np.ndarray, ids) -> str | None:
    """What the robot's footprint at ``xy`` (m) touches: ``"wall"``, an occluder's id, a person's id, or
    ``None``. People are circles of radius ``people_r`` (m) at ``people_xy`` ``(P, 2)``."""
    room, r = sc.room, sc.robot.radius_m
    x, y = float(xy[0]), float(xy[1])
    if x < room.x_min_m + r or x > room.x_max_m - r or y < room.y_min_m + r or y > room.y_max_m - r:
        return "wall"
    for i, occ in enumerate(sc.occluder):
        dx, dy = x - occ.position_m[0], y - occ.position_m[1]
        if occ.kind == "pillar":
            hit = math.hypot(dx, dy) < occ.radius_m + r
        else:
            c, s = math.cos(math.radians(occ.yaw_deg)), math.sin(math.radians(occ.yaw_deg))
            lx, ly = dx * c + dy * s, -dx * s + dy * c
            # distance from the box (local frame) to the centre, against the radius
            ex, ey = max(abs(lx) - occ.size_m[0] / 2, 0.0), max(abs(ly) - occ.size_m[1] / 2, 0.0)
            hit = math.hypot(ex, ey) < r
        if hit:
            return occ.id or f"occluder{i}"
    if len(people_xy):
        d = np.hypot(people_xy[:, 0] - x, people_xy[:, 1] - y) - people_r
        k = int(np.argmin(d))
        if d[k] < r:
            return ids[k]
    return None


def rig_pose(x: float, y: float, heading: float, jitter: np.ndarray, rig_pose_in_platform: Pose) -> Pose:
    """Rig -> world for the robot at ``(x, y, heading)`` with jitter ``(roll, pitch, yaw rad, height m)``:
    ``platform @ jitter @ rig.pose`` (the convention of :mod:`sim.indoor.platform`)."""
    roll, pitch, dyaw, dz = (float(v) for v in jitter)
    yaw = heading - math.pi / 2 + dyaw
    cy, sy, cp, sp, cr, sr = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    ry = np.array([[cr, 0.0, sr], [0.0, 1.0, 0.0], [-sr, 0.0, cr]])
    rot = rz @ rx @ ry
    return Pose((x, y, dz), tuple(tuple(r) for r in rot.tolist())).compose(rig_pose_in_platform)


def randomized_trajectory(traj, rnd: Randomize, rng: np.random.Generator):
    """``traj`` (a :mod:`sim.indoor.config` trajectory) with this episode's variation (see
    :class:`Randomize`); always draws the same numbers from ``rng``, whatever the kind."""
    shift = rng.uniform(-rnd.start_m, rnd.start_m, size=2)
    turn = float(rng.uniform(-rnd.heading_deg, rnd.heading_deg))
    scale = float(rng.uniform(*rnd.speed_scale))
    walk_seed = int(rng.integers(2 ** 31))
    upd: dict = {}
    fields = type(traj).model_fields
    if "start_m" in fields:
        start = np.asarray(traj.start_m, dtype=float) + shift
        bounds = getattr(traj, "bounds_m", None)
        if bounds is not None:
            start = np.clip(start, [bounds[0][0], bounds[1][0]], [bounds[0][1], bounds[1][1]])
        upd["start_m"] = (float(start[0]), float(start[1]))
    elif "points_m" in fields:
        upd["points_m"] = [(float(a + shift[0]), float(b + shift[1])) for a, b in traj.points_m]
    elif "position_m" in fields:
        upd["position_m"] = (float(traj.position_m[0] + shift[0]), float(traj.position_m[1] + shift[1]))
    if "heading_deg" in fields and not isinstance(traj, config.Stationary):
        upd["heading_deg"] = float(traj.heading_deg + turn)
    if "speed_mps" in fields:
        sp = traj.speed_mps
        upd["speed_mps"] = tuple(min(10.0, s * scale) for s in sp) if isinstance(sp, tuple) else min(10.0, sp * scale)
    elif "speeds_mps" in fields:
        upd["speeds_mps"] = [min(10.0, s * scale) for s in traj.speeds_mps]
    if isinstance(traj, config.RandomWalk) and rnd.walk_seed:
        upd["seed"] = walk_seed
    return type(traj).model_validate({**traj.model_dump(), **upd})


def person_radius_m(person: config.Person) -> float:
    """The footprint radius (m) of a person for collisions: half the larger of shoulder width and depth."""
    return 0.5 * max(person.shoulder_width_m, person.torso_depth_m)
