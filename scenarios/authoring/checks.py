"""Warnings for the likely mistakes of an indoor scenario, found before anything is rendered.

:func:`indoor_warnings` looks at the people's tracks (:mod:`scenarios.authoring.bodies`) and the
cameras' visibility timelines (:mod:`scenarios.authoring.visibility`):

* the description promises an occlusion of the target (:func:`expected_occlusion`: ``"full"`` for
  "full(y)", "complete(ly)", "entire(ly)", "total(ly)", "hidden by"; ``"partial"`` for "partial" or any
  mention of occlusion, hiding or crossing in front; ``"none"`` for "no occlusion", "unobstructed", "none
  occludes") that no camera shows, or a full occlusion where it promises none;
* the target is not fully visible (visible fraction below
  :data:`~scenarios.authoring.visibility.PARTIAL_OCCLUSION_BELOW`) in a camera's first frame, where
  trackers take their initial box;
* a person's body (centre line +- half the shoulder width) crosses a wall of the room;
* a person walks through an occluder, or two people through each other (centre lines closer than
  :data:`COLLISION_FRACTION` of the sum of their half torso depths; a body closer to an
  occluder's footprint than half its torso depth).

The target is the person with id ``"target"``, else the first person.
"""

from __future__ import annotations

import re

import numpy as np

from scenarios.authoring.bodies import PersonTrack, occluder_distance
from scenarios.authoring.visibility import FULL_OCCLUSION_BELOW, PARTIAL_OCCLUSION_BELOW, CameraTimeline
from sim.indoor.config import IndoorScenario

TARGET_ID = "target"
"""The id of the person trackers follow (the shipped scenarios' convention)."""
COLLISION_FRACTION = 0.8
"""Two bodies collide when their centre lines are closer than this share of the sum of their half torso depths (m)."""

_NONE = re.compile(r"\bno occlusion|\bunobstructed|\bnone occludes|\bnot occluded|\bwithout occlusion", re.I)
_FULL = re.compile(r"\bfull(y)?\b|\bcomplete(ly)?\b|\bentire(ly)?\b|\btotal(ly)?\b|\bhidden by\b", re.I)
_PARTIAL = re.compile(r"partial|occlu|\bhid(e|es|den|ing)\b|\bin front of\b|\bbehind\b", re.I)


def target_id(scenario: IndoorScenario) -> str | None:
    """The target's id: ``"target"`` when a person has it, else the first person's (``None``: nobody)."""
    ids = [p.id for p in scenario.person]
    return TARGET_ID if TARGET_ID in ids else (ids[0] if ids else None)


def expected_occlusion(description: str) -> str | None:
    """What occlusion of the target ``description`` promises: ``"none"``, ``"full"``, ``"partial"`` or ``None``."""
    if _NONE.search(description):
        return "none"
    if _FULL.search(description):
        return "full"
    if _PARTIAL.search(description):
        return "partial"
    return None


def _fmt(intervals) -> str:
    return ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in intervals)


def occlusion_warnings(scenario: IndoorScenario, timelines: list[CameraTimeline]) -> list[str]:
    """The description's promised occlusion against the cameras' timelines, and the target's first frame."""
    tid = target_id(scenario)
    if tid is None or not timelines:
        return []
    out = []
    promise = expected_occlusion(scenario.scenario.description)
    worst = min(float(np.min(np.where(tl.in_view[tid], tl.fraction[tid], 1.0))) for tl in timelines)
    full = {tl.camera: tl.intervals(tid, "full") for tl in timelines}
    if promise == "full" and worst >= FULL_OCCLUSION_BELOW:
        out.append(f"the description promises a full occlusion, but {tid!r} is never fully occluded: at least "
                   f"{worst:.0%} of it stays visible (full = below {FULL_OCCLUSION_BELOW:.0%}); move the occluder "
                   "nearer its line of sight, make it wider (people walking along x are seen side-on: their "
                   "torso_depth_m sets their width), or make it stand longer")
    elif promise == "partial" and worst >= PARTIAL_OCCLUSION_BELOW:
        out.append(f"the description mentions an occlusion, but {tid!r} is never occluded (at least {worst:.0%} visible)")
    elif promise == "none" and any(full.values()):
        cams = "; ".join(f"{c}: {_fmt(iv)}" for c, iv in full.items() if iv)
        out.append(f"the description promises no occlusion, but {tid!r} is fully occluded ({cams})")
    for tl in timelines:
        f0, v0 = float(tl.fraction[tid][0]), bool(tl.in_view[tid][0])
        if not v0:
            out.append(f"{tid!r} is not in camera {tl.camera!r}'s view in the first frame (t = 0 s): trackers "
                       "start there")
        elif f0 < PARTIAL_OCCLUSION_BELOW:
            out.append(f"{tid!r} is only {f0:.0%} visible in camera {tl.camera!r}'s first frame (t = 0 s): a "
                       "tracker started there gets a partial box")
        if not tl.in_view[tid].any():
            out.append(f"{tid!r} is never in camera {tl.camera!r}'s view")
    return out


def room_warnings(scenario: IndoorScenario, tracks: list[PersonTrack]) -> list[str]:
    """People whose body crosses a wall of the room (first time, which wall)."""
    room = scenario.room
    if not room.walls:
        return []
    out = []
    for tr in tracks:
        r = tr.radius_m
        x, y = tr.xy[:, 0], tr.xy[:, 1]
        sides = (("x_min_m", x - r < room.x_min_m), ("x_max_m", x + r > room.x_max_m),
                 ("y_min_m", y - r < room.y_min_m), ("y_max_m", y + r > room.y_max_m))
        hits = [(int(np.argmax(m)), name) for name, m in sides if m.any()]
        if hits:
            k, name = min(hits)
            out.append(f"person {tr.id!r} leaves the room through the {name} wall at t = {tr.t[k]:.2f} s "
                       f"(at x = {x[k]:.2f}, y = {y[k]:.2f} m; its body reaches {r:.2f} m from its centre line)")
    return out


def _collisions(scenario: IndoorScenario, tracks: list[PersonTrack]) -> list[str]:
    """People who walk through an occluder or through each other (first time)."""
    out = []
    for tr in tracks:
        half = tr.person.torso_depth_m / 2
        for o in scenario.occluder:
            d = np.array([occluder_distance(o, p) for p in tr.xy])
            if (d < half).any():
                k = int(np.argmax(d < half))
                out.append(f"person {tr.id!r} walks through occluder {o.id or o.kind!r} at t = {tr.t[k]:.2f} s")
    for i, a in enumerate(tracks):
        for b in tracks[i + 1:]:
            lim = COLLISION_FRACTION * (a.person.torso_depth_m + b.person.torso_depth_m) / 2
            close = np.hypot(*(a.xy - b.xy).T) < lim
            if close.any():
                k = int(np.argmax(close))
                out.append(f"persons {a.id!r} and {b.id!r} walk through each other at t = {a.t[k]:.2f} s")
    return out


def indoor_warnings(scenario: IndoorScenario, tracks: list[PersonTrack], timelines: list[CameraTimeline]) -> list[str]:
    """Every warning of the module docstring, in that order (empty: nothing suspicious)."""
    return [*occlusion_warnings(scenario, timelines), *room_warnings(scenario, tracks), *_collisions(scenario, tracks)]
