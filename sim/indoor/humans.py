"""Articulated walking humans for the PyBullet indoor scene.

A person is one PyBullet multibody built from primitive shapes (no URDF):

=========  ==========  ===========================================  ======
link       parent      shape                                        colour
=========  ==========  ===========================================  ======
base       --          torso box (depth x torso width x torso h.)   shirt
0 head     base        sphere, fixed joint                          skin
1 l_arm    base        capsule, revolute shoulder (flexion)         shirt
2 r_arm    base        capsule, revolute shoulder                   shirt
3 l_thigh  base        capsule, revolute hip (flexion)              pants
4 l_shin   l_thigh     capsule, revolute knee (flexion)             pants
5 r_thigh  base        capsule, revolute hip                        pants
6 r_shin   r_thigh     capsule, revolute knee                       pants
7 neck     base        cylinder, fixed joint                        skin
=========  ==========  ===========================================  ======

The links are listed depth first, the order in which PyBullet numbers a
multibody's links whatever order they are given in, so these indices are
PyBullet's.

Limbs collide as capsules (what the IR rays hit) and are drawn as cylinders
of the same total length (TinyRenderer draws capsule caps as coarse cones).

Body frame: origin on the floor under the pelvis, x forward (the facing
direction), y to the person's left, z up. The base is posed at the
trajectory's ground position with yaw = heading.

Proportions (fractions of the stature ``H``; segment lengths after Drillis &
Contini, as tabulated in Winter, *Biomechanics and Motor Control of Human
Movement*): hip joint 0.530 H, knee 0.285 H, shoulder 0.818 H, chin 0.870 H,
whole arm (shoulder to fingertip) 0.440 H, head sphere radius 0.065 H with
its top at H. Girth comes from the scenario: ``shoulder_width_m`` is the full
width across the arms, ``torso_depth_m`` the chest depth. Arm radius
0.08 x shoulder width; the torso box is the shoulder width less both arms;
thigh radius min(0.19 x shoulder width, 0.4 x torso depth), the two hip
joints one thigh radius either side of the centre line (the thighs touch);
shin radius 0.65 x thigh radius. The torso box spans 0.48 H .. 0.818 H; a
neck cylinder (radius 0.22 x torso depth) 0.80 H .. 0.89 H.

Gait (kinematic, no physics): the phase advances with the distance walked,
``phase = 2 pi * distance / stride`` with stride (two steps) 0.83 H, so the
cadence is proportional to speed. Amplitudes scale with
``a = min(speed / 1.3 m/s, 1.4)`` and vanish when the person stands:
hip flexion ``0.38 a sin(phase)`` (left; the right leg is in anti-phase),
knee flexion ``a (0.08 + 0.85 max(0, cos phase))`` (bent while the leg
swings forward), shoulder flexion ``-0.30 a sin(phase)`` (arms swing against
the legs). Angles in radians, positive = limb forward (knee: shin back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim._pybullet import p
from sim.indoor import config
from sim.indoor.trajectory import PathFunction, compile_trajectory

# anthropometric fractions of the stature
HIP_H, KNEE_H, SHOULDER_H, TORSO_BOTTOM_H = 0.530, 0.285, 0.818, 0.48
ARM_LEN, HEAD_R = 0.440, 0.065
STRIDE_PER_HEIGHT = 0.83
# gait
REF_SPEED_MPS, MAX_AMP = 1.3, 1.4
HIP_AMP_RAD, KNEE_BASE_RAD, KNEE_SWING_RAD, SHOULDER_AMP_RAD = 0.38, 0.08, 0.85, 0.30

LINK_NAMES = ("head", "l_arm", "r_arm", "l_thigh", "l_shin", "r_thigh", "r_shin", "neck")
NECK_BOTTOM_H, NECK_TOP_H = 0.80, 0.89
JOINTS = (1, 2, 3, 5, 4, 6)  # the revolute joints, in this order: l/r shoulder, l/r hip, l/r knee


@dataclass(frozen=True)
class BodyDims:
    """Dimensions of a person model (m), derived from a :class:`config.Person`."""

    height: float
    shoulder_width: float
    torso_depth: float

    @property
    def arm_r(self):
        return 0.08 * self.shoulder_width

    @property
    def torso_width(self):
        return self.shoulder_width - 4.0 * self.arm_r

    @property
    def thigh_r(self):
        return min(0.19 * self.shoulder_width, 0.4 * self.torso_depth)

    @property
    def shin_r(self):
        return 0.65 * self.thigh_r

    @property
    def stride_m(self):
        return STRIDE_PER_HEIGHT * self.height


def gait_angles(distance_m, speed_mps, height_m: float) -> np.ndarray:
    """Joint angles (rad) for :data:`JOINTS` from distance walked (m) and speed (m/s).

    Vectorised: returns ``(..., 6)`` -- l/r shoulder, l/r hip, l/r knee.
    """
    d = np.asarray(distance_m, dtype=float)
    v = np.asarray(speed_mps, dtype=float)
    phase = 2.0 * np.pi * d / (STRIDE_PER_HEIGHT * height_m)
    a = np.minimum(v / REF_SPEED_MPS, MAX_AMP)
    s, c = np.sin(phase), np.cos(phase)
    hip_l = HIP_AMP_RAD * a * s
    knee_l = a * (KNEE_BASE_RAD + KNEE_SWING_RAD * np.maximum(0.0, c))
    knee_r = a * (KNEE_BASE_RAD + KNEE_SWING_RAD * np.maximum(0.0, -c))
    sh_l = -SHOULDER_AMP_RAD * a * s
    return np.stack([sh_l, -sh_l, hip_l, -hip_l, knee_l, knee_r], axis=-1)


class ShapeCache:
    """Collision/visual shapes of one PyBullet client, shared between bodies of equal size/colour."""

    def __init__(self, client: int):
        self.client = client
        self._col: dict = {}
        self._vis: dict = {}

    def collision(self, kind: str, dims: tuple, offset=(0.0, 0.0, 0.0), orient=(0.0, 0.0, 0.0, 1.0)) -> int:
        key = (kind, tuple(round(x, 9) for x in dims), tuple(offset), tuple(orient))
        if key not in self._col:
            self._col[key] = p.createCollisionShape(
                collisionFrameOrientation=orient, collisionFramePosition=offset, physicsClientId=self.client, **_shape_kwargs(kind, dims)
            )
        return self._col[key]

    def visual(self, kind: str, dims: tuple, color, offset=(0.0, 0.0, 0.0), orient=(0.0, 0.0, 0.0, 1.0)) -> int:
        rgba = (*map(float, color), 1.0)
        key = (kind, tuple(round(x, 9) for x in dims), rgba, tuple(offset), tuple(orient))
        if key not in self._vis:
            kw = _shape_kwargs(kind, dims)
            if kind == "capsule" or kind == "cylinder":
                kw["length"] = kw.pop("height")
            self._vis[key] = p.createVisualShape(
                rgbaColor=rgba, visualFramePosition=offset, visualFrameOrientation=orient, physicsClientId=self.client, **kw
            )
        return self._vis[key]


def _shape_kwargs(kind: str, dims: tuple) -> dict:
    if kind == "box":
        return {"shapeType": p.GEOM_BOX, "halfExtents": [float(x) for x in dims]}
    if kind == "sphere":
        return {"shapeType": p.GEOM_SPHERE, "radius": float(dims[0])}
    if kind == "capsule":  # dims = (radius, total length)
        r, length = dims
        return {"shapeType": p.GEOM_CAPSULE, "radius": float(r), "height": float(max(length - 2 * r, 1e-4))}
    if kind == "cylinder":  # dims = (radius, height)
        return {"shapeType": p.GEOM_CYLINDER, "radius": float(dims[0]), "height": float(dims[1])}
    raise ValueError(kind)


class Human:
    """One walking person in a PyBullet client; :meth:`pose_at` moves it kinematically."""

    def __init__(self, person: config.Person, client: int, shapes: ShapeCache | None = None):
        self.person = person
        self.id = person.id
        self.client = client
        self.path: PathFunction = compile_trajectory(person.trajectory)
        self.dims = d = BodyDims(person.height_m, person.shoulder_width_m, person.torso_depth_m)
        shapes = shapes or ShapeCache(client)
        H = d.height
        shirt, pants, skin = person.shirt_color, person.pants_color, person.skin_color

        torso_h = (SHOULDER_H - TORSO_BOTTOM_H) * H
        torso_c = (0.0, 0.0, (SHOULDER_H + TORSO_BOTTOM_H) / 2 * H)
        torso_half = (d.torso_depth / 2, d.torso_width / 2, torso_h / 2)
        base_col = shapes.collision("box", torso_half, torso_c)
        base_vis = shapes.visual("box", torso_half, shirt, torso_c)

        head_r = HEAD_R * H
        arm_len = ARM_LEN * H
        thigh_len = (HIP_H - KNEE_H) * H
        shin_len = KNEE_H * H
        arm_y = d.shoulder_width / 2 - d.arm_r
        hip_y = d.thigh_r
        shoulder_z = SHOULDER_H * H - d.arm_r

        def down(length):  # a capsule hanging from its joint
            return (0.0, 0.0, -length / 2)

        arm_off = (0.0, 0.0, -(arm_len / 2 - d.arm_r))
        links = [
            # (collision, visual, parent, joint position in parent, joint type, axis)
            (shapes.collision("sphere", (head_r,)), shapes.visual("sphere", (head_r,), skin), 0, (0.0, 0.0, H - head_r), p.JOINT_FIXED, (0, 0, 1)),
            (shapes.collision("capsule", (d.arm_r, arm_len), arm_off), shapes.visual("cylinder", (d.arm_r, arm_len), shirt, arm_off), 0, (0.0, arm_y, shoulder_z), p.JOINT_REVOLUTE, (0, -1, 0)),
            (shapes.collision("capsule", (d.arm_r, arm_len), arm_off), shapes.visual("cylinder", (d.arm_r, arm_len), shirt, arm_off), 0, (0.0, -arm_y, shoulder_z), p.JOINT_REVOLUTE, (0, -1, 0)),
        ]
        for side in (1.0, -1.0):     # left then right leg, each thigh followed by its shin (depth first)
            links.append((shapes.collision("capsule", (d.thigh_r, thigh_len), down(thigh_len)), shapes.visual("cylinder", (d.thigh_r, thigh_len), pants, down(thigh_len)), 0, (0.0, side * hip_y, HIP_H * H), p.JOINT_REVOLUTE, (0, -1, 0)))
            # parent indices count the base as 0, so the thigh just appended (link len - 1) is len
            links.append((shapes.collision("capsule", (d.shin_r, shin_len), down(shin_len)), shapes.visual("cylinder", (d.shin_r, shin_len), pants, down(shin_len)), len(links), (0.0, 0.0, -thigh_len), p.JOINT_REVOLUTE, (0, 1, 0)))
        neck_r = 0.22 * d.torso_depth
        neck_len = (NECK_TOP_H - NECK_BOTTOM_H) * H
        neck_at = (0.0, 0.0, (NECK_TOP_H + NECK_BOTTOM_H) / 2 * H)
        links.append((shapes.collision("cylinder", (neck_r, neck_len)), shapes.visual("cylinder", (neck_r, neck_len), skin), 0, neck_at, p.JOINT_FIXED, (0, 0, 1)))
        n = len(links)
        pos0, _, hdg0, _ = self.path.evaluate(0.0)
        self.body = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=base_col,
            baseVisualShapeIndex=base_vis,
            basePosition=(float(pos0[0]), float(pos0[1]), 0.0),
            baseOrientation=p.getQuaternionFromEuler((0.0, 0.0, float(hdg0))),
            linkMasses=[0.0] * n,
            linkCollisionShapeIndices=[l[0] for l in links],
            linkVisualShapeIndices=[l[1] for l in links],
            linkPositions=[l[3] for l in links],
            linkOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkInertialFramePositions=[(0.0, 0.0, 0.0)] * n,
            linkInertialFrameOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkParentIndices=[l[2] for l in links],
            linkJointTypes=[l[4] for l in links],
            linkJointAxis=[l[5] for l in links],
            physicsClientId=client,
        )
        self.num_links = n
        self.size_m = (float(d.torso_depth), float(d.shoulder_width), float(d.height))
        self.angles = np.zeros(len(JOINTS))
        self.state = None
        self._plan: dict | None = None

    def plan(self, times_s) -> None:
        """Precompute the poses at ``times_s`` (s, 1-D) in one vectorised pass;
        :meth:`pose_at` then serves those times from the table."""
        t = np.asarray(times_s, dtype=float).reshape(-1)
        pos, vel, hdg, dist = self.path.evaluate(t)
        speed = np.hypot(vel[:, 0], vel[:, 1])
        angles = gait_angles(dist, speed, self.dims.height)
        quat = np.stack([np.zeros_like(hdg), np.zeros_like(hdg), np.sin(hdg / 2), np.cos(hdg / 2)], axis=1)
        base = np.concatenate([pos, np.zeros((len(t), 1))], axis=1)
        self._plan = {
            float(tt): (base[i].tolist(), quat[i].tolist(), [[a] for a in angles[i].tolist()], (pos[i], vel[i], float(hdg[i]), float(dist[i])), angles[i])
            for i, tt in enumerate(t)
        }

    def pose_at(self, t: float):
        """Move the body to its pose at time ``t`` (s); returns ``(pos (2,), vel (2,), heading, distance)``."""
        entry = self._plan.get(float(t)) if self._plan else None
        if entry is None:
            pos, vel, hdg, dist = self.path.evaluate(float(t))
            hdg, dist = float(hdg), float(dist)
            angles = gait_angles(dist, float(np.hypot(vel[0], vel[1])), self.dims.height)
            base = (float(pos[0]), float(pos[1]), 0.0)
            quat = (0.0, 0.0, math.sin(hdg / 2), math.cos(hdg / 2))
            targets = [[float(a)] for a in angles]
            state = (pos, vel, hdg, dist)
        else:
            base, quat, targets, state, angles = entry
        c = self.client
        p.resetBasePositionAndOrientation(self.body, base, quat, physicsClientId=c)
        p.resetJointStatesMultiDof(self.body, JOINTS, targets, physicsClientId=c)
        self.angles = angles
        self.state = state
        return state

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned box over the base and every link (m), from PyBullet's AABBs."""
        lo, hi = self.aabb_tuple()
        return np.array(lo), np.array(hi)

    def aabb_tuple(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """:meth:`aabb` as plain tuples (the per-tick ground-truth path)."""
        body, c = self.body, self.client
        boxes = [p.getAABB(body, i, physicsClientId=c) for i in range(-1, self.num_links)]
        lows, highs = zip(*boxes)
        lo = tuple(min(b[k] for b in lows) for k in range(3))
        hi = tuple(max(b[k] for b in highs) for k in range(3))
        return lo, hi

    def joint_angles(self) -> np.ndarray:
        """Current angles (rad) of :data:`JOINTS`, read back from PyBullet."""
        states = p.getJointStates(self.body, JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])
