"""The one particle-filter core of depthfusion: predict, weight, resample, estimate.

Every tracker of the project is this core plus a *motion model* and a
*likelihood* (Stone Soup's split: predictor, updater, resampler). Particles
are an ``(N, D)`` float array whose columns the motion model defines (for
example ``[x, vx, y, vy]`` in m and m/s); weights are kept as log-weights so
that sharp likelihoods never underflow. Everything is vectorised over
particles.

Resamplers (each returns ``N`` indices into the particle array):

* :func:`multinomial_resample` -- i.i.d. draws, the textbook baseline;
* :func:`systematic_resample` -- one uniform offset, lowest variance in practice;
* :func:`stratified_resample` -- one uniform draw per stratum;
* :func:`residual_resample` -- ``floor(N w_i)`` deterministic copies, the rest
  drawn from the *normalised* residuals ``N w_i - floor(N w_i)``. (FilterPy's
  version draws from unnormalised ``w_i - floor(N w_i)/N`` residuals through
  a cumulative sum that does not end at one, which biases it; this one does not.)
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np


class MotionModel(Protocol):
    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        """Move ``(N, D)`` particles forward by ``dt`` seconds (may update in place)."""
        ...


class Likelihood(Protocol):
    def log_likelihood(self, particles: np.ndarray, observation) -> np.ndarray:
        """``(N,)`` log p(observation | particle), up to a constant."""
        ...


# --- resampling ---------------------------------------------------------------

def _normalised(weights: np.ndarray) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    total = w.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError("weights must be finite, non-negative and not all zero")
    return w / total


def _search(cumulative: np.ndarray, positions: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(cumulative, positions, side="right")
    return np.minimum(idx, len(cumulative) - 1)


def multinomial_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    return _search(np.cumsum(w), rng.random(n))


def systematic_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    positions = (rng.random() + np.arange(n)) / n
    return _search(np.cumsum(w), positions)


def stratified_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    positions = (rng.random(n) + np.arange(n)) / n
    return _search(np.cumsum(w), positions)


def residual_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    scaled = n * w
    copies = np.floor(scaled).astype(np.int64)
    deterministic = np.repeat(np.arange(len(w)), copies)
    remaining = n - int(copies.sum())
    if remaining == 0:
        return deterministic
    residual = scaled - copies
    drawn = multinomial_resample(residual, rng, remaining)
    return np.concatenate([deterministic, drawn])


RESAMPLERS: dict[str, Callable] = {
    "multinomial": multinomial_resample,
    "systematic": systematic_resample,
    "stratified": stratified_resample,
    "residual": residual_resample,
}


def effective_sample_size(weights) -> float:
    """Kish's ESS, ``1 / sum(w_i^2)`` of the normalised weights (between 1 and N)."""
    w = _normalised(weights)
    return float(1.0 / np.dot(w, w))


def log_normalise(log_w: np.ndarray) -> np.ndarray:
    """Shift log-weights so that ``sum(exp(log_w)) == 1`` (log-sum-exp)."""
    m = np.max(log_w)
    if not np.isfinite(m):
        return np.full_like(log_w, -np.log(len(log_w)))
    return log_w - (m + np.log(np.sum(np.exp(log_w - m))))


# --- the filter -----------------------------------------------------------------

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


# --- reusable models ------------------------------------------------------------

class ConstantVelocity:
    """``[x, vx, y, vy, ...]`` constant-velocity model with white acceleration noise.

    ``accel_std`` (m/s^2) per axis; the state holds (position, velocity) pairs.
    """

    def __init__(self, accel_std=0.5):
        self.accel_std = accel_std

    def propagate(self, particles, dt, rng):
        p = particles
        n_axes = p.shape[1] // 2
        a = np.broadcast_to(np.asarray(self.accel_std, dtype=float), (n_axes,)) * rng.standard_normal((p.shape[0], n_axes))
        pos, vel = p[:, 0::2], p[:, 1::2]
        pos += vel * dt + 0.5 * a * dt * dt
        vel += a * dt
        return p


class GaussianPositionLikelihood:
    """Gaussian likelihood of an observed position over given state columns.

    ``columns`` index the particle state (e.g. ``(0, 2)`` for x and y);
    ``std`` is the measurement standard deviation (m) per column.
    """

    def __init__(self, columns=(0, 2), std=0.1):
        self.columns = tuple(columns)
        self.std = std

    def log_likelihood(self, particles, observation):
        d = (particles[:, self.columns] - np.asarray(observation, dtype=float)) / np.asarray(self.std, dtype=float)
        return -0.5 * np.einsum("ij,ij->i", d, d)
