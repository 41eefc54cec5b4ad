"""What every PyBullet-rendered indoor camera shares: pinhole rendering, lighting and image ground truth.

:class:`RenderedCamera` is the base of the Kinect-like RGB-D camera
(:mod:`sim.indoor.kinect`) and the colour camera (:mod:`sim.indoor.color_camera`);
a subclass names its ``KIND`` (the :class:`sensors.CameraSpec` ``kind`` it
accepts) and its ``DEFAULT_PARAMS`` and turns a raw :class:`Render` into its
frame record.

Geometry
--------
Everything comes from the :class:`sensors.CameraSpec`: image size, field of
view (hence the pinhole :class:`sensors.CameraIntrinsics`) and the optical
frame's pose in the rig (OpenCV's x right, y down, z forward). The camera's
pose in the world is ``rig_pose @ spec.extrinsics``; :meth:`RenderedCamera.set_rig_pose`
moves it (a rig on a moving platform), which only rebuilds the view matrix
and the world -> optical transform.

PyBullet renders with an OpenGL-style view matrix (camera x right, y up, looking
down -z) and projection matrix; :func:`projection_matrix` builds the latter
from the pinhole intrinsics so that a point at optical-frame ``(X, Y, Z)`` lands
on pixel ``(fx X/Z + cx, fy Y/Z + cy)`` with pixel centres on integer
coordinates (``cx = (W-1)/2``), exactly the convention of
:class:`sensors.CameraIntrinsics`.

Renderers (``params.renderer``)
-------------------------------
``"raycast"`` (the default) ray casts the scene's primitives with numpy
(:class:`sim.indoor.raycast.RayCaster`): exact depth, and for a camera that
stands still only the moving bodies are re-cast each frame. ``"tiny"`` is
PyBullet's TinyRenderer (CPU, portable; the EGL plugin is not used -- it
crashed on Mesa llvmpipe here), the reference the ray caster is tested
against; its depth buffer ``d`` in [0, 1] is the non-linear OpenGL one, and the
metric distance along the optical axis is ``z = far*near / (far - (far -
near) * d)`` (:func:`depth_from_buffer`; exactly the optical-frame Z). Both give
the same colours for the same scene up to the rims of round shapes, which
TinyRenderer draws as polygons.

Colour
------
The renderer's RGB, multiplied by the lighting schedule of ``params.lighting``
(:class:`sim.physics.lighting.LightingSchedule`), plus pixel noise ``round(N(0,
color_noise))`` (8-bit units), clipped to uint8 (:func:`sim.physics.kinect_noise.lit_color`).

Ground truth (:meth:`RenderedCamera.ground_truth`)
--------------------------------------------------
For every annotated body the frame's segmentation mask gives its *visible*
pixels. Its *full* silhouette needs its unoccluded extent: the 8 corners of
every link AABB are projected to get a window that surely contains the body;
if no other body is seen in that window nearer than the body's far side,
the full silhouette is the visible one; otherwise the window alone is
re-rendered without those nearer bodies (the ray caster leaves them out; for
TinyRenderer they are moved out of the way and put back), so the cost is
proportional to the window's area. ``visible_fraction`` = visible pixels / full-silhouette
pixels; ``occlusion`` = ``"none"`` / ``"partial"`` / ``"full"`` (visible fraction
below :data:`PARTIAL_OCCLUSION_BELOW` / :data:`FULL_OCCLUSION_BELOW`) or
``"out_of_view"``. Boxes are ``[x0, y0, x1, y1]`` in pixel coordinates of the
intrinsics (pixel ``i`` spans ``[i - 0.5, i + 0.5]``), ``None`` when empty.
``xz_m`` is the body's vertical axis (base position at the height of its AABB
centre) in the camera's optical frame: ``[x (right), z (forward)]`` (m);
``position_rig_m`` is the ground-contact point in the rig frame of the rig
pose the camera has at that moment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, GroundTruth, ImageTruth, Pose
from sensors.rig import CameraSpec
from sim._pybullet import p
from sim.physics.kinect_noise import lit_color
from sim.physics.lighting import LightingSchedule

# OpenCV optical frame -> OpenGL camera frame (x right, y up, z backward)
_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])
_FAR_AWAY = (0.0, 0.0, -1000.0)

FULL_OCCLUSION_BELOW = 0.10
"""Visible fraction under which a body counts as fully occluded (``occlusion = "full"``):
a sliver seen through a gap between an occluder's legs is not a trackable target, and
a human annotator (e.g. of the Princeton benchmark) would mark the frame occluded."""
PARTIAL_OCCLUSION_BELOW = 0.95
"""Visible fraction under which a body counts as partially occluded."""
MIN_FPS, MAX_FPS = 0.1, 240.0
"""Range of a camera's frame rate (Hz, ``params.fps``)."""
RENDERERS = ("raycast", "tiny")
"""Values of a camera's ``params.renderer``: the numpy ray caster (the default) or PyBullet's TinyRenderer."""
DEFAULT_RENDERER = RENDERERS[0]


def check_renderer(value, camera: str) -> str:
    """``value`` if it is one of :data:`RENDERERS`, else a one-line ``InputError`` naming camera ``camera``'s
    ``params.renderer``."""
    if value not in RENDERERS:
        raise InputError(f"camera {camera!r}", "params.renderer",
                         f"expected one of {', '.join(map(repr, RENDERERS))}, got {value!r}")
    return value
MIN_NEAR_M, MAX_FAR_M = 0.01, 1000.0
"""Closest near and farthest far clip plane (m, ``params.near_m`` / ``params.far_m``): a near plane at 0 leaves
no depth resolution (every depth reads 0)."""


def occlusion_level(visible_fraction: float) -> str:
    """``"none"``, ``"partial"`` or ``"full"`` from a visible fraction (see the thresholds)."""
    if visible_fraction < FULL_OCCLUSION_BELOW:
        return "full"
    if visible_fraction < PARTIAL_OCCLUSION_BELOW:
        return "partial"
    return "none"


def projection_matrix(intr: CameraIntrinsics, near: float, far: float) -> np.ndarray:
    """4x4 OpenGL projection for pinhole ``intr`` (pixel centres on integers); ``near``/``far`` in m."""
    w, h = intr.width, intr.height
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * intr.fx / w
    # TinyRenderer samples a pixel at the integer corner of its viewport cell (x_vp = i, rows counted from
    # the bottom), not at the cell's centre: these offsets put pixel (u, v) of ``intr`` exactly there
    m[0, 2] = 1.0 - 2.0 * intr.cx / w
    m[1, 1] = 2.0 * intr.fy / h
    m[1, 2] = (2.0 * intr.cy + 2.0) / h - 1.0
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def view_matrix(camera_to_world: Pose) -> np.ndarray:
    """4x4 OpenGL view matrix (world -> GL camera) for an optical frame pose."""
    return np.linalg.inv(camera_to_world.matrix @ _CV_TO_GL)


def _gl(m: np.ndarray) -> list[float]:
    return [float(v) for v in m.T.reshape(-1)]  # column-major


def depth_from_buffer(d: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric depth (m) along the optical axis from PyBullet's depth buffer."""
    d = np.asarray(d, dtype=np.float64)
    return (far * near / (far - (far - near) * d)).astype(np.float32)


@dataclass
class Render:
    """One raw render: ``rgb`` (H,W,3) uint8, ``z`` (H,W) float32 m, ``seg`` (H,W) int32 body ids (-1 none)."""

    rgb: np.ndarray
    z: np.ndarray
    seg: np.ndarray


class RenderedCamera:
    """A PyBullet-rendered pinhole camera with lighting and image ground truth (see the module docstring).

    ``spec`` the camera (its ``kind`` must be the subclass's ``KIND``); ``rig_pose``
    rig -> world (:meth:`set_rig_pose` moves it). ``params`` override
    ``spec.params``; every name must be one of ``DEFAULT_PARAMS``. Common
    params: ``fps`` (Hz), ``near_m``/``far_m`` (m, the render's clip planes),
    ``color_noise`` (8-bit units), ``noise`` (bool), ``lighting`` (a schedule).
    """

    KIND = ""
    DEFAULT_PARAMS: dict = {}

    def __init__(self, spec: CameraSpec, rig_pose: Pose | None = None, **params):
        if spec.kind != self.KIND:
            raise InputError(f"camera {spec.name!r}", "kind", f"expected {self.KIND!r}, got {spec.kind!r}")
        unknown = set(spec.params) | set(params)
        unknown -= set(self.DEFAULT_PARAMS)
        if unknown:
            raise InputError(f"camera {spec.name!r}", f"params.{sorted(unknown)[0]}",
                             f"unknown parameter; known: {', '.join(self.DEFAULT_PARAMS)}")
        self.spec = spec
        self.params = {**self.DEFAULT_PARAMS, **spec.params, **params}
        self.name = spec.name
        self.intrinsics = spec.intrinsics
        self.extrinsics = spec.extrinsics  # optical -> rig
        self.near = self._number("near_m")
        self.far = self._number("far_m")
        if not (MIN_NEAR_M <= self.near < self.far <= MAX_FAR_M):
            raise InputError(f"camera {spec.name!r}", "params.near_m",
                             f"expected {MIN_NEAR_M} <= near_m < far_m <= {MAX_FAR_M} (m), got {self.near} and "
                             f"{self.far}")
        if spec.kind == "rgbd" and not (spec.min_range_m < self.far and spec.max_range_m > self.near):
            raise InputError(f"camera {spec.name!r}", "min_range_m",
                             f"the valid depth range [{spec.min_range_m}, {spec.max_range_m}] m lies outside the "
                             f"rendered range [near_m, far_m] = [{self.near}, {self.far}] m: every depth pixel "
                             f"would be invalid")
        fps = self._number("fps")
        if not (MIN_FPS <= fps <= MAX_FPS):
            raise InputError(f"camera {spec.name!r}", "params.fps",
                             f"expected {MIN_FPS} <= fps <= {MAX_FPS} (Hz), got {fps}")
        self.period_s = 1.0 / fps
        self.renderer = check_renderer(self.params["renderer"], spec.name)
        self._casters: dict = {}
        self.lighting = LightingSchedule.from_params(self.params["lighting"], where=f"camera {spec.name!r}")
        self._proj = _gl(projection_matrix(self.intrinsics, self.near, self.far))
        self.set_rig_pose(rig_pose or Pose())
        self._objects: dict[str, tuple[int, str]] = {}
        self._last: dict[str, tuple[float, np.ndarray]] = {}
        self._background: set[int] = set()

    def _number(self, name: str) -> float:
        """``params[name]`` as a finite float, else an :class:`InputError`."""
        v = self.params[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"camera {self.spec.name!r}", f"params.{name}", f"expected a finite number, got {v!r}")
        return float(v)

    def set_rig_pose(self, rig_pose: Pose) -> None:
        """Place the rig (rig -> world) for the next renders and ground truth."""
        self.rig_pose = rig_pose
        self.pose = rig_pose.compose(self.extrinsics)  # optical -> world
        self._view = _gl(view_matrix(self.pose))
        self._world_to_cam = self.pose.inverse()
        self._world_to_rig = rig_pose.inverse()

    # --- rendering ---------------------------------------------------------------
    def render(self, client: int, intr: CameraIntrinsics | None = None, *, color: bool = True,
               exclude=()) -> Render:
        """Render the scene of ``client`` (whole image, or the window of ``intr``) without the bodies ``exclude``."""
        intr = intr or self.intrinsics
        if self.renderer == "raycast":
            caster = self._casters.get(client)
            if caster is None:
                from sim.indoor.raycast import RayCaster

                caster = self._casters[client] = RayCaster(client)
            rgb, z, seg = caster.render(self.pose.matrix, intr, self.near, self.far, color=color, exclude=exclude,
                                        layer=intr is self.intrinsics)
            return Render(rgb if color else np.zeros((0, 0, 3), np.uint8), z, seg)
        if exclude:
            return self._render_without(client, intr, list(exclude), color)
        proj = self._proj if intr is self.intrinsics else _gl(projection_matrix(intr, self.near, self.far))
        w, h, rgba, depth, seg = p.getCameraImage(
            intr.width, intr.height, self._view, proj,
            renderer=p.ER_TINY_RENDERER, shadow=0, physicsClientId=client,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)
        z = depth_from_buffer(np.asarray(depth, dtype=np.float32).reshape(h, w), self.near, self.far)
        seg = np.asarray(seg, dtype=np.int32).reshape(h, w)
        return Render(rgba[:, :, :3] if color else rgba[:0, :0, :3], z, seg)

    def _render_without(self, client: int, intr: CameraIntrinsics, bodies: list[int], color: bool) -> Render:
        """TinyRenderer's render with ``bodies`` moved out of the way for it (and put back)."""
        saved = [(i, p.getBasePositionAndOrientation(i, physicsClientId=client)) for i in bodies]
        try:
            for i, _ in saved:
                p.resetBasePositionAndOrientation(i, _FAR_AWAY, (0, 0, 0, 1), physicsClientId=client)
            return self.render(client, intr, color=color)
        finally:
            for i, (pos, orn) in saved:
                p.resetBasePositionAndOrientation(i, pos, orn, physicsClientId=client)

    def lit_color(self, rgb: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray:
        """Colour image under the lighting of time ``t`` (s), with pixel noise; uint8 RGB."""
        return lit_color(rgb, self.lighting.factors(t), self.params, rng)

    # --- which bodies get ground truth --------------------------------------------------
    def annotate(self, objects: Mapping[str, int], cls: str | Mapping[str, str] = "person", background=()) -> None:
        """Emit image ground truth for these bodies: ``{object_id: pybullet body id}``.

        ``background``: body ids that can never hide an annotated body (the
        floor seen from above, the walls behind); they are never moved for
        the full-silhouette pass.
        """
        self._background |= {int(b) for b in background}
        for oid, body in objects.items():
            c = cls if isinstance(cls, str) else cls.get(oid, "object")
            self._objects[oid] = (int(body), c)

    def annotate_scene(self, scene) -> None:
        """Annotate every person and static occluder of a :class:`sim.indoor.scene.Scene`
        (the floor, walls and ceiling are background)."""
        self.annotate({h.id: h.body for h in scene.humans}, "person")
        self.annotate({scene.body_names[b]: b for _, b in scene.occluders}, "occluder")
        bg = [scene.floor, *getattr(scene, "walls", [])]
        if getattr(scene, "ceiling", None) is not None:
            bg.append(scene.ceiling)
        self._background |= {int(b) for b in bg}

    # --- ground truth ----------------------------------------------------------------
    def project(self, points_world) -> tuple[np.ndarray, np.ndarray]:
        """Pixels ``(N, 2)`` and optical depths ``(N,)`` (m) of world points ``(N, 3)``."""
        pc = self._world_to_cam.apply(np.asarray(points_world, dtype=float).reshape(-1, 3))
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.intrinsics.fx * pc[:, 0] / z + self.intrinsics.cx
            v = self.intrinsics.fy * pc[:, 1] / z + self.intrinsics.cy
        return np.stack([u, v], axis=1), z

    def to_camera(self, points_world) -> np.ndarray:
        """World points ``(N, 3)`` in the optical frame (m)."""
        return self._world_to_cam.apply(np.asarray(points_world, dtype=float).reshape(-1, 3))

    @staticmethod
    def _box(mask: np.ndarray, u0: int = 0, v0: int = 0):
        # first and last occupied row and column (two boolean reductions; cheaper than np.nonzero)
        rows, cols = mask.any(axis=1), mask.any(axis=0)
        if not rows.any():
            return None
        y0, y1 = int(rows.argmax()), len(rows) - 1 - int(rows[::-1].argmax())
        x0, x1 = int(cols.argmax()), len(cols) - 1 - int(cols[::-1].argmax())
        return (float(x0 + u0 - 0.5), float(y0 + v0 - 0.5), float(x1 + u0 + 0.5), float(y1 + v0 + 0.5))

    def _window(self, uv: np.ndarray, zc: np.ndarray) -> tuple[int, int, int, int] | None:
        """The pixel window ``(u0, v0, u1, v1)`` that surely holds projected corners ``uv``
        (depths ``zc``), or ``None`` when they are all behind the camera or off the image."""
        W, H = self.intrinsics.width, self.intrinsics.height
        if np.all(zc <= self.near):
            return None
        if np.any(zc <= self.near):  # straddles the camera plane: use the whole image
            return 0, 0, W, H
        u0 = int(max(0, math.floor(uv[:, 0].min() - 1)))
        v0 = int(max(0, math.floor(uv[:, 1].min() - 1)))
        u1 = int(min(W, math.ceil(uv[:, 0].max() + 2)))
        v1 = int(min(H, math.ceil(uv[:, 1].max() + 2)))
        return None if u1 <= u0 or v1 <= v0 else (u0, v0, u1, v1)

    def image_truth(self, client: int, body: int, render: Render) -> dict:
        """Visible/full boxes, pixel counts and visible fraction of ``body`` in a raw render
        (keyword arguments of :class:`sensors.ImageTruth`)."""
        seg = render.seg
        visible = seg == body
        n_vis = int(visible.sum())
        uv, zc = self.project(_link_aabb_corners(client, body))
        info = {"visible_box_xyxy": self._box(visible), "visible_pixels": n_vis}
        window = self._window(uv, zc)
        if window is None:
            info.update(box_xyxy=None, full_pixels=0, visible_fraction=0.0, in_view=False, occlusion="out_of_view")
            return info
        u0, v0, u1, v1 = window
        win = seg[v0:v1, u0:u1]
        z_far = np.float32(zc.max())
        # bodies seen in the window, nearer there than the body's far side, may hide part of it
        near = win[(render.z[v0:v1, u0:u1] < z_far) & (win >= 0) & (win != body)]
        hiders = [int(i) for i in np.unique(near) if int(i) not in self._background]
        if not hiders:
            full_mask, fu0, fv0 = visible, 0, 0
        else:
            full_mask, fu0, fv0 = self._unoccluded(client, body, hiders, window), u0, v0
        n_full = int(full_mask.sum())
        n_full = max(n_full, n_vis)
        frac = (n_vis / n_full) if n_full else 0.0
        info.update(
            box_xyxy=self._box(full_mask, fu0, fv0) if n_full else None,
            full_pixels=n_full,
            visible_fraction=frac,
            in_view=bool(n_full),
            occlusion=occlusion_level(frac) if n_full else "out_of_view",
        )
        return info

    def _unoccluded(self, client: int, body: int, hiders: list[int], window) -> np.ndarray:
        """``body``'s mask in ``window`` rendered without the ``hiders``."""
        u0, v0, u1, v1 = window
        sub = CameraIntrinsics(u1 - u0, v1 - v0, self.intrinsics.fx, self.intrinsics.fy,
                               self.intrinsics.cx - u0, self.intrinsics.cy - v0)
        return self.render(client, sub, color=False, exclude=hiders).seg == body

    def ground_truth(self, client: int, t: float, object_id: str, body: int, render: Render, cls: str = "person",
                     velocity_mps=None, heading_rad: float | None = None) -> GroundTruth:
        """A :class:`GroundTruth` for ``body`` with the image truth of this camera in ``image``."""
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
        lo, hi = _body_aabb(client, body)
        centre = np.array([pos[0], pos[1], 0.5 * (lo[2] + hi[2])])
        xyz_c = self.to_camera(centre)[0]
        # ground-contact centre: the base's x, y and the lowest point (a person's base is on
        # the floor already; a box occluder's base is its centre)
        pos_np = np.array([pos[0], pos[1], min(float(pos[2]), float(lo[2]))])
        if velocity_mps is None:
            prev = self._last.get(object_id)
            velocity_mps = (pos_np - prev[1]) / (t - prev[0]) if prev is not None and t > prev[0] else np.zeros(3)
        self._last[object_id] = (float(t), pos_np)
        if heading_rad is None:
            heading_rad = float(p.getEulerFromQuaternion(orn)[2])
        image = ImageTruth(camera=self.name, **self.image_truth(client, body, render),
                           xz_m=(float(xyz_c[0]), float(xyz_c[2])), camera_xyz_m=tuple(float(v) for v in xyz_c))
        rig_xyz = self._world_to_rig.apply(pos_np)
        return GroundTruth(
            t=float(t), object_id=object_id, cls=cls, position_m=tuple(float(v) for v in pos_np),
            heading_rad=float(heading_rad), velocity_mps=tuple(float(v) for v in np.asarray(velocity_mps, dtype=float)),
            size_m=tuple(float(v) for v in (hi - lo)), position_rig_m=tuple(float(v) for v in rig_xyz),
            bbox_min_m=tuple(float(v) for v in lo), bbox_max_m=tuple(float(v) for v in hi), image=image,
        )


def _link_aabb_corners(client: int, body: int) -> np.ndarray:
    boxes = [p.getAABB(body, -1, physicsClientId=client)]
    boxes += [p.getAABB(body, i, physicsClientId=client) for i in range(p.getNumJoints(body, physicsClientId=client))]
    arr = np.asarray(boxes, dtype=float)  # (L, 2, 3)
    sel = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])  # (8, 3)
    corners = arr[:, sel, [0, 1, 2]]  # (L, 8, 3)
    return corners.reshape(-1, 3)


def _body_aabb(client: int, body: int) -> tuple[np.ndarray, np.ndarray]:
    c = _link_aabb_corners(client, body)
    return c.min(axis=0), c.max(axis=0)
