"""``depthfusion/PersonFollowing-v0``: drive a robot carrying the section 2.5 rig after a person.

The world is the PyBullet indoor scene of a scenario file (:mod:`sim.envs.following_config`): room,
occluders, the target person on its trajectory (varied per episode) and any distractor people; the robot
is a differential-drive platform with the rig (five Sharp IR sensors, the C920 colour camera) and the
platform vibration of :mod:`sim.physics.platform_jitter`.

Step: ``dt`` = the IR sample period (0.1 s for the 10 Hz sensors). The action ``(v, w)`` -- forward speed
(m/s) in ``[robot.min_speed_mps, robot.max_speed_mps]`` (default -0.3..1.2) and yaw rate (rad/s, positive
= left) in ``+-robot.max_yaw_rate_rad_s`` (default 1.5) -- is limited by the wheels
(:func:`sim.envs.following_world.wheel_limited`) and driven for ``dt`` along the exact arc; the people
walk to ``t + dt``; then the sensors sample. An action outside the space or with a NaN is a
``ValueError`` naming ``action[i]`` -- never clipped.

Observation (``Dict``): ``ir`` -- the five ranges (m, float32, rig order, Eq. 1 of the noisy, quantised
voltage; out-of-range readings are reported as the sensor reports them); with ``image=True`` ``image``
(uint8 HxWx3 RGB of the colour camera, lit and noisy); with ``depth=True`` ``depth`` (uint16 mm, the
same render's optical-axis depth, 0 outside the camera's ``[min_range_m, max_range_m]``). ``image_size``
= ``(W, H)`` renders smaller images with the same field of view.

Reward per step: ``distance_weight * (1 - min(|d - follow_distance_m| / distance_scale_m, 1))`` (``d``
the robot-centre to target-centre distance, m) ``+ centre_weight * (1 - min(|u - cx| / (W / 2), 1))``
(``u`` the target's image column) while the target is visible, ``-lost_penalty`` while it is not,
``-collision_penalty`` on a collision. Visible: at least ``visible_fraction_min`` of 13 points on the
target's body are inside the image and on a clear line of sight from the camera (a ray batch, so the
reward is the same whether or not the image is rendered). ``lost``: not visible for ``lost_after_s``.

Terminated when the robot's footprint touches a wall, an occluder or a person: a *collision* when the
robot hit it (a person: while driving towards them faster than :data:`APPROACH_MPS`), else -- a scripted
person, who never gives way, walking into a robot that stands or backs away -- a *contact*
(``info["contact"]``, no penalty; the people cannot walk on through the robot); truncated at
``task.time_limit_s``. ``info``: ``t`` (s), ``robot_pose`` (x, y m, heading rad), ``target_xy_m``,
``target_rig_m`` (x right, y forward, m), ``target_distance_m``, ``target_bearing_rad`` (rig frame,
positive = left), ``target_visible_fraction``, ``target_visible``, ``target_px`` (u, v or NaN),
``target_lost``, ``time_unseen_s``, ``collision`` ("" or what was hit), ``contact`` ("" or the person
touching a robot that did not drive into them), ``wheel_limited`` (the
achieved ``(v, w)``). The sensor records of the step (IR readings, camera frame, ground truth) are in
:attr:`PersonFollowingEnv.records` for :mod:`sim.envs.recording`.

Randomness: ``reset(seed=s)`` seeds Gymnasium's ``np_random``; the episode's trajectory variation, the
jitter's seed and the seeds of two noise streams -- the IR sensors' and the camera's -- come from it, so a
seed reproduces an episode bit for bit, and the IR readings of a seed under the same actions are the same
whether or not the camera renders (``image``, ``depth``).
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sensors.records import GroundTruth
from sensors.sharp import A, B, V0
from sim.envs import following_world as world
from sim.envs.following_config import default_scenario, load
from sim.envs.following_render import FollowCamera
from sim.physics.sharp_ir import adc_quantise_v

OPTIONS = ("scenario", "render_mode", "image", "depth", "image_size", "render_size")
"""The constructor's keyword options (anything else is a ``ValueError``)."""
APPROACH_MPS = 0.05
"""A touch of a person counts as the robot's collision only when the robot drives towards them faster than
this (m/s); otherwise it is ``info["contact"]``."""
RESET_OPTIONS: tuple[str, ...] = ()
"""Keys ``reset(options=...)`` accepts (none yet; anything else is a ``ValueError``)."""


def ir_range_bounds_m(model) -> tuple[float, float]:
    """The smallest and largest range (m) a Sharp sensor of ``model`` can report: Eq. (1) at the ADC's top
    code and at its lowest code above the law's asymptote (:func:`sim.physics.sharp_ir.adc_quantise_v`)."""
    vq = adc_quantise_v(np.array([1e9, 0.0]), model)
    r = (A * vq + B) / (vq - V0) / 100.0
    return float(np.float32(r.min())), float(np.nextafter(np.float32(r.max()), np.float32(np.inf)))


class PersonFollowingEnv(gym.Env):
    """See the module docstring. ``scenario``: a scenario file (None: the built-in default)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str | Path | None = None, render_mode: str | None = None, image: bool = False,
                 depth: bool = False, image_size=None, render_size=(320, 240), **unknown):
        if unknown:
            name = sorted(unknown)[0]
            raise ValueError(f"PersonFollowing-v0: unknown option {name!r}; known: {', '.join(OPTIONS)}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"PersonFollowing-v0: render_mode: expected None or 'rgb_array', got {render_mode!r}")
        for name, v in (("image", image), ("depth", depth)):
            if not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"PersonFollowing-v0: {name}: expected True or False, got {v!r}")
        self.sc, self.rig, self.scenario_text = load(scenario) if scenario is not None else default_scenario()
        self.scenario_path = None if scenario is None else str(scenario)
        self.render_mode = render_mode
        self.use_image, self.use_depth = bool(image), bool(depth)
        self.task, self.robot = self.sc.task, self.sc.robot
        self.dt = 1.0 / self.rig.ir_model.sample_rate_hz
        limit = self.task.time_limit_s if self.task.time_limit_s is not None else self.sc.scenario.duration_s
        self.max_steps = max(1, int(round(limit / self.dt)))
        self.cam = FollowCamera(self.sc, self.rig, image_size, render_size)   # the PyBullet client and scene
        self.client, self.scene = self.cam.client, self.cam.scene
        self.ids = [h.id for h in self.scene.humans]
        self.target_index = self.ids.index(self.task.target_id)
        self.people_r = np.array([world.person_radius_m(h.person) for h in self.scene.humans])
        self.action_space = spaces.Box(np.array([self.robot.min_speed_mps, -self.robot.max_yaw_rate_rad_s], np.float32),
                                       np.array([self.robot.max_speed_mps, self.robot.max_yaw_rate_rad_s], np.float32),
                                       dtype=np.float32)
        lo, hi = ir_range_bounds_m(self.rig.ir_model)
        obs = {"ir": spaces.Box(lo, hi, (len(self.rig.ir_sensor),), np.float32)}
        w, h = self.cam.size
        if self.use_image:
            obs["image"] = spaces.Box(0, 255, (h, w, 3), np.uint8)
        if self.use_depth:
            obs["depth"] = spaces.Box(0, np.iinfo(np.uint16).max, (h, w), np.uint16)
        self.observation_space = spaces.Dict(obs)
        self._records: dict = {}
        self._pending = None
        self._pose = None
        self._closed = False

    # --- episode ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            unknown = [k for k in options if k not in RESET_OPTIONS]
            if unknown:
                raise ValueError(f"PersonFollowing-v0.reset: unknown option {unknown[0]!r}; "
                                 f"known: {', '.join(RESET_OPTIONS) or 'none'}")
        rng = self.np_random
        target = self.scene.humans[self.target_index]
        traj = world.randomized_trajectory(self.sc.person[self.target_index].trajectory, self.task.randomize, rng)
        target.path = world.compile_path(traj)
        self.scene.plan(np.arange(self.max_steps + 1) * self.dt)
        self.jitter = world.JitterModel(self.robot.jitter, int(rng.integers(2 ** 31)))
        # one noise stream per sensor, so that rendering the camera (or not) leaves the IR readings unchanged
        self._ir_rng, self._camera_rng = (np.random.default_rng(int(s)) for s in rng.integers(2 ** 63, size=2))
        x, y = self.robot.start_m
        self._pose = (float(x), float(y), math.radians(self.robot.heading_deg))
        self._speed = 0.0
        self.k = 0
        self.time_unseen_s = 0.0
        obs, info, _ = self._observe(0.0, (0.0, 0.0))
        return obs, info

    def step(self, action):
        if self._pose is None:
            raise RuntimeError("PersonFollowing-v0: step() before reset()")
        v, w = self._check_action(action)
        v, w = world.wheel_limited(v, w, self.robot)
        self._pose = world.drive(*self._pose, v, w, self.dt)
        self._speed = abs(v) + self.robot.jitter.lever_m * abs(w)
        self.k += 1
        obs, info, visible = self._observe(self.k * self.dt, (v, w))
        end = bool(info["collision"] or info["contact"])
        reward = self._reward(info, visible)
        return obs, reward, end, bool(self.k >= self.max_steps and not end), info

    def _check_action(self, action) -> tuple[float, float]:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"PersonFollowing-v0: action: expected 2 numbers (v m/s, w rad/s), got {action!r}") from None
        if a.shape != (2,):
            raise ValueError(f"PersonFollowing-v0: action: expected shape (2,) (v m/s, w rad/s), got shape {a.shape}")
        lo, hi = self.action_space.low.astype(np.float64), self.action_space.high.astype(np.float64)
        names = ("forward speed (m/s)", "yaw rate (rad/s)")
        for i in range(2):
            if not math.isfinite(a[i]):
                raise ValueError(f"PersonFollowing-v0: action[{i}] ({names[i]}): expected a finite number, got {a[i]}")
            if not lo[i] <= a[i] <= hi[i]:
                raise ValueError(f"PersonFollowing-v0: action[{i}] ({names[i]}) = {a[i]:g} is outside "
                                 f"[{lo[i]:g}, {hi[i]:g}]")
        return float(a[0]), float(a[1])

    # --- sensing ------------------------------------------------------------------------------------
    def _observe(self, t: float, achieved):
        states = self.scene.pose_at(t)
        x, y, heading = self._pose
        jit = self.jitter.offsets(t, self._speed)
        pose = world.rig_pose(x, y, heading, jit, self.rig.pose)
        people_xy = np.array([s[0] for s in states], dtype=float).reshape(-1, 2)
        hit = world.collision(self.sc, (x, y), people_xy, self.people_r, self.ids) or ""
        contact = ""
        if hit in self.ids:
            # the people are scripted and never give way: a person walking into a robot that stands or backs
            # away is a contact, not the robot's collision
            d = people_xy[self.ids.index(hit)] - np.array([x, y])
            approach = achieved[0] * (math.cos(heading) * d[0] + math.sin(heading) * d[1]) / max(np.hypot(*d), 1e-9)
            if approach <= APPROACH_MPS:
                hit, contact = "", hit
        readings = self.cam.sample_ir(pose, t, self._ir_rng)
        obs = {"ir": np.array([r.range_m for r in readings], dtype=np.float32)}
        frame = None
        if self.use_image or self.use_depth:
            frame, depth_mm = self.cam.capture(pose, t, self._camera_rng, self.use_depth)
            if self.use_image:
                obs["image"] = frame.image
            if self.use_depth:
                obs["depth"] = depth_mm
        vis = self.cam.target_visibility(self.scene.humans[self.target_index])
        visible = vis["fraction"] >= self.task.visible_fraction_min and vis["fraction"] > 0
        self.time_unseen_s = 0.0 if visible else self.time_unseen_s + (self.dt if t > 0 else 0.0)
        tx, ty = (float(v) for v in states[self.target_index][0])
        rel = pose.inverse().apply(np.array([tx, ty, 0.0]))
        info = {
            "t": float(t), "robot_pose": np.array([x, y, heading]), "target_xy_m": np.array([tx, ty]),
            "target_rig_m": np.array([rel[0], rel[1]]), "target_distance_m": float(math.hypot(tx - x, ty - y)),
            "target_bearing_rad": float(math.atan2(-rel[0], rel[1])), "target_visible_fraction": vis["fraction"],
            "target_visible": bool(visible), "target_px": np.asarray(vis["px"], dtype=float),
            "target_lost": bool(self.time_unseen_s >= self.task.lost_after_s and not visible),
            "time_unseen_s": float(self.time_unseen_s), "collision": hit, "contact": contact,
            "wheel_limited": np.array(achieved, dtype=float),
        }
        self._pending, self._records = (t, readings, frame, states, pose, vis), {}
        return obs, info, visible

    @property
    def records(self) -> dict:
        """The last step's sensor records: ``t`` (s), ``ir`` (IRReading list), ``frame`` (CameraFrame or None),
        ``truth`` (GroundTruth list). Built on first access in that step (ground truth costs a fifth of an
        IR-only step), so read it before the next ``step``."""
        if self._pending is not None:
            t, readings, frame, states, pose, vis = self._pending
            self._pending = None
            self._records = {"t": float(t), "ir": readings, "frame": frame, "truth": self._truth(t, states, pose, vis)}
        return self._records

    def _truth(self, t: float, states, pose, vis) -> list[GroundTruth]:
        """Every person's :class:`GroundTruth` at ``t`` (the target marked), then the robot's."""
        inv = pose.inverse()
        out = []
        for h, (pos, vel, hdg, dist) in zip(self.scene.humans, states):
            lo, hi = h.aabb_tuple()
            rel = inv.apply(np.array([float(pos[0]), float(pos[1]), 0.0]))
            out.append(GroundTruth(
                t=float(t), object_id=h.id, cls="person", position_m=(float(pos[0]), float(pos[1]), 0.0),
                heading_rad=float(hdg), velocity_mps=(float(vel[0]), float(vel[1]), 0.0), size_m=h.size_m,
                position_rig_m=tuple(float(v) for v in rel), bbox_min_m=lo, bbox_max_m=hi,
                distance_walked_m=round(float(dist), 6), target=h.id == self.task.target_id, frame=self.k,
                image=self.cam.image_truth(h, vis) if h.id == self.task.target_id else None))
        x, y, heading = self._pose
        r = self.robot.radius_m
        out.append(GroundTruth(
            t=float(t), object_id="platform", cls="robot", position_m=(x, y, 0.0), heading_rad=float(heading),
            velocity_mps=(0.0, 0.0, 0.0), size_m=(2 * r, 2 * r, 1.2),
            position_rig_m=tuple(float(v) for v in inv.apply(np.array([x, y, 0.0]))), frame=self.k))
        return out

    def _reward(self, info: dict, visible: bool) -> float:
        tk = self.task
        err = abs(info["target_distance_m"] - tk.follow_distance_m)
        r = tk.distance_weight * (1.0 - min(err / tk.distance_scale_m, 1.0))
        if visible:
            u = float(info["target_px"][0])
            half = 0.5 * self.cam.size[0]
            r += tk.centre_weight * (1.0 - min(abs(u - (self.cam.size[0] - 1) / 2) / half, 1.0))
        else:
            r -= tk.lost_penalty
        if info["collision"]:
            r -= tk.collision_penalty
        return float(r)

    # --- rendering and lifetime -------------------------------------------------------------------------
    def render(self):
        if self.render_mode != "rgb_array" or self._pose is None:
            return None
        x, y, heading = self._pose
        pose = world.rig_pose(x, y, heading, self.jitter.offsets(self.k * self.dt, self._speed), self.rig.pose)
        return self.cam.view(pose)

    def close(self):
        if not self._closed:
            self._closed = True
            self.cam.close()

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

