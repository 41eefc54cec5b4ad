"""Drawing an indoor scenario's preview with matplotlib: the top-down plan and the visibility timelines.

:func:`draw_plan` -- world frame seen from above (x right, y up the page = forward, m): the room's walls,
the occluders (filled in their own colour, labelled), every person's path in their shirt colour with a
tick and a time label every :data:`TICK_S`, the rig (or the platform's path) with each IR sensor's beam
(its width, out to its maximum range) and each camera's horizontal field of view (out to its maximum
range), at t = 0.

:func:`draw_timeline` -- one camera: every person's visible fraction against time, the target's full
occlusions shaded red, its partial ones orange and its time out of view grey, the two thresholds dashed.
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.authoring.bodies import PersonTrack, occluder_footprint_points
from scenarios.authoring.visibility import FULL_OCCLUSION_BELOW, PARTIAL_OCCLUSION_BELOW, CameraTimeline
from sensors.records import Pose
from sensors.rig import Rig
from sim.indoor.config import IndoorScenario

TICK_S = 1.0
"""Time between the ticks on a path (s)."""
FULL_COLOR, PARTIAL_COLOR, OUT_COLOR = "#d62728", "#ff7f0e", "#7f7f7f"


def _wedge(ax, origin, yaw, half_width, reach, **kw) -> None:
    """A filled sector from ``origin`` (x, y) around direction ``yaw`` (rad, 0 = +x), m."""
    from matplotlib.patches import Polygon

    a = np.linspace(yaw - half_width, yaw + half_width, 24)
    pts = np.r_[[origin], np.c_[origin[0] + reach * np.cos(a), origin[1] + reach * np.sin(a)]]
    ax.add_patch(Polygon(pts, closed=True, **kw))


def _sensor_world(rig_pose: Pose, position_rig, yaw_rig_rad: float):
    """World (x, y) and heading (rad, 0 = +x) of a sensor at ``position_rig`` looking along rig +y turned by ``yaw``."""
    p = rig_pose.apply(np.asarray(position_rig, dtype=float).reshape(1, 3))[0]
    d = rig_pose.matrix[:3, :3] @ np.array([-math.sin(yaw_rig_rad), math.cos(yaw_rig_rad), 0.0])
    return p[:2], math.atan2(d[1], d[0])


def draw_rig(ax, rig: Rig, rig_pose: Pose, room_reach: float) -> None:
    """IR beams and camera fields of view of ``rig`` at ``rig_pose`` (rig -> world)."""
    for s in rig.ir_sensor:
        xy, yaw = _sensor_world(rig_pose, s.position_m, s.yaw_rad)
        _wedge(ax, xy, yaw, math.radians(rig.ir_model.beam_width_deg) / 2, rig.ir_model.max_range_m,
               color="#9467bd", alpha=0.35, lw=0, zorder=2)
        ax.plot(*xy, marker="s", ms=3, color="#9467bd", zorder=5)
    for c in rig.camera:
        xy, yaw = _sensor_world(rig_pose, c.position_m, math.radians(c.yaw_deg))
        _wedge(ax, xy, yaw, math.radians(c.hfov_deg) / 2, min(c.max_range_m, room_reach), color="#1f77b4",
               alpha=0.10, lw=0.8, ec="#1f77b4", zorder=1)
        ax.plot(*xy, marker="^", ms=6, color="#1f77b4", zorder=5)
        ax.annotate(c.name, xy, xytext=(4, -10), textcoords="offset points", fontsize=7, color="#1f77b4")


def draw_plan(ax, scenario: IndoorScenario, rig: Rig, tracks: list[PersonTrack], rig_path=None, rig_pose0=None) -> None:
    """The top-down plan (see the module docstring); ``rig_path`` (T, 2) m is the platform's, ``rig_pose0`` the
    rig's pose at t = 0."""
    from matplotlib.patches import Circle, Polygon, Rectangle

    room = scenario.room
    ax.add_patch(Rectangle((room.x_min_m, room.y_min_m), room.x_max_m - room.x_min_m, room.y_max_m - room.y_min_m,
                           fill=False, lw=2.5 if room.walls else 0.8, ec="black", ls="-" if room.walls else ":",
                           zorder=3))
    for o in scenario.occluder:
        col = tuple(o.color)
        if o.kind == "pillar":
            ax.add_patch(Circle(o.position_m, o.radius_m, color=col, zorder=4))
        else:
            ax.add_patch(Polygon(occluder_footprint_points(o), closed=True, color=col, zorder=4))
        ax.annotate(o.id or o.kind, o.position_m, xytext=(0, 6), textcoords="offset points", fontsize=6,
                    ha="center", zorder=6)
    reach = math.hypot(room.x_max_m - room.x_min_m, room.y_max_m - room.y_min_m)
    draw_rig(ax, rig, rig_pose0 if rig_pose0 is not None else rig.pose, reach)
    if rig_path is not None:
        ax.plot(rig_path[:, 0], rig_path[:, 1], "k--", lw=1, zorder=5, label="platform")
    for tr in tracks:
        col = tuple(tr.person.shirt_color)
        ax.plot(tr.xy[:, 0], tr.xy[:, 1], "-", color="k", lw=2.4, alpha=0.35, zorder=6)  # keeps light shirts visible
        ax.plot(tr.xy[:, 0], tr.xy[:, 1], "-", color=col, lw=1.6, zorder=6)
        ax.plot(*tr.xy[0], "o", color=col, ms=5, zorder=7)
        ax.annotate(tr.id, tr.xy[0], xytext=(4, 4), textcoords="offset points", fontsize=7, color=col, zorder=8,
                    fontweight="bold")
        dt = float(tr.t[1] - tr.t[0]) if len(tr.t) > 1 else 1.0
        every = max(1, int(round(TICK_S / dt)))
        for k in range(every, len(tr.t), every):
            ax.plot(*tr.xy[k], "|", color=col, ms=6, zorder=7)
            if (k // every) % 2 == 0 or len(tr.t) // every <= 6:
                ax.annotate(f"{tr.t[k]:.0f}s", tr.xy[k], xytext=(3, -8), textcoords="offset points", fontsize=5.5,
                            color=col, zorder=8)
    pad = 0.3
    ax.set_xlim(room.x_min_m - pad, room.x_max_m + pad)
    ax.set_ylim(room.y_min_m - pad, room.y_max_m + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, right)")
    ax.set_ylabel("y (m, forward)")
    ax.grid(True, lw=0.3, alpha=0.5)


def draw_timeline(ax, tl: CameraTimeline, tracks: list[PersonTrack], tid: str | None, lighting=()) -> None:
    """One camera's visibility timeline (see the module docstring); ``lighting``: the camera's lighting events
    (``params.lighting`` tables), each marked where it starts with its gain."""
    colors = {tr.id: tuple(tr.person.shirt_color) for tr in tracks}
    for ev in lighting or ():
        t0 = float(ev.get("t_s", 0.0))
        ax.axvline(t0, color="#8c564b", ls="--", lw=0.8)
        ax.annotate(f"light x{float(ev.get('gain', 1.0)):g}", (t0, 0.5), xytext=(2, 0), textcoords="offset points",
                    fontsize=6, color="#8c564b", rotation=90, va="center")
    if tid is not None:
        for level, col, alpha in (("full", FULL_COLOR, 0.30), ("partial", PARTIAL_COLOR, 0.15),
                                  ("out_of_view", OUT_COLOR, 0.25)):
            for a, b in tl.intervals(tid, level):
                ax.axvspan(a, b, color=col, alpha=alpha, lw=0)
    for pid, f in tl.fraction.items():
        shown = np.where(tl.in_view[pid], f, np.nan)
        ax.plot(tl.t, shown, color=colors.get(pid, "k"), lw=2.2 if pid == tid else 1.0, label=pid)
    for y in (FULL_OCCLUSION_BELOW, PARTIAL_OCCLUSION_BELOW):
        ax.axhline(y, color="k", ls=":", lw=0.6)
    ax.set_ylim(-0.03, 1.05)
    ax.set_xlim(0, float(tl.t[-1]) + (float(tl.t[1] - tl.t[0]) if len(tl.t) > 1 else 0.0))
    ax.set_ylabel("visible fraction")
    ax.set_title(f"camera {tl.camera!r}: visible fraction ({tl.size_px[0]}x{tl.size_px[1]} px geometric pass)",
                 fontsize=8)
    from matplotlib.patches import Patch

    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(color=FULL_COLOR, alpha=0.3, label=f"{tid} fully occluded"),
                Patch(color=PARTIAL_COLOR, alpha=0.15, label="partly"), Patch(color=OUT_COLOR, alpha=0.25, label="out of view")]
    ax.legend(handles=handles, fontsize=6, loc="lower left", ncol=4)
    ax.grid(True, lw=0.3, alpha=0.5)


MARKERS = "o^sDv<>pP*"


def draw_ir(ax, hits, scenario: IndoorScenario, tracks: list[PersonTrack]) -> None:
    """Every IR beam axis's range against time, each point coloured by what it meets (person: shirt colour,
    occluder: its colour, wall: grey), one marker per sensor; gaps = nothing within the maximum range."""
    colors = {tr.id: tuple(tr.person.shirt_color) for tr in tracks}
    colors.update({(o.id or f"occluder{k}"): tuple(o.color) for k, o in enumerate(scenario.occluder)})
    colors["wall"] = (0.7, 0.7, 0.7)
    for i, name in enumerate(hits.sensors):
        r, what = hits.range_m[i], hits.what[i]
        ax.plot(hits.t, r, "-", color="k", lw=0.4, alpha=0.5)
        ok = np.isfinite(r)
        ax.scatter(hits.t[ok], r[ok], s=7, marker=MARKERS[i % len(MARKERS)],
                   c=[colors.get(w, (0, 0, 0)) for w in what[ok]], label=name, linewidths=0)
    ax.set_ylabel("range on the beam axis (m)")
    ax.set_title("IR beams (axis only): range to what each meets; colour = what (person's shirt, wall grey)",
                 fontsize=8)
    ax.legend(fontsize=6, loc="upper right", ncol=5, markerscale=1.5)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_xlim(0, float(hits.t[-1]) if len(hits.t) else 1.0)
