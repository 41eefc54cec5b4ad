"""The one particle-filter core of depthfusion: predict, weight, resample, estimate.

Every tracker of the project is this core plus a *motion model*
(:mod:`algorithms.filters.motion`) and a *likelihood*
(:mod:`algorithms.filters.likelihoods`) -- Stone Soup's split into predictor,
updater and resampler (:mod:`algorithms.filters.resampling`). Particles are an
``(N, D)`` float array whose columns the motion model defines; weights are
kept as log-weights so that sharp likelihoods never underflow, and beside them as
normalised linear weights, computed once per change (the ESS test, the resampler
and the estimate all read that one array). The normalised log-weights are only
materialised when something reads them (the next update on non-uniform weights, a
prior, a caller): a filter that resamples every step never pays for them.
Everything is vectorised over particles and written into buffers made once per
filter (the weights, systematic resampling's cumulative sums and copy counts, a
second particle array the other resamplers gather into); the read-only views
handed out are views of those buffers, valid until the next step.
Trackers drive the filter through its methods only: its state is exposed read-only.
:mod:`algorithms.filters.batch` runs many independent filters as one array.
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.filters.base import Likelihood, MotionModel
from algorithms.filters.resampling import KERNELS, RESAMPLERS, systematic_counts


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

    The state is read through read-only properties (``particles``,
    ``log_weights``, ``weights``) and changed only by the methods: the four
    steps, :meth:`initialize`, :meth:`add_log_prior` (a weight factor that is
    not a measurement) and :meth:`set_column` (overwrite one state column of
    some particles, e.g. sensor resetting).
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
        self._motion_model = motion_model
        self._likelihood = likelihood
        self._n = int(n_particles)
        self._resampler = resampler
        self._ess_threshold = float(ess_threshold)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._kernel = KERNELS[resampler]
        self._systematic = resampler == "systematic"
        self._particles: np.ndarray | None = None
        self._spare: np.ndarray | None = None             # resampling gathers into it, then the two swap
        self._log_weights: np.ndarray | None = None       # normalised; None until read (see _log_w)
        self._raw_log_w: np.ndarray | None = None          # the last unnormalised log-weights ...
        self._log_shift = (0.0, 1.0)                       # ... and (max, sum of exp(raw - max)) that normalise them
        self._weights: np.ndarray | None = None
        self._w = np.empty(self._n)                        # the weights buffer of every update
        self._cum = np.empty(self._n + 1)                  # systematic resampling: [0, cumulative weights]
        self._below = np.empty(self._n + 1, dtype=np.intp)   # ... as whole numbers of positions below them
        self._counts = np.empty(self._n, dtype=np.intp)      # ... and each particle's number of copies
        self._uniform: tuple[np.ndarray, np.ndarray] | None = None
        self._is_uniform = False

    # configuration (read-only) -----------------------------------------------------
    @property
    def motion_model(self) -> MotionModel:
        return self._motion_model

    @property
    def likelihood(self) -> Likelihood:
        return self._likelihood

    @property
    def n_particles(self) -> int:
        return self._n

    @property
    def resampler(self) -> str:
        return self._resampler

    @property
    def ess_threshold(self) -> float:
        return self._ess_threshold

    @property
    def rng(self) -> np.random.Generator:
        return self._rng

    # state ---------------------------------------------------------------------
    def initialize(self, particles: np.ndarray) -> "ParticleFilter":
        p = np.array(particles, dtype=float)
        if p.ndim != 2 or p.shape[0] != self._n:
            raise ValueError(f"expected ({self._n}, D) particles, got {p.shape}")
        self._particles = p
        self._spare = np.empty_like(p)
        self._set_uniform()
        return self

    def initialize_gaussian(self, mean, std) -> "ParticleFilter":
        """Particles drawn around ``mean`` with per-dimension standard deviation ``std``."""
        mean = np.asarray(mean, dtype=float)
        std = np.broadcast_to(np.asarray(std, dtype=float), mean.shape)
        return self.initialize(mean + std * self._rng.standard_normal((self._n, mean.size)))

    @property
    def initialized(self) -> bool:
        return self._particles is not None

    @property
    def particles(self) -> np.ndarray | None:
        """The ``(N, D)`` particles, as a read-only view (change them through the methods)."""
        return _read_only(self._particles)

    @property
    def log_weights(self) -> np.ndarray | None:
        """The ``(N,)`` normalised log-weights, as a read-only view."""
        return _read_only(self._log_w())

    @property
    def weights(self) -> np.ndarray | None:
        """The ``(N,)`` normalised weights (summing to one), as a read-only view."""
        return _read_only(self._weights)

    def add_log_prior(self, log_prior) -> None:
        """Multiply the weights by ``exp(log_prior)`` (``(N,)``, up to a constant) and renormalise:
        knowledge about the state that is not a measurement of the likelihood's kind."""
        self._set_log_weights(self._log_w() + log_prior)

    def _set_uniform(self) -> None:
        # shared read-only arrays: an update writes the weights buffer, never these
        if self._uniform is None:
            self._uniform = (_frozen(np.full(self._n, -np.log(self._n))), _frozen(np.full(self._n, 1.0 / self._n)))
        self._log_weights, self._weights = self._uniform
        self._raw_log_w = None
        self._is_uniform = True

    def _set_log_weights(self, log_w: np.ndarray) -> None:
        """Normalise unnormalised log-weights (log-sum-exp; ``log_w`` is the filter's to overwrite) into the
        weights buffer; all ``-inf`` or a NaN makes them uniform (no particle is preferred). The normalised
        log-weights ``log_w - (max + log(sum))`` wait in :meth:`_log_w` until something reads them."""
        m = np.maximum.reduce(log_w)        # the ufunc's reduce: what .max() calls, without its overhead
        if not math.isfinite(m):
            self._set_uniform()
            return
        w = self._w
        np.subtract(log_w, m, out=w)
        np.exp(w, out=w)
        total = np.add.reduce(w)
        w /= total
        self._raw_log_w, self._log_shift, self._log_weights = log_w, (m, total), None
        self._weights = w
        self._is_uniform = False

    def _log_w(self) -> np.ndarray | None:
        """The normalised log-weights, made from the last update's on first use."""
        if self._log_weights is None and self._raw_log_w is not None:
            raw, self._raw_log_w = self._raw_log_w, None
            m, total = self._log_shift
            raw -= m + np.log(total)
            self._log_weights = raw
        return self._log_weights

    def set_column(self, column: int, values, rows=None) -> None:
        """Overwrite state column ``column`` of the particles ``rows`` (indices; default all) with
        ``values``; the weights are kept."""
        if rows is None:
            self._particles[:, column] = values
        else:
            self._particles[rows, column] = values

    # the four steps ------------------------------------------------------------
    def predict(self, dt: float) -> None:
        self._particles = self._motion_model.propagate(self._particles, dt, self._rng)

    def update(self, observation) -> None:
        """Weight by the likelihood of ``observation`` (``None`` = no measurement)."""
        if observation is None:
            return
        ll = np.asarray(self._likelihood.log_likelihood(self._particles, observation), dtype=float)
        # uniform prior weights (after every resampling) add a constant the normalisation removes
        if not self._is_uniform:
            ll = np.add(ll, self._log_w(), out=ll if ll.flags.writeable else None)
        self._set_log_weights(ll)

    def effective_sample_size(self) -> float:
        """Kish's ESS ``1 / sum(w_i^2)`` of the current weights (between 1 and N)."""
        w = self._weights
        return float(1.0 / np.dot(w, w))

    def resample(self, force: bool = False) -> bool:
        """Resample if forced or if ESS < ``ess_threshold * N``; returns whether it did."""
        if not force:
            if self._ess_threshold <= 0.0 or self.effective_sample_size() >= self._ess_threshold * self._n:
                return False
        p = self._particles
        if self._systematic:
            # counts, not indices (O(N), no search), and np.repeat gathers the copies in one pass
            self._particles = np.repeat(p, systematic_counts(self._weights, self._rng.random(), self._cum,
                                                              self._below, self._counts), axis=0)
            self._set_uniform()
            return True
        idx = self._kernel(self._weights, self._rng, self._n)
        if self._spare.shape != p.shape or self._spare.dtype != p.dtype:     # a motion model made a new array
            self._spare = np.empty_like(p)
        np.take(p, idx, axis=0, out=self._spare, mode="clip")   # "clip": unbuffered; the indices are valid
        self._particles, self._spare = self._spare, p
        self._set_uniform()
        return True

    def estimate(self) -> np.ndarray:
        """The posterior mean ``(D,)``."""
        return np.dot(self._weights, self._particles)

    def step(self, observation, dt: float) -> np.ndarray:
        """predict -> update -> resample -> estimate."""
        self.predict(dt)
        self.update(observation)
        self.resample()
        return self.estimate()


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _read_only(a: np.ndarray | None) -> np.ndarray | None:
    if a is None:
        return None
    v = a.view()
    v.flags.writeable = False
    return v
