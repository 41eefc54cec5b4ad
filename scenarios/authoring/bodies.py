"""Engine-free 3-D outlines of an indoor scene's people and occluders, for the scenario preview.

Each person is the articulated body of :mod:`sim.indoor.humans` (same proportions, same gait angles
from :func:`sim.indoor.humans.gait_angles`), each part reduced to a small cloud of surface points whose
projected convex hull is that part's silhouette: the torso box (8 corners), the head sphere (26 points),
the neck, arms, thighs and shins as cylinders (two 8-point rings). Occluders are boxes (8 corners) and
pillars (two 12-point rings). No PyBullet: everything is numpy, vectorised over time.

World frame: x right, y forward, z up (m); a body's own frame: x forward (its heading), y to its left,
z up, origin on the floor under the pelvis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.indoor import config
from sim.indoor.humans import (ARM_LEN, HEAD_R, HIP_H, KNEE_H, NECK_BOTTOM_H, NECK_TOP_H, SHOULDER_H,
                               TORSO_BOTTOM_H, BodyDims, gait_angles)
from sim.indoor.trajectory import compile_trajectory

RING = 8
"""Points on each end circle of a limb cylinder."""


def _sphere_dirs() -> np.ndarray:
    """26 unit directions: the cube's face centres, edge midpoints and corners."""
    d = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)],
                 dtype=float)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


_SPHERE = _sphere_dirs()
_ANG = np.linspace(0.0, 2 * math.pi, RING, endpoint=False)
_OUT = 1.0 / math.cos(math.pi / RING)
"""Ring radius over the cylinder's: the ring's polygon then encloses the circle (its outline is never too narrow)."""


def _box_corners(half) -> np.ndarray:
    """``(8, 3)`` corners of a box of half extents ``half`` (m) about the origin."""
    s = np.array([(i, j, k) for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    return s * np.asarray(half, dtype=float)


def _limb(top: np.ndarray, angle: np.ndarray, length: float, radius: float, start: float = 0.0) -> np.ndarray:
    """Surface points ``(T, 2 RING, 3)`` (body frame, m) of a cylinder of ``radius`` hanging from the joint
    ``top`` ((T, 3) or (3,)) at ``angle`` (T,) rad forward of straight down, from ``start`` above the joint
    to ``length - start`` below it."""
    a = np.asarray(angle, dtype=float)[:, None]
    axis = np.stack([np.sin(a), np.zeros_like(a), -np.cos(a)], axis=-1)      # (T, 1, 3)
    u = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], axis=-1)          # perpendicular, in the x-z plane
    v = np.array([0.0, 1.0, 0.0])
    ring = _OUT * radius * (np.cos(_ANG)[None, :, None] * u + np.sin(_ANG)[None, :, None] * v)  # (T, RING, 3)
    top = np.broadcast_to(np.asarray(top, dtype=float), (a.shape[0], 3))[:, None, :]
    p0 = top - start * axis
    p1 = top + (length - start) * axis
    return np.concatenate([p0 + ring, p1 + ring], axis=1)


@dataclass
class PersonTrack:
    """One person's ground track sampled at ``t`` (s): ``xy`` (T, 2) m, ``heading`` (T,) rad, ``speed`` (T,)
    m/s, ``distance`` (T,) m walked; ``parts``: the body's surface points, world frame, a list of (T, K, 3)."""

    id: str
    person: config.Person
    t: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    distance: np.ndarray
    parts: list

    @property
    def radius_m(self) -> float:
        """Half the shoulder width (m): how far the body reaches from its centre line."""
        return self.person.shoulder_width_m / 2


def rendered_limb_angles(angles: np.ndarray) -> np.ndarray:
    """Forward angles (rad, from straight down, positive = forward) of the limbs *as PyBullet poses them*,
    ``(T, 6)``: l/r arm, l/r thigh, l/r shin (absolute, not relative to the thigh), from the gait angles of
    :func:`sim.indoor.humans.gait_angles` (l/r shoulder, l/r hip, l/r knee).

    The thighs turn by the hip angles about -y (forward positive), the shins by the knee angles about +y
    relative to their thigh (backward positive), the arms by the shoulder angles about -y."""
    sh_l, sh_r, hip_l, hip_r, knee_l, knee_r = (angles[..., i] for i in range(6))
    return np.stack([sh_l, sh_r, hip_l, hip_r, hip_l - knee_l, hip_r - knee_r], axis=-1)


def body_parts_local(person: config.Person, distance: np.ndarray, speed: np.ndarray) -> list[np.ndarray]:
    """The parts' surface points in the body frame (m), each ``(T, K, 3)``, posed as rendered
    (:func:`rendered_limb_angles`) by the gait at the distances walked ``distance`` (m) and speeds ``speed`` (m/s)."""
    d = BodyDims(person.height_m, person.shoulder_width_m, person.torso_depth_m)
    H = d.height
    n = len(distance)
    ang = rendered_limb_angles(gait_angles(distance, speed, H))  # (T, 6): l/r arm, l/r thigh, l/r shin
    torso_c = np.array([0.0, 0.0, (SHOULDER_H + TORSO_BOTTOM_H) / 2 * H])
    torso = _box_corners((d.torso_depth / 2, d.torso_width / 2, (SHOULDER_H - TORSO_BOTTOM_H) * H / 2)) + torso_c
    head_r = HEAD_R * H
    head = _SPHERE * head_r + np.array([0.0, 0.0, H - head_r])
    neck_r, neck_len = 0.22 * d.torso_depth, (NECK_TOP_H - NECK_BOTTOM_H) * H
    neck = _limb(np.array([0.0, 0.0, NECK_TOP_H * H]), np.zeros(n), neck_len, neck_r)
    parts = [np.broadcast_to(torso, (n, 8, 3)), np.broadcast_to(head, (n, len(head), 3)), neck]
    arm_len, arm_y, shoulder_z = ARM_LEN * H, d.shoulder_width / 2 - d.arm_r, SHOULDER_H * H - d.arm_r
    thigh_len, shin_len = (HIP_H - KNEE_H) * H, KNEE_H * H
    for side, k in ((1.0, 0), (-1.0, 1)):
        parts.append(_limb(np.array([0.0, side * arm_y, shoulder_z]), ang[:, k], arm_len, d.arm_r, start=d.arm_r))
        hip = np.array([0.0, side * d.thigh_r, HIP_H * H])
        a_thigh = ang[:, 2 + k]
        parts.append(_limb(hip, a_thigh, thigh_len, d.thigh_r))
        knee = hip + thigh_len * np.stack([np.sin(a_thigh), np.zeros(n), -np.cos(a_thigh)], axis=-1)
        parts.append(_limb(knee, ang[:, 4 + k], shin_len, d.shin_r))
    return parts


def _to_world(local: np.ndarray, xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Body-frame points ``(T, K, 3)`` into the world for ground positions ``xy`` (T, 2) and headings (T,)."""
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    x = xy[:, :1] + c * local[..., 0] - s * local[..., 1]
    y = xy[:, 1:2] + s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y, local[..., 2]], axis=-1)


def person_track(person: config.Person, t: np.ndarray, with_parts: bool = True) -> PersonTrack:
    """``person``'s track and (``with_parts``) body outline at the times ``t`` (s)."""
    t = np.asarray(t, dtype=float)
    pos, vel, hdg, dist = compile_trajectory(person.trajectory).evaluate(t)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    parts = [_to_world(np.asarray(p), pos, hdg) for p in body_parts_local(person, dist, speed)] if with_parts else []
    return PersonTrack(person.id, person, t, pos, hdg, speed, dist, parts)


def occluder_points(o: config.Occluder) -> np.ndarray:
    """``(K, 3)`` world points of an occluder's surface (box corners, or two rings of a pillar), m."""
    x, y = o.position_m
    if o.kind == "pillar":
        ang = np.linspace(0.0, 2 * math.pi, 12, endpoint=False)
        ring = np.stack([x + o.radius_m * np.cos(ang), y + o.radius_m * np.sin(ang)], axis=1)
        return np.concatenate([np.c_[ring, np.zeros(12)], np.c_[ring, np.full(12, o.size_m[2])]])
    return occluder_footprint_points(o, with_height=True)


def occluder_footprint_points(o: config.Occluder, with_height: bool = False) -> np.ndarray:
    """A box occluder's 4 footprint corners ``(4, 2)`` (world, m, counter-clockwise), or its 8 corners
    ``(8, 3)`` with ``with_height``."""
    hx, hy, hz = (v / 2 for v in o.size_m)
    c, s = math.cos(math.radians(o.yaw_deg)), math.sin(math.radians(o.yaw_deg))
    local = np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])
    xy = np.c_[o.position_m[0] + c * local[:, 0] - s * local[:, 1], o.position_m[1] + s * local[:, 0] + c * local[:, 1]]
    if not with_height:
        return xy
    return np.concatenate([np.c_[xy, np.zeros(4)], np.c_[xy, np.full(4, 2 * hz)]])


def occluder_distance(o: config.Occluder, point_xy) -> float:
    """Horizontal distance (m) from ``point_xy`` to the nearest point of the occluder's footprint."""
    px, py = (float(v) for v in point_xy[:2])
    if o.kind == "pillar":
        return max(0.0, math.hypot(px - o.position_m[0], py - o.position_m[1]) - o.radius_m)
    c, s = math.cos(math.radians(o.yaw_deg)), math.sin(math.radians(o.yaw_deg))
    dx, dy = px - o.position_m[0], py - o.position_m[1]
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    ex, ey = max(abs(lx) - o.size_m[0] / 2, 0.0), max(abs(ly) - o.size_m[1] / 2, 0.0)
    return math.hypot(ex, ey)
