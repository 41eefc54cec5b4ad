"""The preview of a highway scenario: the traffic of its first frame from above and as the camera sees it.

:func:`highway_preview` places the traffic as ``generate`` does (:class:`sim.highway.source.HighwaySource`
with the same seed, nothing rendered) and draws

* the plan (world frame: x along the road to the right, y to the left, m): lane markings, the ego, every
  vehicle as its footprint coloured by its class and outlined by its fate under the detection rule of
  :mod:`sim.highway.detection_rule` (solid black = detection; dashed = hidden, cut by the image border,
  too small or out of view), with a dot when it returns to the radar; the radar's beam and the camera's
  horizontal field of view out to their ranges;
* a sketch of the camera image: every vehicle's box, detections solid, the others dashed with the reason.

Its summary lists, per frame, every vehicle's class, lane, range (m), visible and in-image fractions,
rule outcome and radar return. Warnings: a staged set-up that did not come about, a frame without any
detection, ``missing_returns`` with fewer camera detections to drop returns from.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenarios.authoring.preview import Preview, _figure, _footer, _pixel_map, save_png_atomically

CLASS_COLORS = {"car": "#1f77b4", "van": "#2ca02c", "truck": "#d62728", "bus": "#ff7f0e"}
LANE_WIDTH_M = 4.0
"""highway-env's lane width (m); lane ``i``'s centre is at world y = -4 i."""


def _frames(path: Path, seed: int | None):
    """``(scenario, rig, [(t, ego_pose, truths with image and radar truth)])`` of every frame of one episode,
    the traffic of ``generate`` at the same seed. The radar truth is that of :class:`sim.highway.source.HighwaySource`
    (range and azimuth of the nearest footprint point, returns when the scene lets it, in the beam and in range),
    computed without building the radar's profile model (which costs more than the whole preview)."""
    import dataclasses

    from sensors.records import RadarTruth
    from sim.highway.camera import ForwardCamera, nearest_point_distance
    from sim.highway.config import load_scenario
    from sim.highway.ego import MIN_RANGE_M
    from sim.highway.traffic import HighwayTraffic
    from sim.physics.radar import RadarParams

    sc = load_scenario(path)
    traffic = HighwayTraffic(sc)
    rig = traffic.reset(seed=sc.scenario.seed if seed is None else int(seed))
    cam = ForwardCamera(rig.camera[0])
    radar = rig.radar[0]
    params = RadarParams.from_dict(dict(radar.params), "rig.radar[0].params")
    frames = []
    while (truths := traffic.step()) is not None:
        ego = traffic.ego_pose
        obs = cam.observe(truths, ego)
        if obs:
            pos = np.asarray(radar.position_m, dtype=float)
            rng, nearest = nearest_point_distance(obs, ego.apply(pos), return_points=True)
            rel = ego.inverse().apply(nearest) - pos
            az = np.arctan2(rel[:, 0], rel[:, 1]) - math.radians(radar.yaw_deg)
            ok = ((np.abs(az) <= math.radians(params.azimuth_fov_deg) / 2) & (rng > MIN_RANGE_M)
                  & (rng <= params.max_range_m))
            obs = [dataclasses.replace(g, radar=RadarTruth(range_m=float(r), azimuth_rad=float(a),
                                                           returns=bool(k and (g.radar is None or g.radar.returns))))
                   for g, r, a, k in zip(obs, rng, az, ok)]
        frames.append((traffic.t, ego, obs))
    return sc, rig, frames


def _vehicle_rows(truths, ego) -> list[dict]:
    from sim.highway.detection_rule import rejection

    rows = []
    for g in truths:
        im, rd = g.image, g.radar
        rows.append({"id": g.object_id, "class": g.cls, "lane": g.lane, "staged": g.staged or "",
                     "x_m": round(g.position_m[0], 2), "y_m": round(g.position_m[1], 2),
                     "range_m": None if rd is None or rd.range_m is None else round(float(rd.range_m), 2),
                     "visible_fraction": None if im is None else round(im.visible(0.0), 3),
                     "in_image_fraction": None if im is None or im.in_image_fraction is None
                     else round(float(im.in_image_fraction), 3),
                     "box_xyxy": None if im is None or im.box_xyxy is None else [round(v, 1) for v in im.box_xyxy],
                     "not_detected_because": rejection(im), "radar_return": bool(rd is not None and rd.returns)})
    return rows


def _draw_plan(ax, sc, rig, truths, ego, rows) -> None:
    from matplotlib.patches import Polygon

    ex = ego.position_m[0]
    lanes = sc.road.lanes
    xs = [g.position_m[0] for g in truths]
    x0, x1 = min([ex - 25.0, *xs]) - 6.0, max([ex + sc.traffic.ahead_m[1], *xs]) + 10.0
    for k in range(lanes + 1):
        y = LANE_WIDTH_M / 2 - k * LANE_WIDTH_M
        ax.plot([x0, x1], [y, y], color="k", lw=1.5 if k in (0, lanes) else 0.6, ls="-" if k in (0, lanes) else "--")
    for spec, col, reach, fov in ((rig.camera[0], "#1f77b4", rig.camera[0].max_range_m, rig.camera[0].hfov_deg),
                                  (rig.radar[0], "#9467bd", float(rig.radar[0].params.get("max_range_m", 150.0)),
                                   float(rig.radar[0].params.get("azimuth_fov_deg", 60.0)))):
        p = ego.apply(np.asarray(spec.position_m, dtype=float).reshape(1, 3))[0]
        yaw = ego.yaw_rad + math.pi / 2 + math.radians(getattr(spec, "yaw_deg", 0.0))
        a = np.linspace(yaw - math.radians(fov) / 2, yaw + math.radians(fov) / 2, 30)
        pts = np.r_[[p[:2]], np.c_[p[0] + reach * np.cos(a), p[1] + reach * np.sin(a)]]
        ax.add_patch(Polygon(pts, closed=True, fc=col, alpha=0.08, lw=1.2, ec=col))
    ego_fp = _footprint(ego.position_m, ego.yaw_rad + math.pi / 2, (4.5, 1.8))
    ax.add_patch(Polygon(ego_fp, closed=True, color="black", zorder=4))
    ax.annotate("ego", ego.position_m[:2], xytext=(-6, 6), textcoords="offset points", fontsize=7)
    for g, r in zip(truths, rows):
        det = r["not_detected_because"] is None
        fp = _footprint(g.position_m, g.heading_rad, g.size_m[:2])
        ax.add_patch(Polygon(fp, closed=True, fc=CLASS_COLORS.get(g.cls, "grey"), ec="black", lw=1.6 if det else 0.8,
                             ls="-" if det else "--", zorder=5))
        if r["radar_return"]:
            ax.plot(g.position_m[0], g.position_m[1], "o", color="#9467bd", ms=3, zorder=6)
        label = g.object_id + ("" if det else f" ({r['not_detected_because']})")
        ax.annotate(label, g.position_m[:2], xytext=(0, 7), textcoords="offset points", fontsize=5.5, ha="center",
                    zorder=7)
    ax.set_xlim(x0, x1)
    ax.set_ylim(LANE_WIDTH_M / 2 - lanes * LANE_WIDTH_M - 3.0, LANE_WIDTH_M / 2 + 3.0)
    ax.set_xlabel("x along the road (m)")
    ax.set_ylabel("y (m, left)")
    ax.set_title("plan, first frame: solid outline = detection, dashed = not (why); dot = radar return; "
                 "camera field of view blue, radar beam purple", fontsize=7)


def _footprint(position, heading, size) -> np.ndarray:
    """``(4, 2)`` world corners of a footprint of ``size`` (length, width, m) at ``position`` along ``heading`` (rad)."""
    L, W = size[0] / 2, size[1] / 2
    c, s = math.cos(heading), math.sin(heading)
    local = np.array([(L, W), (-L, W), (-L, -W), (L, -W)])
    return np.c_[position[0] + c * local[:, 0] - s * local[:, 1], position[1] + s * local[:, 0] + c * local[:, 1]]


def _draw_image(ax, rig, rows) -> None:
    from matplotlib.patches import Rectangle

    cam = rig.camera[0]
    ax.add_patch(Rectangle((0, 0), cam.width, cam.height, fill=False, lw=1.5, ec="black"))
    for r in rows:
        if r["box_xyxy"] is None:
            continue
        x0, y0, x1, y1 = r["box_xyxy"]
        det = r["not_detected_because"] is None
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=CLASS_COLORS.get(r["class"], "grey"),
                               lw=1.6 if det else 0.8, ls="-" if det else "--"))
        ax.annotate(r["id"] if det else f"{r['id']} ({r['not_detected_because']})", (x0, y0), fontsize=5.5,
                    xytext=(1, -2), textcoords="offset points")
    ax.set_xlim(-20, cam.width + 20)
    ax.set_ylim(cam.height + 20, -20)
    ax.set_aspect("equal")
    ax.set_title(f"camera {cam.name!r} ({cam.width}x{cam.height} px): boxes of the first frame", fontsize=7)


def highway_warnings(sc, frames_rows: list[list[dict]]) -> list[str]:
    out = []
    staged = sc.traffic.staged
    if staged != "none" and not any(r["staged"] for rows in frames_rows for r in rows):
        out.append(f"traffic.staged = {staged!r}, but no vehicle took a staged role (no room for it at this seed?)")
    for k, rows in enumerate(frames_rows):
        n_det = sum(r["not_detected_because"] is None for r in rows)
        if n_det == 0:
            out.append(f"frame {k}: no vehicle is a detection (nothing for the association to do)")
        elif sc.radar.missing_returns > n_det:
            out.append(f"frame {k}: radar.missing_returns = {sc.radar.missing_returns} but only {n_det} detections")
    return out


def highway_preview(path: Path, out: Path, seed: int | None = None) -> Preview:
    """The highway preview of ``path`` into ``out`` (see the module docstring)."""
    sc, rig, frames = _frames(path, seed)
    frames_rows = [_vehicle_rows(truths, ego) for _, ego, truths in frames]
    warnings = highway_warnings(sc, frames_rows)
    foot = 0.35 + 0.13 * len(warnings)
    fig = _figure((13, 5.2 + foot))
    bottom = foot / fig.get_size_inches()[1]
    gs = fig.add_gridspec(1, 2, width_ratios=[1.7, 1.0], left=0.05, right=0.98, top=0.86, bottom=bottom + 0.08,
                          wspace=0.12)
    ax_plan = fig.add_subplot(gs[0, 0])
    t0, ego0, truths0 = frames[0]
    _draw_plan(ax_plan, sc, rig, truths0, ego0, frames_rows[0])
    _draw_image(fig.add_subplot(gs[0, 1]), rig, frames_rows[0])
    fig.suptitle(f"{sc.scenario.name}: {sc.road.lanes} lanes, {len(frames)} frames {sc.traffic.frame_interval_s:g} s "
                 f"apart, staged {sc.traffic.staged!r}\n{sc.scenario.description}", fontsize=9)
    _footer(fig, warnings, bottom + 0.02)
    save_png_atomically(fig, out)  # draws the figure once, at DPI: the plan's transform is then the PNG's
    plan_px = _pixel_map(fig, ax_plan)
    summary = {"kind": "highway", "scenario": sc.scenario.name, "out": str(out), "warnings": warnings,
               "frames": [{"frame": k, "t": round(float(t), 3), "vehicles": rows,
                           "detections": sum(r["not_detected_because"] is None for r in rows),
                           "radar_returns": sum(r["radar_return"] for r in rows)}
                          for k, ((t, _, _), rows) in enumerate(zip(frames, frames_rows))]}
    return Preview("highway", sc.scenario.name, out, warnings, summary, plan_px)
