"""Section 2.5's primary tracker: a fixed-size box in the image on the particle-filter core (algorithm box, step 3).

State ``[x, x_dot, x_ddot, y, y_dot, y_ddot]`` (px, px/s, px/s^2): the box centre, its velocity and
acceleration, moved by the constant-acceleration model (Eqs. 14-15,
:class:`~algorithms.filters.motion.ConstantAcceleration`) and weighted by
:class:`~algorithms.filters.likelihoods.ColourHOGLikelihood` (Eq. 18 or 19) from the Bhattacharyya distances of
every particle's patch to the reference model (:mod:`.features`). :class:`CameraPF` splits a frame into its
steps so that the fusion can compute the metrics of Eqs. 16-17 on the predicted particles before it chooses
the likelihood.
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.likelihoods import ColourHOGLikelihood
from algorithms.filters.motion import ConstantAcceleration
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.ir_camera.features import PatchLayout, Reference, match_distance
from algorithms.tracking.ir_camera.params import IRCameraParams

CENTRE = (0, 3)
"""State columns of the box centre (x, y)."""


class CameraPF:
    """The camera tracker's filter: :meth:`start`, then per frame :meth:`predict`, :meth:`measure`,
    :meth:`weigh` (Eq. 18 with an IR point, Eq. 19 without) and :meth:`resample_estimate` (the
    weighted mean, then resampling)."""

    def __init__(self, layout: PatchLayout, reference: Reference, params: IRCameraParams,
                 rng: np.random.Generator):
        self.layout, self.reference, self.params = layout, reference, params
        noise = (params.position_noise_px, params.velocity_noise_pxps, params.acceleration_noise_pxps2)
        self.pf = ParticleFilter(ConstantAcceleration(noise),
                                 ColourHOGLikelihood(params.sigma_color, params.sigma_hog, params.sigma_ir_px, CENTRE),
                                 n_particles=params.n_particles, resampler=params.camera_resampler,
                                 ess_threshold=params.camera_ess_threshold, rng=rng)
        self.d_color = self.d_hog = np.zeros(0)

    def start(self, centre_px) -> "CameraPF":
        """Particles around ``centre_px`` (x, y) (px), at rest."""
        x, y = (float(v) for v in centre_px)
        s = self.params.init_std_px
        self.pf.initialize_gaussian([x, 0.0, 0.0, y, 0.0, 0.0], [s, 0.0, 0.0, s, 0.0, 0.0])
        return self

    @property
    def centres(self) -> np.ndarray:
        """``(N, 2)`` particle box centres (px)."""
        return self.pf.particles[:, CENTRE]

    def predict(self, dt: float) -> None:
        self.pf.predict(dt)

    def measure(self, image_rgb: np.ndarray) -> np.ndarray:
        """Patch distances of the current particles (kept for :meth:`weigh`); returns ``d_ref`` ``(N,)``."""
        self.d_color, self.d_hog = self.reference.distances(image_rgb, self.centres, self.layout)
        return match_distance(self.d_color, self.d_hog)

    def weigh(self, point_px=None) -> None:
        """Weight by Eq. 18 (``point_px`` the projected IR point, px) or Eq. 19 (``None``)."""
        self.pf.update((self.d_color, self.d_hog, None if point_px is None else tuple(point_px)))

    def resample_estimate(self) -> np.ndarray:
        """The posterior mean centre ``(x, y)`` (px) of the weighted particles, then resample."""
        centre = self.pf.estimate()[list(CENTRE)]
        self.pf.resample()
        return centre
