"""3-D positions of associated detections: the box's anchor ray scaled to the radar range (section 4.3).

Once a detection has its radar range (m), its position follows from the ray through one pixel of its box
(the bottom centre, where the vehicle's rear meets the road, or the box centre): :func:`positions_3d`, in the
camera optical frame (x right, y down, z forward) or, with the extrinsics, in the rig frame.
"""

from __future__ import annotations

import numpy as np

from algorithms.association import validation as check
from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose


def positions_3d(boxes_xyxy, ranges_m, intrinsics: CameraIntrinsics, extrinsics: Pose | None = None, *,
                 anchor: str = "bottom", radar_position_m=None) -> np.ndarray:
    """3-D position of each detection from its box and its associated radar range.

    The ray through the box's anchor pixel -- ``"bottom"``: bottom-centre
    ``((x0 + x1) / 2, y1)``, where the vehicle's rear meets the road;
    ``"center"``: the box centre -- is back-projected with the pinhole
    ``intrinsics`` and scaled so that the point lies at the radar range.
    Without ``extrinsics`` the result is in the camera optical frame (x right,
    y down, z forward; m) and the range is measured from the camera centre.
    With ``extrinsics`` (camera optical -> rig) it is in the rig frame; if
    ``radar_position_m`` (rig frame, m) is also given, the point is the one on
    the ray whose distance from the *radar* equals the range (the nearer
    root of the quadratic), which removes the camera-radar offset error.
    Rows with a NaN range (unassigned) are NaN. Returns ``(n, 3)``.
    """
    where = "positions_3d"
    b = check.boxes(boxes_xyxy, where)
    rng_m = check.per_box(ranges_m, b.shape[0], where, "ranges_m", "range (m)", "ranges")
    if np.any(np.isinf(rng_m)) or np.any(rng_m[~np.isnan(rng_m)] < 0):
        raise InputError(where, "ranges_m", "expected ranges >= 0 m (NaN = unassigned)")
    check.intrinsics(intrinsics, where)
    if anchor == "bottom":
        u, vpx = 0.5 * (b[:, 0] + b[:, 2]), b[:, 3]
    elif anchor == "center":
        u, vpx = 0.5 * (b[:, 0] + b[:, 2]), 0.5 * (b[:, 1] + b[:, 3])
    else:
        raise InputError(where, "anchor", f"expected 'bottom' or 'center', got {anchor!r}")
    d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (vpx - intrinsics.cy) / intrinsics.fy, np.ones_like(u)], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)  # unit rays, camera optical frame
    if extrinsics is None:
        if radar_position_m is not None:
            raise InputError(where, "radar_position_m", "needs extrinsics (camera optical -> rig) to place the radar")
        return d * rng_m[:, None]
    rot = np.asarray(extrinsics.rotation, dtype=float)
    cam = np.asarray(extrinsics.position_m, dtype=float)
    d_rig = d @ rot.T
    if radar_position_m is None:
        return cam + d_rig * rng_m[:, None]
    rad = check.point3(radar_position_m, where)
    # |cam + t d - rad| = r  ->  t^2 + 2 t d.(cam - rad) + |cam - rad|^2 - r^2 = 0, take the root t >= 0
    w = cam - rad
    bq = d_rig @ w
    disc = bq * bq - (w @ w - rng_m ** 2)
    with np.errstate(invalid="ignore"):
        t = -bq + np.sqrt(np.maximum(disc, 0.0))
    t = np.where(np.isnan(rng_m), np.nan, np.maximum(t, 0.0))
    return cam + d_rig * t[:, None]
