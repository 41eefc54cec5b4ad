"""Is an indoor scene physically possible at its start? People and occluders inside the room, apart.

:func:`check_layout` raises a one-line :class:`sensors.InputError` naming the scenario file and the field
when a scenario describes something the simulator would render without complaint but that cannot exist
(and would give ground truth that contradicts the sensors -- a person inside a box is seen by the IR as
the box):

* an occluder whose footprint leaves the room (``occluder[j].position_m``);
* a person whose body is outside the room or inside a wall at the start (``person[i].trajectory.start_m``,
  ``.position_m`` for ``stationary``, ``.points_m`` for ``waypoints``), or a waypoint outside the room, or a
  ``random_walk`` whose ``bounds_m`` leave the room;
* a person standing inside an occluder at the start;
* two people overlapping at the start;
* a sensor of a static rig outside the room (field ``room``: it would look at the walls from outside);
* a person standing on a sensor of a static rig (its mount inside the body) or on the robot platform's
  footprint at its first point (``platform.points_m[0]``, ``platform.radius_m``).

Footprints on the floor (world frame, m): a person is a disc of radius ``torso_depth_m / 2`` about the
trajectory's position (the body's core: arms and shoulders may brush a wall or a shelf, a torso may not
stand in one); a ``box`` occluder the rectangle ``size_m[0] x size_m[1]`` turned by ``yaw_deg`` about its
``position_m``; a ``pillar`` the disc of ``radius_m``. Touching is allowed; overlapping by more than
:data:`TOLERANCE_M` is not. Where people walk later is not checked here (a scripted walk may end at a wall).
"""

from __future__ import annotations

import math

from sensors.errors import InputError
from sim.indoor import config

TOLERANCE_M = 1e-3
"""Overlap (m) below which two footprints, or a footprint and a wall, count as touching, not overlapping."""


def person_radius_m(person: config.Person) -> float:
    """Radius (m) of a person's core footprint: half the torso depth."""
    return person.torso_depth_m / 2.0


def start_field(person: config.Person) -> tuple[str, tuple[float, float]]:
    """``(field name under trajectory, (x, y) m)`` of where ``person`` stands at t = 0."""
    traj = person.trajectory
    if isinstance(traj, config.Stationary):
        return "position_m", tuple(traj.position_m)
    if isinstance(traj, config.Waypoints):
        return "points_m[0]", tuple(traj.points_m[0])
    return "start_m", tuple(traj.start_m)


def _box_corners(occ: config.Occluder) -> list[tuple[float, float]]:
    c, s = math.cos(math.radians(occ.yaw_deg)), math.sin(math.radians(occ.yaw_deg))
    hx, hy = occ.size_m[0] / 2.0, occ.size_m[1] / 2.0
    x0, y0 = occ.position_m
    return [(x0 + c * ax - s * ay, y0 + s * ax + c * ay) for ax, ay in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]


def _occluder_name(occ: config.Occluder, j: int) -> str:
    return occ.id or f"occluder{j}"


def _disc_overlaps_occluder(q: tuple[float, float], r: float, occ: config.Occluder) -> float:
    """How far (m) a disc of radius ``r`` at ``q`` reaches into ``occ``'s footprint (<= 0: it does not)."""
    dx, dy = q[0] - occ.position_m[0], q[1] - occ.position_m[1]
    if occ.kind == "pillar":
        return occ.radius_m + r - math.hypot(dx, dy)
    c, s = math.cos(math.radians(occ.yaw_deg)), math.sin(math.radians(occ.yaw_deg))
    lx, ly = abs(dx * c + dy * s), abs(-dx * s + dy * c)
    ox, oy = max(lx - occ.size_m[0] / 2.0, 0.0), max(ly - occ.size_m[1] / 2.0, 0.0)
    return r - math.hypot(ox, oy)


def _outside_room(points, room: config.Room, margin: float = 0.0) -> float:
    """How far (m) the worst of ``points`` (each with clearance ``margin``) lies beyond the room's walls."""
    return max(max(room.x_min_m + margin - x, x - (room.x_max_m - margin),
                   room.y_min_m + margin - y, y - (room.y_max_m - margin)) for x, y in points)


def _bounds_text(room: config.Room) -> str:
    return f"x in [{room.x_min_m}, {room.x_max_m}] m, y in [{room.y_min_m}, {room.y_max_m}] m"


def _check_occluders(sc: config.IndoorScenario, where: str) -> None:
    room = sc.room
    for j, occ in enumerate(sc.occluder):
        if occ.kind == "pillar":
            far = _outside_room([tuple(occ.position_m)], room, occ.radius_m)
        else:
            far = _outside_room(_box_corners(occ), room)
        if far > TOLERANCE_M:
            raise InputError(where, f"occluder[{j}].position_m",
                             f"occluder {_occluder_name(occ, j)!r} at {list(occ.position_m)} reaches {far:.3f} m "
                             f"outside the room ({_bounds_text(room)})")


def _check_person_in_room(sc: config.IndoorScenario, i: int, where: str) -> None:
    person, room = sc.person[i], sc.room
    r = person_radius_m(person)
    name, q = start_field(person)
    field = f"person[{i}].trajectory.{name}"
    if _outside_room([q], room) > 0:
        raise InputError(where, field, f"person {person.id!r} starts at {list(q)} m, outside the room "
                                       f"({_bounds_text(room)})")
    if _outside_room([q], room, r) > TOLERANCE_M:
        raise InputError(where, field, f"person {person.id!r} starts at {list(q)} m with its body (radius {r} m) "
                                       f"inside a wall of the room ({_bounds_text(room)})")
    traj = person.trajectory
    if isinstance(traj, config.Waypoints):
        for k, pt in enumerate(traj.points_m):
            if _outside_room([tuple(pt)], room) > 0:
                raise InputError(where, f"person[{i}].trajectory.points_m[{k}]",
                                 f"waypoint {list(pt)} m of person {person.id!r} is outside the room "
                                 f"({_bounds_text(room)})")
    if isinstance(traj, config.RandomWalk) and traj.bounds_m is not None:
        (x0, x1), (y0, y1) = traj.bounds_m
        if _outside_room([(x0, y0), (x1, y1)], room) > TOLERANCE_M:
            raise InputError(where, f"person[{i}].trajectory.bounds_m",
                             f"the walk's bounds {[list(b) for b in traj.bounds_m]} leave the room "
                             f"({_bounds_text(room)})")


def _check_person_clear(sc: config.IndoorScenario, i: int, where: str) -> None:
    person = sc.person[i]
    r = person_radius_m(person)
    name, q = start_field(person)
    field = f"person[{i}].trajectory.{name}"
    for j, occ in enumerate(sc.occluder):
        depth = _disc_overlaps_occluder(q, r, occ)
        if depth > TOLERANCE_M:
            raise InputError(where, field, f"person {person.id!r} starts at {list(q)} m inside occluder "
                                           f"{_occluder_name(occ, j)!r} ({occ.kind} at {list(occ.position_m)} m; "
                                           f"the body, radius {r} m, reaches {depth:.3f} m into it)")
    for k in range(i):
        other = sc.person[k]
        _, q2 = start_field(other)
        gap = math.hypot(q[0] - q2[0], q[1] - q2[1])
        need = r + person_radius_m(other)
        if need - gap > TOLERANCE_M:
            raise InputError(where, field, f"persons {other.id!r} and {person.id!r} start {gap:.3f} m apart, "
                                           f"inside each other (their bodies need {need:.3f} m)")


def _check_rig_in_room(sc: config.IndoorScenario, rig, where: str) -> None:
    if sc.platform is not None:  # a moving rig's sensors are checked along its path (sim.indoor.platform)
        return
    specs = (*rig.ir_sensor, *rig.camera, *rig.radar)
    if not specs:
        return
    world = rig.pose.apply([s.position_m for s in specs])
    for spec, w in zip(specs, world):
        if _outside_room([(float(w[0]), float(w[1]))], sc.room) > TOLERANCE_M:
            raise InputError(where, "room", f"sensor {spec.name!r} of rig {rig.name!r} stands at "
                                            f"({w[0]:.3f}, {w[1]:.3f}) m, outside the room ({_bounds_text(sc.room)})")


def _check_people_off_the_rig(sc: config.IndoorScenario, rig, where: str) -> None:
    if sc.platform is not None:
        x0, y0 = sc.platform.points_m[0]
        mounts = [("the robot platform", (x0, y0), sc.platform.radius_m)]
    else:
        specs = (*rig.ir_sensor, *rig.camera, *rig.radar)
        world = rig.pose.apply([s.position_m for s in specs]) if specs else []
        mounts = [(f"sensor {s.name!r}", (float(w[0]), float(w[1])), 0.0) for s, w in zip(specs, world)]
    for i, person in enumerate(sc.person):
        r = person_radius_m(person)
        name, q = start_field(person)
        for what, m, radius in mounts:
            gap = math.hypot(q[0] - m[0], q[1] - m[1])
            if r + radius - gap > TOLERANCE_M:
                raise InputError(where, f"person[{i}].trajectory.{name}",
                                 f"person {person.id!r} starts at {list(q)} m on top of {what} at "
                                 f"({m[0]:.3f}, {m[1]:.3f}) m (the body, radius {r} m, holds it)")


def check_layout(sc: config.IndoorScenario, where: str, rig=None) -> None:
    """An :class:`InputError` for the first impossible start layout of ``sc`` (see the module docstring);
    ``rig`` (a :class:`sensors.Rig`) adds the check that nobody stands on a sensor or the platform."""
    _check_occluders(sc, where)
    for i in range(len(sc.person)):
        _check_person_in_room(sc, i, where)
    for i in range(len(sc.person)):
        _check_person_clear(sc, i, where)
    if rig is not None:
        _check_rig_in_room(sc, rig, where)
        _check_people_off_the_rig(sc, rig, where)
