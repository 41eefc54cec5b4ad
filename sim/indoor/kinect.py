"""A Kinect v2-like RGB-D camera rendered with PyBullet (section 3.4).

Geometry
--------
512 x 424 pixels, about 70.6 x 60 deg field of view, depth registered to
colour (one pinhole for both), valid range 0.5-4.5 m, 30 Hz -- all taken from
the :class:`sensors.CameraSpec` (``kind = "rgbd"``) and its ``params``.
Rendering (``params.renderer``: the ray caster by default, or TinyRenderer;
the pinhole projection), lighting and the image ground truth are
:class:`sim.indoor.camera_base.RenderedCamera`'s; this module adds the depth
image. ``tests/sim/indoor/test_kinect.py`` checks the recovered depth on a plane.

Noise
-----
Depth and colour noise are :mod:`sim.physics.kinect_noise`'s (axial, lateral, edge dropout,
random dropout, quantisation, range; lighting gains and pixel noise).

Colour
------
The renderer's RGB, multiplied by the lighting schedule of ``params.lighting``
(:class:`sim.physics.lighting.LightingSchedule`), plus pixel noise ``round(N(0,
color_noise))`` (8-bit units, default 2), clipped to uint8. Depth is not
touched by lighting.
"""

from __future__ import annotations

import numpy as np

from sensors.records import RGBDFrame
from sim.indoor.camera_base import (  # noqa: F401  (the camera geometry and truth helpers, importable from here)
    DEFAULT_RENDERER,
    FULL_OCCLUSION_BELOW,
    PARTIAL_OCCLUSION_BELOW,
    Render,
    RenderedCamera,
    depth_from_buffer,
    occlusion_level,
    projection_matrix,
    view_matrix,
)
from sim.physics.kinect_noise import noisy_depth

DEFAULT_PARAMS = {
    "renderer": DEFAULT_RENDERER,
    "fps": 30.0,
    "near_m": 0.1,
    "far_m": 12.0,
    "axial_sigma0_m": 0.0012,
    "axial_k_per_m": 0.0019,
    "axial_z0_m": 0.4,
    "lateral_sigma_px": 0.8,
    "edge_min_m": 0.05,
    "edge_rel": 0.04,
    "dropout_probability": 0.0,
    "quantum_m": 0.001,
    "color_noise": 2.0,
    "noise": True,
    "lighting": [],
}


class KinectCamera(RenderedCamera):
    """A simulated RGB-D camera; a ``SimSensor`` (``period_s``, ``sample``).

    ``spec`` the camera (``kind == "rgbd"``); ``rig_pose`` rig -> world.
    ``params`` override ``spec.params`` (see the module docstring and
    :data:`DEFAULT_PARAMS` for their meaning and defaults).
    """

    KIND = "rgbd"
    DEFAULT_PARAMS = DEFAULT_PARAMS

    def noisy_depth(self, z: np.ndarray, seg: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The sensor's depth image (m, 0 = invalid) from the clean depth ``z`` (see :mod:`sim.physics.kinect_noise`)."""
        clean = np.array(z, dtype=np.float32)          # a copy: the render's depth is not changed
        np.copyto(clean, np.float32(np.inf), where=seg < 0)
        return noisy_depth(clean, self.params, self.spec.min_range_m, self.spec.max_range_m, rng)

    def frame(self, t: float, render: Render, rng: np.random.Generator) -> RGBDFrame:
        """An :class:`RGBDFrame` at ``t`` from a raw render."""
        color = self.lit_color(render.rgb, t, rng)
        depth = self.noisy_depth(render.z, render.seg, rng)
        return RGBDFrame(t=float(t), sensor=self.name, color=color, depth_m=depth,
                         intrinsics=self.intrinsics, extrinsics=self.extrinsics)

    def sample(self, client: int, t: float, rng: np.random.Generator) -> list:
        """Render at time ``t`` (s): ``[RGBDFrame, GroundTruth per annotated body ...]``."""
        r = self.render(client)
        out: list = [self.frame(t, r, rng)]
        for oid, (body, c) in self._objects.items():
            out.append(self.ground_truth(client, t, oid, body, r, c))
        return out
