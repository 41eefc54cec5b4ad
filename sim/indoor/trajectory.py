"""Trajectories of walking people: scenario descriptions -> vectorised path functions.

:func:`compile_trajectory` turns a :mod:`sim.indoor.config` trajectory into a
:class:`PathFunction`, a function of time ``t`` (s, scalar or any-shaped
array) giving, in the world frame (x right, y forward, z up; metres):

* ``position(t)`` -- ``(..., 2)`` ground position (m),
* ``velocity(t)`` -- ``(..., 2)`` velocity (m/s),
* ``heading(t)``  -- direction of travel about +z (rad, 0 = +x,
  counter-clockwise); a standing person keeps the heading it last walked
  with (before it first moves: the heading it is about to walk with),
* ``distance(t)`` -- path length walked so far (m); it drives the gait phase.

Every kind starts standing at its start point until ``start_time_s``.
Conventions of the individual kinds:

* ``stationary`` -- stands at ``position_m`` facing ``heading_deg`` forever.
* ``straight`` -- constant velocity along ``heading_deg``; stops (and stays)
  after ``distance_m`` if given.
* ``waypoints`` -- straight legs between ``points_m`` at ``speeds_mps`` (one
  per leg, or one for all), with an optional dwell ``pauses_s[i]`` at point
  ``i`` (the dwell at the first point delays the start; the last point is
  the final resting place). A leg of speed 0 is never finished: the person
  stands at its start from then on.
* ``zigzag`` -- a triangle wave about the line from ``start_m`` along
  ``heading_deg``: lateral offset ``amplitude_m * tri(x / wavelength_m)``
  where ``x`` is the distance advanced along the heading and ``tri`` starts
  at 0 towards the left (+90 deg), reaches +1 at a quarter wavelength and
  -1 at three quarters. ``speed_mps`` is the walking speed *along the
  zig-zag legs*, so progress along the heading is slower by the factor
  ``cos(atan(4 A / wavelength))``.
* ``stop_and_go`` -- walks ``walk_s`` at ``speed_mps``, stands ``stop_s``,
  repeats, always along ``heading_deg``.
* ``sudden_turn`` -- walks along ``heading_deg``; after ``turn_after_s`` of
  walking turns instantly by ``turn_deg`` (counter-clockwise positive) and
  walks on at the same speed.
* ``random_walk`` -- erratic motion (:func:`random_walk_knots`): legs of
  random duration (uniform in ``leg_s``) at random speeds (uniform in
  ``speed_mps``), the heading changing by a uniform random angle in
  +-``max_turn_deg`` at the start of every leg but the first; a leg that
  would leave ``bounds_m`` is drawn again (up to
  :data:`RANDOM_WALK_TRIES` times), then aimed at the bounds' centre and
  cut at the boundary. The walk draws from ``default_rng(seed)`` only, so a
  file always gives the same walk; it stands still after ``duration_s``.

Velocities are those of the right-hand piece at a breakpoint (the velocity
"from now on").
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sim.indoor import config


class PathFunction:
    """A person's ground track as a function of time; see the module docstring.

    Subclasses implement :meth:`_eval` returning ``(position, velocity,
    heading, distance)`` for a flat float array of times.
    """

    def _eval(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def evaluate(self, t):
        """All four quantities at once: ``(position (...,2) m, velocity (...,2) m/s,
        heading (...) rad, distance (...) m)``."""
        ta = np.asarray(t, dtype=float)
        pos, vel, hdg, dist = self._eval(ta.reshape(-1))
        shape = ta.shape
        return pos.reshape(shape + (2,)), vel.reshape(shape + (2,)), hdg.reshape(shape), dist.reshape(shape)

    def position(self, t) -> np.ndarray:
        """World ``(x, y)`` ground position (m), shape ``t.shape + (2,)``."""
        return self.evaluate(t)[0]

    def velocity(self, t) -> np.ndarray:
        """World velocity (m/s), shape ``t.shape + (2,)``."""
        return self.evaluate(t)[1]

    def heading(self, t) -> np.ndarray:
        """Heading about +z (rad, 0 = +x, CCW positive), in (-pi, pi]."""
        return self.evaluate(t)[2]

    def distance(self, t) -> np.ndarray:
        """Path length walked since the start (m)."""
        return self.evaluate(t)[3]

    def speed(self, t) -> np.ndarray:
        """Walking speed (m/s)."""
        return np.linalg.norm(self.velocity(t), axis=-1)


def _unit(heading_rad: float) -> np.ndarray:
    return np.array([math.cos(heading_rad), math.sin(heading_rad)])


def _wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


class PiecewiseLinearPath(PathFunction):
    """Piecewise constant-velocity motion through knots.

    ``times_s`` (K,) increasing knot times, ``points_m`` (K, 2) positions at
    them; before the first knot the person stands at the first point; after
    the last knot it moves on with ``final_velocity_mps`` (zero to stand).
    ``initial_heading_rad`` is used until the first moving piece.
    """

    def __init__(self, times_s, points_m, final_velocity_mps=(0.0, 0.0), initial_heading_rad: float = 0.0):
        self.times = np.asarray(times_s, dtype=float)
        self.points = np.asarray(points_m, dtype=float).reshape(-1, 2)
        if self.times.ndim != 1 or len(self.times) != len(self.points) or len(self.times) == 0:
            raise ValueError("times_s and points_m must have the same length >= 1")
        if np.any(np.diff(self.times) < 0):
            raise ValueError("knot times must be non-decreasing")
        self.final_velocity = np.asarray(final_velocity_mps, dtype=float)
        k = len(self.times)
        # velocity of piece i = [t_i, t_{i+1}); piece k-1 is the open end
        vel = np.zeros((k, 2))
        dt = np.diff(self.times)
        dp = np.diff(self.points, axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            seg_v = np.where(dt[:, None] > 0, dp / np.where(dt > 0, dt, 1.0)[:, None], 0.0)
        vel[:-1] = seg_v
        vel[-1] = self.final_velocity
        self.piece_velocity = vel
        # heading per piece: direction of travel; standing pieces keep the previous one
        heading = np.empty(k)
        moving = np.linalg.norm(vel, axis=1) > 1e-12
        h = float(initial_heading_rad)
        for i in range(k):  # K is a handful of knots: built once
            if moving[i]:
                h = math.atan2(vel[i, 1], vel[i, 0])
            heading[i] = h
        self.piece_heading = heading
        self.initial_heading = float(initial_heading_rad)
        seg_len = np.linalg.norm(dp, axis=1)
        self.knot_distance = np.concatenate([[0.0], np.cumsum(seg_len)])

    def _eval(self, t):
        i = np.searchsorted(self.times, t, side="right") - 1  # piece index, -1 = before the start
        before = i < 0
        ic = np.clip(i, 0, len(self.times) - 1)
        dt = t - self.times[ic]
        vel = self.piece_velocity[ic].copy()
        pos = self.points[ic] + vel * dt[:, None]
        dist = self.knot_distance[ic] + np.linalg.norm(vel, axis=1) * dt
        heading = self.piece_heading[ic].copy()
        if np.any(before):
            pos[before] = self.points[0]
            vel[before] = 0.0
            dist[before] = 0.0
            heading[before] = self.initial_heading
        return pos, vel, _wrap(heading), dist


class StopAndGoPath(PathFunction):
    """Periodic walk ``walk_s`` / stand ``stop_s`` along a fixed heading."""

    def __init__(self, start_m, heading_rad: float, speed_mps: float, walk_s: float, stop_s: float, start_time_s: float = 0.0):
        self.start = np.asarray(start_m, dtype=float)
        self.heading_rad = float(heading_rad)
        self.u = _unit(heading_rad)
        self.speed_mps = float(speed_mps)
        self.walk_s, self.stop_s, self.t0 = float(walk_s), float(stop_s), float(start_time_s)

    def _eval(self, t):
        tau = np.maximum(t - self.t0, 0.0)
        cycle = self.walk_s + self.stop_s
        n = np.floor(tau / cycle)
        r = tau - n * cycle
        walked_time = n * self.walk_s + np.minimum(r, self.walk_s)
        dist = self.speed_mps * walked_time
        pos = self.start + dist[:, None] * self.u
        walking = (t >= self.t0) & (r < self.walk_s)
        vel = np.where(walking[:, None], self.speed_mps * self.u, 0.0)
        heading = np.full(t.shape, _wrap(self.heading_rad))
        return pos, vel, heading, dist


class ZigZagPath(PathFunction):
    """Triangle-wave walk about a straight line (see the module docstring)."""

    def __init__(self, start_m, heading_rad: float, speed_mps: float, amplitude_m: float, wavelength_m: float, start_time_s: float = 0.0):
        self.start = np.asarray(start_m, dtype=float)
        self.heading_rad = float(heading_rad)
        self.u = _unit(heading_rad)                       # forward
        self.n = np.array([-self.u[1], self.u[0]])        # left
        self.speed_mps = float(speed_mps)
        self.amp, self.wl, self.t0 = float(amplitude_m), float(wavelength_m), float(start_time_s)
        self.slope = 4.0 * self.amp / self.wl             # |d lateral / d forward|
        self.k = math.sqrt(1.0 + self.slope ** 2)         # path length per unit forward

    def _eval(self, t):
        tau = np.maximum(t - self.t0, 0.0)
        dist = self.speed_mps * tau
        x = dist / self.k
        w = np.mod(x / self.wl - 0.25, 1.0)
        lateral = self.amp * (4.0 * np.abs(w - 0.5) - 1.0)
        sign = np.where(w >= 0.5, 1.0, -1.0)              # d lateral / dx sign
        pos = self.start + x[:, None] * self.u + lateral[:, None] * self.n
        fwd_speed = self.speed_mps / self.k
        moving = (t >= self.t0) & (self.speed_mps > 0)
        vel = fwd_speed * (self.u[None, :] + (sign * self.slope)[:, None] * self.n[None, :])
        vel = np.where(moving[:, None], vel, 0.0)
        # before the start: face the first leg (left of the heading line)
        first = self.heading_rad + math.atan(self.slope)
        heading = np.where(moving, np.arctan2(vel[:, 1], vel[:, 0]), first)
        return pos, vel, _wrap(heading), dist


def _straight(start, heading, speed, t0, duration=None) -> PiecewiseLinearPath:
    u = _unit(heading)
    start = np.asarray(start, dtype=float)
    if speed <= 0:
        return PiecewiseLinearPath([t0], [start], (0.0, 0.0), heading)
    if duration is None:
        return PiecewiseLinearPath([t0], [start], speed * u, heading)
    return PiecewiseLinearPath([t0, t0 + duration], [start, start + speed * duration * u], (0.0, 0.0), heading)


RANDOM_WALK_TRIES = 20
"""How many random turns a random walk tries for a leg that stays inside its bounds before it aims home."""


@functools.lru_cache(maxsize=64)
def random_walk_knots(traj: "config.RandomWalk") -> tuple[np.ndarray, np.ndarray]:
    """``(times (K,) s, points (K, 2) m)`` of a random walk's knots (see the module docstring), read-only.

    Cached per process (the frozen trajectory is the key): a dataset is made in chunks of frames and each
    chunk builds its scene afresh, so without the cache a walk's knots were drawn again from its start for
    every chunk -- O(duration^2) per dataset, 16 of the 64 s of a 10-minute 256x212 dataset."""
    times, points = _random_walk_knots(traj)
    times.flags.writeable = False
    points.flags.writeable = False
    return times, points


def _random_walk_knots(traj: "config.RandomWalk") -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(int(traj.seed) & 0xFFFFFFFFFFFFFFFF)
    t = float(traj.start_time_s)
    t_end = t + float(traj.duration_s)
    pos = np.asarray(traj.start_m, dtype=float)
    heading = math.radians(traj.heading_deg)
    times, points = [t], [pos]
    max_turn = math.radians(traj.max_turn_deg)
    first = True
    while t < t_end - 1e-9:
        leg = min(float(rng.uniform(*traj.leg_s)), t_end - t)
        speed = float(rng.uniform(*traj.speed_mps))
        for _ in range(RANDOM_WALK_TRIES):
            h = heading if first else heading + float(rng.uniform(-max_turn, max_turn))
            end = pos + speed * leg * _unit(h)
            if traj.bounds_m is None or _inside(end, traj.bounds_m):
                break
            first = False
        else:
            (x0, x1), (y0, y1) = traj.bounds_m
            h = math.atan2((y0 + y1) / 2 - pos[1], (x0 + x1) / 2 - pos[0])
            end = _clip_to_box(pos, _unit(h), speed * leg, traj.bounds_m)
            leg = float(np.linalg.norm(end - pos)) / speed if speed > 0 else leg
        first = False
        heading = h
        t += max(leg, 1e-6)
        pos = end
        times.append(t)
        points.append(end)
    return np.asarray(times), np.asarray(points)


def _inside(point, bounds) -> bool:
    (x0, x1), (y0, y1) = bounds
    return bool(x0 <= point[0] <= x1 and y0 <= point[1] <= y1)


def _clip_to_box(start, direction, length, bounds) -> np.ndarray:
    """The point ``length`` m from ``start`` along unit ``direction``, or where it first meets the box edge."""
    (x0, x1), (y0, y1) = bounds
    s = length
    for k, (lo, hi) in enumerate(((x0, x1), (y0, y1))):
        if direction[k] > 1e-12:
            s = min(s, (hi - start[k]) / direction[k])
        elif direction[k] < -1e-12:
            s = min(s, (lo - start[k]) / direction[k])
    return start + max(s, 0.0) * direction


def compile_trajectory(traj: "config.Trajectory") -> PathFunction:
    """The :class:`PathFunction` of a scenario trajectory (any kind of :mod:`sim.indoor.config`)."""
    t0 = float(traj.start_time_s)
    if isinstance(traj, config.Stationary):
        return PiecewiseLinearPath([t0], [traj.position_m], (0.0, 0.0), math.radians(traj.heading_deg))
    if isinstance(traj, config.Straight):
        h = math.radians(traj.heading_deg)
        dur = None if traj.distance_m is None or traj.speed_mps <= 0 else traj.distance_m / traj.speed_mps
        return _straight(traj.start_m, h, traj.speed_mps, t0, dur)
    if isinstance(traj, config.SuddenTurn):
        h = math.radians(traj.heading_deg)
        h2 = h + math.radians(traj.turn_deg)
        v = traj.speed_mps
        if v <= 0:
            return PiecewiseLinearPath([t0], [traj.start_m], (0.0, 0.0), h)
        turn_point = np.asarray(traj.start_m) + v * traj.turn_after_s * _unit(h)
        return PiecewiseLinearPath([t0, t0 + traj.turn_after_s], [traj.start_m, turn_point], v * _unit(h2), h)
    if isinstance(traj, config.StopAndGo):
        return StopAndGoPath(traj.start_m, math.radians(traj.heading_deg), traj.speed_mps, traj.walk_s, traj.stop_s, t0)
    if isinstance(traj, config.ZigZag):
        return ZigZagPath(traj.start_m, math.radians(traj.heading_deg), traj.speed_mps, traj.amplitude_m, traj.wavelength_m, t0)
    if isinstance(traj, config.RandomWalk):
        times, points = random_walk_knots(traj)
        return PiecewiseLinearPath(times, points, (0.0, 0.0), math.radians(traj.heading_deg))
    if isinstance(traj, config.Waypoints):
        pts = [np.asarray(p, dtype=float) for p in traj.points_m]
        n = len(pts)
        speeds = list(traj.speeds_mps) * (n - 1) if len(traj.speeds_mps) == 1 else list(traj.speeds_mps)
        pauses = list(traj.pauses_s) if traj.pauses_s is not None else [0.0] * n
        times, points = [t0], [pts[0]]
        t = t0
        first_heading = None
        for i in range(n - 1):
            d = float(np.linalg.norm(pts[i + 1] - pts[i]))
            if d > 0 and first_heading is None:
                first_heading = math.atan2(*(pts[i + 1] - pts[i])[::-1])
            if pauses[i] > 0:
                t += pauses[i]
                times.append(t)
                points.append(pts[i])
            if d == 0:
                continue
            if speeds[i] <= 0:          # never finishes this leg: stands here for good
                break
            t += d / speeds[i]
            times.append(t)
            points.append(pts[i + 1])
        return PiecewiseLinearPath(times, points, (0.0, 0.0), first_heading if first_heading is not None else 0.0)
    raise TypeError(f"unknown trajectory kind {getattr(traj, 'kind', type(traj).__name__)!r}")
