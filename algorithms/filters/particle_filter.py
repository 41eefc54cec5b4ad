"""The one particle-filter core of depthfusion: predict, weight, resample, estimate.

Every tracker of the project is this core plus a *motion model*
(:mod:`algorithms.filters.motion`) and a *likelihood*
(:mod:`algorithms.filters.likelihoods`) -- Stone Soup's split into predictor,
updater and resampler (:mod:`algorithms.filters.resampling`). Particles are an
``(N, D)`` float array whose columns the motion model defines; weights are
kept as log-weights so that sharp likelihoods never underflow. Everything is
vectorised over particles. Trackers drive the filter through its methods only.
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.base import Likelihood, MotionModel
from algorithms.filters.resampling import RESAMPLERS, effective_sample_size, log_normalise


class ParticleFilter:
    """A bootstrap particle filter over ``(N, D)`` particles.

    Parameters
    ----------
    motion_model, likelihood
        The two parts that differ between trackers.
    n_particles
        Number of particles ``N``.
    resampler
        ``"systematic"``, ``"stratified"``, ``"residual"`` or ``"multinomial"``.
    ess_threshold
        Resample when the effective sample size falls below this fraction of
        ``N`` (1.0 = every step, 0 = never).
    rng
        The run's random generator (all randomness flows from it).
    """

    def __init__(self, motion_model: MotionModel, likelihood: Likelihood, *, n_particles: int = 500,
                 resampler: str = "systematic", ess_threshold: float = 0.5,
                 rng: np.random.Generator | None = None):
        if n_particles < 1:
            raise ValueError("n_particles must be >= 1")
        if resampler not in RESAMPLERS:
            raise ValueError(f"resampler must be one of {sorted(RESAMPLERS)}, got {resampler!r}")
        if not 0.0 <= ess_threshold <= 1.0:
            raise ValueError("ess_threshold must lie in [0, 1]")
        self.motion_model = motion_model
        self.likelihood = likelihood
        self.n_particles = int(n_particles)
        self.resampler = resampler
        self.ess_threshold = float(ess_threshold)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.particles: np.ndarray | None = None
        self.log_weights: np.ndarray | None = None

    # state ---------------------------------------------------------------------
    def initialize(self, particles: np.ndarray) -> "ParticleFilter":
        p = np.array(particles, dtype=float)
        if p.ndim != 2 or p.shape[0] != self.n_particles:
            raise ValueError(f"expected ({self.n_particles}, D) particles, got {p.shape}")
        self.particles = p
        self.log_weights = np.full(self.n_particles, -np.log(self.n_particles))
        return self

    def initialize_gaussian(self, mean, std) -> "ParticleFilter":
        """Particles drawn around ``mean`` with per-dimension standard deviation ``std``."""
        mean = np.asarray(mean, dtype=float)
        std = np.broadcast_to(np.asarray(std, dtype=float), mean.shape)
        return self.initialize(mean + std * self.rng.standard_normal((self.n_particles, mean.size)))

    @property
    def initialized(self) -> bool:
        return self.particles is not None

    @property
    def weights(self) -> np.ndarray:
        return np.exp(self.log_weights)

    # the four steps ------------------------------------------------------------
    def predict(self, dt: float) -> None:
        self.particles = self.motion_model.propagate(self.particles, dt, self.rng)

    def update(self, observation) -> None:
        """Weight by the likelihood of ``observation`` (``None`` = no measurement)."""
        if observation is None:
            return
        ll = np.asarray(self.likelihood.log_likelihood(self.particles, observation), dtype=float)
        self.log_weights = log_normalise(self.log_weights + ll)

    def resample(self, force: bool = False) -> bool:
        """Resample if forced or if ESS < ``ess_threshold * N``; returns whether it did."""
        w = self.weights
        if not force and effective_sample_size(w) >= self.ess_threshold * self.n_particles:
            return False
        idx = RESAMPLERS[self.resampler](w, self.rng, self.n_particles)
        self.particles = self.particles[idx]
        self.log_weights = np.full(self.n_particles, -np.log(self.n_particles))
        return True

    def estimate(self) -> np.ndarray:
        """The posterior mean ``(D,)``."""
        return self.weights @ self.particles

    def step(self, observation, dt: float) -> np.ndarray:
        """predict -> update -> resample -> estimate."""
        self.predict(dt)
        self.update(observation)
        self.resample()
        return self.estimate()
