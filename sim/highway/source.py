"""The highway scene as a :class:`sensors.Source`: ground truth, camera frames and radar scans.

Each ``step()`` returns, for one frame: one :class:`sensors.GroundTruth` per vehicle
(with its camera truth ``image`` -- box, visible and in-image fractions -- and its
radar truth ``radar`` -- range, azimuth, whether it returns), a :class:`sensors.CameraFrame`
(rendered with PyBullet when ``render=True``; its ``detections`` are the ground-truth
boxes), and a :class:`sensors.RadarScan` (range profile of every vehicle in the beam,
including hidden ones). ``sim`` does not run CFAR: the scan's detections come from the
``detector`` the caller passes (e.g. :mod:`algorithms.detection.cfar`), none without one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sensors.records import RadarTruth, Record
from sensors.rig import Rig
from sensors.source import SourceBase
from sim.highway.config import HighwayScenario
from sim.highway.ego import MIN_RANGE_M, EgoSensors
from sim.highway.traffic import HighwayTraffic


class HighwaySource(SourceBase):
    """Traffic + forward camera + range-only radar; ``render`` draws camera images (~0.1-0.3 s each);
    ``detector``: anything with ``detect(range_bins_m, profile)`` run on every scan."""

    def __init__(self, scenario: HighwayScenario, *, render: bool = True, detector=None):
        self.traffic = HighwayTraffic(scenario)
        self.rig = self.traffic.rig
        self.sensors = EgoSensors(self.rig)
        self.camera, self.radar, self.radar_spec = self.sensors.camera, self.sensors.radar, self.sensors.radar_spec
        self.rcs = self.sensors.rcs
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
        rng_m, az = self.sensors.radar_view(obs, ego)
        returns = np.array(self.sensors.returns(obs), dtype=bool) & (rng_m > MIN_RANGE_M)
        beam = self.sensors.in_beam(az)
        out: list[Record] = [dataclasses.replace(g, radar=RadarTruth(range_m=float(r), azimuth_rad=float(a),
                                                                     returns=bool(ok and b)))
                             for g, r, a, ok, b in zip(obs, rng_m, az, returns, beam)]
        t = self.traffic.t
        if self.render:
            out.append(self.camera.render(obs, ego, t, self.traffic.scenario.road.lanes))
        rcs = np.array([self.rcs[g.cls] for g in obs])
        out.append(self.radar.scan(rng_m[returns], rcs[returns], self.rng, t=t, sensor=self.radar_spec.name,
                                   detector=self.detector, azimuth_rad=az[returns]))
        return out

    def close(self) -> None:
        self.sensors.close()
