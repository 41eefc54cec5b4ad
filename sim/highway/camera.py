"""The ego vehicle's forward camera: projected boxes, visible fractions, rendered images.

* :meth:`ForwardCamera.observe` -- analytic: the 8 corners of each vehicle's 3-D box
  (length x width x height, metres) are projected through the pinhole model of the
  :class:`sensors.CameraSpec`; the box is their pixel bounding box clipped to the
  image; the *visible fraction* is the share of the vehicle's projected silhouette
  (convex hull of the corners, the part inside the image) that is not hidden by a
  nearer vehicle, from a painter's-algorithm label image (nearest vehicle drawn last);
  truncation by the image border is reported apart, as ``in_image_fraction``.
* :meth:`ForwardCamera.render` -- a colour image of a PyBullet scene: grey road
  with white lane markings on grass, box-shaped vehicles (body, cabin, dark windows,
  wheels, red tail lights, coloured by class) at highway-env's poses. The camera's
  ``params.renderer`` draws it: ``"raycast"`` (the default) with the indoor scene's
  numpy ray caster (:class:`sim.indoor.raycast.RayCaster`, every face of every box
  exactly; the scene is all boxes), ``"tiny"`` with PyBullet's TinyRenderer, the
  reference the ray caster is tested against (``tests/sim/highway/test_camera.py``
  bounds their difference). Both light the scene from :data:`LIGHT_DIRECTION`.

Coordinate frames: see :mod:`sim.highway`. Pixel coordinates: x right, y down,
(0, 0) the centre of the top-left pixel.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from sensors.records import CameraFrame, CameraIntrinsics, Detection, GroundTruth, ImageTruth, Pose
from sensors.rig import CameraSpec
from sim.highway.detection_rule import is_detection
from sim.highway.vehicles import CLASS_SPECS

NEAR_M = 0.3
"""Corners closer than this to the image plane (m) make a vehicle unprojectable."""

LANE_WIDTH_M = 4.0
"""highway-env's StraightLane.DEFAULT_WIDTH (m)."""

LIGHT_DIRECTION = (-0.3, 0.4, 1.0)
"""Towards the light, world frame (unnormalised): the sun of the rendered images."""
NEAR_CLIP_M, FAR_CLIP_M = 0.2, 400.0
"""The renderers' near and far clip planes (m)."""


def box_corners_world(truths: list[GroundTruth]) -> np.ndarray:
    """``(N, 8, 3)`` world corners of each vehicle's box (m); first 4 at the ground."""
    if not truths:
        return np.zeros((0, 8, 3))
    pos = np.array([g.position_m for g in truths], dtype=float)
    size = np.array([g.size_m for g in truths], dtype=float)
    yaw = np.array([g.heading_rad for g in truths], dtype=float)
    sx = np.array([1, 1, -1, -1, 1, 1, -1, -1], dtype=float) / 2
    sy = np.array([1, -1, -1, 1, 1, -1, -1, 1], dtype=float) / 2
    sz = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=float)
    lx = size[:, :1] * sx  # (N, 8) in the vehicle frame
    ly = size[:, 1:2] * sy
    lz = size[:, 2:3] * sz
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return np.stack([pos[:, :1] + c * lx - s * ly, pos[:, 1:2] + s * lx + c * ly, pos[:, 2:3] + lz], axis=-1)


def nearest_point_distance(truths: list[GroundTruth], point_world, return_points: bool = False):
    """Horizontal distance (m) from ``point_world`` to the nearest point of each footprint;
    with ``return_points`` also those nearest points ``(N, 3)`` (world, at the point's height)."""
    p0 = np.asarray(point_world, dtype=float)
    if not truths:
        return (np.zeros(0), np.zeros((0, 3))) if return_points else np.zeros(0)
    pos = np.array([g.position_m for g in truths], dtype=float)
    size = np.array([g.size_m for g in truths], dtype=float)
    yaw = np.array([g.heading_rad for g in truths], dtype=float)
    d = p0[:2] - pos[:, :2]
    c, s = np.cos(yaw), np.sin(yaw)
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    clipped = np.clip(local, -size[:, :2] / 2, size[:, :2] / 2)
    dist = np.linalg.norm(local - clipped, axis=1)
    if not return_points:
        return dist
    world = pos[:, :2] + np.stack([c * clipped[:, 0] - s * clipped[:, 1], s * clipped[:, 0] + c * clipped[:, 1]], axis=1)
    return dist, np.c_[world, np.full(len(truths), p0[2] if p0.size > 2 else 0.0)]


class ForwardCamera:
    """A pinhole colour camera on the ego vehicle, described by a :class:`CameraSpec`."""

    def __init__(self, spec: CameraSpec):
        self.spec = spec
        self.intrinsics: CameraIntrinsics = spec.intrinsics
        self.extrinsics: Pose = spec.extrinsics  # optical -> rig
        from sim.indoor.camera_base import DEFAULT_RENDERER, check_renderer

        self.renderer = check_renderer(spec.params.get("renderer", DEFAULT_RENDERER), spec.name)
        self._renderer: _Renderer | None = None

    # ---------------------------------------------------------------- geometry
    def world_to_optical(self, ego_pose: Pose) -> np.ndarray:
        """4x4 transform world -> camera optical frame for the ego pose (rig -> world)."""
        return np.linalg.inv(ego_pose.matrix @ self.extrinsics.matrix)

    def project(self, points_world: np.ndarray, ego_pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """Pixels ``(..., 2)`` and optical depth z (m) ``(...)`` of world points ``(..., 3)``."""
        m = self.world_to_optical(ego_pose)
        p = np.asarray(points_world, dtype=float) @ m[:3, :3].T + m[:3, 3]
        z = p[..., 2]
        k = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([k.fx * p[..., 0] / z + k.cx, k.fy * p[..., 1] / z + k.cy], axis=-1)
        return uv, z

    def observe(self, truths: list[GroundTruth], ego_pose: Pose) -> list[GroundTruth]:
        """The same records with this camera's :class:`sensors.ImageTruth` in ``image``:

        ``box_xyxy`` (pixel box of the projected 3-D box, clipped to the image, or
        ``None`` when the vehicle is not in view), ``visible_fraction`` (0..1: the share of
        its silhouette's part inside the image that no nearer vehicle hides),
        ``in_image_fraction`` (0..1: the share of its silhouette inside the image),
        ``visible_box_xyxy`` (box of its visible pixels, or ``None``) and
        ``depth_m`` (optical-axis depth of its nearest corner, m).
        """
        if not truths:
            return []
        k = self.intrinsics
        w, h = k.width, k.height
        corners = box_corners_world(truths)
        uv, z = self.project(corners, ego_pose)
        ok = np.all(z > NEAR_M, axis=1)
        cam_world = (ego_pose.matrix @ self.extrinsics.matrix)[:3, 3]
        dist = nearest_point_distance(truths, cam_world)
        labels = np.zeros((h, w), dtype=np.int32)  # 0 = background, i + 1 = vehicle i
        area = np.zeros(len(truths))  # silhouette area inside the image (px^2)
        full_area = np.zeros(len(truths))  # whole silhouette, inside the image or not (px^2)
        frame_rect = np.array([[[0, 0]], [[w, 0]], [[w, h]], [[0, h]]], dtype=np.float32)
        windows: list = [None] * len(truths)  # pixel bounds of what each vehicle's fill can have painted
        for i in np.argsort(-dist):  # farthest first; nearer vehicles overwrite them
            if not ok[i]:
                continue
            hull = cv2.convexHull(uv[i].astype(np.float32))
            full_area[i] = cv2.contourArea(hull)
            inter, _ = cv2.intersectConvexConvex(hull, frame_rect)
            area[i] = max(float(inter), 0.0)
            pts = np.round(hull.reshape(-1, 2) * (1 << FILL_SHIFT)).astype(np.int32)
            # limit coordinates to keep cv2's fixed-point arithmetic safe for huge hulls
            pts = np.clip(pts, -(1 << 26), 1 << 26)
            cv2.fillConvexPoly(labels, pts, int(i + 1), lineType=cv2.LINE_8, shift=FILL_SHIFT)
            windows[i] = fill_window(pts, w, h)
        counts = np.bincount(labels.ravel(), minlength=len(truths) + 1)[1:]
        vis_box = visible_boxes(labels, windows, counts)
        out = []
        for i, g in enumerate(truths):
            box = None
            frac = 0.0
            if ok[i]:
                x0, y0 = np.min(uv[i], axis=0)
                x1, y1 = np.max(uv[i], axis=0)
                cx0, cy0, cx1, cy1 = max(x0, 0.0), max(y0, 0.0), min(x1, float(w)), min(y1, float(h))
                if cx1 > cx0 and cy1 > cy0:
                    box = (float(cx0), float(cy0), float(cx1), float(cy1))
                frac = float(min(1.0, counts[i] / area[i])) if area[i] > 0 else 0.0
            image = ImageTruth(
                camera=self.spec.name, box_xyxy=box, visible_fraction=frac if box is not None else 0.0,
                in_image_fraction=float(min(1.0, area[i] / full_area[i])) if full_area[i] > 0 else 0.0,
                visible_box_xyxy=None if np.isnan(vis_box[i, 0]) else tuple(float(v) for v in vis_box[i]),
                depth_m=float(np.min(z[i])) if ok[i] else float("nan"))
            out.append(dataclasses.replace(g, image=image))
        return out

    # --------------------------------------------------------------- rendering
    def render(self, truths: list[GroundTruth], ego_pose: Pose, t: float, lanes: int) -> CameraFrame:
        """A :class:`CameraFrame` rendered by the camera's renderer (``params.renderer``).

        ``lanes`` is the road's lane count; lane ``i``'s centre is at world
        ``y = -4 i`` m (highway-env's lane 0 is the leftmost).
        """
        if self._renderer is None:
            self._renderer = _Renderer(self.renderer)
        image = self._renderer.render(self, truths, ego_pose, lanes)
        return CameraFrame(t=float(t), sensor=self.spec.name, image=image, intrinsics=self.intrinsics,
                           extrinsics=self.extrinsics, detections=detections_from_truth(truths))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


FILL_SHIFT = 4
"""Fractional bits of the silhouettes' vertex coordinates given to ``cv2.fillConvexPoly``."""


def fill_window(pts: np.ndarray, width: int, height: int) -> tuple[int, int, int, int] | None:
    """``(x0, y0, x1, y1)`` (px, end exclusive, inside the image) holding every pixel ``cv2.fillConvexPoly``
    can paint for the ``(k, 2)`` fixed-point vertices ``pts`` (:data:`FILL_SHIFT` fractional bits): their
    bounding box widened by a pixel on each side; ``None`` when that misses the image."""
    lo, hi = pts.min(axis=0) >> FILL_SHIFT, pts.max(axis=0) >> FILL_SHIFT
    x0, y0 = max(int(lo[0]) - 1, 0), max(int(lo[1]) - 1, 0)
    x1, y1 = min(int(hi[0]) + 2, width), min(int(hi[1]) + 2, height)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def visible_boxes(labels: np.ndarray, windows, counts) -> np.ndarray:
    """``(n, 4)`` boxes ``(x0, y0, x1, y1)`` (px, end exclusive) of each vehicle's pixels in ``labels``
    (``i + 1`` = vehicle ``i``), NaN where it has none: ``windows[i]`` bounds every pixel vehicle ``i`` may
    have (:func:`fill_window`, or ``None``), ``counts[i]`` its number of pixels. Only the windows are read, not
    the whole image."""
    out = np.full((len(windows), 4), np.nan)
    for i, win in enumerate(windows):
        if win is None or counts[i] == 0:
            continue
        x0, y0, x1, y1 = win
        mine = labels[y0:y1, x0:x1] == i + 1
        cols = np.flatnonzero(mine.any(axis=0))
        rows = np.flatnonzero(mine.any(axis=1))
        out[i] = (x0 + cols[0], y0 + rows[0], x0 + cols[-1] + 1, y0 + rows[-1] + 1)
    return out


def detections_from_truth(truths: list[GroundTruth]) -> tuple[Detection, ...]:
    """Ground-truth image boxes (label = class) of the vehicles that pass the detection rule of
    :mod:`sim.highway.detection_rule`, for a frame's ``detections``."""
    return tuple(Detection(tuple(g.image.box_xyxy), 1.0, g.cls) for g in truths if is_detection(g.image))


# ---------------------------------------------------------------------------
# PyBullet scene

_DARK = (0.05, 0.05, 0.06, 1.0)
_GLASS = (0.10, 0.12, 0.16, 1.0)
_RED = (0.85, 0.05, 0.05, 1.0)
_PLATE = (0.95, 0.95, 0.90, 1.0)


def _parts(cls_: str) -> list[tuple[tuple[float, float, float], tuple[float, float, float], tuple]]:
    """Boxes of one vehicle: (centre xyz, half extents xyz, rgba), vehicle frame x forward,
    y left, z up, origin at the ground-contact centre (m)."""
    spec = CLASS_SPECS[cls_]
    L, W, H = spec.length_m, spec.width_m, spec.height_m
    col = (*spec.color, 1.0)
    parts = []
    wheel_r = 0.35 if cls_ in ("car", "van") else 0.5
    clear = 0.25 if cls_ in ("car", "van") else 0.45
    for xw in (-L / 2 + 0.9, L / 2 - 0.9):
        for yw in (-W / 2 + 0.25, W / 2 - 0.25):
            parts.append(((xw, yw, wheel_r), (wheel_r, 0.14, wheel_r), _DARK))
    if cls_ == "car":
        parts.append(((0.0, 0.0, (clear + 0.95) / 2), (L / 2, W / 2, (0.95 - clear) / 2), col))
        cab_l = 0.5 * L
        parts.append(((-0.05 * L, 0.0, (0.95 + H) / 2), (cab_l / 2, 0.45 * W, (H - 0.95) / 2), col))
        parts.append(((-0.05 * L - cab_l / 2 - 0.01, 0.0, (0.98 + H - 0.05) / 2), (0.02, 0.38 * W, (H - 0.05 - 0.98) / 2), _GLASS))
        parts.append(((cab_l / 2 - 0.05 * L + 0.01, 0.0, (0.98 + H - 0.05) / 2), (0.02, 0.38 * W, (H - 0.05 - 0.98) / 2), _GLASS))
        rear_z = 0.75
    elif cls_ == "van":
        parts.append(((0.0, 0.0, (clear + H) / 2), (L / 2, W / 2, (H - clear) / 2), col))
        parts.append(((-L / 2 - 0.01, 0.0, H - 0.45), (0.02, 0.40 * W, 0.30), _GLASS))
        rear_z = 0.8
    elif cls_ == "truck":
        cab = 2.3
        parts.append(((L / 2 - cab / 2, 0.0, (clear + 3.0) / 2), (cab / 2, W / 2 - 0.05, (3.0 - clear) / 2), (0.85, 0.85, 0.85, 1.0)))
        parts.append(((-cab / 2, 0.0, (1.1 + H) / 2), ((L - cab) / 2 - 0.1, W / 2, (H - 1.1) / 2), col))
        parts.append(((-cab / 2, 0.0, (clear + 1.1) / 2), ((L - cab) / 2 - 0.1, 0.35 * W, (1.1 - clear) / 2), _DARK))
        parts.append(((-L / 2 + 0.05, 0.0, (1.1 + H) / 2), (0.03, 0.015, (H - 1.1) / 2 - 0.1), _DARK))  # door gap
        rear_z = 0.9
    else:  # bus
        parts.append(((0.0, 0.0, (clear + H) / 2), (L / 2, W / 2, (H - clear) / 2), col))
        parts.append(((-L / 2 - 0.01, 0.0, H - 0.7), (0.02, 0.42 * W, 0.45), _GLASS))
        parts.append(((0.0, W / 2 + 0.01, H - 0.9), (L / 2 - 0.8, 0.02, 0.45), _GLASS))
        parts.append(((0.0, -W / 2 - 0.01, H - 0.9), (L / 2 - 0.8, 0.02, 0.45), _GLASS))
        rear_z = 1.0
    for yl in (-W / 2 + 0.22, W / 2 - 0.22):
        parts.append(((-L / 2 - 0.02, yl, rear_z), (0.02, 0.17, 0.09), _RED))
    parts.append(((-L / 2 - 0.02, 0.0, rear_z - 0.25), (0.02, 0.26, 0.06), _PLATE))
    return parts


class _Renderer:
    """A PyBullet DIRECT client holding the road, lane markings and a pool of vehicles."""

    ROAD_LENGTH_M = 10000.0
    DASH_LENGTH_M = 3.0
    DASH_PERIOD_M = 12.0
    VIEW_M = 220.0

    def __init__(self, renderer: str = "raycast"):
        from sim._pybullet import p

        self.p = p
        self.cid = p.connect(p.DIRECT)
        self.caster = None
        if renderer == "raycast":
            from sim.indoor.raycast import RayCaster

            light = np.asarray(LIGHT_DIRECTION, dtype=np.float64)
            self.caster = RayCaster(self.cid, light_direction=light / np.linalg.norm(light))
        self._pool: dict[str, list[int]] = {c: [] for c in CLASS_SPECS}
        self._vis_cache: dict[str, tuple] = {}
        self._road_lanes = None
        self._road_bodies: list[int] = []
        self._dashes: list[int] = []

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.cid)
        except Exception:  # already gone
            pass

    def _box_body(self, centre, half, rgba) -> int:
        p = self.p
        vs = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba), physicsClientId=self.cid)
        return p.createMultiBody(baseMass=0, baseVisualShapeIndex=vs, basePosition=list(centre), physicsClientId=self.cid)

    def _build_road(self, lanes: int) -> None:
        p = self.p
        for b in self._road_bodies + self._dashes:
            p.removeBody(b, physicsClientId=self.cid)
        self._road_bodies, self._dashes = [], []
        half_w = lanes * LANE_WIDTH_M / 2 + 0.5
        y_mid = -(lanes - 1) * LANE_WIDTH_M / 2
        L = self.ROAD_LENGTH_M
        self._road_bodies.append(self._box_body((L / 2, y_mid, -0.06), (L / 2, 200.0, 0.05), (0.30, 0.50, 0.25, 1)))
        self._road_bodies.append(self._box_body((L / 2, y_mid, -0.005), (L / 2, half_w, 0.005), (0.42, 0.42, 0.43, 1)))
        for edge in (0.5 * LANE_WIDTH_M, 0.5 * LANE_WIDTH_M - lanes * LANE_WIDTH_M):
            self._road_bodies.append(self._box_body((L / 2, edge - np.sign(edge) * 0.2, 0.002), (L / 2, 0.08, 0.002), (0.95, 0.95, 0.95, 1)))
        n = int(self.VIEW_M / self.DASH_PERIOD_M) + 2
        for k in range(1, lanes):
            y = 0.5 * LANE_WIDTH_M - k * LANE_WIDTH_M
            for _ in range(n):
                self._dashes.append(self._box_body((0, y, 0.002), (self.DASH_LENGTH_M / 2, 0.08, 0.002), (0.95, 0.95, 0.95, 1)))
        self._dash_y = [0.5 * LANE_WIDTH_M - k * LANE_WIDTH_M for k in range(1, lanes) for _ in range(n)]
        self._dash_k = [j for _ in range(1, lanes) for j in range(n)]
        self._road_lanes = lanes

    def _vehicle_body(self, cls_: str) -> int:
        p = self.p
        parts = _parts(cls_)
        shapes = [p.createVisualShape(p.GEOM_BOX, halfExtents=list(h), rgbaColor=list(c), physicsClientId=self.cid,
                                      **({"visualFramePosition": list(parts[0][0])} if i == 0 else {}))
                  for i, (_, h, c) in enumerate(parts)]
        n = len(parts) - 1
        return p.createMultiBody(
            baseMass=0, baseVisualShapeIndex=shapes[0], basePosition=[0, 0, -50],
            linkMasses=[0] * n, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=shapes[1:],
            linkPositions=[list(c) for c, _, _ in parts[1:]], linkOrientations=[[0, 0, 0, 1]] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n, linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n,
            physicsClientId=self.cid)

    def render(self, cam: ForwardCamera, truths: list[GroundTruth], ego_pose: Pose, lanes: int) -> np.ndarray:
        p = self.p
        if self._road_lanes != lanes:
            self._build_road(lanes)
        ex = ego_pose.position_m[0]
        base = math.floor((ex - 10.0) / self.DASH_PERIOD_M) * self.DASH_PERIOD_M
        for body, y, j in zip(self._dashes, self._dash_y, self._dash_k):
            p.resetBasePositionAndOrientation(body, [base + j * self.DASH_PERIOD_M, y, 0.002], [0, 0, 0, 1],
                                              physicsClientId=self.cid)
        used = {c: 0 for c in CLASS_SPECS}
        parked = []
        for g in truths:
            if abs(g.position_m[0] - ex) > self.VIEW_M:
                continue
            pool = self._pool[g.cls]
            if used[g.cls] == len(pool):
                pool.append(self._vehicle_body(g.cls))
            body = pool[used[g.cls]]
            used[g.cls] += 1
            q = p.getQuaternionFromEuler([0, 0, g.heading_rad])
            p.resetBasePositionAndOrientation(body, list(g.position_m), q, physicsClientId=self.cid)
        for c, pool in self._pool.items():
            for body in pool[used[c]:]:
                p.resetBasePositionAndOrientation(body, [0, 0, -50], [0, 0, 0, 1], physicsClientId=self.cid)
                parked.append(body)
        k = cam.intrinsics
        cam_to_world = ego_pose.matrix @ cam.extrinsics.matrix
        if self.caster is not None:
            # the camera moves every frame: no static layer to keep; the parked vehicles (under the road) are
            # left out rather than cast and hidden
            rgb, _, _ = self.caster.render(cam_to_world, k, NEAR_CLIP_M, FAR_CLIP_M, exclude=parked, layer=False)
            return rgb
        eye = cam_to_world[:3, 3]
        fwd = cam_to_world[:3, 2]
        up = -cam_to_world[:3, 1]
        view = p.computeViewMatrix(eye.tolist(), (eye + fwd).tolist(), up.tolist(), physicsClientId=self.cid)
        proj = _projection_from_intrinsics(k, near=NEAR_CLIP_M, far=FAR_CLIP_M)
        _, _, rgba, _, _ = p.getCameraImage(k.width, k.height, view, proj, renderer=p.ER_TINY_RENDERER,
                                            flags=p.ER_NO_SEGMENTATION_MASK, shadow=0,
                                            lightDirection=list(LIGHT_DIRECTION), physicsClientId=self.cid)
        img = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[:, :, :3]
        return np.ascontiguousarray(img)


def _projection_from_intrinsics(k: CameraIntrinsics, near: float, far: float) -> list[float]:
    """OpenGL projection (column-major 16 floats) reproducing the pinhole ``k``.

    Pixel centres at integer coordinates: the OpenGL viewport maps NDC x = -1 to
    the left edge of pixel 0, i.e. to pixel coordinate -0.5.
    """
    w, h = k.width, k.height
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * k.fx / w
    m[1, 1] = 2.0 * k.fy / h
    m[0, 2] = 1.0 - 2.0 * (k.cx + 0.5) / w
    m[1, 2] = 2.0 * (k.cy + 0.5) / h - 1.0
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m.T.ravel().tolist()
