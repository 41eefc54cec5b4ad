"""The ego vehicle's sensors on the highway: its forward camera and its range-only radar (section 4).

:class:`EgoSensors` builds both from a rig (its first camera and first radar) and says what the radar sees
of each vehicle: the range (m) and azimuth (rad) of the vehicle's footprint point nearest the radar --
the point a single-element radar's echo comes from -- and which vehicles return at all. Both the
:class:`sensors.Source` of a highway scenario (:class:`sim.highway.source.HighwaySource`) and the scene
harness of the radar-vision experiment (:class:`sim.highway.scenes.SceneSimulator`) use it.

Frames: see :mod:`sim.highway` (world z up; rig x right, y forward, z up); azimuth 0 is the radar's
boresight (its ``yaw_deg`` about rig z), positive towards rig +x.
"""

from __future__ import annotations

import math

import numpy as np

from sensors.records import GroundTruth, Pose
from sensors.rig import Rig
from sim.highway.camera import ForwardCamera, nearest_point_distance
from sim.physics.radar import RCS_M2, RadarModel, RadarParams

MIN_RANGE_M = 0.5
"""A vehicle whose nearest point is closer than this to the radar (m) gives no return."""


class EgoSensors:
    """The rig's camera (``rig.camera[0]``) and radar (``rig.radar[0]``); ``swerling`` overrides the radar
    parameters' fluctuation model (0: constant class-mean RCS, 1: Rayleigh amplitude per scan)."""

    def __init__(self, rig: Rig, *, swerling: int | None = None):
        self.rig = rig
        self.camera = ForwardCamera(rig.camera[0])
        self.radar_spec = rig.radar[0]
        params = dict(self.radar_spec.params)
        if swerling is not None:
            params["swerling"] = int(swerling)
        self.radar = RadarModel(RadarParams.from_dict(params, "rig.radar[0].params"))
        self.rcs = RCS_M2
        """Radar cross section (m^2) of each vehicle class."""

    def radar_view(self, truths: list[GroundTruth], ego: Pose) -> tuple[np.ndarray, np.ndarray]:
        """``(ranges_m, azimuth_rad)`` of each vehicle's nearest footprint point from the radar (horizontal
        distance, m; azimuth from boresight, rad); ``ego`` is the rig's pose in the world."""
        if not truths:
            return np.zeros(0), np.zeros(0)
        radar_rig = np.asarray(self.radar_spec.position_m)
        ranges, nearest = nearest_point_distance(truths, ego.apply(radar_rig), return_points=True)
        rel = ego.inverse().apply(nearest) - radar_rig
        # the echo comes from the vehicle's nearest point: its azimuth decides whether it is in the beam
        return ranges, np.arctan2(rel[:, 0], rel[:, 1]) - math.radians(self.radar_spec.yaw_deg)

    def in_beam(self, azimuth_rad) -> np.ndarray:
        """Which azimuths (rad) lie inside the radar's beam, ``+-azimuth_fov_deg / 2``."""
        return np.abs(azimuth_rad) <= math.radians(self.radar.params.azimuth_fov_deg) / 2

    @staticmethod
    def returns(truths: list[GroundTruth]) -> list[bool]:
        """Which vehicles the scene lets the radar see (``radar.returns``; unknown = yes)."""
        return [g.radar is None or g.radar.returns for g in truths]

    def radar_targets(self, truths: list[GroundTruth], ego: Pose):
        """``(ids, ranges_m, azimuth_rad, rcs_m2)`` of the vehicles that return (:meth:`returns`, at least
        :data:`MIN_RANGE_M` away), in the order of ``truths``; the beam is left to the radar model."""
        ret = [g for g, ok in zip(truths, self.returns(truths)) if ok]
        if not ret:
            return [], np.zeros(0), np.zeros(0), np.zeros(0)
        ranges, az = self.radar_view(ret, ego)
        ok = ranges > MIN_RANGE_M
        ret = [g for g, k in zip(ret, ok) if k]
        return [g.object_id for g in ret], ranges[ok], az[ok], np.array([self.rcs[g.cls] for g in ret])

    def close(self) -> None:
        self.camera.close()
