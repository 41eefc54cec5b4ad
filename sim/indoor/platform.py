"""The rig's pose over time: standing still, or carried by a robot platform driving through the room.

Frames (world: x right, y forward, z up, m; see :mod:`sim.indoor.config`)
-------------------------------------------------------------------------
The *platform frame* has its origin on the floor under the robot's centre,
+y along its direction of travel, z up. The rig is mounted on it at the
rig's own ``pose_m`` / ``yaw_deg`` (identity for the shipped rigs), so at time
``t``

``rig -> world = platform(t) @ jitter(t) @ rig.pose``

where ``platform(t)`` is the driven pose (translation ``(x, y, 0)``, yaw
``heading - 90 deg``: the rig's +y is the direction of travel, heading 0 =
world +x) and ``jitter(t)`` the vibration of :mod:`sim.physics.platform_jitter`
(``Rz(yaw) @ Rx(pitch) @ Ry(roll)`` about the platform origin, raised by the
height offset; positive pitch lifts the nose, positive roll lowers the right
side). Without a ``[platform]`` the rig stands at ``rig.pose`` for the whole
run (:class:`RigMotion` with ``platform = None``) -- bit for bit the static rig.

Driving (:class:`PlatformPath`)
-------------------------------
Knots ``(t, x, y, yaw)`` with linear interpolation between them: the robot
waits until ``start_time_s`` facing its first leg, then at every point ``i``
dwells ``pauses_s[i]``, turns on the spot at ``turn_rate_deg_s`` (the shorter
way) to face the next leg, and drives it in a straight line at that leg's
speed; it stays at the last point. Its velocity and turn rate are those of
the piece starting at ``t`` (the motion "from now on").

Ground truth (:meth:`RigMotion.truth`): a :class:`sensors.GroundTruth` with
``object_id = "platform"``, ``cls = "robot"``: ``position_m`` the platform
origin in the world (``z`` = the height offset of the jitter), ``heading_rad``
its true heading (direction of travel plus the yaw jitter, about world +z,
0 = +x), ``velocity_mps`` its ground velocity, ``size_m`` its footprint
diameter twice and the height of the rig's highest sensor, ``position_rig_m``
its origin in the rig frame of that moment, and ``extra`` = ``{"roll_rad",
"pitch_rad"}`` (the jitter's).

:func:`check_platform` rejects a path that leaves the room, runs through an
occluder or carries a sensor outside the walls (a one-line ``InputError``).
"""

from __future__ import annotations

import math

import numpy as np

from sensors.errors import InputError
from sensors.records import GroundTruth, Pose
from sensors.rig import Rig
from sim.indoor import config
from sim.indoor.config import PLATFORM_ID
from sim.physics.platform_jitter import JitterModel

CHECK_STEP_S = 0.01
"""Time step (s) at which :func:`check_platform` samples the path (3 cm at the fastest 3 m/s)."""


def _wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


class PlatformPath:
    """The driven path of a :class:`sim.indoor.config.Platform` (see the module docstring).

    ``times`` (K,) s, ``xy`` (K, 2) m, ``yaw`` (K,) rad (unwrapped heading of the
    direction of travel, 0 = world +x) are the knots; ``legs`` (K,) the index of
    the leg a knot ends (-1: a pause, a turn or the start).
    """

    def __init__(self, platform: config.Platform):
        pts = [np.asarray(q, dtype=float) for q in platform.points_m]
        n = len(pts)
        speeds = list(platform.speeds_mps) * (n - 1) if len(platform.speeds_mps) == 1 else list(platform.speeds_mps)
        pauses = list(platform.pauses_s) if platform.pauses_s is not None else [0.0] * n
        rate = math.radians(platform.turn_rate_deg_s)
        dirs = [pts[i + 1] - pts[i] for i in range(n - 1)]
        moving = [i for i, d in enumerate(dirs) if np.hypot(*d) > 0]
        yaw = math.atan2(dirs[moving[0]][1], dirs[moving[0]][0])
        t = float(platform.start_time_s)
        times, xy, yaws, legs = [0.0], [pts[0]], [yaw], [-1]
        if t > 0:
            times, xy, yaws, legs = times + [t], xy + [pts[0]], yaws + [yaw], legs + [-1]
        for i in range(n - 1):
            if pauses[i] > 0:
                t += pauses[i]
                times, xy, yaws, legs = times + [t], xy + [pts[i]], yaws + [yaw], legs + [-1]
            length = float(np.hypot(*dirs[i]))
            if length == 0:
                continue
            turn = float(_wrap(math.atan2(dirs[i][1], dirs[i][0]) - yaw))
            if abs(turn) > 1e-12:
                t += abs(turn) / rate
                yaw += turn
                times, xy, yaws, legs = times + [t], xy + [pts[i]], yaws + [yaw], legs + [-1]
            t += length / speeds[i]
            times, xy, yaws, legs = times + [t], xy + [pts[i + 1]], yaws + [yaw], legs + [i]
        self.times = np.asarray(times)
        self.xy = np.asarray(xy).reshape(-1, 2)
        self.yaw = np.asarray(yaws)
        self.legs = np.asarray(legs)
        dt = np.diff(self.times)
        safe = np.where(dt > 0, dt, 1.0)[:, None]
        self.piece_velocity = np.vstack([np.where(dt[:, None] > 0, np.diff(self.xy, axis=0) / safe, 0.0), [[0.0, 0.0]]])
        self.piece_turn_rate = np.append(np.where(dt > 0, np.diff(self.yaw) / safe[:, 0], 0.0), 0.0)
        self.end_s = float(self.times[-1])

    def evaluate(self, t):
        """``(xy (..., 2) m, heading (...) rad, velocity (..., 2) m/s, turn rate (...) rad/s)`` at ``t`` (s)."""
        ta = np.asarray(t, dtype=float)
        flat = ta.reshape(-1)
        x = np.interp(flat, self.times, self.xy[:, 0])
        y = np.interp(flat, self.times, self.xy[:, 1])
        yaw = np.interp(flat, self.times, self.yaw)
        i = np.clip(np.searchsorted(self.times, flat, side="right") - 1, 0, len(self.times) - 1)
        vel, rate = self.piece_velocity[i], self.piece_turn_rate[i]
        return (np.stack([x, y], axis=-1).reshape(ta.shape + (2,)), _wrap(yaw).reshape(ta.shape),
                vel.reshape(ta.shape + (2,)), rate.reshape(ta.shape))


def _rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``Rz(yaw) @ Rx(pitch) @ Ry(roll)`` (rad)."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    ry = np.array([[cr, 0.0, sr], [0.0, 1.0, 0.0], [-sr, 0.0, cr]])
    return rz @ rx @ ry


class RigMotion:
    """Where the rig is at any time: static (``platform = None``) or on a driving, vibrating platform.

    ``seed`` seeds the jitter (see :mod:`sim.physics.platform_jitter`).
    """

    def __init__(self, rig: Rig, platform: config.Platform | None, seed: int):
        self.rig = rig
        self.platform = platform
        self.moving = platform is not None
        self.path = PlatformPath(platform) if platform is not None else None
        self.jitter = JitterModel(platform.jitter, seed) if platform is not None else None
        tops = [s.position_m[2] for s in rig.ir_sensor] + [c.position_m[2] for c in rig.camera]
        radius = platform.radius_m if platform is not None else 0.3
        self.size_m = (2 * radius, 2 * radius, float(max(tops, default=0.0) + rig.pose_m[2]))

    def state(self, t: float) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
        """``(xy (2,) m, heading rad, velocity (2,) m/s, jitter (4,): roll, pitch, yaw rad, height m)`` at ``t``."""
        if self.path is None:
            yaw = math.radians(self.rig.yaw_deg) + math.pi / 2
            return np.zeros(2), float(_wrap(yaw)), np.zeros(2), np.zeros(4)
        xy, heading, vel, rate = self.path.evaluate(float(t))
        speed = float(np.hypot(*vel)) + self.platform.jitter.lever_m * abs(float(rate))
        return xy, float(heading), vel, self.jitter.offsets(float(t), speed)

    def platform_pose(self, t: float) -> Pose:
        """Platform -> world at ``t`` (s), jitter included (identity for a static rig)."""
        if self.path is None:
            return Pose()
        xy, heading, _, jit = self.state(t)
        roll, pitch, dyaw, dz = (float(v) for v in jit)
        rot = _rotation(heading - math.pi / 2 + dyaw, pitch, roll)
        return Pose((float(xy[0]), float(xy[1]), dz), tuple(tuple(r) for r in rot.tolist()))

    def rig_pose(self, t: float) -> Pose:
        """Rig -> world at ``t`` (s): ``rig.pose`` for a static rig, else ``platform(t) @ jitter(t) @ rig.pose``."""
        if self.path is None:
            return self.rig.pose
        return self.platform_pose(t).compose(self.rig.pose)

    def truth(self, t: float, rig_pose: Pose | None = None, frame: int | None = None) -> GroundTruth:
        """The platform's :class:`GroundTruth` at ``t`` (s) (see the module docstring)."""
        xy, heading, vel, jit = self.state(t)
        if self.path is None:
            origin = np.asarray(self.rig.pose_m, dtype=float)
            origin = np.array([origin[0], origin[1], 0.0])
        else:
            origin = np.array([float(xy[0]), float(xy[1]), float(jit[3])])
        rig_pose = rig_pose if rig_pose is not None else self.rig_pose(t)
        rig_xyz = rig_pose.inverse().apply(origin)
        return GroundTruth(
            t=float(t), object_id=PLATFORM_ID, cls="robot", position_m=tuple(float(v) for v in origin),
            heading_rad=float(_wrap(heading + float(jit[2]))), velocity_mps=(float(vel[0]), float(vel[1]), 0.0),
            size_m=self.size_m, position_rig_m=tuple(float(v) for v in rig_xyz), frame=frame,
            extra={"roll_rad": float(jit[0]), "pitch_rad": float(jit[1])},
        )


def check_platform(scenario: config.IndoorScenario, rig: Rig, where: str) -> None:
    """An ``InputError`` (field ``platform.points_m``) when the platform's footprint leaves the room or
    touches an occluder, or a sensor of the rig leaves the room, anywhere along the path."""
    pf = scenario.platform
    if pf is None:
        return
    path = PlatformPath(pf)
    t = np.concatenate([np.arange(0.0, path.end_s, CHECK_STEP_S), path.times])
    xy, heading, _, _ = path.evaluate(t)
    legs = _leg_at(path, t)
    room, r = scenario.room, pf.radius_m
    out = ((xy[:, 0] < room.x_min_m + r) | (xy[:, 0] > room.x_max_m - r)
           | (xy[:, 1] < room.y_min_m + r) | (xy[:, 1] > room.y_max_m - r))
    bounds = f"x in [{room.x_min_m}, {room.x_max_m}] m, y in [{room.y_min_m}, {room.y_max_m}] m"
    _fail(where, pf, out, xy, legs, f"takes its footprint (radius_m = {r} m) through a wall of the room ({bounds})")
    for i, occ in enumerate(scenario.occluder):
        d = xy - np.asarray(occ.position_m, dtype=float)
        if occ.kind == "pillar":
            hit = np.hypot(d[:, 0], d[:, 1]) < occ.radius_m + r
        else:
            c, s = math.cos(math.radians(occ.yaw_deg)), math.sin(math.radians(occ.yaw_deg))
            lx, ly = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
            hit = (np.abs(lx) < occ.size_m[0] / 2 + r) & (np.abs(ly) < occ.size_m[1] / 2 + r)
        _fail(where, pf, hit, xy, legs, f"runs through occluder {occ.id or f'occluder{i}'!r}")
    mounts = [(s.name, s.position_m) for s in (*rig.ir_sensor, *rig.camera)]
    if not mounts:
        return
    rel = rig.pose.apply(np.asarray([m for _, m in mounts], dtype=float))[:, :2]       # (M, 2) platform frame
    yaw = heading - math.pi / 2
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    wx = xy[:, :1] + c * rel[None, :, 0] - s * rel[None, :, 1]
    wy = xy[:, 1:] + s * rel[None, :, 0] + c * rel[None, :, 1]
    bad = (wx < room.x_min_m) | (wx > room.x_max_m) | (wy < room.y_min_m) | (wy > room.y_max_m)   # (T, M)
    if bad.any():
        m = int(np.argmax(bad[int(np.argmax(bad.any(axis=1)))]))
        _fail(where, pf, bad.any(axis=1), xy, legs, f"carries sensor {mounts[m][0]!r} through a wall ({bounds})")


def _leg_at(path: PlatformPath, t: np.ndarray) -> np.ndarray:
    """The waypoint index a sample at ``t`` drives away from (its leg)."""
    i = np.clip(np.searchsorted(path.times, t, side="left"), 0, len(path.times) - 1)
    last = int(path.legs.max())
    nxt = np.array([next((int(path.legs[j]) for j in range(k, len(path.legs)) if path.legs[j] >= 0), last)
                    for k in range(len(path.legs))])
    return nxt[i]


def _fail(where: str, pf: config.Platform, mask: np.ndarray, xy: np.ndarray, legs: np.ndarray, what: str) -> None:
    if not mask.any():
        return
    k = int(np.argmax(mask))
    leg = int(legs[k])
    a, b = pf.points_m[leg], pf.points_m[leg + 1]
    raise InputError(where, "platform.points_m",
                     f"the leg from point {leg} {list(a)} to point {leg + 1} {list(b)} {what}, "
                     f"at ({xy[k, 0]:.2f}, {xy[k, 1]:.2f}) m")
