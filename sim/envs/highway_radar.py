"""highway-env observed through the 76.5 GHz radar and the forward camera: observation type ``"RadarCamera"``
and ``depthfusion/HighwayRadar-v0``.

highway-env builds observations with ``observation_factory(env, config)``, a closed ``match`` on
``config["type"]``. Importing this module (``gymnasium.make("depthfusion/HighwayRadar-v0")`` does) wraps that factory (in the two modules that call it:
``highway_env.envs.common.observation`` -- used by ``DictObservation``/``TupleObservation`` -- and
``highway_env.envs.common.abstract``) so that ``"RadarCamera"`` builds :class:`RadarCameraObservation`
and every other type is highway-env's own: any highway-env scene takes it, e.g.
``gymnasium.make("merge-v1", config={"observation": {"type": "RadarCamera"}})``.

Observation (``Dict``), from the ego vehicle's rig (default :func:`sim.highway.config.default_rig`:
camera 640x480, 60 deg, and radar 1.5 m ahead of the ego's centre):

* ``range_profile`` -- the pulse-compressed range profile's magnitude per bin (linear, unit noise power;
  bins ``0 .. max_range_m`` every ``bin_spacing_m``; :class:`sim.physics.radar.RadarModel`) of every
  vehicle in the beam, hidden ones included (float32);
* ``radar_returns`` -- ``(max_returns, 2)`` float32: range (m) and amplitude of the detector's returns,
  nearest first, zero rows after ``radar_returns_count``; the detector is the ``detector`` option
  (anything with ``detect(range_bins_m, profile)``, or a callable ``make(RadarModel)`` returning one, e.g.
  ``lambda radar: CFARDetector(method="os", **radar.cfar_params())`` from
  :mod:`algorithms.detection.cfar`). ``sim`` never imports ``algorithms``, so without a detector there
  are no returns;
* ``camera_boxes`` -- ``(max_boxes, 4)`` float32 image boxes ``x0, y0, x1, y1`` (px) of the vehicles the
  camera sees (projected 3-D boxes, visible fraction > 0; :meth:`sim.highway.camera.ForwardCamera.observe`),
  nearest first, zero rows after ``camera_boxes_count``;
* with ``image=True`` ``image``: the camera's colour image (uint8 HxWx3, :meth:`ForwardCamera.render`; a
  straight road of ``lanes`` lanes, highway-env's highway geometry).

Randomness: the radar noise comes from a generator seeded, at every reset (highway-env rebuilds the
observation then), from the state of the env's ``np_random`` without drawing from it -- a ``reset(seed=...)``
reproduces the observations exactly and the traffic is the same as with highway-env's own observations.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import gymnasium as gym
import highway_env  # noqa: F401  (registers highway-env's scenes)
import numpy as np
from gymnasium import spaces
from highway_env.envs.common import abstract as _abstract
from highway_env.envs.common import observation as _observation

from sensors.records import GroundTruth, Pose, RadarTruth
from sim.highway.camera import detections_from_truth
from sim.highway.config import default_rig
from sim.highway.ego import MIN_RANGE_M, EgoSensors

TYPE = "RadarCamera"
OPTIONS = ("type", "rig", "detector", "max_returns", "max_boxes", "image", "lanes")
"""The ``RadarCamera`` observation config's keys (anything else is a ``ValueError``)."""


class RadarCameraObservation(_observation.ObservationType):
    """The radar-and-camera observation of highway-env's ego vehicle (see the module docstring)."""

    def __init__(self, env, rig=None, detector=None, max_returns: int = 16, max_boxes: int = 16, image: bool = False,
                 lanes: int | None = None, **unknown):
        super().__init__(env)
        unknown.pop("type", None)
        if unknown:
            raise ValueError(f"RadarCamera observation: unknown option {sorted(unknown)[0]!r}; known: {', '.join(OPTIONS)}")
        for name, v in (("max_returns", max_returns), ("max_boxes", max_boxes)):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not 1 <= v <= 1024:
                raise ValueError(f"RadarCamera observation: {name}: expected an integer in 1..1024, got {v!r}")
        self.rig = rig if rig is not None else default_rig()
        self.sensors = EgoSensors(self.rig)
        self.camera, self.radar = self.sensors.camera, self.sensors.radar
        if detector is not None and not hasattr(detector, "detect"):
            detector = detector(self.radar) if callable(detector) else None
            if detector is None or not hasattr(detector, "detect"):
                raise ValueError("RadarCamera observation: detector: expected an object with detect(range_bins_m, "
                                 "profile) or a callable making one from the RadarModel")
        self.detector = detector
        self.max_returns, self.max_boxes = int(max_returns), int(max_boxes)
        self.image = bool(image)
        self.lanes = lanes
        # the radar's noise stream: seeded from the env's generator without drawing from it, so the traffic
        # (placed from that generator) is the same as with any other observation type
        self.rng = np.random.default_rng(int(copy.deepcopy(env.np_random).integers(2 ** 63)))
        self._ids: dict[int, tuple] = {}
        self.last_truth: list[GroundTruth] = []
        self.last_scan = None
        self.last_frame = None

    def space(self) -> spaces.Space:
        k = self.camera.intrinsics
        n = len(self.radar.range_bins_m)
        big = np.float32(np.finfo(np.float32).max)
        d = {"range_profile": spaces.Box(0.0, big, (n,), np.float32),
             "radar_returns": spaces.Box(0.0, big, (self.max_returns, 2), np.float32),
             "radar_returns_count": spaces.Discrete(self.max_returns + 1),
             "camera_boxes": spaces.Box(0.0, float(max(k.width, k.height)), (self.max_boxes, 4), np.float32),
             "camera_boxes_count": spaces.Discrete(self.max_boxes + 1)}
        if self.image:
            d["image"] = spaces.Box(0, 255, (k.height, k.width, 3), np.uint8)
        return spaces.Dict(d)

    def _truths(self) -> tuple[list[GroundTruth], Pose, float]:
        """The other vehicles as :class:`GroundTruth` in the world frame of :mod:`sim.highway` (y left)."""
        ego = self.observer_vehicle
        x, y = ego.position
        pose = Pose.from_yaw((float(x), float(-y), 0.0), -float(ego.heading) - math.pi / 2)
        t = float(getattr(self.env, "time", 0.0))
        out = []
        for v in (v for v in self.env.road.vehicles if v is not ego):
            h = -float(v.heading)
            c, s = math.cos(h), math.sin(h)
            out.append(GroundTruth(
                t=t, object_id=self._object_id(v), cls=getattr(type(v), "CLASS", "car"),
                position_m=(float(v.position[0]), float(-v.position[1]), 0.0), heading_rad=h,
                velocity_mps=(float(v.speed) * c, float(v.speed) * s, 0.0),
                size_m=(float(v.LENGTH), float(v.WIDTH), float(getattr(v, "HEIGHT", 1.5)))))
        return out, pose, t

    def _object_id(self, vehicle) -> str:
        """``"v<N>"``: vehicles numbered in the order this episode's observation first saw them (stable over
        runs, unlike ``id()``; highway-env rebuilds the observation at every reset)."""
        key = id(vehicle)
        if key not in self._ids:
            self._ids[key] = (vehicle, f"v{len(self._ids)}")       # the vehicle kept alive: its id() stays unique
        return self._ids[key][1]

    def observe(self) -> dict:
        truths, ego, t = self._truths()
        obs = self.camera.observe(truths, ego)
        if obs:        # the radar's truth of every vehicle, as sim.highway.source gives it
            rng_m, azimuth = self.sensors.radar_view(obs, ego)
            ok = (rng_m > MIN_RANGE_M) & self.sensors.in_beam(azimuth) & (rng_m <= self.radar.params.max_range_m)
            obs = [dataclasses.replace(g, radar=RadarTruth(range_m=float(r), azimuth_rad=float(a), returns=bool(k)))
                   for g, r, a, k in zip(obs, rng_m, azimuth, ok)]
        _, ranges, az, rcs = self.sensors.radar_targets(obs, ego)
        scan = self.radar.scan(ranges, rcs, self.rng, t=t, sensor=self.sensors.radar_spec.name,
                               detector=self.detector, azimuth_rad=az)
        returns = np.zeros((self.max_returns, 2), np.float32)
        dets = sorted(scan.detections, key=lambda d: d.range_m)[: self.max_returns]
        for i, d in enumerate(dets):
            returns[i] = (d.range_m, d.amplitude)
        boxes = np.zeros((self.max_boxes, 4), np.float32)
        seen = [(g.image.depth_m, g) for g in obs if g.image is not None and g.image.box_xyxy is not None
                and g.image.visible() > 0.0]
        seen.sort(key=lambda e: e[0])
        for i, (_, g) in enumerate(seen[: self.max_boxes]):
            boxes[i] = g.image.box_xyxy
        out = {"range_profile": scan.profile.astype(np.float32), "radar_returns": returns,
               "radar_returns_count": len(dets), "camera_boxes": boxes,
               "camera_boxes_count": min(len(seen), self.max_boxes)}
        self.last_truth, self.last_scan, self.last_frame = obs, scan, None
        if self.image:
            lanes = self.lanes if self.lanes is not None else int(self.env.config.get("lanes_count", 4))
            self.last_frame = self.camera.render(obs, ego, t, lanes)
            out["image"] = self.last_frame.image
        return out

    def close(self) -> None:
        self.sensors.close()


def _wrap(factory):
    def observation_factory(env, config: dict):
        if config.get("type") == TYPE:
            old = getattr(env, "observation_type", None)
            if isinstance(old, RadarCameraObservation):   # highway-env rebuilds its spaces on every reset
                old.close()
            return RadarCameraObservation(env, **config)
        return factory(env, config)

    observation_factory.__wrapped__ = factory
    observation_factory.depthfusion = True
    return observation_factory


def register_observation_type() -> None:
    """Teach highway-env's ``observation_factory`` the ``"RadarCamera"`` type (idempotent)."""
    for mod in (_observation, _abstract):
        if not getattr(mod.observation_factory, "depthfusion", False):
            mod.observation_factory = _wrap(mod.observation_factory)


register_observation_type()


def make_highway_radar(scene: str = "highway-v0", *, detector=None, image: bool = False, rig=None,
                       max_returns: int = 16, max_boxes: int = 16, config: dict | None = None,
                       render_mode: str | None = None, **unknown):
    """``depthfusion/HighwayRadar-v0``: highway-env's ``scene`` (default ``highway-v0``) with the
    ``RadarCamera`` observation; ``config`` is highway-env's config (its ``observation`` is replaced).
    The ego sensors' PyBullet renderer is closed with the env."""
    if unknown:
        raise ValueError(f"HighwayRadar-v0: unknown option {sorted(unknown)[0]!r}; known: scene, detector, image, "
                         "rig, max_returns, max_boxes, config, render_mode")
    cfg = dict(config or {})
    cfg["observation"] = {"type": TYPE, "rig": rig, "detector": detector, "max_returns": max_returns,
                          "max_boxes": max_boxes, "image": image}
    env = gym.make(scene, config=cfg, render_mode=render_mode, disable_env_checker=True).unwrapped
    return HighwayRadarEnv(env)


def _scalar(arr: np.ndarray, space):
    """A 0-d action as the type ``space`` expects (an int for a ``Discrete`` space)."""
    if isinstance(space, spaces.Discrete) and arr.dtype.kind in "iu":
        return int(arr)
    return arr


def make_highway_plain(scene: str = "highway-v0", config: dict | None = None):
    """The same scene with highway-env's own default observation (the benchmark's reference)."""
    return gym.make(scene, config=dict(config or {}), disable_env_checker=True).unwrapped


class HighwayRadarEnv(gym.Wrapper):
    """``HighwayRadar-v0``: checks every action against the action space (a ``ValueError`` naming ``action``,
    never a silent clip) and closes the observation's sensors (their PyBullet client) with the env."""

    def step(self, action):
        arr = np.asarray(action)
        if arr.dtype.kind in "fc" and not np.all(np.isfinite(arr)):
            raise ValueError(f"HighwayRadar-v0: action: expected finite numbers, got {action!r}")
        if not self.action_space.contains(action if arr.ndim else _scalar(arr, self.action_space)):
            raise ValueError(f"HighwayRadar-v0: action: {action!r} is not in the action space {self.action_space}")
        return self.env.step(action)

    def close(self):
        obs_type = getattr(self.env, "observation_type", None)
        if isinstance(obs_type, RadarCameraObservation):
            obs_type.close()
        return super().close()
