"""The ground-plane extension of section 4.3 (ours, not the dissertation's method): depth from where a box
bottom meets a flat road.

Eq. 29's only depth cue is box size, which makes big vehicles look near and side views of cars in other
lanes too. On a flat road the box bottom gives depth whatever the vehicle's size, from the camera's known
height and pitch:

* :func:`ground_plane_depth` -- distance from the radar (or camera) to the road point under the box's
  bottom-centre pixel (m);
* :func:`ground_plane_range` -- a predicted radar *range*: horizontal distance from the radar to the
  nearest point of the road segment under the box's bottom edge (a vehicle in another lane echoes from
  its inner rear corner), m;
* :func:`ground_plane_sigma` -- the cue's expected st. dev., ``sigma_px z^2 / (f h) + sigma_0`` (m), for
  the association's ``cost="normalized"``: one pixel of box bottom is ``z^2 / (f h)`` metres.

Frames: ``extrinsics`` is camera optical (x right, y down, z forward) -> rig (z up); the road is the plane
``z = ground_z_m`` of the rig frame. Boxes ``(x0, y0, x1, y1)`` px.
"""

from __future__ import annotations

import numpy as np

from algorithms.association import validation as check
from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose


def road_points(u, v_px, intrinsics: CameraIntrinsics, extrinsics: Pose, ground_z_m: float = 0.0) -> np.ndarray:
    """Rig-frame points (n, 3), m, where the rays through pixels ``(u, v_px)`` meet the road plane;
    NaN rows for rays at or above the horizon (they do not meet the road ahead)."""
    d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v_px - intrinsics.cy) / intrinsics.fy,
                  np.ones_like(u)], axis=1) @ np.asarray(extrinsics.rotation, dtype=float).T
    cam = np.asarray(extrinsics.position_m, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (float(ground_z_m) - cam[2]) / d[:, 2]
    t = np.where((d[:, 2] < 0) & (t > 0), t, np.nan)
    return cam + d * t[:, None]


def ground_plane_depth(boxes_xyxy, intrinsics: CameraIntrinsics, extrinsics: Pose, *, radar_position_m=None,
                       ground_z_m: float = 0.0) -> np.ndarray:
    """Depth of each detection from where its box bottom meets a flat road (an alternative cue to Eq. 28).

    Not the dissertation's method (it uses the box bottom only to *rank*),
    offered as an ablation: the ray through the bottom-centre pixel is
    intersected with the road plane ``z = ground_z_m`` of the rig frame
    (rig z up; ``extrinsics`` camera optical -> rig), and the distance from
    the radar (``radar_position_m``, rig frame) -- or from the camera if not
    given -- to that road point is returned (m). Unlike the size law it needs
    no assumption about the vehicle's size, but one pixel of box-bottom error
    moves a far vehicle by ``z^2 / (f h)`` metres. Rows whose ray does not
    meet the road ahead (at or above the horizon) are NaN; pass the result as
    ``depth_m`` to the association functions (replace NaNs first, e.g. by
    the size-law depth).
    """
    where = "ground_plane_depth"
    b = check.boxes(boxes_xyxy, where)
    check.intrinsics(intrinsics, where)
    check.extrinsics(extrinsics, where)
    p = road_points(0.5 * (b[:, 0] + b[:, 2]), b[:, 3], intrinsics, extrinsics, ground_z_m)
    if radar_position_m is None:
        origin = np.asarray(extrinsics.position_m, dtype=float)
    else:
        origin = check.point3(radar_position_m, where)
    return np.linalg.norm(p - origin, axis=1)


def ground_plane_range(boxes_xyxy, intrinsics: CameraIntrinsics, extrinsics: Pose, *, radar_position_m,
                       ground_z_m: float = 0.0, point: str = "nearest") -> np.ndarray:
    """Predicted radar range of each detection (m): horizontal distance from the radar to the box's road line.

    The radar reports the distance to a vehicle's *nearest point*; this
    predicts it from the box alone (an extension, not the dissertation's
    method). The rays through the two bottom corners ``(x0, y1)`` and
    ``(x1, y1)`` are intersected with the road plane ``z = ground_z_m`` of
    the rig frame (rig z up; ``extrinsics`` camera optical -> rig), giving a
    segment on the road at the vehicle's near face, spanning the box's
    columns. ``point="nearest"`` (default): the range is the horizontal
    distance from the radar (``radar_position_m``, rig frame, m) to the
    nearest point of that segment -- for a vehicle in another lane its inner
    rear corner, for one straight ahead the point of its rear face in front
    of the radar, as the radar's nearest-point echo; ``"centre"``: to the
    bottom-centre point (the segment's midpoint on the road). Horizontal,
    because vehicle faces are vertical: the nearest point at the radar's
    height lies straight above the road point. Rows whose bottom ray does not
    meet the road ahead (at or above the horizon) are NaN. Returns ``(n,)``.
    """
    where = "ground_plane_range"
    b = check.boxes(boxes_xyxy, where)
    check.intrinsics(intrinsics, where)
    check.extrinsics(extrinsics, where)
    if point not in ("nearest", "centre"):
        raise InputError(where, "point", f"expected 'nearest' or 'centre', got {point!r}")
    rad = check.point3(radar_position_m, where)

    def road_point(u):
        return road_points(u, b[:, 3], intrinsics, extrinsics, ground_z_m)[:, :2]  # horizontal (rig x, y), m

    if point == "centre":
        q = road_point(0.5 * (b[:, 0] + b[:, 2]))
    else:
        p0, p1 = road_point(b[:, 0]), road_point(b[:, 2])
        seg = p1 - p0
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.sum((rad[:2] - p0) * seg, axis=1) / np.sum(seg * seg, axis=1)
        s = np.clip(np.nan_to_num(s, nan=0.5), 0.0, 1.0)
        q = p0 + seg * s[:, None]
    return np.linalg.norm(q - rad[:2], axis=1)


def ground_plane_sigma(depth_m, intrinsics: CameraIntrinsics, camera_height_m: float, *, sigma_px: float = 1.0,
                       sigma_0_m: float = 0.3) -> np.ndarray:
    """Expected st. dev. (m) of a ground-plane depth: ``sigma_px * z^2 / (f h) + sigma_0_m``.

    On a flat road a box bottom ``y`` px below the horizon is at depth
    ``z = f h / y`` (``f`` = ``intrinsics.fy`` px, ``h`` = camera height
    above the road, m), so ``dz/dy = z^2 / (f h)``: ``sigma_px`` px of
    box-bottom noise moves the depth by ``sigma_px z^2 / (f h)`` m;
    ``sigma_0_m`` (m) is a floor for everything else (the radar's nearest
    point against the box's road line, range quantisation). For
    ``cost="normalized"``.
    """
    where = "ground_plane_sigma"
    z = check.positive(depth_m, where, "depth_m") if np.size(depth_m) else np.zeros(0)
    check.intrinsics(intrinsics, where)
    h = float(camera_height_m)
    if not (np.isfinite(h) and h > 0):
        raise InputError(where, "camera_height_m", f"expected a number > 0 (m), got {camera_height_m!r}")
    if not (np.isfinite(sigma_px) and sigma_px >= 0 and np.isfinite(sigma_0_m) and sigma_0_m >= 0
            and sigma_px + sigma_0_m > 0):
        raise InputError(where, "sigma_px", "expected sigma_px >= 0 px and sigma_0_m >= 0 m, not both 0")
    return float(sigma_px) * z * z / (float(intrinsics.fy) * h) + float(sigma_0_m)
