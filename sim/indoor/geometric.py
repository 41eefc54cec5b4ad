"""The engine-free model of a section 2.4 walk: a 2-D analytic ray caster in front of the one Sharp model.

Where the PyBullet array (:mod:`sim.indoor.ir`) casts the rays of
:func:`sim.physics.sharp_ir.beam_pattern` into a 3-D scene, this module casts
the same rays in the array's horizontal plane against two analytic shapes:

* the **body**, an ellipse of semi-axes ``torso_depth_m / 2`` along the
  walking direction and ``shoulder_width_m / 2`` across it (a vertical
  elliptic cylinder: no head, legs or arms), its centre moving along
  :func:`sim.indoor.walks.waypoints` at ``speed_mps`` after
  :data:`sim.indoor.walks.START_DELAY_S`;
* the **back wall**, the line ``y = wall_m`` (rig frame), if the walk has one.

Everything after the hit distances -- spot centroid, voltage, noise, spurious
readings, ADC, Eq. (1), the multiplexed read-out times -- is
:mod:`sim.physics.sharp_ir`, called as the PyBullet array calls it: one
:func:`~sim.physics.sharp_ir.sensor_readout` per tick, in tick order, on the
walk's ``default_rng(seed)``, so the two simulators draw the same noise for the
same seed and differ only in where the rays hit.

2-D reduction: a ray of unit direction ``d = (dx, dy, dz)`` (sensor frame) runs
horizontally along ``u = (dx, dy) / h`` with ``h = |(dx, dy)|``. Against
vertical surfaces it hits where its horizontal projection does, at horizontal
distance ``s``, i.e. ``s / h`` along the ray: it reaches the surface within
``max_ray_length_m`` iff ``s <= h * max_ray_length_m``, and its hit distance
along the beam axis is ``s * (u . axis)``, as in the 3-D caster. Rays that hit
nothing contribute nothing. The floor is out of reach (a ray 1.75 deg below
the axis from 0.75 m meets it ~25 m away, beyond the 12 m rays).

Frames: the walk, the sensors and the ground truth are all in the rig frame
(x right, y forward, m); each sensor's yaw turns its rays.
"""

from __future__ import annotations

import math

import numpy as np

from sensors.rig import Rig
from sim.indoor.walks import START_DELAY_S, WalkParams, WalkRun, scenario_duration_s, waypoints
from sim.physics.sharp_ir import beam_pattern, mux_offsets_s, sensor_readout, spot


def array_rays(rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rig's beams in its horizontal plane: ``(origins (S, 2) m, directions (S, R, 2) unit,
    reach (R,) = h, axial (S, R) = u . axis)`` (see the module docstring)."""
    pattern = beam_pattern(rig.ir_model)                                  # (R, 3) sensor frame
    reach = np.hypot(pattern[:, 0], pattern[:, 1])
    origins, dirs, axial = [], [], []
    for spec in rig.ir_sensor:
        rot = np.asarray(spec.pose.rotation)                              # sensor -> rig, a yaw
        d = (pattern @ rot.T)[:, :2] / reach[:, None]
        origins.append(spec.position_m[:2])
        dirs.append(d)
        axial.append(d @ rot[:2, 1])
    n, r = len(origins), len(reach)
    return (np.asarray(origins, dtype=float).reshape(n, 2), np.asarray(dirs, dtype=float).reshape(n, r, 2),
            reach, np.asarray(axial, dtype=float).reshape(n, r))


def body_path(p: WalkParams, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(centre (T, 2) m, heading (T,) rad)`` of the body at ``times_s``: standing at the first
    waypoint until ``START_DELAY_S``, then along the polyline at ``speed_mps``, then standing at its end."""
    pts = waypoints(p)
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    dist = np.clip((np.asarray(times_s, dtype=float) - START_DELAY_S) * p.speed_mps, 0.0, cum[-1])
    k = np.clip(np.searchsorted(cum, dist, side="right") - 1, 0, len(seg) - 1)
    frac = (dist - cum[k]) / seg_len[k]
    return pts[k] + seg[k] * frac[:, None], np.arctan2(seg[k, 1], seg[k, 0])


def ellipse_hits(origins, dirs, centre, heading, semi_axes) -> np.ndarray:
    """``(T, S, R)`` distance (m) along each horizontal ray to where it enters the ellipse, ``inf`` if it misses.

    ``origins`` (S, 2) m, ``dirs`` (S, R, 2) unit; the ellipse per tick: ``centre`` (T, 2) m,
    ``heading`` (T,) rad (its first semi-axis lies along it), ``semi_axes`` (along, across) m.
    Solved in the body frame scaled to the unit circle, all ticks x sensors x rays at once."""
    a_along, a_across = semi_axes
    o = np.asarray(origins)[None, :, None, :] - np.asarray(centre)[:, None, None, :]   # (T, S, 1, 2)
    d = np.asarray(dirs)[None]                                                        # (1, S, R, 2)
    c, s = np.cos(heading)[:, None, None], np.sin(heading)[:, None, None]
    ox = (o[..., 0] * c + o[..., 1] * s) / a_along
    oy = (-o[..., 0] * s + o[..., 1] * c) / a_across
    dx = (d[..., 0] * c + d[..., 1] * s) / a_along
    dy = (-d[..., 0] * s + d[..., 1] * c) / a_across
    qa = dx * dx + dy * dy
    qb = 2 * (ox * dx + oy * dy)
    qc = ox * ox + oy * oy - 1
    disc = qb * qb - 4 * qa * qc
    with np.errstate(invalid="ignore"):
        near = (-qb - np.sqrt(disc)) / (2 * qa)
    return np.where((disc >= 0) & (near > 0), near, np.inf)


def wall_hits(origins, dirs, wall_y_m: float | None) -> np.ndarray:
    """``(S, R)`` distance (m) along each horizontal ray to the line ``y = wall_y_m``, ``inf`` if it
    points away from it or there is no wall (``None``)."""
    dirs = np.asarray(dirs)
    if wall_y_m is None:
        return np.full(dirs.shape[:2], np.inf)
    uy = dirs[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (wall_y_m - np.asarray(origins)[:, 1:2]) / uy
    return np.where((uy > 0) & (s > 0), s, np.inf)


def geometric_walk(p: WalkParams, rig: Rig, rng: np.random.Generator) -> WalkRun:
    """One walk across ``rig``'s IR sensors in the 2-D model (see the module docstring).

    Ticks ``k / sample_rate_hz`` over :func:`sim.indoor.walks.scenario_duration_s`; sensor ``i``'s
    reading is stamped with its multiplexed read-out delay. Ground truth per tick: the ellipse's
    centre, its nearest y and its lateral extent."""
    m = rig.ir_model
    n_ticks = max(1, math.ceil(scenario_duration_s(p) * m.sample_rate_hz - 1e-9))
    times = np.arange(n_ticks) / m.sample_rate_hz
    centre, heading = body_path(p, times)
    a_along, a_across = p.torso_depth_m / 2, p.shoulder_width_m / 2
    origins, dirs, reach, axial = array_rays(rig)
    s = np.minimum(ellipse_hits(origins, dirs, centre, heading, (a_along, a_across)),
                   wall_hits(origins, dirs, p.wall_m)[None])                               # (T, S, R)
    hit = s <= reach * m.max_ray_length_m
    dist = np.where(hit, s, 0.0) * axial
    n_sensors, n_rays = dirs.shape[:2]
    d_eff = spot(dist.reshape(-1, n_rays), hit.reshape(-1, n_rays))[0].reshape(n_ticks, n_sensors)
    ranges = np.empty((n_ticks, n_sensors))
    for k in range(n_ticks):                     # tick by tick: the PyBullet array's order of draws
        ranges[k] = sensor_readout(d_eff[k], m, rng)[1]
    stamps = np.round(times[:, None] + mux_offsets_s(n_sensors, m.sample_rate_hz)[None, :], 9)
    half_x = np.sqrt((a_along * np.cos(heading)) ** 2 + (a_across * np.sin(heading)) ** 2)
    half_y = np.sqrt((a_along * np.sin(heading)) ** 2 + (a_across * np.cos(heading)) ** 2)
    return WalkRun(stamps.reshape(-1), np.tile(np.arange(n_sensors), n_ticks), ranges.reshape(-1), times, centre,
                   centre[:, 1] - half_y, np.column_stack([centre[:, 0] - half_x, centre[:, 0] + half_x]),
                   "geometric", p)
