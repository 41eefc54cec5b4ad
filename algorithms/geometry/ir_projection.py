"""Section 2.5's projection of IR range readings into a colour camera's image (Eqs. 8-11).

Three steps, each vectorised over points:

1. :func:`ir_points_rig` -- a reading's range along its sensor's beam (the sensor's +y, its pose from the
   :class:`~sensors.rig.Rig`) gives a rig-frame point (m; rig frame x right, y forward, z up) at the sensor's
   height, i.e. in the IR plane.
2. :func:`rig_to_optical` -- rig-frame points into the camera's optical frame through the camera's extrinsics
   (``CameraSpec.extrinsics`` / ``CameraFrame.extrinsics``, a :class:`~sensors.records.Pose` optical -> rig).
3. :func:`project_rectilinear` -- optical-frame points to pixels with the rectilinear-lens mapping of the text::

       R     = f tan(theta)                      (8)   theta: angle between the ray and the optical axis
       phi   = atan(y_cam / z_cam)               (9)   the ray's polar angle in the image
       y_proj = -R cos(phi) + y_center           (10)
       x_proj = -R sin(phi) + x_center           (11)

**Axes.** The dissertation's camera frame (Fig. 15) has its first axis along the optical axis and
``(y_cam, z_cam)`` spanning the image plane: Eqs. 10-11 put the image row *above* the centre for ``z_cam > 0``
and the column *left* of it for ``y_cam > 0``, so the frame is x forward, y left, z up. OpenCV's optical frame
(the project's, :mod:`sensors`) is x right, y down, z forward. The correspondence is::

    x_cam = z_opt,   y_cam = -x_opt,   z_cam = -y_opt        (:func:`optical_to_dissertation`)

and with it Eqs. 8-11 equal the pinhole projection ``u = cx + fx x/z``, ``v = cy + fy y/z`` in the optical frame
(``tan(theta) = sqrt(y_cam^2 + z_cam^2) / x_cam``; ``phi`` is taken quadrant-aware, ``atan2(y_cam, z_cam)``,
which Eq. 9's ``atan`` means for points on either side of the centre). Eq. 8 has one focal length; for
non-square pixels the column term uses ``fx`` and the row term ``fy``, which reduces to the text when
``fx == fy``. Points at or behind the camera plane (``theta >= 90 deg``) have no image: NaN.

Units: metres, radians, pixels (pixel ``i`` spans ``[i - 0.5, i + 0.5]``, as :mod:`sensors.records`).
"""

from __future__ import annotations

import numpy as np

from sensors.records import CameraIntrinsics, Pose


def ir_points_rig(positions_m, yaws_rad, ranges_m) -> np.ndarray:
    """``(M, 3)`` rig-frame points (m) of M readings: sensor position + range along the beam.

    ``positions_m`` ``(M, 3)`` the sensors' positions in the rig frame (m); ``yaws_rad`` ``(M,)`` their yaw
    about rig +z (0 faces +y, counter-clockwise positive); ``ranges_m`` ``(M,)`` the ranges (m). The beam is
    horizontal, so every point lies at its sensor's height (the IR plane).
    """
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    yaw = np.asarray(yaws_rad, dtype=float).reshape(-1)
    r = np.asarray(ranges_m, dtype=float).reshape(-1)
    out = pos.copy()
    out[:, 0] -= r * np.sin(yaw)
    out[:, 1] += r * np.cos(yaw)
    return out


def rig_to_optical(points_rig, extrinsics: Pose) -> np.ndarray:
    """``(..., 3)`` rig-frame points (m) in the camera's optical frame (x right, y down, z forward; m).

    ``extrinsics`` is the camera's pose optical -> rig (``p_rig = R p_opt + t``), so ``p_opt = R^T (p_rig - t)``.
    """
    p = np.asarray(points_rig, dtype=float)
    rot = np.asarray(extrinsics.rotation, dtype=float)
    return (p - np.asarray(extrinsics.position_m, dtype=float)) @ rot


def optical_to_rig(points_optical, extrinsics: Pose) -> np.ndarray:
    """``(..., 3)`` optical-frame points (m) in the rig frame (m): ``p_rig = R p_opt + t``."""
    return extrinsics.apply(points_optical)


def optical_to_dissertation(points_optical) -> np.ndarray:
    """``(..., 3)`` OpenCV optical-frame points as the dissertation's ``(x_cam, y_cam, z_cam)`` (x forward,
    y left, z up; m)."""
    p = np.asarray(points_optical, dtype=float)
    return np.stack([p[..., 2], -p[..., 0], -p[..., 1]], axis=-1)


def project_rectilinear(points_optical, intrinsics: CameraIntrinsics) -> np.ndarray:
    """``(..., 2)`` pixel ``(x_proj, y_proj)`` of optical-frame points by Eqs. 8-11 (NaN behind the camera).

    The image centre ``(x_center, y_center)`` is the principal point ``(cx, cy)``.
    """
    cam = optical_to_dissertation(points_optical)
    x_cam, y_cam, z_cam = cam[..., 0], cam[..., 1], cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.arctan2(np.hypot(y_cam, z_cam), x_cam)                  # angle off the optical axis
        tan_theta = np.where(theta < 0.5 * np.pi, np.tan(theta), np.nan)
        phi = np.arctan2(y_cam, z_cam)                                     # Eq. 9, quadrant-aware
        y_proj = -intrinsics.fy * tan_theta * np.cos(phi) + intrinsics.cy  # Eqs. 8, 10
        x_proj = -intrinsics.fx * tan_theta * np.sin(phi) + intrinsics.cx  # Eqs. 8, 11
    return np.stack([x_proj, y_proj], axis=-1)


def project_pinhole(points_optical, intrinsics: CameraIntrinsics) -> np.ndarray:
    """``(..., 2)`` pixel ``(u, v)`` of optical-frame points by the pinhole model (NaN at or behind z = 0)."""
    p = np.asarray(points_optical, dtype=float)
    z = np.where(p[..., 2] > 0, p[..., 2], np.nan)
    return np.stack([intrinsics.cx + intrinsics.fx * p[..., 0] / z, intrinsics.cy + intrinsics.fy * p[..., 1] / z],
                    axis=-1)


def pixel_ray_optical(pixels, intrinsics: CameraIntrinsics) -> np.ndarray:
    """``(..., 3)`` optical-frame rays ``((u - cx)/fx, (v - cy)/fy, 1)`` of pixels ``(..., 2)`` (z = 1 m)."""
    px = np.asarray(pixels, dtype=float)
    return np.stack([(px[..., 0] - intrinsics.cx) / intrinsics.fx, (px[..., 1] - intrinsics.cy) / intrinsics.fy,
                     np.ones(px.shape[:-1])], axis=-1)


def project_rig_points(points_rig, intrinsics: CameraIntrinsics, extrinsics: Pose) -> np.ndarray:
    """``(..., 2)`` pixels of rig-frame points (m): :func:`rig_to_optical` then :func:`project_rectilinear`."""
    return project_rectilinear(rig_to_optical(points_rig, extrinsics), intrinsics)
