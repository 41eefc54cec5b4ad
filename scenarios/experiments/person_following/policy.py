"""The baseline followers: a section 2.5 tracker feeding a proportional controller.

Each step the tracker sees what the robot's sensors give -- the colour frame and the step's IR readings --
and the follower turns its output into the target's range ``r`` (m, from the rig origin = the robot's
centre) and bearing ``b`` (rad, rig frame, positive = left), then commands

``v = clip((k_v (r - follow_distance_m) + s) cos(b)^2, action limits)``, ``w = clip(k_w b, action limits)``

(m/s, rad/s; the ``cos(b)^2`` cuts the forward speed while the bearing is large, so the robot turns before
it drives). ``s`` is the *feed-forward*: the target's radial speed (m/s, away positive) -- the range's rate
of change plus the robot's own last forward speed along the bearing, clipped to a person's
:data:`V_MAX_MPS` and smoothed with the time constant ``feed_forward_s`` (s). Without it (``feed_forward_s =
0``, the plain proportional law) the robot trails a person walking away at ``u`` m/s by ``u / k_v`` m beyond
the follow distance; with it, a noisy range feeds its noise into ``s``, so whether it helps depends on the
follower (the experiment selects it per follower). While the tracker has lost the target the follower stops
and turns towards the last bearing (a search).

* ``fused`` -- :class:`IRCameraTracker`: bearing from the camera box's centre column, range from the IR
  point (below) -- or, when the camera's flat-floor range (below) is under the IR sensors' minimum range,
  that one: the Sharp sensor folds back there and reads a person at 0.5 m as farther than 1 m;
* ``ir_only`` -- the IR tracker of :class:`IROnlyTracker` (:class:`~algorithms.tracking.ir_camera.ir_tracker.IRTracker`,
  the same settings and seed) without its projection into an image the follower never reads: range and
  bearing from the IR point, while the IR estimate is fresh. It needs no camera frame (``frame`` may be
  ``None``), so its episodes need not render one;
* ``camera_only`` -- :class:`CameraOnlyTracker`: bearing from the box centre column, range from the flat
  floor: the box centre's pixel ray cut at the height the initial box centre had (measured once at the
  start from the user's point), a monocular range.

The *IR point* (``(x_right, y_forward)``, m, rig frame) is the range source of ``fused`` and ``ir_only``;
``ir_point`` selects how it is kept (:data:`IR_POINT` has each follower's default):

* ``tracker`` -- the IR tracker's posterior mean as it is (the section 2.5 tracker's own output);
* ``carried`` -- the tracker's estimate after a round with a reading through its gate, carried between such
  rounds by the robot's own motion (odometry: the commands the follower gave, integrated along their
  arcs). The tracker works in the rig frame and, while no reading passes its gate, does not know that the
  robot moved, so its estimate rides along with the robot: a fused follower driving on that stale range
  closes in on the person, a stale bearing turns with the robot. A new estimate replaces the carried point
  only if it passes a speed gate (a person cannot have moved farther since the point was last measured);
* ``ray`` (``fused`` only; our extension) -- ``carried``, and each step the valid IR points that lie on the
  tracked box's camera ray (within a person's radius of it in the ground plane) are candidates too: the
  beam meets what the camera sees in that direction, so the range stays measured while the IR tracker's
  gate has lost the target (it walked out of the gate's reach, or sideways off the forward beams' line).

All start like the dissertation's trackers: on the first frame, from the target's true box and point.
The pixel parameters of :class:`IRCameraParams` are for the 640-px C920; they are scaled by
``image width / 640``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from algorithms.geometry.ir_projection import pixel_ray_optical
from algorithms.tracking import ir_camera as ic
from algorithms.tracking.ir_camera.inputs import IRSensors, check_point
from algorithms.tracking.ir_camera.ir_tracker import IRTracker
from algorithms.tracking.ir_camera.state import IRCameraState

FOLLOWERS = ("fused", "ir_only", "camera_only")
K_V = 1.5
"""Speed gain (1/s): m/s per m of range error."""
K_W = 1.5
"""Turn gain (1/s): rad/s per rad of bearing."""
FEED_FORWARD_S = 1.0
"""Time constant (s) of the feed-forward's smoothing of the target's radial speed when it is on (ten 0.1 s
steps, set a priori, not tuned); ``0`` turns the feed-forward off."""
FEED_FORWARDS = (0.0, FEED_FORWARD_S)
"""The feed-forward settings (s) the experiment selects each follower's from: off, on."""
FEED_FORWARD = {"fused": FEED_FORWARD_S, "ir_only": 0.0, "camera_only": 0.0}
"""Each follower's feed-forward (s) when none is given: the settings the reference run's selection chose (see
:data:`IR_POINT`; of 60 development episodes, fused ``ray``: 44 successes with it and 44 without, mean distance
error 0.213 m against 0.402 m; ir_only ``carried``: 22 with it, 25 without; camera_only: 15 with it, 16
without)."""
SEARCH_TURN = 0.6
"""Turn rate (rad/s) while searching for a lost target (towards its last bearing)."""
V_MAX_MPS = 2.5
"""Speed gate (m/s): the most a person can move (relative to the carried IR point) per second -- the same
a-priori bound the feedback PF's two-reading start uses."""
GATE_M = 0.3
"""Speed gate at zero age (m): the IR tracker's sigma plus a person's radius."""
RAY_GATE_M = 0.25
"""Largest distance (m) of an IR point from the box centre's camera ray for ``fused`` to take it as the
target's: a person's radius."""
IR_POINTS = ("tracker", "carried", "ray")
"""How a follower gets its *IR point* (see the module docstring)."""
IR_POINT = {"fused": "ray", "ir_only": "carried", "camera_only": None}
"""Each follower's IR-point mode when none is given (``camera_only`` uses no IR: ``None``). The experiment selects them
afresh in every run (:func:`scenarios.experiments.person_following.run.select_settings`); these are the
modes that selection chose in the reference run (seed 0: development seed 8, 30 episodes each of
``pillars`` and ``random_walk``; ir_only's by 25 successes of 60 against ``tracker``'s 24)."""
PX_FIELDS = ("init_std_px", "position_noise_px", "velocity_noise_pxps", "acceleration_noise_pxps2",
             "sigma_ir_px", "search_std_px")
"""The :class:`IRCameraParams` fields in pixels, scaled with the image width."""


def carried(point_rig_m, v_mps: float, w_rad_s: float, dt_s: float) -> np.ndarray:
    """A fixed point ``(x_right, y_forward)`` (m, rig frame) in the rig frame after the robot drove ``v_mps``
    (m/s, forward) and ``w_rad_s`` (rad/s, positive = left) for ``dt_s`` (s) along the exact arc."""
    th = w_rad_s * dt_s
    if abs(th) < 1e-9:
        fwd, left = v_mps * dt_s, 0.0
    else:
        fwd, left = v_mps / w_rad_s * math.sin(th), v_mps / w_rad_s * (1.0 - math.cos(th))
    dx, dy = float(point_rig_m[0]) + left, float(point_rig_m[1]) - fwd   # x_right: a left shift is -x
    c, s = math.cos(th), math.sin(th)
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def scaled_params(width_px: int, params: ic.IRCameraParams | None = None) -> ic.IRCameraParams:
    """``params`` (default the tracker's) with their pixel quantities scaled to a ``width_px``-wide image."""
    params = params if params is not None else ic.IRCameraParams()
    k = width_px / 640.0
    return replace(params, **{f: getattr(params, f) * k for f in PX_FIELDS if hasattr(params, f)})


class Follower:
    """One follower (``kind`` in :data:`FOLLOWERS`) on ``rig``'s camera ``camera``; ``seed`` seeds its tracker.

    ``start(t_s, frame, box_xyxy, point_rig_m)`` then ``act(t_s, frame, ir) -> (v, w)`` every step (``t_s`` the
    step's time, s; ``frame`` the colour frame, ``None`` allowed for ``ir_only``); ``limits`` = ``(v_min,
    v_max, w_max)`` (m/s, rad/s); ``follow_distance_m`` the distance to keep (m); ``feed_forward_s`` the
    feed-forward's time constant (s; 0 = off; see the module docstring; ``None``: :data:`FEED_FORWARD`'s)."""

    def __init__(self, kind: str, rig, camera: str, limits, follow_distance_m: float, seed: int = 0,
                 ir_point: str | None = None, feed_forward_s: float | None = None):
        if kind not in FOLLOWERS:
            raise ValueError(f"unknown follower {kind!r}; known: {', '.join(FOLLOWERS)}")
        self.kind, self.rig, self.camera = kind, rig, camera
        self.v_min, self.v_max, self.w_max = (float(x) for x in limits)
        self.follow = float(follow_distance_m)
        self.seed = int(seed)
        self.feed_forward_s = float(FEED_FORWARD[kind] if feed_forward_s is None else feed_forward_s)
        if not (math.isfinite(self.feed_forward_s) and self.feed_forward_s >= 0):
            raise ValueError(f"feed_forward_s must be a time constant >= 0 s, not {feed_forward_s!r}")
        if kind == "camera_only":
            ir_point = None                 # it has no IR point to keep
        else:
            ir_point = IR_POINT[kind] if ir_point is None else check_ir_point(ir_point)
            if ir_point == "ray" and kind != "fused":
                raise ValueError(f"ir_point 'ray' needs the camera's box: fused only, not {kind!r}")
        self.ir_point_mode = ir_point
        self.keeper: IRPointKeeper | None = None
        self.tracker = None             # the section 2.5 tracker on the camera frames (fused, camera_only)
        self.ir: IRTracker | None = None    # the IR tracker (ir_only: on its own; fused: the tracker's)
        self.bearing = 0.0
        self.last_state = None
        self._command = (0.0, 0.0)      # the last (v m/s, w rad/s) given
        self._t = math.nan              # the last frame's time (s)
        self._range: float | None = None    # the last range the command used (m)
        self.radial_speed = 0.0         # the feed-forward's smoothed target radial speed (m/s, away positive)

    def start(self, t_s: float, frame, box_xyxy, point_rig_m) -> None:
        self._t = float(t_s)
        self.bearing = math.atan2(-point_rig_m[0], point_rig_m[1])
        if self.kind == "ir_only":
            # what IROnlyTracker.init makes: its IR tracker, its (default) IR settings, its generator
            self.ir = IRTracker(IRSensors.of(self.rig), ic.IRCameraParams(), np.random.default_rng(self.seed))
            self.ir.init(check_point(point_rig_m), self._t)
        else:
            cls = ic.IRCameraTracker if self.kind == "fused" else ic.CameraOnlyTracker
            self.tracker = cls(self.rig, camera=self.camera, params=scaled_params(frame.image.shape[1]), seed=self.seed)
            self.tracker.init(frame, box_xyxy, point_rig_m=point_rig_m)
            self.ir = self.tracker.ir
            self.height_m = self._centre_height(frame, box_xyxy, point_rig_m)
        if self.ir_point_mode is not None:
            self.keeper = IRPointKeeper(self.ir_point_mode, point_rig_m, self.ir.last_gated_s)

    def _centre_height(self, frame, box, point) -> float:
        """Height (m, rig frame) of the initial box centre at the user's point's depth (for ``camera_only``)."""
        ext = frame.extrinsics
        cam = np.asarray(ext.position_m, dtype=float)
        depth = float(np.asarray(ext.inverse().apply([point[0], point[1], cam[2]]))[2])
        ray = pixel_ray_optical(np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])]), frame.intrinsics)
        return float(ext.apply(ray * depth)[2])

    def _box_bearing(self, frame, box) -> tuple[float, np.ndarray]:
        """Bearing (rad, rig frame, left positive) of the box centre's pixel ray and that ray (rig frame)."""
        ray = pixel_ray_optical(np.array([0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])]), frame.intrinsics)
        d = np.asarray(frame.extrinsics.rotation, dtype=float) @ ray
        return math.atan2(-d[0], d[1]), d

    def estimate(self, frame, state) -> tuple[float, float] | None:
        """``(range m, bearing rad)`` of the target from a tracker state, or ``None`` when it has none."""
        ir = self.ir_point if state.ir_point_rig_m is not None else None
        box = state.box_xyxy if state.status != "lost" else None
        if self.kind == "ir_only" or (self.kind == "fused" and box is None):
            if ir is None or state.ir_fresh is False:
                return None
            return math.hypot(ir[0], ir[1]), math.atan2(-ir[0], ir[1])
        if box is None:
            return None
        bearing, d = self._box_bearing(frame, box)
        floor = self._floor_range(frame, d)
        if self.kind == "fused":
            if floor is not None and floor < self.rig.ir_model.min_range_m:
                return floor, bearing
            return (math.hypot(ir[0], ir[1]) if ir is not None else self.follow), bearing
        return (floor if floor is not None else self.follow), bearing

    def _floor_range(self, frame, ray_rig: np.ndarray) -> float | None:
        """Range (m, rig frame) where the box centre's ray ``ray_rig`` reaches the initial box centre's height,
        or ``None`` when the ray does not descend to it."""
        origin = np.asarray(frame.extrinsics.position_m, dtype=float)
        drop = float(origin[2]) - self.height_m
        if not ray_rig[2] < -1e-6 or drop <= 0:               # at or above the horizon
            return None
        hit = origin + (drop / -ray_rig[2]) * ray_rig
        return math.hypot(hit[0], hit[1])

    def act(self, t_s: float, frame, ir) -> tuple[float, float]:
        """The command ``(v m/s, w rad/s)`` after the tracker's update on ``frame`` and the step's ``ir`` at
        time ``t_s`` (s)."""
        if self.tracker is None:
            est, fresh = self.ir.update(ir), self.ir.fresh(float(t_s))
            state = IRCameraState(None, None, "tracking" if fresh else "lost", t=float(t_s), mode="ir",
                                  ir_point_rig_m=tuple(est), ir_fresh=fresh)
        else:
            state = self.tracker.update(frame, ir)
        self.last_state = state
        dt, self._t = float(t_s) - self._t, float(t_s)
        self._carry(dt, frame, ir, state)
        est = self.estimate(frame, state)
        if est is None:
            w = math.copysign(SEARCH_TURN, self.bearing)
            self._command = (0.0, float(np.clip(w, -self.w_max, self.w_max)))
            self._range = None
            return self._command
        r, b = est
        self.bearing = b
        v = (K_V * (r - self.follow) + self._feed_forward(dt, r, b)) * max(0.0, math.cos(b)) ** 2
        self._command = (float(np.clip(v, self.v_min, self.v_max)), float(np.clip(K_W * b, -self.w_max, self.w_max)))
        return self._command

    def _feed_forward(self, dt_s: float, range_m: float, bearing_rad: float) -> float:
        """The feed-forward ``s`` (m/s) after a step of ``dt_s`` (s) to the range ``range_m`` (m) at ``bearing_rad``
        (rad): 0 when off; else the smoothed radial speed, updated when the last step also had a range."""
        if self.feed_forward_s <= 0:
            return 0.0
        if self._range is not None and dt_s > 0:
            rate = (range_m - self._range) / dt_s + self._command[0] * math.cos(bearing_rad)
            rate = min(max(rate, -V_MAX_MPS), V_MAX_MPS)
            self.radial_speed += min(1.0, dt_s / self.feed_forward_s) * (rate - self.radial_speed)
        self._range = float(range_m)
        return self.radial_speed

    def _carry(self, dt_s: float, frame, readings, state) -> None:
        """Update the IR point after a step of ``dt_s`` (s) from the tracker, the step's ``readings`` and
        ``state``."""
        if self.keeper is None:
            return
        ray = ()
        if self.keeper.mode == "ray" and state.box_xyxy is not None and state.status == "tracking":
            _, pts = self.tracker.sensors.points(readings)
            _, d = self._box_bearing(frame, state.box_xyxy)
            ray = points_on_ray(pts, np.asarray(frame.extrinsics.position_m, dtype=float)[:2], d[:2], RAY_GATE_M)
        self.keeper.step(dt_s, self._command, self.ir.estimate_rig_m, self.ir.last_gated_s, ray)

    @property
    def ir_point(self) -> np.ndarray | None:
        """The IR point ``(x_right, y_forward)`` (m, rig frame), or ``None`` before :meth:`start`."""
        return None if self.keeper is None else self.keeper.point


def check_ir_point(mode: str) -> str:
    """``mode`` if it is one of :data:`IR_POINTS`, else a ``ValueError``."""
    if mode not in IR_POINTS:
        raise ValueError(f"ir_point {mode!r} is not one of {', '.join(IR_POINTS)}")
    return mode


def points_on_ray(points_rig_m, origin_xy_m, direction_xy, radius_m: float) -> np.ndarray:
    """The points ``(K, 2)`` ``(x_right, y_forward)`` (m) within ``radius_m`` (m) of the ground-plane ray from
    ``origin_xy_m`` along ``direction_xy`` (any length), and in front of its origin."""
    pts = np.asarray(points_rig_m, dtype=float).reshape(-1, 2)
    u = np.asarray(direction_xy, dtype=float)[:2]
    u = u / max(float(np.hypot(*u)), 1e-12)
    rel = pts - np.asarray(origin_xy_m, dtype=float)[:2]
    off = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    return pts[(rel @ u > 0) & (off <= radius_m)]


class IRPointKeeper:
    """The *IR point* of a follower (see the module docstring): ``mode`` in :data:`IR_POINTS`, starting at
    ``point_rig_m`` ``(x_right, y_forward)`` (m, rig frame), measured at the tracker's gated time
    ``gated_s`` (s).

    :meth:`step` each frame: in ``tracker`` mode the point is the tracker's estimate. Otherwise the point is
    carried by the last command over ``dt``, then replaced by the mean of the step's *candidates* that pass
    the speed gate -- within ``GATE_M + V_MAX_MPS * age`` of the carried point, ``age`` (s) the time since it
    was last measured: a person cannot have moved farther. Candidates: the tracker's estimate if its gated
    time changed (a reading passed its gate) and, in ``ray`` mode, the points on the camera box's ray."""

    def __init__(self, mode: str, point_rig_m, gated_s: float):
        self.mode = check_ir_point(mode)
        self.point = np.asarray(point_rig_m, dtype=float).copy()
        self.gated_s = float(gated_s)
        self.age_s = 0.0

    def step(self, dt_s: float, command, estimate_rig_m, gated_s: float, ray_points=()) -> np.ndarray:
        """Advance by ``dt_s`` (s) under ``command`` ``(v m/s, w rad/s)`` (the one given for that interval);
        ``estimate_rig_m`` the tracker's estimate and ``gated_s`` its last gated time (s); ``ray_points``
        ``(K, 2)`` (m) the ray's IR points. Returns the point."""
        if self.mode == "tracker":
            self.point = np.asarray(estimate_rig_m, dtype=float).copy()
            return self.point
        if dt_s > 0:
            self.point = carried(self.point, command[0], command[1], dt_s)
            self.age_s += dt_s
        cands = [np.asarray(p, dtype=float) for p in ray_points] if self.mode == "ray" else []
        if gated_s != self.gated_s:
            self.gated_s = float(gated_s)
            cands.append(np.asarray(estimate_rig_m, dtype=float))
        if cands:
            c = np.array(cands).reshape(-1, 2)
            ok = np.hypot(*(c - self.point).T) <= GATE_M + V_MAX_MPS * self.age_s
            if ok.any():
                self.point, self.age_s = c[ok].mean(axis=0), 0.0
        return self.point
