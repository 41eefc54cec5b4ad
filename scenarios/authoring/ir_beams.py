"""What each IR beam's axis meets over time, from 2-D geometry: the IR part of the scenario preview.

:func:`beam_hits` casts, at each sample time, the axis of every IR sensor's beam (the rig's pose at that
time, on its platform if it drives) in the horizontal plane against

* every person, a vertical elliptic cylinder of semi-axes ``torso_depth_m / 2`` along its heading and
  ``shoulder_width_m / 2`` across it (the body of :mod:`sim.indoor.geometric`), when it is taller than the
  sensor;
* every occluder taller than the sensor (a box, possibly turned, or a pillar);
* the room's walls.

It gives the distance (m) to the nearest of them and what it is, or nothing when that lies beyond the
sensor's ``max_range_m`` (the Sharp model then reads its no-return voltage). Only the axis is cast: a beam
``beam_width_deg`` wide also catches edges the axis misses, so this is the expected reading, not the noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scenarios.authoring.bodies import PersonTrack
from sensors.rig import Rig
from sim.indoor.config import IndoorScenario
from sim.indoor.platform import RigMotion

WALL = "wall"
"""The name of a wall hit."""


@dataclass
class BeamHits:
    """Per IR sensor (``sensors``, names) and sample time ``t`` (T,) s: ``range_m`` (S, T), NaN = no return within
    ``max_range_m``; ``what`` (S, T) the object id hit (person or occluder id, :data:`WALL`, or "")."""

    t: np.ndarray
    sensors: list
    range_m: np.ndarray
    what: np.ndarray


def _ellipse(o, d, centre, heading, a, b) -> np.ndarray:
    """Ray parameter (m, >= 0) of the first hit of rays ``o + s d`` ((T, 2) each, unit ``d``) with ellipses of
    semi-axes ``a`` (along ``heading`` (T,)) and ``b`` centred at ``centre`` (T, 2); inf = none."""
    c, s = np.cos(heading), np.sin(heading)
    rel = o - centre
    ox, oy = (c * rel[:, 0] + s * rel[:, 1]) / a, (-s * rel[:, 0] + c * rel[:, 1]) / b
    dx, dy = (c * d[:, 0] + s * d[:, 1]) / a, (-s * d[:, 0] + c * d[:, 1]) / b
    qa, qb, qc = dx * dx + dy * dy, 2 * (ox * dx + oy * dy), ox * ox + oy * oy - 1.0
    disc = qb * qb - 4 * qa * qc
    root = np.sqrt(np.maximum(disc, 0.0))
    s0, s1 = (-qb - root) / (2 * qa), (-qb + root) / (2 * qa)
    hit = np.where(s0 >= 0, s0, np.where(s1 >= 0, 0.0, np.inf))  # inside the body: 0
    return np.where(disc >= 0, hit, np.inf)


def _box(o, d, centre, yaw, hx, hy) -> np.ndarray:
    """Ray parameter of the first hit with a box of half extents ``hx``, ``hy`` turned by ``yaw`` (rad) (slabs)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rel = o - np.asarray(centre, dtype=float)
    lo = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], axis=1)
    ld = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    half = np.array([hx, hy])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-half - lo) / ld, (half - lo) / ld
    t1 = np.where(ld == 0, np.where(np.abs(lo) <= half, -np.inf, np.inf), t1)
    t2 = np.where(ld == 0, np.inf, t2)  # parallel to a slab: never leaves it if inside, never enters if not
    near, far = np.minimum(t1, t2).max(axis=1), np.maximum(t1, t2).min(axis=1)
    return np.where((far >= np.maximum(near, 0.0)), np.maximum(near, 0.0), np.inf)


def _walls(o, d, room) -> np.ndarray:
    """Ray parameter at which rays from inside the room reach a wall."""
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = np.where(d[:, 0] > 0, (room.x_max_m - o[:, 0]) / d[:, 0],
                      np.where(d[:, 0] < 0, (room.x_min_m - o[:, 0]) / d[:, 0], np.inf))
        sy = np.where(d[:, 1] > 0, (room.y_max_m - o[:, 1]) / d[:, 1],
                      np.where(d[:, 1] < 0, (room.y_min_m - o[:, 1]) / d[:, 1], np.inf))
    return np.maximum(np.minimum(sx, sy), 0.0)


def _sensor_rays(rig: Rig, motion: RigMotion, t: np.ndarray):
    """Per sensor ``(origin (T, 2), unit direction (T, 2), height m)`` in the world."""
    poses = [motion.rig_pose(float(tt)) for tt in t] if motion.moving else [rig.pose] * len(t)
    rot = np.stack([p.matrix[:3, :3] for p in poses])
    trans = np.stack([p.matrix[:3, 3] for p in poses])
    out = []
    for s in rig.ir_sensor:
        pos = trans + rot @ np.asarray(s.position_m, dtype=float)
        d = rot @ np.asarray(s.direction, dtype=float)
        d2 = d[:, :2] / np.maximum(np.linalg.norm(d[:, :2], axis=1, keepdims=True), 1e-12)
        out.append((pos[:, :2], d2, float(np.mean(pos[:, 2]))))
    return out


def beam_hits(scenario: IndoorScenario, rig: Rig, tracks: list[PersonTrack], seed: int,
              t: np.ndarray | None = None) -> BeamHits:
    """The nearest object on every IR beam axis at the times ``t`` (s; default: the tracks' sample times, which
    must be the same for every track) -- see the module docstring."""
    if t is None:
        t = tracks[0].t if tracks else np.zeros(1)
    t = np.asarray(t, dtype=float)
    motion = RigMotion(rig, scenario.platform, seed)
    names, ranges, whats = [], [], []
    for s, (o, d, z) in zip(rig.ir_sensor, _sensor_rays(rig, motion, t)):
        cands = [(WALL, _walls(o, d, scenario.room) if scenario.room.walls else np.full(len(t), np.inf))]
        for tr in tracks:
            if tr.person.height_m > z:
                cands.append((tr.id, _ellipse(o, d, tr.xy, tr.heading, tr.person.torso_depth_m / 2,
                                              tr.person.shoulder_width_m / 2)))
        for k, oc in enumerate(scenario.occluder):
            if oc.size_m[2] <= z:
                continue
            name = oc.id or f"occluder{k}"
            if oc.kind == "pillar":
                cands.append((name, _ellipse(o, d, np.broadcast_to(oc.position_m, (len(t), 2)), np.zeros(len(t)),
                                             oc.radius_m, oc.radius_m)))
            else:
                cands.append((name, _box(o, d, oc.position_m, math.radians(oc.yaw_deg), oc.size_m[0] / 2,
                                         oc.size_m[1] / 2)))
        dist = np.stack([c for _, c in cands])
        best = np.argmin(dist, axis=0)
        r = dist[best, np.arange(len(t))]
        names.append(s.name)
        ranges.append(np.where(r <= rig.ir_model.max_range_m, r, np.nan))
        whats.append(np.where(np.isfinite(ranges[-1]), np.array([n for n, _ in cands])[best], ""))
    return BeamHits(t, names, np.array(ranges).reshape(len(names), len(t)),
                    np.array(whats).reshape(len(names), len(t)))
