"""The PyBullet side of ``PersonFollowing-v0``: one client with the scene, the IR array and the colour camera.

:class:`FollowCamera` samples the IR array and renders the camera at the rig pose of each step, and
measures how well the camera sees the target without rendering: :data:`VIS_POINTS` points on the
target's body (4 heights x 3 across its torso, perpendicular to the line of sight, and the head's centre;
all on the body of a standing person seen from any side) are projected into
the image and joined to the camera by one ``rayTestBatch``; the visible fraction is the share of points
inside the image whose ray first hits the target. The target's box is the projection of its links'
axis-aligned boxes (px, clipped to the image).

The image and its optical-axis depth come from the colour camera's renderer (``params.renderer``; the
ray caster by default, see :mod:`sim.indoor.camera_base`).
"""

from __future__ import annotations

import numpy as np

from sensors.records import CameraFrame, ImageTruth, Pose
from sensors.rig import Rig
from sim._pybullet import p
from sim.indoor.camera_base import occlusion_level
from sim.indoor.color_camera import ColorCamera
from sim.indoor.ir import SharpIRArray
from sim.indoor.scene import Scene

VIS_HEIGHTS = (0.55, 0.62, 0.69, 0.76)
"""Heights of the torso's visibility points, as fractions of the person's stature (the torso spans 0.48-0.82)."""
VIS_ACROSS = (-0.8, 0.0, 0.8)
"""Their offsets across the body, as fractions of half the torso's smaller side (so they lie on the torso
from any side)."""
VIS_HEAD = 0.935
"""Height of the one more point, on the head's centre (fraction of the stature)."""
VIS_POINTS = len(VIS_HEIGHTS) * len(VIS_ACROSS) + 1
MAX_IMAGE_SIDE = 4096


def _size(value, name: str, spec) -> tuple[int, int]:
    if value is None:
        return spec.width, spec.height
    try:
        w, h = (int(v) for v in value)
        ok = tuple(value) == (w, h) and 1 <= w <= MAX_IMAGE_SIDE and 1 <= h <= MAX_IMAGE_SIDE
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"PersonFollowing-v0: {name}: expected (width, height) in px, 1..{MAX_IMAGE_SIDE}, "
                         f"got {value!r}")
    return w, h


class FollowCamera:
    """The env's PyBullet client (``client``), ``scene``, IR array and colour camera (``size`` = (W, H) px of
    the observation image; ``render_size`` of :meth:`view`)."""

    def __init__(self, sc, rig: Rig, image_size=None, render_size=(320, 240)):
        spec = next(c for c in rig.camera if c.kind == "rgb" and (sc.task.camera in (None, c.name)))
        self.size = _size(image_size, "image_size", spec)
        rsize = _size(render_size, "render_size", spec)
        self.client = p.connect(p.DIRECT)
        try:
            self.scene = Scene(sc, self.client)
            self.ir = SharpIRArray(rig, self.client)
            self.camera = ColorCamera(spec.model_copy(update={"width": self.size[0], "height": self.size[1]}), rig.pose)
            self.viewer = ColorCamera(spec.model_copy(update={"width": rsize[0], "height": rsize[1]}), rig.pose,
                                      noise=False)
        except BaseException:
            p.disconnect(physicsClientId=self.client)
            raise
        self.spec = spec
        h = np.asarray(VIS_HEIGHTS)[:, None] * np.ones(len(VIS_ACROSS))
        a = np.ones(len(VIS_HEIGHTS))[:, None] * np.asarray(VIS_ACROSS)
        self._vis_h, self._vis_a = np.append(h.reshape(-1), VIS_HEAD), np.append(a.reshape(-1), 0.0)

    def sample_ir(self, pose: Pose, t: float, rng: np.random.Generator):
        """The IR array's readings at ``t`` (s) with the rig at ``pose`` (rig -> world)."""
        self.ir.set_rig_pose(pose)
        self.camera.set_rig_pose(pose)
        return self.ir.sample(self.client, t, rng)

    def _render(self, cam: ColorCamera) -> tuple[np.ndarray, np.ndarray]:
        r = cam.render(self.client)
        return r.rgb, r.z

    def capture(self, pose: Pose, t: float, rng: np.random.Generator, want_depth: bool):
        """``(CameraFrame, depth uint16 mm or None)`` at ``t`` (s), the rig at ``pose``."""
        cam = self.camera
        cam.set_rig_pose(pose)
        rgb, z = self._render(cam)
        frame = CameraFrame(float(t), cam.name, cam.lit_color(rgb, t, rng), cam.intrinsics, cam.extrinsics)
        if not want_depth:
            return frame, None
        ok = (z >= self.spec.min_range_m) & (z <= self.spec.max_range_m)
        mm = np.where(ok, np.minimum(np.rint(z * 1000.0), np.iinfo(np.uint16).max), 0).astype(np.uint16)
        return frame, mm

    def view(self, pose: Pose) -> np.ndarray:
        """The ``rgb_array`` render: the colour camera's view at ``render_size``, noise-free."""
        self.viewer.set_rig_pose(pose)
        return np.ascontiguousarray(self._render(self.viewer)[0])

    def target_visibility(self, human) -> dict:
        """``fraction`` (0..1), ``px`` (u, v of the torso centre, NaN when behind the camera) and ``in_image``
        (share of the points inside the image) of ``human`` as the camera at its last pose sees it (see the
        module docstring)."""
        cam = self.camera
        pos, _, _, _ = human.state
        eye = np.asarray(cam.pose.position_m, dtype=float)
        H, half = human.dims.height, 0.5 * min(human.dims.torso_width, human.dims.torso_depth)
        los = np.array([pos[0] - eye[0], pos[1] - eye[1]])
        n = np.hypot(*los)
        across = np.array([-los[1], los[0]]) / n if n > 1e-9 else np.array([1.0, 0.0])
        pts = np.column_stack([pos[0] + across[0] * half * self._vis_a, pos[1] + across[1] * half * self._vis_a,
                               H * self._vis_h])
        uv, zc = cam.project(pts)
        W, Hp = cam.intrinsics.width, cam.intrinsics.height
        inside = (zc > cam.near) & (uv[:, 0] >= -0.5) & (uv[:, 0] <= W - 0.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] <= Hp - 0.5)
        d = pts - eye
        ends = pts + 0.3 * d / np.linalg.norm(d, axis=1, keepdims=True)
        res = p.rayTestBatch(np.repeat(eye[None], len(pts), axis=0), ends, numThreads=1, physicsClientId=self.client)
        clear = np.array([r[0] == human.body for r in res])
        frac = float(np.mean(inside & clear))
        centre = np.array([[pos[0], pos[1], 0.65 * H]])
        cuv, cz = cam.project(centre)
        px = (float(cuv[0, 0]), float(cuv[0, 1])) if cz[0] > cam.near else (np.nan, np.nan)
        return {"fraction": frac, "px": px, "in_image": float(np.mean(inside))}

    def image_truth(self, human, vis: dict) -> ImageTruth:
        """The camera's :class:`ImageTruth` of ``human`` (its box, and ``vis`` from :meth:`target_visibility`),
        the scene and camera posed as they were for ``vis``."""
        cam = self.camera
        pos = human.state[0]
        box = self._box(human)
        xyz = cam.to_camera(np.array([[pos[0], pos[1], 0.65 * human.dims.height]]))[0]
        frac = vis["fraction"]
        return ImageTruth(camera=cam.name, box_xyxy=box, visible_fraction=frac, in_image_fraction=vis["in_image"],
                          occlusion=occlusion_level(frac) if box is not None else "out_of_view",
                          in_view=box is not None, xz_m=(float(xyz[0]), float(xyz[2])),
                          camera_xyz_m=tuple(float(v) for v in xyz))

    def _box(self, human):
        """The projected box (px, clipped to the image) of the links' AABBs, or ``None`` when not in view."""
        cam = self.camera
        boxes = np.asarray([p.getAABB(human.body, i, physicsClientId=self.client)
                            for i in range(-1, human.num_links)], dtype=float)          # (L, 2, 3)
        sel = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        corners = boxes[:, sel, [0, 1, 2]].reshape(-1, 3)
        uv, zc = cam.project(corners)
        if np.any(zc <= cam.near):
            return None
        W, H = cam.intrinsics.width, cam.intrinsics.height
        x0, y0 = max(uv[:, 0].min(), -0.5), max(uv[:, 1].min(), -0.5)
        x1, y1 = min(uv[:, 0].max(), W - 0.5), min(uv[:, 1].max(), H - 0.5)
        if x1 <= x0 or y1 <= y0:
            return None
        return (float(x0), float(y0), float(x1), float(y1))

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client is not None:
            try:
                p.disconnect(physicsClientId=self.client)
            except Exception:  # already gone (interpreter shutdown)
                pass
            self.client = None
