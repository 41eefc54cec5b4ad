"""A CPU ray caster for the indoor scene: the same images as TinyRenderer, from analytic primitives.

The indoor scene is built from PyBullet primitives only (boxes, spheres,
cylinders; :mod:`sim.indoor.scene`, :mod:`sim.indoor.humans`). Instead of
tessellating them and rasterising triangles, :class:`RayCaster` intersects every
pixel's ray with the primitives exactly, vectorised with numpy, and culls in
screen space: a primitive is tested only against the pixels of the window its
bounding box (a box face: its near-clipped outline) projects to. PyBullet stays
the scene -- bodies, link poses, articulation -- and is read every render
(``getBasePositionAndOrientation``, ``getLinkStates``).

Static layer
------------
Bodies without joints whose pose has not changed since the previous render
form the *static layer* (the room, the occluders). For a camera that has not
moved, the layer's depth, primitive index and shade buffers are kept, and
each render starts from a copy of them and casts only the moving bodies --
the people. The output is the same bit for bit with or without the layer (the
z-buffer test is the same comparison either way).

What it reproduces of TinyRenderer (``tests/sim/indoor/test_raycast.py``
bounds the differences on the shipped scenes)
--------------------------------------------------------------------------
* pixel centres on integer coordinates of :class:`sensors.CameraIntrinsics`;
  the ray of pixel ``(u, v)`` is ``((u - cx)/fx, (v - cy)/fy, 1)`` in the optical
  frame, so its parameter at a hit *is* the optical depth ``z`` (m);
* back faces culled and geometry nearer than the near plane clipped away: a
  primitive is seen only where the ray enters it at ``z >= near``; nothing
  beyond ``far`` is drawn (``z = far``, segmentation -1 there);
* colour ``floor(a * (AMBIENT + SPECULAR + DIFFUSE * max(0, n . l)))`` with
  ``a = floor(255 * rgba)`` the 8-bit albedo, ``n`` the world normal and ``l``
  :data:`LIGHT_DIRECTION` (PyBullet's default light for a z-up world, no shadows);
  :data:`BACKGROUND_RGB` where nothing is hit.

Cylinders and spheres are exact here, so their silhouettes differ from
TinyRenderer's polygons by a fraction of a pixel at the rim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraIntrinsics
from sim._pybullet import p

AMBIENT, DIFFUSE, SPECULAR, SHININESS = 0.6, 0.35, 0.05, 2.0
"""TinyRenderer's shading (PyBullet's defaults): ambient, diffuse and specular weight, specular exponent."""
LIGHT_DIRECTION = np.array([-50.0, 30.0, 100.0]) / np.linalg.norm([-50.0, 30.0, 100.0])
"""Unit vector towards the light in the world (PyBullet's default light for a z-up world)."""
BACKGROUND_RGB = (255, 255, 255)
"""Colour (8-bit RGB) where no primitive is hit."""

_BOX, _SPHERE, _CYLINDER = 0, 1, 2


@dataclass
class _Prim:
    """One analytic primitive: ``kind``, ``size`` (box half extents; sphere ``(r,)``; cylinder ``(r, half length)``,
    m), its pose in its link frame (4x4), the body and link it belongs to and its 8-bit albedo (3,)."""

    body: int
    link: int
    kind: int
    size: tuple
    local: np.ndarray
    albedo: np.ndarray


def _matrix(pos, orn) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    m[:3, 3] = pos
    return m


def _prims_of(client: int, body: int) -> list[_Prim]:
    """The analytic primitives of ``body``'s visual shapes (``InputError`` for a mesh or a plane)."""
    out = []
    for v in p.getVisualShapeData(body, physicsClientId=client):
        link, geom, dims, pos, orn, rgba = v[1], v[2], v[3], v[5], v[6], v[7]
        if rgba[3] == 0:  # TinyRenderer skips fully transparent shapes too
            continue
        local = _matrix(pos, orn)
        albedo = np.floor(255.0 * np.asarray(rgba[:3], dtype=np.float64))
        if geom == p.GEOM_BOX:
            out.append(_Prim(body, link, _BOX, tuple(0.5 * float(d) for d in dims), local, albedo))
        elif geom == p.GEOM_SPHERE:
            out.append(_Prim(body, link, _SPHERE, (float(dims[0]),), local, albedo))
        elif geom in (p.GEOM_CYLINDER, p.GEOM_CAPSULE):
            length, r = float(dims[0]), float(dims[1])
            out.append(_Prim(body, link, _CYLINDER, (r, length / 2), local, albedo))
            if geom == p.GEOM_CAPSULE:  # the hemispherical caps
                for s in (-1.0, 1.0):
                    cap = local.copy()
                    cap[:3, 3] += local[:3, 2] * s * length / 2
                    out.append(_Prim(body, link, _SPHERE, (r,), cap, albedo))
        else:
            raise InputError(f"PyBullet body {body}", f"link {link}",
                             "the ray-cast renderer draws boxes, spheres, cylinders and capsules only; "
                             "use the camera parameter renderer = \"tiny\" for meshes and planes")
    return out


def _packed(rgb) -> np.uint32:
    """An 8-bit RGB colour as one RGBx pixel of a :class:`_Buffers` colour buffer (native byte order)."""
    return np.array([*rgb, 0], dtype=np.uint8).view(np.uint32)[0]


class _Buffers:
    """One render's z-buffer (m), segmentation (body id, -1 none) and colour (or None).

    The colour is kept as one uint32 per pixel (its bytes R, G, B, unused): a flat face's colour is then one
    masked scalar copy, several times faster than a masked copy into three interleaved uint8 channels.
    :attr:`rgb` is the channels' view, :meth:`rgb_image` the (H, W, 3) image."""

    def __init__(self, h: int, w: int, far: float, color: bool):
        self.z = np.full((h, w), np.float32(far), dtype=np.float32)
        self.seg = np.full((h, w), -1, dtype=np.int32)
        self.px = np.full((h, w), _packed(BACKGROUND_RGB), dtype=np.uint32) if color else None

    def _rgbx(self) -> np.ndarray:
        """The colour buffer's bytes as (H, W, 4) uint8."""
        return self.px.view(np.uint8).reshape(*self.px.shape, 4)

    @property
    def rgb(self) -> np.ndarray | None:
        """The colour's (H, W, 3) uint8 RGB view (writable, not contiguous)."""
        return None if self.px is None else self._rgbx()[:, :, :3]

    def rgb_image(self) -> np.ndarray | None:
        """The colour as a contiguous (H, W, 3) uint8 RGB image."""
        if self.px is None:
            return None
        import cv2  # dropping the fourth byte: numpy's strided copy is about 50x slower

        return cv2.cvtColor(self._rgbx(), cv2.COLOR_RGBA2RGB)

    def copy(self, color: bool) -> "_Buffers":
        b = _Buffers.__new__(_Buffers)
        b.z, b.seg = self.z.copy(), self.seg.copy()
        b.px = self.px.copy() if color else None
        return b


class RayCaster:
    """Renders a PyBullet client's scene by ray casting its visual primitives (see the module docstring)."""

    def __init__(self, client: int, light_direction: np.ndarray = LIGHT_DIRECTION):
        """``light_direction``: unit vector towards the light, world frame (PyBullet's default light unless the
        scene's renderer was given another, as the highway camera's is)."""
        self.client = client
        self._light = np.asarray(light_direction, dtype=np.float64)
        self._prims: dict[int, list[_Prim]] = {}
        self._jointed: dict[int, bool] = {}
        self._last_sig: dict[int, tuple] = {}
        self._layer = None  # (key, bodies, signatures, buffers)

    # --- the scene as PyBullet has it now -------------------------------------------------------------
    def _bodies(self) -> list[int]:
        c = self.client
        ids = [p.getBodyUniqueId(i, physicsClientId=c) for i in range(p.getNumBodies(physicsClientId=c))]
        for b in ids:
            if b not in self._prims:
                self._prims[b] = _prims_of(c, b)
                self._jointed[b] = p.getNumJoints(b, physicsClientId=c) > 0
        return ids

    def _link_poses(self, body: int) -> dict[int, tuple]:
        c = self.client
        poses = {-1: p.getBasePositionAndOrientation(body, physicsClientId=c)}
        links = sorted({q.link for q in self._prims[body] if q.link >= 0})
        if links:
            states = p.getLinkStates(body, links, computeForwardKinematics=1, physicsClientId=c)
            poses.update({k: (s[4], s[5]) for k, s in zip(links, states)})
        return poses

    # --- rendering ----------------------------------------------------------------------------------
    def render(self, camera_to_world: np.ndarray, intr: CameraIntrinsics, near: float, far: float, *,
               color: bool = True, exclude=(), layer: bool = True):
        """``(rgb (H,W,3) uint8 or None, z (H,W) float32 m, seg (H,W) int32 body id or -1)`` of the scene seen
        from the optical frame ``camera_to_world`` (4x4) through ``intr``; bodies in ``exclude`` are left out.
        ``layer``: reuse the static layer (for the camera's full image; pointless for a small window)."""
        bodies = self._bodies()
        poses = {b: self._link_poses(b) for b in bodies}
        sigs = {b: tuple(poses[b].items()) for b in bodies}
        world_to_cam = np.linalg.inv(camera_to_world)
        geom = (world_to_cam, intr, float(near), float(far))
        exclude = {int(b) for b in exclude}
        key = (camera_to_world.tobytes(), intr, float(near), float(far))
        buf, drawn = None, set()
        if layer and not exclude:
            buf, drawn = self._from_layer(key, bodies, sigs, poses, geom, color)
        if buf is None:
            buf = _Buffers(intr.height, intr.width, far, color)
        prims = [(q, poses[q.body]) for b in bodies if b not in drawn and b not in exclude for q in self._prims[b]]
        self._draw(buf, prims, geom)
        self._last_sig = sigs
        return buf.rgb_image(), buf.z, buf.seg

    def _from_layer(self, key, bodies, sigs, poses, geom, color):
        """The static layer's buffers (a copy) and its bodies, rebuilt first if the camera or a layer body moved."""
        if self._layer is not None:
            lkey, lbodies, lsigs, lbuf = self._layer
            if lkey == key and all(sigs.get(b) == s for b, s in zip(lbodies, lsigs)):
                return lbuf.copy(color), set(lbodies)
        still = [b for b in bodies if not self._jointed[b] and self._last_sig.get(b, sigs[b]) == sigs[b]]
        world_to_cam, intr, near, far = geom
        lbuf = _Buffers(intr.height, intr.width, far, True)
        self._draw(lbuf, [(q, poses[q.body]) for b in still for q in self._prims[b]], geom)
        self._layer = (key, still, [sigs[b] for b in still], lbuf)
        return lbuf.copy(color), set(still)

    def _draw(self, buf: _Buffers, prims, geom) -> None:
        world_to_cam, intr, near, far = geom
        # the light direction and the world's up axis in the optical frame, and the light's world z (shading)
        light = _Light(np.stack([world_to_cam[:3, :3] @ self._light, world_to_cam[:3, 2]]), float(self._light[2]))
        for q, poses in prims:
            pos, orn = poses[q.link]
            to_cam = world_to_cam @ _matrix(pos, orn) @ q.local  # primitive -> optical frame
            if q.kind == _BOX:
                _draw_box(buf, q, to_cam, light, intr, near, far)
            else:
                _draw_round(buf, q, to_cam, light, intr, near, far)


# --- ray grids -------------------------------------------------------------------------------------------
def _grid(intr: CameraIntrinsics, win):
    """Normalised image coordinates ``U`` (1, w) and ``V`` (h, 1) of the window's pixel centres."""
    u0, v0, u1, v1 = win
    U = ((np.arange(u0, u1, dtype=np.float64) - intr.cx) / intr.fx)[None, :]
    V = ((np.arange(v0, v1, dtype=np.float64) - intr.cy) / intr.fy)[:, None]
    return U, V


def _window(uv: np.ndarray, intr: CameraIntrinsics):
    """Pixel window ``(u0, v0, u1, v1)`` holding the projected points ``uv`` (N, 2), or None if off the image."""
    u0 = max(0, math.floor(float(uv[:, 0].min())))
    v0 = max(0, math.floor(float(uv[:, 1].min())))
    u1 = min(intr.width, math.ceil(float(uv[:, 0].max())) + 1)
    v1 = min(intr.height, math.ceil(float(uv[:, 1].max())) + 1)
    return None if u1 <= u0 or v1 <= v0 else (u0, v0, u1, v1)


def _project_window(pts_cam: np.ndarray, intr: CameraIntrinsics, near: float, polygon: bool = False):
    """Window of the convex hull of optical-frame points ``pts_cam`` (N, 3) clipped to ``z >= near``:
    ``polygon`` -- the points are a planar convex polygon, in order, which is clipped exactly; otherwise
    (a box's corners) a hull that straddles the near plane takes the whole image."""
    z = pts_cam[:, 2]
    if np.all(z < near):
        return None
    if np.any(z < near):
        if not polygon:
            return (0, 0, intr.width, intr.height)
        pts_cam = _clip_near(pts_cam, near)
        z = pts_cam[:, 2]
    uv = np.stack([intr.fx * pts_cam[:, 0] / z + intr.cx, intr.fy * pts_cam[:, 1] / z + intr.cy], axis=1)
    return _window(uv, intr)


def _clip_near(poly: np.ndarray, near: float) -> np.ndarray:
    """A planar convex polygon (N, 3), in order, clipped to ``z >= near`` (Sutherland-Hodgman)."""
    out = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ina, inb = a[2] >= near, b[2] >= near
        if ina:
            out.append(a)
        if ina != inb:
            out.append(a + (b - a) * ((near - a[2]) / (b[2] - a[2])))
    return np.array(out)


def _commit(buf: _Buffers, win, z: np.ndarray, hit: np.ndarray, q: _Prim, shade) -> None:
    """z-buffer test of a primitive's hits in ``win``: nearer hits overwrite depth, body id and colour
    (``floor(albedo * shade)``; ``shade`` a scalar for a flat face, else per pixel)."""
    u0, v0, u1, v1 = win
    zb = buf.z[v0:v1, u0:u1]
    m = hit & (z < zb)
    np.copyto(zb, z, where=m, casting="unsafe")
    np.copyto(buf.seg[v0:v1, u0:u1], q.body, where=m)
    if buf.px is not None:
        if np.ndim(shade) == 0:
            col = np.minimum(np.floor(q.albedo * shade), 255.0).astype(np.uint8)
            np.copyto(buf.px[v0:v1, u0:u1], _packed(col), where=m)
        else:
            shade = np.where(m, shade, 0.0).astype(np.float32)  # no NaN off the primitive
            col = np.minimum(np.floor(shade[:, :, None] * q.albedo.astype(np.float32)), 255.0).astype(np.uint8)
            np.copyto(buf.rgb[v0:v1, u0:u1], col, where=m[:, :, None])


@dataclass(frozen=True)
class _Light:
    """A render's light: ``frame`` (2, 3) the light direction and the world's up axis in the optical frame,
    ``z`` the light direction's world z."""

    frame: np.ndarray
    z: float


def _shade(n_dot_l, n_z, light_z: float):
    """TinyRenderer's Phong factor from ``n . l`` and the normal's world z (its specular term is the world-z
    component of the reflected light direction, ``light_z`` that of the light, to the power :data:`SHININESS`)."""
    reflected_z = 2.0 * n_dot_l * n_z - light_z
    return AMBIENT + DIFFUSE * np.maximum(0.0, n_dot_l) + SPECULAR * np.maximum(0.0, reflected_z) ** SHININESS


# --- primitives ------------------------------------------------------------------------------------------
def _draw_box(buf, q: _Prim, to_cam: np.ndarray, light: _Light, intr, near, far) -> None:
    """The front faces of a box: per face, the plane hit and the test that it lies inside the face."""
    R, t = to_cam[:3, :3], to_cam[:3, 3]
    o = -R.T @ t  # camera centre in the box frame
    a = np.asarray(q.size)
    for k in range(3):
        for s in (-1.0, 1.0):
            if s * o[k] <= a[k]:  # back face (or the camera inside the slab): culled
                continue
            j, l = [x for x in range(3) if x != k]
            corners = np.array([[0.0, 0.0, 0.0]] * 4)
            corners[:, k] = s * a[k]
            corners[:, j] = (-a[j], a[j], a[j], -a[j])
            corners[:, l] = (-a[l], -a[l], a[l], a[l])
            cam = corners @ R.T + t
            win = _project_window(cam, intr, near, polygon=True)
            if win is None:
                continue
            U, V = _grid(intr, win)
            # ray direction in the box frame, per component: R^T @ (U, V, 1)
            d = lambda i: R[0, i] * U + R[1, i] * V + R[2, i]  # noqa: E731
            with np.errstate(divide="ignore", invalid="ignore"):
                z = (s * a[k] - o[k]) / d(k)
                hit = (z >= near) & (z <= far)
                hit &= np.abs(o[j] + z * d(j)) <= a[j]
                hit &= np.abs(o[l] + z * d(l)) <= a[l]
            n_l, n_up = s * (light.frame @ R[:, k])
            _commit(buf, win, z, hit, q, _shade(float(n_l), float(n_up), light.z))


def _draw_round(buf, q: _Prim, to_cam: np.ndarray, light: _Light, intr, near, far) -> None:
    """A sphere or a capped cylinder (axis = the primitive's z): the ray's entry point, if at ``z >= near``."""
    R, t = to_cam[:3, :3], to_cam[:3, 3]
    o = -R.T @ t
    r = q.size[0]
    h = q.size[1] if q.kind == _CYLINDER else r
    corners = np.array([[x, y, zz] for x in (-r, r) for y in (-r, r) for zz in (-h, h)])
    win = _project_window(corners @ R.T + t, intr, near)
    if win is None:
        return
    U, V = _grid(intr, win)
    dx, dy, dz = (R[0, i] * U + R[1, i] * V + R[2, i] for i in range(3))
    with np.errstate(divide="ignore", invalid="ignore"):
        if q.kind == _SPHERE:
            A = dx * dx + dy * dy + dz * dz
            B = o[0] * dx + o[1] * dy + o[2] * dz
            disc = B * B - A * (o @ o - r * r)
            z = (-B - np.sqrt(disc)) / A
            nx, ny, nz = ((o[i] + z * d) / r for i, d in enumerate((dx, dy, dz)))
            side = None
        else:
            A = dx * dx + dy * dy
            B = o[0] * dx + o[1] * dy
            disc = B * B - A * (o[0] ** 2 + o[1] ** 2 - r * r)
            sq = np.sqrt(disc)
            ts0, ts1 = (-B - sq) / A, (-B + sq) / A
            tz0, tz1 = (-h - o[2]) / dz, (h - o[2]) / dz
            tz0, tz1 = np.minimum(tz0, tz1), np.maximum(tz0, tz1)
            side = ts0 >= tz0
            z = np.where(side, ts0, tz0)
            disc = np.where(np.minimum(ts1, tz1) >= z, disc, -1.0)
            nx = np.where(side, (o[0] + z * dx) / r, 0.0)
            ny = np.where(side, (o[1] + z * dy) / r, 0.0)
            nz = np.where(side, 0.0, -np.sign(dz))
        hit = (disc >= 0) & (z >= near) & (z <= far)
    lw, up = light.frame @ R  # the light and the up axis in the primitive frame
    _commit(buf, win, z, hit, q, _shade(nx * lw[0] + ny * lw[1] + nz * lw[2], nx * up[0] + ny * up[1] + nz * up[2],
                                        light.z))
