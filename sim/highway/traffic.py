"""Highway traffic from highway-env: a straight multi-lane road, mixed vehicle classes.

The road and vehicles are highway-env's own (:class:`highway_env.road.road.Road`,
:class:`~highway_env.road.road.RoadNetwork`, IDM vehicles of
:mod:`sim.highway.vehicles`) stepped with ``road.act(); road.step(dt)`` at
highway-env's 15 Hz simulation rate. Only vehicles near the ego vehicle are
created (the ones within sensor range plus a margin), which keeps one sub-step
around a millisecond instead of highway-v0's ~50 ms for 50 vehicles.

Frames and units: see :mod:`sim.highway` (world x along the road, y left, z up;
rig x right, y forward, z up; metres, seconds, radians).
"""

from __future__ import annotations

import math

import numpy as np
from highway_env.road.road import Road, RoadNetwork

from sensors.records import GroundTruth, Pose, RadarTruth
from sensors.rig import Rig
from sim.highway.config import HighwayScenario
from sim.highway.vehicles import CLASS_SPECS, VEHICLE_TYPES

SIM_DT_S = 1.0 / 15.0
"""highway-env's default simulation step (s)."""

EGO_START_M = 300.0
"""Longitudinal start of the ego on the 10 km road (m)."""

BEHIND_MARGIN_M = 30.0
AHEAD_MARGIN_M = 20.0


class HighwayTraffic:
    """A :class:`sensors.Source` of highway traffic ground truth around an ego vehicle.

    ``reset(seed=...)`` builds the road and places traffic (class mix, density and
    staged set-ups from the scenario), runs ``warmup_steps`` highway-env sub-steps and
    returns the rig; each ``step()`` returns one :class:`sensors.GroundTruth` per
    vehicle (ego excluded) at the next frame, ``frame_interval_s`` apart, or ``None``
    after ``frames`` frames. ``extra`` of every record holds ``lane`` (int),
    ``radar_return`` (bool: False for a vehicle the scene makes invisible to the
    radar) and ``staged`` (its role in a staged set-up, or "").
    """

    def __init__(self, scenario: HighwayScenario, *, dt_s: float = SIM_DT_S):
        self.scenario = scenario
        self.dt_s = float(dt_s)
        self.rig: Rig = scenario.sensor_rig
        self.road: Road | None = None
        self.ego = None
        self.t = 0.0
        self._frame = 0
        self._meta: dict[int, dict] = {}

    # ------------------------------------------------------------------ setup
    def reset(self, *, seed: int | None = None) -> Rig:
        sc = self.scenario
        rng = np.random.default_rng(sc.scenario.seed if seed is None else seed)
        lanes = sc.road.lanes
        net = RoadNetwork.straight_road_network(lanes, length=10000.0, speed_limit=sc.road.speed_limit_mps)
        self.road = Road(network=net, np_random=np.random.RandomState(int(rng.integers(2**31 - 1))),
                         record_history=False)
        self._meta = {}
        self._id = 0
        tr = sc.traffic
        ego_lane = int(rng.integers(lanes))
        ego_speed = float(rng.uniform(*tr.speed_mps))
        self.ego = self._add("car", ego_lane, EGO_START_M, ego_speed, lane_change=False, role="ego")
        occupied: list[tuple[int, float, float]] = [(ego_lane, EGO_START_M, VEHICLE_TYPES["car"].LENGTH)]

        sep = tr.min_range_separation_m

        def free(lane: int, s: float, length: float) -> bool:
            if not all(l != lane or abs(s - s0) >= (length + l0) / 2 + tr.min_gap_m for l, s0, l0 in occupied):
                return False
            rear = s - length / 2
            if sep > 0 and rear > EGO_START_M:
                return all(abs(rear - (s0 - l0 / 2)) >= sep for _, s0, l0 in occupied[1:])
            return True

        lo, hi = tr.ahead_m
        # staged set-ups (section 4.4, Fig. 30)
        if tr.staged == "truck_behind_car":
            lane_car = int(rng.integers(lanes))
            near = [l for l in (lane_car - 1, lane_car + 1) if 0 <= l < lanes] or [lane_car]
            lane_big = int(rng.choice(near))
            d_car = float(rng.uniform(max(lo, 12.0), max(lo, 12.0) + 18.0))
            d_big = d_car + float(rng.uniform(4.0, 15.0))
            big = "truck" if rng.random() < 0.6 else "bus"
            for cls_, lane, d, role in (("car", lane_car, d_car, "near_car"), (big, lane_big, d_big, "far_big")):
                s = EGO_START_M + d + CLASS_SPECS[cls_].length_m / 2  # rear face d metres ahead of the ego centre
                if free(lane, s, CLASS_SPECS[cls_].length_m):
                    self._add(cls_, lane, s, ego_speed, lane_change=False, role=role)
                    occupied.append((lane, s, CLASS_SPECS[cls_].length_m))
        elif tr.staged == "car_behind_truck":
            d_truck = float(rng.uniform(max(lo, 14.0), max(lo, 14.0) + 14.0))
            s_truck = EGO_START_M + d_truck + CLASS_SPECS["truck"].length_m / 2
            self._add("truck", ego_lane, s_truck, ego_speed, lane_change=False, role="occluder")
            occupied.append((ego_lane, s_truck, CLASS_SPECS["truck"].length_m))
            s_car = s_truck + CLASS_SPECS["truck"].length_m / 2 + float(rng.uniform(3.0, 8.0)) + CLASS_SPECS["car"].length_m / 2
            self._add("car", ego_lane, s_car, ego_speed, lane_change=False, role="hidden")
            occupied.append((ego_lane, s_car, CLASS_SPECS["car"].length_m))

        # random traffic: per lane a renewal process with the requested density
        names = sorted(tr.class_mix)
        weights = np.array([tr.class_mix[n] for n in names], dtype=float)
        weights /= weights.sum()
        mean_headway = 1000.0 / tr.density_per_km_lane
        for lane in range(lanes):
            s = EGO_START_M - BEHIND_MARGIN_M + float(rng.uniform(0.0, mean_headway))
            while s < EGO_START_M + hi + AHEAD_MARGIN_M:
                cls_ = names[int(rng.choice(len(names), p=weights))]
                length = CLASS_SPECS[cls_].length_m
                speed = float(rng.uniform(*tr.speed_mps))
                if free(lane, s, length):
                    self._add(cls_, lane, s, speed, lane_change=tr.lane_changes, role="")
                    occupied.append((lane, s, length))
                s += length + tr.min_gap_m + float(rng.exponential(mean_headway))

        # scene-level radar misses: among vehicles ahead in the camera's field
        if sc.radar.missing_returns:
            ahead = [v for v in self.road.vehicles if v is not self.ego
                     and lo <= v.position[0] - EGO_START_M <= hi
                     and abs(v.position[1] - self.ego.position[1]) < 0.5 * (v.position[0] - EGO_START_M)]
            k = min(sc.radar.missing_returns, len(ahead))
            for i in rng.choice(len(ahead), size=k, replace=False) if k else []:
                self._meta[id(ahead[int(i)])]["radar_return"] = False

        self.t = 0.0
        self._frame = 0
        self.advance(tr.warmup_steps * self.dt_s)
        return self.rig

    def _add(self, cls_: str, lane: int, s: float, speed: float, *, lane_change: bool, role: str):
        lane_obj = self.road.network.get_lane(("0", "1", lane))
        vtype = VEHICLE_TYPES[cls_]
        v = vtype(self.road, lane_obj.position(s, 0.0), lane_obj.heading_at(s), speed,
                  target_speed=speed, enable_lane_change=lane_change)
        self.road.vehicles.append(v)
        self._meta[id(v)] = {"id": "ego" if role == "ego" else f"v{self._id}", "cls": cls_,
                             "radar_return": True, "staged": role}
        if role != "ego":
            self._id += 1
        return v

    # --------------------------------------------------------------- stepping
    def advance(self, seconds: float) -> None:
        """Run highway-env's IDM/kinematics for ``seconds`` (rounded to whole sub-steps)."""
        for _ in range(int(round(seconds / self.dt_s))):
            self.road.act()
            self.road.step(self.dt_s)
            self.t += self.dt_s

    def step(self):
        if self.road is None:
            raise RuntimeError("call reset() first")
        if self._frame >= self.scenario.traffic.frames:
            return None
        if self._frame:
            self.advance(self.scenario.traffic.frame_interval_s)
        self._frame += 1
        return self.truth()

    # ------------------------------------------------------------ ground truth
    @property
    def ego_pose(self) -> Pose:
        """Rig -> world for the current ego state (rig y = ego heading)."""
        x, y = self.ego.position
        return Pose.from_yaw((float(x), float(-y), 0.0), -float(self.ego.heading) - math.pi / 2)

    def truth(self) -> list[GroundTruth]:
        """One :class:`GroundTruth` per non-ego vehicle at the current time."""
        others = [v for v in self.road.vehicles if v is not self.ego]
        if not others:
            return []
        pos = np.array([[v.position[0], -v.position[1], 0.0] for v in others])
        heading = -np.array([v.heading for v in others])
        speed = np.array([v.speed for v in others])
        size = np.array([[v.LENGTH, v.WIDTH, v.HEIGHT] for v in others])
        rig_pos = self.ego_pose.inverse().apply(pos)
        c, s = np.cos(heading), np.sin(heading)
        half_l, half_w = size[:, 0] / 2, size[:, 1] / 2
        ext_x = np.abs(c) * half_l + np.abs(s) * half_w
        ext_y = np.abs(s) * half_l + np.abs(c) * half_w
        out = []
        for i, v in enumerate(others):
            m = self._meta[id(v)]
            lane = v.lane_index[2] if v.lane_index else -1
            out.append(GroundTruth(
                t=float(self.t), object_id=m["id"], cls=m["cls"],
                position_m=tuple(pos[i].tolist()), heading_rad=float(heading[i]),
                velocity_mps=(float(speed[i] * c[i]), float(speed[i] * s[i]), 0.0),
                size_m=tuple(size[i].tolist()), position_rig_m=tuple(rig_pos[i].tolist()),
                bbox_min_m=(float(pos[i, 0] - ext_x[i]), float(pos[i, 1] - ext_y[i]), 0.0),
                bbox_max_m=(float(pos[i, 0] + ext_x[i]), float(pos[i, 1] + ext_y[i]), float(size[i, 2])),
                lane=int(lane), staged=m["staged"], radar=RadarTruth(returns=bool(m["radar_return"])),
            ))
        return out
