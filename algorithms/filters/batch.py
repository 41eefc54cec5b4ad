"""B independent particle filters as one array: ``(B, N, D)`` particles, ``(B, N)`` log-weights.

An ablation or an experiment that runs many filters of the same kind (one per walk, per seed, per
coefficient) pays numpy's per-call overhead once per step for all of them instead of once per filter.
Each filter keeps its own weights, its own ESS test and its own resampling; they share the motion model,
the likelihood and one random generator (so a batch of B filters is deterministic for a seed, but its
draws are not those of B separately seeded :class:`~algorithms.filters.particle_filter.ParticleFilter`\\ s).

Motion models and likelihoods that index particles with ``[..., column]`` work on both shapes
(:class:`~algorithms.filters.motion.ConstantVelocity`,
:class:`~algorithms.filters.likelihoods.GaussianPositionLikelihood`); a likelihood gets the ``(B, N, D)``
particles and the observations of the filters that have one this step.
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.base import Likelihood, MotionModel
from algorithms.filters.particle_filter import _read_only
from algorithms.filters.resampling import RESAMPLERS


class BatchParticleFilter:
    """``n_filters`` bootstrap particle filters of ``n_particles`` each, stepped together.

    Parameters are those of :class:`~algorithms.filters.particle_filter.ParticleFilter` plus
    ``n_filters`` (B). Observations are a ``(B, ...)`` array, one per filter; a filter whose observation
    row is NaN (or masked out with ``mask``) is not weighted that step.
    """

    def __init__(self, motion_model: MotionModel, likelihood: Likelihood, *, n_filters: int,
                 n_particles: int = 500, resampler: str = "systematic", ess_threshold: float = 0.5,
                 rng: np.random.Generator | None = None):
        if n_filters < 1 or n_particles < 1:
            raise ValueError("n_filters and n_particles must be >= 1")
        if resampler not in RESAMPLERS:
            raise ValueError(f"resampler must be one of {sorted(RESAMPLERS)}, got {resampler!r}")
        if not 0.0 <= ess_threshold <= 1.0:
            raise ValueError("ess_threshold must lie in [0, 1]")
        self.motion_model, self.likelihood = motion_model, likelihood
        self.n_filters, self.n_particles = int(n_filters), int(n_particles)
        self.resampler, self.ess_threshold = resampler, float(ess_threshold)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._particles: np.ndarray | None = None
        self._log_weights: np.ndarray | None = None
        self._weights: np.ndarray | None = None
        self._uniform_rows: np.ndarray | None = None      # (B,) rows whose weights are uniform
        self._log_total: np.ndarray | None = None         # (B, 1) log-sums the log-weights still owe

    # state ---------------------------------------------------------------------
    def initialize(self, particles: np.ndarray) -> "BatchParticleFilter":
        p = np.array(particles, dtype=float)
        if p.ndim != 3 or p.shape[:2] != (self.n_filters, self.n_particles):
            raise ValueError(f"expected ({self.n_filters}, {self.n_particles}, D) particles, got {p.shape}")
        self._particles = p
        self._set_uniform(slice(None))
        return self

    def initialize_gaussian(self, mean, std) -> "BatchParticleFilter":
        """Particles drawn around ``mean`` (``(D,)`` shared or ``(B, D)`` per filter) with standard
        deviation ``std`` (broadcast the same way)."""
        mean = np.asarray(mean, dtype=float)
        mean = np.broadcast_to(mean, (self.n_filters, mean.shape[-1]))
        std = np.broadcast_to(np.asarray(std, dtype=float), mean.shape)
        noise = self.rng.standard_normal((self.n_filters, self.n_particles, mean.shape[-1]))
        return self.initialize(mean[:, None, :] + std[:, None, :] * noise)

    @property
    def particles(self) -> np.ndarray | None:
        """``(B, N, D)``, read-only."""
        return _read_only(self._particles)

    @property
    def log_weights(self) -> np.ndarray | None:
        """``(B, N)`` normalised log-weights, read-only."""
        return _read_only(self._log_w())

    @property
    def weights(self) -> np.ndarray | None:
        """``(B, N)`` normalised weights (each row sums to one), read-only."""
        return _read_only(self._weights)

    def _set_uniform(self, rows) -> None:
        if self._log_weights is None:
            shape = (self.n_filters, self.n_particles)
            self._log_weights, self._weights = np.empty(shape), np.empty(shape)
            self._uniform_rows = np.zeros(self.n_filters, dtype=bool)
            self._log_total = None
        if isinstance(rows, slice):
            self._log_total = None               # every row is reset: nothing owed
        else:
            self._log_w()                        # rows not reset keep their (now finished) log-weights
        self._log_weights[rows] = -np.log(self.n_particles)
        self._weights[rows] = 1.0 / self.n_particles
        self._uniform_rows[rows] = True

    def _log_w(self) -> np.ndarray | None:
        """The ``(B, N)`` normalised log-weights: the last full update leaves them unnormalised beside
        their ``(B, 1)`` log-sums, and they are only finished when something reads them (a filter that
        resamples every step never does)."""
        if self._log_total is not None:
            self._log_weights -= self._log_total
            self._log_total = None
        return self._log_weights

    # the four steps ------------------------------------------------------------
    def predict(self, dt: float) -> None:
        self._particles = self.motion_model.propagate(self._particles, dt, self.rng)

    def update(self, observations, mask=None) -> None:
        """Weight each filter by the likelihood of its row of ``observations`` (``(B, ...)``); rows that
        are all NaN, or ``False`` in ``mask`` (``(B,)`` bool), are left unweighted."""
        obs = np.asarray(observations, dtype=float)
        if obs.shape[0] != self.n_filters:
            raise ValueError(f"expected {self.n_filters} observation rows, got {obs.shape[0]}")
        have = ~np.isnan(obs.reshape(self.n_filters, -1)).all(axis=1)
        if mask is not None:
            have &= np.asarray(mask, dtype=bool)
        if not have.any():
            return
        if have.all():
            ll = np.asarray(self.likelihood.log_likelihood(self._particles, obs), dtype=float)
            if not self._uniform_rows.all():   # uniform rows' prior is a constant the normalisation removes
                ll += self._log_w()
            self._normalise_all(ll)
        else:
            ll = self.likelihood.log_likelihood(self._particles[have], obs[have])
            self._normalise(self._log_w()[have] + ll, have)

    def _normalise_all(self, log_w: np.ndarray) -> None:
        """Every row at once, into the filter's buffers: ``log_w`` (``(B, N)``, the filter's to overwrite)
        becomes the log-weights shifted by their row maxima, their exp the weights buffer."""
        m = log_w.max(axis=1, keepdims=True)
        bad = ~np.isfinite(m[:, 0])
        if bad.any():
            m[bad] = 0.0
        log_w -= m
        w = self._weights
        np.exp(log_w, out=w)
        total = w.sum(axis=1, keepdims=True)
        w /= total
        self._log_weights, self._log_total = log_w, np.log(total)
        self._uniform_rows[:] = False
        if bad.any():                              # all -inf or NaN: no particle is preferred
            self._set_uniform(bad)

    def _normalise(self, log_w: np.ndarray, rows) -> None:
        m = log_w.max(axis=1, keepdims=True)
        bad = ~np.isfinite(m[:, 0])
        m[bad] = 0.0
        log_w -= m
        w = np.exp(log_w)
        total = w.sum(axis=1, keepdims=True)
        w /= total
        log_w -= np.log(total)
        if bad.any():                              # all -inf or NaN: no particle is preferred
            log_w[bad], w[bad] = -np.log(self.n_particles), 1.0 / self.n_particles
        self._log_weights[rows], self._weights[rows] = log_w, w
        self._uniform_rows[rows] = bad

    def effective_sample_size(self) -> np.ndarray:
        """``(B,)`` Kish's ESS of each filter."""
        w = self._weights
        return 1.0 / np.matmul(w[:, None, :], w[:, :, None])[:, 0, 0]

    def resample(self, force: bool = False) -> np.ndarray:
        """Resample every filter whose ESS < ``ess_threshold * N`` (all if ``force``); returns the
        ``(B,)`` bool mask of the filters that did."""
        if force or self.ess_threshold >= 1.0:
            which = np.ones(self.n_filters, dtype=bool)
        elif self.ess_threshold <= 0.0:
            return np.zeros(self.n_filters, dtype=bool)
        else:
            which = self.effective_sample_size() < self.ess_threshold * self.n_particles
        if not which.any():
            return which
        every = bool(which.all())
        rows = slice(None) if every else np.flatnonzero(which)
        p = self._particles
        d = p.shape[-1]
        if self.resampler == "systematic":
            # counts, not indices: np.repeat gathers the resampled particles in one pass
            counts = _systematic_counts(self._weights[rows], self.rng.random((self.n_filters if every else len(rows), 1)))
            new = np.repeat(p[rows].reshape(-1, d), counts.ravel(), axis=0)
        else:
            sel = np.arange(self.n_filters)[rows]
            idx = batch_indices(self.resampler, self._weights[rows], self.rng)
            idx += sel[:, None] * self.n_particles           # flat row-major particle numbers
            new = np.take(p.reshape(-1, d), idx.ravel(), axis=0)
        if every:
            self._particles = new.reshape(p.shape)
        else:
            self._particles[rows] = new.reshape(len(rows), self.n_particles, d)
        self._set_uniform(rows)
        return which

    def estimate(self) -> np.ndarray:
        """``(B, D)`` posterior means (a batched matrix product: several times faster than einsum here)."""
        return np.matmul(self._weights[:, None, :], self._particles)[:, 0]

    def step(self, observations, dt: float, mask=None) -> np.ndarray:
        """predict -> update -> resample -> estimate, for every filter."""
        self.predict(dt)
        self.update(observations, mask)
        self.resample()
        return self.estimate()


def batch_indices(name: str, weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``(R, N)`` resampled indices for ``R`` rows of normalised weights ``(R, N)``, each row on its
    own, with the resampler ``name`` -- one ``searchsorted`` over all rows (each row's cumulative sum
    offset by its row number keeps the rows apart)."""
    if name not in RESAMPLERS:
        raise ValueError(f"resampler must be one of {sorted(RESAMPLERS)}, got {name!r}")
    r, n = weights.shape
    if name == "residual":
        return _residual(weights, rng)
    if name == "systematic":
        return _systematic_rows(weights, rng.random((r, 1)))
    offsets = np.arange(r, dtype=float)[:, None]
    grid = np.arange(n) / n
    if name == "stratified":
        u = grid + rng.random((r, n)) / n
    else:
        u = rng.random((r, n))
    return _search_rows(weights, u, offsets)


def _systematic_counts(weights: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(R, N)`` int copies of each particle under systematic resampling of each row with its offset
    ``u`` (``(R, 1)`` in [0, 1)), in O(N): particle ``i`` is drawn once for every position ``(u + j) / N``
    in ``[c_(i-1), c_i)``, and the number of positions below ``c_i`` is ``ceil(N c_i - u)``. Each row's
    counts sum to ``N``."""
    r, n = weights.shape
    below = np.empty((r, n + 1))
    below[:, 0] = 0.0
    c = below[:, 1:]
    np.cumsum(weights, axis=1, out=c)
    c *= n
    c -= u
    np.ceil(c, out=c)                               # >= 0 already: N c - u > -1
    c[:, -1] = n                                    # every position lies below the last cumulative sum
    if u.min() < 1e-6:                              # only then can rounding (a cumulative sum ~1e-13 above
        np.minimum(c, n, out=c)                     # one) push a count past N
    whole = below.astype(np.intp)                   # exact: whole numbers
    return np.subtract(whole[:, 1:], whole[:, :-1])


def _systematic_rows(weights: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Systematic resampling of each row with its offset ``u`` (``(R, 1)`` in [0, 1)): the indices of
    :func:`_systematic_counts`."""
    r, n = weights.shape
    return np.repeat(np.tile(np.arange(n), r), _systematic_counts(weights, u).ravel()).reshape(r, n)


def _search_rows(weights: np.ndarray, u: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """For each row, the indices where the positions ``u`` (in [0, 1)) fall in its cumulative weights."""
    r, n = weights.shape
    c = np.cumsum(weights, axis=1)
    c[:, -1] = 1.0                                  # rounding must not leave a position past the end
    flat = np.searchsorted((c + offsets).ravel(), (u + offsets).ravel(), side="right")
    local = flat.reshape(r, -1) - (offsets.astype(np.int64) * n)
    return np.minimum(local, n - 1, out=local)


def _residual(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Residual resampling of each row: ``floor(N w)`` copies, the rest drawn from the normalised
    residuals, as :func:`algorithms.filters.resampling.residual_resample` does for one row."""
    r, n = weights.shape
    scaled = n * weights
    copies = np.floor(scaled).astype(np.int64)
    kept = copies.sum(axis=1)
    residual = scaled - copies
    total = residual.sum(axis=1, keepdims=True)
    residual = np.divide(residual, total, out=np.full_like(residual, 1.0 / n), where=total > 0)
    offsets = np.arange(r, dtype=float)[:, None]
    drawn = _search_rows(residual, rng.random((r, n)), offsets)
    cols = np.arange(n)
    deterministic = cols < kept[:, None]
    out = np.empty((r, n), dtype=np.int64)
    out[deterministic] = np.repeat(np.tile(cols, r), copies.ravel())
    out[~deterministic] = drawn[cols < (n - kept)[:, None]]
    return out

