"""The baseline followers: a section 2.5 tracker feeding a proportional controller.

Each step the tracker sees what the robot's sensors give -- the colour frame and the step's IR readings --
and the follower turns its output into the target's range ``r`` (m, from the rig origin = the robot's
centre) and bearing ``b`` (rad, rig frame, positive = left), then commands

``v = clip(k_v (r - follow_distance_m), action limits)``, ``w = clip(k_w b, action limits)``

(m/s, rad/s; the forward speed is cut while the bearing is large, so the robot turns before it drives).
While the tracker has lost the target it stops and turns towards the last bearing (a search).

* ``fused`` -- :class:`IRCameraTracker`: bearing from the camera box's centre column, range from the IR
  estimate (the IR point the fusion keeps even while the camera part searches) -- or, when the camera's
  flat-floor range (below) is under the IR sensors' minimum range, that one: the Sharp sensor folds back
  there and reads a person at 0.5 m as farther than 1 m;
* ``ir_only`` -- :class:`IROnlyTracker`: range and bearing from the IR estimate;
* ``camera_only`` -- :class:`CameraOnlyTracker`: bearing from the box centre column, range from the flat
  floor: the box centre's pixel ray cut at the height the initial box centre had (measured once at the
  start from the user's point), a monocular range.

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

FOLLOWERS = ("fused", "ir_only", "camera_only")
K_V = 1.5
"""Speed gain (1/s): m/s per m of range error."""
K_W = 1.5
"""Turn gain (1/s): rad/s per rad of bearing."""
SEARCH_TURN = 0.6
"""Turn rate (rad/s) while searching for a lost target (towards its last bearing)."""
PX_FIELDS = ("init_std_px", "position_noise_px", "velocity_noise_pxps", "acceleration_noise_pxps2",
             "sigma_ir_px", "search_std_px")
"""The :class:`IRCameraParams` fields in pixels, scaled with the image width."""


def scaled_params(width_px: int, params: ic.IRCameraParams | None = None) -> ic.IRCameraParams:
    """``params`` (default the tracker's) with their pixel quantities scaled to a ``width_px``-wide image."""
    params = params if params is not None else ic.IRCameraParams()
    k = width_px / 640.0
    return replace(params, **{f: getattr(params, f) * k for f in PX_FIELDS if hasattr(params, f)})


class Follower:
    """One follower (``kind`` in :data:`FOLLOWERS`) on ``rig``'s camera ``camera``; ``seed`` seeds its tracker.

    ``start(frame, box_xyxy, point_rig_m)`` then ``act(frame, ir) -> (v, w)`` every step; ``limits`` =
    ``(v_min, v_max, w_max)`` (m/s, rad/s); ``follow_distance_m`` the distance to keep (m)."""

    def __init__(self, kind: str, rig, camera: str, limits, follow_distance_m: float, seed: int = 0):
        if kind not in FOLLOWERS:
            raise ValueError(f"unknown follower {kind!r}; known: {', '.join(FOLLOWERS)}")
        self.kind, self.rig, self.camera = kind, rig, camera
        self.v_min, self.v_max, self.w_max = (float(x) for x in limits)
        self.follow = float(follow_distance_m)
        self.seed = int(seed)
        self.tracker = None
        self.bearing = 0.0
        self.last_state = None

    def start(self, frame, box_xyxy, point_rig_m) -> None:
        cls = {"fused": ic.IRCameraTracker, "ir_only": ic.IROnlyTracker, "camera_only": ic.CameraOnlyTracker}[self.kind]
        self.tracker = cls(self.rig, camera=self.camera, params=scaled_params(frame.image.shape[1]), seed=self.seed)
        self.tracker.init(frame, box_xyxy, point_rig_m=point_rig_m)
        self.bearing = math.atan2(-point_rig_m[0], point_rig_m[1])
        self.height_m = self._centre_height(frame, box_xyxy, point_rig_m)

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
        ir = state.ir_point_rig_m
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

    def act(self, frame, ir) -> tuple[float, float]:
        """The command ``(v m/s, w rad/s)`` after the tracker's update on ``frame`` and the step's ``ir``."""
        state = self.tracker.update(frame, ir)
        self.last_state = state
        est = self.estimate(frame, state)
        if est is None:
            w = math.copysign(SEARCH_TURN, self.bearing)
            return 0.0, float(np.clip(w, -self.w_max, self.w_max))
        r, b = est
        self.bearing = b
        v = K_V * (r - self.follow) * max(0.0, math.cos(b)) ** 2
        return float(np.clip(v, self.v_min, self.v_max)), float(np.clip(K_W * b, -self.w_max, self.w_max))
