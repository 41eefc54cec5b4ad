"""Single highway scenes for the radar-vision experiment (section 4): traffic, camera truth and radar scans.

:class:`SceneSimulator` keeps one :class:`sim.highway.traffic.HighwayTraffic` per scene type (each a
scenario file of ``scenarios/highway/``) and one set of ego sensors (:class:`sim.highway.ego.EgoSensors`,
the same camera and radar model as :class:`sim.highway.source.HighwaySource`). :meth:`SceneSimulator.next_scene`
takes the next frame of that type's current episode (a new episode, seeded from the simulator's generator,
when one ends) and returns a :class:`Scene`: the vehicles with their camera truth, the ids and true ranges
(m) of the vehicles in the radar beam that return, the radar scan (the caller's detector, e.g. a CFAR,
finds its returns), optionally the rendered image and earlier scans of the same moment.

All randomness (episode seeds, radar noise) comes from the one ``numpy.random.Generator`` given.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from sensors.records import GroundTruth, Pose, RadarScan
from sim.highway.config import HighwayScenario
from sim.highway.ego import EgoSensors
from sim.highway.traffic import HighwayTraffic
from sim.physics.radar import RadarModel


@dataclass
class Scene:
    """One frame of one scene type. ``truths``: every vehicle with its camera truth (``image``);
    ``radar_ids`` / ``radar_true_ranges_m`` (m): the vehicles in the radar beam and range that return;
    ``scan``: the radar scan of the frame; ``image``: the rendered camera image (``render=True``);
    ``earlier_scans``: scans before ``scan``, oldest first (``radar_scans`` > 1)."""

    scene_type: str
    t: float
    truths: list[GroundTruth]
    ego_pose: Pose
    lanes: int
    radar_ids: list[str]
    radar_true_ranges_m: np.ndarray
    scan: RadarScan
    image: np.ndarray | None = None
    earlier_scans: tuple = ()

    def scan_returns(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ranges_m, amplitudes)`` of the latest scan's detections."""
        d = self.scan.detections
        return np.array([x.range_m for x in d], dtype=float), np.array([x.amplitude for x in d], dtype=float)


class SceneSimulator:
    """Traffic, camera and radar for the scene types of ``scenarios`` (scene type -> scenario; their rig is
    the first one's). ``make_detector(radar_model)`` gives the radar detector run on every scan (called once,
    so that it can match the radar's bins; ``None``: scans without detections); ``render``: draw camera
    images; ``swerling``: override the radar's fluctuation model; ``radar_scans``: scans per scene (the
    earlier ones ``1 / scan_rate_hz`` apart)."""

    def __init__(self, scenarios: Mapping[str, HighwayScenario], rng: np.random.Generator, *,
                 make_detector: Callable[[RadarModel], object] | None = None, render: bool = False,
                 swerling: int | None = None, radar_scans: int = 1):
        self.rng = rng
        self.render = render
        self.scenarios = dict(scenarios)
        self.traffic = {k: HighwayTraffic(sc) for k, sc in self.scenarios.items()}
        self.rig = next(iter(self.traffic.values())).rig
        self.sensors = EgoSensors(self.rig, swerling=swerling)
        self.camera, self.radar, self.radar_spec = self.sensors.camera, self.sensors.radar, self.sensors.radar_spec
        self.detector = None if make_detector is None else make_detector(self.radar)
        self.radar_scans = int(radar_scans)
        self.restart_episodes()

    def restart_episodes(self) -> None:
        """The next scene of every type starts a new episode."""
        self._pending: dict[str, int] = {k: 0 for k in self.traffic}

    def close(self) -> None:
        self.sensors.close()

    def radar_targets(self, truths: list[GroundTruth], ego: Pose):
        """``(ids, ranges_m, azimuth_rad, rcs_m2)`` of the vehicles that return (:meth:`EgoSensors.radar_targets`)."""
        return self.sensors.radar_targets(truths, ego)

    def scan(self, truths: list[GroundTruth], ego: Pose, t: float) -> RadarScan:
        """One radar scan at time ``t`` (s) of the vehicles ``truths`` seen from the ego pose ``ego``."""
        _, ranges, az, rcs = self.radar_targets(truths, ego)
        return self.radar.scan(ranges, rcs, self.rng, t=t, sensor=self.radar_spec.name, detector=self.detector,
                               azimuth_rad=az)

    def next_scene(self, scene_type: str) -> Scene:
        tr = self.traffic[scene_type]
        truths = tr.step() if self._pending[scene_type] else None
        if truths is None:
            tr.reset(seed=int(self.rng.integers(2**31 - 1)))
            truths = tr.step()
        self._pending[scene_type] = 1
        ego = tr.ego_pose
        obs = self.camera.observe(truths, ego)
        ids, ranges, az, rcs = self.radar_targets(obs, ego)
        scan = self.radar.scan(ranges, rcs, self.rng, t=tr.t, sensor=self.radar_spec.name, detector=self.detector,
                               azimuth_rad=az)
        keep = self.sensors.in_beam(az)
        keep &= ranges <= self.radar.params.max_range_m
        earlier = self.earlier_scans(tr, obs, ego)
        image = None
        if self.render:
            image = self.camera.render(obs, ego, tr.t, tr.scenario.road.lanes).image
        return Scene(scene_type, tr.t, obs, ego, tr.scenario.road.lanes, [i for i, k in zip(ids, keep) if k],
                     ranges[keep], scan, image, earlier)

    def earlier_scans(self, tr: HighwayTraffic, truths: list[GroundTruth], ego: Pose) -> tuple:
        """The ``radar_scans - 1`` scans before the current one (oldest first), ``1 / scan_rate_hz`` apart, each
        vehicle moved back by its velocity relative to the ego's (constant over the fraction of a second)."""
        if self.radar_scans <= 1:
            return ()
        h = -float(tr.ego.heading)
        v_ego = float(tr.ego.speed) * np.array([math.cos(h), math.sin(h), 0.0])
        out = []
        for k in range(self.radar_scans - 1, 0, -1):
            dt = k / self.radar.params.scan_rate_hz
            back = [dataclasses.replace(g, position_m=tuple((np.asarray(g.position_m)
                                                             - dt * (np.asarray(g.velocity_mps) - v_ego)).tolist()))
                    for g in truths]
            out.append(self.scan(back, ego, tr.t - dt))
        return tuple(out)
