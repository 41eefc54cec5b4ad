"""The highway scene as a :class:`sensors.Source`: ground truth, camera frames and radar scans.

Each ``step()`` returns, for one frame: one :class:`sensors.GroundTruth` per vehicle
(with the camera truth ``box_xyxy``, ``visible_fraction``, ``in_image_fraction`` and
``radar_range_m`` in ``extra``), a :class:`sensors.CameraFrame` (rendered with
PyBullet when ``render=True``; its ``detections`` are the ground-truth boxes), and a
:class:`sensors.RadarScan` (range profile of every vehicle in the beam, including
hidden ones; no detections -- ``sim`` does not run CFAR, pass a detector to
:class:`sim.physics.radar.RadarModel` yourself or run :mod:`algorithms.detection.cfar` on the profile).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from sensors.records import RadarTruth, Record
from sensors.rig import Rig
from sensors.source import SourceBase
from sim.highway.camera import ForwardCamera, nearest_point_distance
from sim.highway.config import HighwayScenario
from sim.highway.traffic import HighwayTraffic


class HighwaySource(SourceBase):
    """Traffic + forward camera + range-only radar; ``render`` draws camera images (~0.1-0.3 s each)."""

    def __init__(self, scenario: HighwayScenario, *, render: bool = True, detector=None):
        from sim.physics.radar import RCS_M2, RadarModel, RadarParams

        self.traffic = HighwayTraffic(scenario)
        self.rig = self.traffic.rig
        self.camera = ForwardCamera(self.rig.camera[0])
        self.radar_spec = self.rig.radar[0]
        self.radar = RadarModel(RadarParams.from_dict(self.radar_spec.params, "rig.radar[0].params"))
        self.rcs = RCS_M2
        self.render = render
        self.detector = detector
        self.rng = np.random.default_rng(scenario.scenario.seed)

    def reset(self, *, seed: int | None = None) -> Rig:
        seed = self.traffic.scenario.scenario.seed if seed is None else seed
        self.rng = np.random.default_rng([seed, 4])
        return self.traffic.reset(seed=seed)

    def step(self) -> list[Record] | None:
        truths = self.traffic.step()
        if truths is None:
            return None
        ego = self.traffic.ego_pose
        obs = self.camera.observe(truths, ego)
        radar_world = ego.apply(np.asarray(self.radar_spec.position_m))
        rng_m, nearest = nearest_point_distance(obs, radar_world, return_points=True)
        rel = ego.inverse().apply(nearest) - np.asarray(self.radar_spec.position_m) if len(obs) else np.zeros((0, 3))
        az = np.arctan2(rel[:, 0], rel[:, 1]) - math.radians(self.radar_spec.yaw_deg) if len(obs) else np.zeros(0)
        returns = np.array([g.radar is None or g.radar.returns for g in obs], dtype=bool) & (rng_m > 0.5)
        out: list[Record] = []
        for g, r, a, ok in zip(obs, rng_m, az, returns):
            radar = RadarTruth(range_m=float(r), azimuth_rad=float(a),
                               returns=bool(ok and abs(a) <= math.radians(self.radar.params.azimuth_fov_deg) / 2))
            out.append(dataclasses.replace(g, radar=radar))
        t = self.traffic.t
        if self.render:
            out.append(self.camera.render(obs, ego, t, self.traffic.scenario.road.lanes))
        rcs = np.array([self.rcs[g.cls] for g in obs])
        out.append(self.radar.scan(rng_m[returns], rcs[returns], self.rng, t=t, sensor=self.radar_spec.name,
                                   detector=self.detector, azimuth_rad=az[returns]))
        return out

    def close(self) -> None:
        self.camera.close()
