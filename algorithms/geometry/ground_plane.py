"""Ground-plane removal on an RGB-D frame (§3.3.2): a RANSAC plane fit on the depth point cloud.

The depth image is back-projected with the frame's pinhole intrinsics into the
camera optical frame (OpenCV: x right, y down, z forward, metres). RANSAC draws
point triples, keeps the plane ``n . p + d = 0`` (``|n| = 1``, metres) with the
most inliers within ``threshold_m``, and refines it by a least-squares (SVD) fit
on those inliers. Only planes whose normal lies within ``max_tilt_deg`` of the
prior "up" direction (``-y`` in the optical frame) count as ground, so a wall
facing the camera is never taken for the floor.

Because a camera on a static rig sees the same floor in every frame, the plane
is fitted once (``fit``) and then removed from every frame (``transform``) by
one multiply-add per pixel: the distance of the back-projected pixel to the
plane is ``z * (n . r_uv) + d`` with the per-pixel ray ``r_uv = ((u - cx)/fx,
(v - cy)/fy, 1)``, which is precomputed.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sensors.records import CameraIntrinsics, RGBDFrame


def pixel_rays(intrinsics: CameraIntrinsics, step: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel ray components ``((u - cx)/fx, (v - cy)/fy)`` on a grid sampled every ``step`` pixels.

    Returns two float32 arrays of the (sub-sampled) image shape; multiplying by
    the depth ``z`` (m) gives the camera-frame ``x`` and ``y`` (m).
    """
    u = (np.arange(0, intrinsics.width, step, dtype=np.float32) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(0, intrinsics.height, step, dtype=np.float32) - intrinsics.cy) / intrinsics.fy
    rx = np.broadcast_to(u[None, :], (v.size, u.size))
    ry = np.broadcast_to(v[:, None], (v.size, u.size))
    return rx, ry


def back_project(depth_m: np.ndarray, intrinsics: CameraIntrinsics, step: int = 1) -> np.ndarray:
    """``(M, 3)`` camera-frame points (m) of the valid (non-zero) pixels of ``depth_m``."""
    d = np.asarray(depth_m, dtype=np.float32)[::step, ::step]
    rx, ry = pixel_rays(intrinsics, step)
    valid = d > 0
    z = d[valid]
    return np.column_stack([rx[valid] * z, ry[valid] * z, z])


def fit_plane_ransac(points: np.ndarray, rng: np.random.Generator, *, threshold_m: float = 0.03,
                     iterations: int = 200, up=(0.0, -1.0, 0.0), max_tilt_deg: float = 30.0,
                     batch: int = 50) -> tuple[np.ndarray, float, np.ndarray]:
    """RANSAC plane fit on ``(M, 3)`` points (m).

    Hypotheses are scored in batches of ``batch`` planes at once (an ``(M, batch)``
    distance matrix), so there is no Python loop over points. Returns
    ``(normal, offset, inlier_mask)`` with ``normal . p + offset = 0`` and the
    normal pointing along ``up`` (towards the camera's side of the floor).
    Only planes below the camera count (``offset > 0``: the origin on the side the normal points to), so a
    ceiling -- level too, and sometimes the larger plane in view -- is never taken for the floor.
    Raises ``ValueError`` if no such plane within ``max_tilt_deg`` of ``up`` is found.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3:
        raise ValueError("need at least 3 points of shape (M, 3)")
    up = np.asarray(up, dtype=float)
    up = up / np.linalg.norm(up)
    cos_tilt = np.cos(np.radians(max_tilt_deg))
    best_count, best = -1, None
    done = 0
    while done < iterations:
        b = min(batch, iterations - done)
        done += b
        tri = p[rng.integers(0, len(p), size=(b, 3))]                   # (b, 3 pts, 3)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])      # (b, 3)
        norm = np.linalg.norm(n, axis=1)
        ok = norm > 1e-9
        n = np.where(ok[:, None], n / np.where(ok, norm, 1.0)[:, None], 0.0)
        sign = np.sign(n @ up)
        sign[sign == 0] = 1.0
        n *= sign[:, None]
        ok &= (n @ up) >= cos_tilt
        if not ok.any():
            continue
        n, tri = n[ok], tri[ok]
        d = -np.einsum("ij,ij->i", n, tri[:, 0])
        counts = (np.abs(p @ n.T + d) < threshold_m).sum(axis=0)
        counts[d <= 0] = -1           # the camera (the origin) must lie above the plane: a ceiling is no floor
        k = int(np.argmax(counts))
        if counts[k] > best_count and counts[k] >= 0:
            best_count, best = int(counts[k]), (n[k], d[k])
    if best is None:
        raise ValueError(f"no plane below the camera within {max_tilt_deg} deg of {tuple(up)} found")
    n, d = best
    inliers = np.abs(p @ n + d) < threshold_m
    # least-squares refinement on the inliers (smallest singular vector)
    q = p[inliers]
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    n2 = vt[-1]
    if n2 @ up < 0:
        n2 = -n2
    if n2 @ up >= cos_tilt and -n2 @ c > 0:
        n, d = n2, float(-n2 @ c)
        inliers = np.abs(p @ n + d) < threshold_m
    return n, float(d), inliers


class GroundPlaneRemover:
    """Fit the floor once, then zero the floor pixels of every depth image.

    Parameters
    ----------
    threshold_m
        Inlier tolerance of the plane fit and of the removal (m).
    iterations
        RANSAC hypotheses.
    fit_step
        Fit on every ``fit_step``-th pixel in each direction (speed).
    max_tilt_deg
        Largest angle (deg) between the floor normal and the optical frame's up (``-y``).
    rng
        The run's generator (RANSAC sampling).

    After :meth:`fit`: ``normal_`` (unit, optical frame), ``offset_m_`` (m, so
    ``normal_ . p + offset_m_ = 0`` on the floor; ``offset_m_`` is the camera
    height above the floor), ``inlier_fraction_``.
    """

    def __init__(self, threshold_m: float = 0.04, iterations: int = 200, fit_step: int = 4,
                 max_tilt_deg: float = 30.0, rng: np.random.Generator | None = None):
        if threshold_m <= 0 or iterations < 1 or fit_step < 1:
            raise ValueError("threshold_m > 0, iterations >= 1 and fit_step >= 1 required")
        self.threshold_m = float(threshold_m)
        self.iterations = int(iterations)
        self.fit_step = int(fit_step)
        self.max_tilt_deg = float(max_tilt_deg)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.normal_: np.ndarray | None = None
        self.offset_m_: float | None = None
        self.inlier_fraction_: float | None = None
        self._k_cache: dict = {}

    def fit(self, frame: RGBDFrame) -> "GroundPlaneRemover":
        pts = back_project(frame.depth_m, frame.intrinsics, self.fit_step)
        n, d, inl = fit_plane_ransac(pts, self.rng, threshold_m=self.threshold_m, iterations=self.iterations,
                                     max_tilt_deg=self.max_tilt_deg)
        self.normal_, self.offset_m_ = n, d
        self.inlier_fraction_ = float(inl.mean())
        self._k_cache = {}
        return self

    @property
    def fitted(self) -> bool:
        return self.normal_ is not None

    def _k(self, intrinsics: CameraIntrinsics, step: int) -> np.ndarray:
        key = (intrinsics, step)
        k = self._k_cache.get(key)
        if k is None:
            rx, ry = pixel_rays(intrinsics, step)
            n = self.normal_
            k = (n[0] * rx + n[1] * ry + n[2]).astype(np.float32)
            self._k_cache[key] = k
        return k

    def height_above_plane(self, depth_m: np.ndarray, intrinsics: CameraIntrinsics, step: int = 1) -> np.ndarray:
        """Signed distance (m) of every pixel's 3-D point from the floor, positive above it (NaN where invalid)."""
        if not self.fitted:
            raise RuntimeError("fit() first")
        d = np.asarray(depth_m, dtype=np.float32)
        h = d * self._k(intrinsics, step) + np.float32(self.offset_m_)
        return np.where(d > 0, h, np.nan)

    def floor_mask(self, depth_m: np.ndarray, intrinsics: CameraIntrinsics, step: int = 1) -> np.ndarray:
        """Boolean mask of valid pixels lying on (or below) the floor plane within ``threshold_m``."""
        if not self.fitted:
            raise RuntimeError("fit() first")
        d = np.asarray(depth_m, dtype=np.float32)
        h = d * self._k(intrinsics, step) + np.float32(self.offset_m_)
        return (d > 0) & (h < self.threshold_m)

    def remove(self, depth_m: np.ndarray, intrinsics: CameraIntrinsics, step: int = 1) -> np.ndarray:
        """A copy of ``depth_m`` (m) with the floor pixels set to 0 (invalid)."""
        d = np.array(depth_m, dtype=np.float32, copy=True)
        d[self.floor_mask(d, intrinsics, step)] = 0.0
        return d

    def transform(self, frame: RGBDFrame) -> RGBDFrame:
        """The frame with its floor pixels' depth set to 0."""
        return dataclasses.replace(frame, depth_m=self.remove(frame.depth_m, frame.intrinsics))

    def fit_transform(self, frame: RGBDFrame) -> RGBDFrame:
        return self.fit(frame).transform(frame)

    def foot_y(self, x_m, z_m):
        """Optical-frame ``y`` (m) of the floor below the point ``(x, ., z)`` (m)."""
        n, d = self.normal_, self.offset_m_
        return -(d + n[0] * np.asarray(x_m) + n[2] * np.asarray(z_m)) / n[1]
