"""A Logitech C920-like colour camera rendered with PyBullet (section 2.5).

640 x 480 pixels, about 55.9 x 43.3 deg field of view (square pixels), 30 frames/s by default
-- all taken from the :class:`sensors.CameraSpec` (``kind = "rgb"``) and its
``params``; no depth output. Rendering, the lighting schedule
(``params.lighting``, :mod:`sim.physics.lighting`) and the per-frame image
ground truth of every annotated body (full and visible box, visible fraction,
occlusion) are :class:`sim.indoor.camera_base.RenderedCamera`'s, exactly as for
the Kinect-like camera; a frame is a :class:`sensors.CameraFrame`.

``params`` (defaults in :data:`DEFAULT_PARAMS`): ``renderer`` (``"raycast"`` or ``"tiny"``,
see :mod:`sim.indoor.camera_base`), ``fps`` (Hz), ``near_m`` /
``far_m`` (m; the far plane is 30 m so a long hallway's end wall is drawn),
``color_noise`` (standard deviation of the integer pixel noise, 8-bit units),
``noise`` (False: no pixel noise at all), ``lighting`` (the schedule).
"""

from __future__ import annotations

import numpy as np

from sensors.records import CameraFrame
from sim.indoor.camera_base import DEFAULT_RENDERER, Render, RenderedCamera

DEFAULT_PARAMS = {
    "renderer": DEFAULT_RENDERER,
    "fps": 30.0,
    "near_m": 0.1,
    "far_m": 30.0,
    "color_noise": 2.0,
    "noise": True,
    "lighting": [],
}


class ColorCamera(RenderedCamera):
    """A simulated colour camera; a ``SimSensor`` (``period_s``, ``sample``).

    ``spec`` the camera (``kind == "rgb"``); ``rig_pose`` rig -> world
    (:meth:`set_rig_pose` moves it with a moving platform). ``params``
    override ``spec.params``.
    """

    KIND = "rgb"
    DEFAULT_PARAMS = DEFAULT_PARAMS

    def frame(self, t: float, render: Render, rng: np.random.Generator) -> CameraFrame:
        """A :class:`CameraFrame` at ``t`` (s) from a raw render: lit colour plus pixel noise from ``rng``."""
        return CameraFrame(t=float(t), sensor=self.name, image=self.lit_color(render.rgb, t, rng),
                           intrinsics=self.intrinsics, extrinsics=self.extrinsics)

    def sample(self, client: int, t: float, rng: np.random.Generator) -> list:
        """Render at time ``t`` (s): ``[CameraFrame, GroundTruth per annotated body ...]``."""
        r = self.render(client)
        out: list = [self.frame(t, r, rng)]
        for oid, (body, c) in self._objects.items():
            out.append(self.ground_truth(client, t, oid, body, r, c))
        return out
