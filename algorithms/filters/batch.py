"""B independent particle filters as one array: ``(B, N, D)`` particles, ``(B, N)`` log-weights.

An ablation or an experiment that runs many filters of the same kind (one per walk, per seed, per
coefficient) pays numpy's per-call overhead once per step for all of them instead of once per filter.
Each filter keeps its own weights, its own ESS test and its own resampling; they share the motion model
and the likelihood. Randomness: either one generator for the batch (deterministic for a seed, but its
draws are not those of B separately seeded filters), or one generator per filter, ``rng=[g_0, ...]``:
then filter ``b`` draws exactly what a lone
:class:`~algorithms.filters.particle_filter.ParticleFilter` with ``g_b`` draws, and -- the arithmetic
being the core's, row by row -- its estimates are bit-identical to that filter's.

Motion models and likelihoods that index particles with ``[..., column]`` work on both shapes
(:class:`~algorithms.filters.motion.ConstantVelocity`,
:class:`~algorithms.filters.likelihoods.GaussianPositionLikelihood`,
:class:`~algorithms.filters.likelihoods.RobustPointLikelihood`); a likelihood gets the ``(B, N, D)``
particles and the observations of the filters that have one this step.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from algorithms.filters.base import Likelihood, MotionModel, standard_normal
from algorithms.filters.particle_filter import _read_only
from algorithms.filters.resampling import KERNELS, RESAMPLERS, systematic_counts


class BatchParticleFilter:
    """``n_filters`` bootstrap particle filters of ``n_particles`` each, stepped together.

    Parameters are those of :class:`~algorithms.filters.particle_filter.ParticleFilter` plus
    ``n_filters`` (B); ``rng`` is one generator or a sequence of B (one stream per filter). Observations
    are a ``(B, ...)`` array, one per filter; a filter whose observation row is NaN (or masked out with
    ``mask``) is not weighted that step. :meth:`keep` drops filters (e.g. those whose runs ended).
    """

    def __init__(self, motion_model: MotionModel, likelihood: Likelihood, *, n_filters: int,
                 n_particles: int = 500, resampler: str = "systematic", ess_threshold: float = 0.5,
                 rng: np.random.Generator | Sequence[np.random.Generator] | None = None):
        if n_filters < 1 or n_particles < 1:
            raise ValueError("n_filters and n_particles must be >= 1")
        if resampler not in RESAMPLERS:
            raise ValueError(f"resampler must be one of {sorted(RESAMPLERS)}, got {resampler!r}")
        if not 0.0 <= ess_threshold <= 1.0:
            raise ValueError("ess_threshold must lie in [0, 1]")
        self.motion_model, self.likelihood = motion_model, likelihood
        self.n_filters, self.n_particles = int(n_filters), int(n_particles)
        self.resampler, self.ess_threshold = resampler, float(ess_threshold)
        if rng is None:
            rng = np.random.default_rng(0)
        if not isinstance(rng, np.random.Generator):
            rng = list(rng)
            if len(rng) != self.n_filters:
                raise ValueError(f"expected one generator per filter ({self.n_filters}), got {len(rng)}")
        self.rng = rng
        self._particles: np.ndarray | None = None
        self._log_weights: np.ndarray | None = None       # normalised, or unnormalised owing _shift
        self._shift: np.ndarray | None = None             # (B, 1): log_w = _log_weights - _shift
        self._weights: np.ndarray | None = None
        self._uniform_rows: np.ndarray | None = None      # (B,) rows whose weights are uniform

    @property
    def streams(self) -> bool:
        """Whether every filter draws from its own generator."""
        return not isinstance(self.rng, np.random.Generator)

    # state ---------------------------------------------------------------------
    def initialize(self, particles: np.ndarray) -> "BatchParticleFilter":
        p = np.array(particles, dtype=float)
        if p.ndim != 3 or p.shape[:2] != (self.n_filters, self.n_particles):
            raise ValueError(f"expected ({self.n_filters}, {self.n_particles}, D) particles, got {p.shape}")
        self._particles = p
        shape = (self.n_filters, self.n_particles)
        self._log_weights, self._weights, self._shift = np.empty(shape), np.empty(shape), None
        self._uniform_rows = np.zeros(self.n_filters, dtype=bool)
        self._set_uniform(slice(None))
        return self

    def initialize_gaussian(self, mean, std) -> "BatchParticleFilter":
        """Particles drawn around ``mean`` (``(D,)`` shared or ``(B, D)`` per filter) with standard
        deviation ``std`` (broadcast the same way)."""
        mean = np.asarray(mean, dtype=float)
        mean = np.broadcast_to(mean, (self.n_filters, mean.shape[-1]))
        std = np.broadcast_to(np.asarray(std, dtype=float), mean.shape)
        noise = standard_normal(self.rng, np.empty((self.n_filters, self.n_particles, mean.shape[-1])))
        return self.initialize(mean[:, None, :] + std[:, None, :] * noise)

    def keep(self, rows) -> None:
        """Keep only the filters ``rows`` (indices or a ``(B,)`` bool mask), in that order; the motion
        model's own per-filter state, if any, is its owner's to cut the same way."""
        rows = np.flatnonzero(rows) if np.asarray(rows).dtype == bool else np.asarray(rows, dtype=np.intp)
        self._log_w()
        self._particles = self._particles[rows]
        self._log_weights, self._weights = self._log_weights[rows], self._weights[rows]
        self._uniform_rows = self._uniform_rows[rows]
        if self.streams:
            self.rng = [self.rng[r] for r in rows]
        self.n_filters = len(rows)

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
        if isinstance(rows, slice):
            self._shift = None                   # every row is reset: nothing owed
        else:
            self._log_w()                        # rows not reset keep their (now finished) log-weights
        self._log_weights[rows] = -np.log(self.n_particles)
        self._weights[rows] = 1.0 / self.n_particles
        self._uniform_rows[rows] = True

    def _log_w(self) -> np.ndarray | None:
        """The ``(B, N)`` normalised log-weights: a full update leaves them unnormalised beside the
        ``(B, 1)`` shifts that normalise them, finished only when something reads them (a filter that
        resamples every step never does) -- the core's arithmetic, ``raw - (max + log(sum))``."""
        if self._shift is not None:
            self._log_weights -= self._shift
            self._shift = None
        return self._log_weights

    # the four steps ------------------------------------------------------------
    def predict(self, dt) -> None:
        """Move every filter by ``dt`` seconds (a scalar, or ``(B,)`` for motion models that take one
        interval per filter)."""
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
            # uniform rows' prior is a constant the normalisation removes (as in the core: not added)
            prior = ~self._uniform_rows
            if prior.all():
                ll += self._log_w()
            elif prior.any():
                ll[prior] += self._log_w()[prior]
            self._normalise_all(ll)
        else:
            ll = np.asarray(self.likelihood.log_likelihood(self._particles[have], obs[have]), dtype=float)
            prior = ~self._uniform_rows[have]
            ll[prior] += self._log_w()[have][prior]
            self._normalise(ll, have)

    def _normalise_all(self, raw: np.ndarray) -> None:
        """Every row at once, into the filter's buffers: ``raw`` (``(B, N)``, the filter's to overwrite)
        stays as the log-weights, owing their shifts; their normalised exp fills the weights buffer."""
        m = np.maximum.reduce(raw, axis=1, keepdims=True)
        bad = ~np.isfinite(m[:, 0])
        if bad.any():
            m[bad] = 0.0
        w = self._weights
        np.subtract(raw, m, out=w)
        np.exp(w, out=w)
        total = np.add.reduce(w, axis=1, keepdims=True)
        w /= total
        self._log_weights, self._shift = raw, m + np.log(total)
        self._uniform_rows[:] = False
        if bad.any():                              # all -inf or NaN: no particle is preferred
            self._set_uniform(np.flatnonzero(bad))

    def _normalise(self, raw: np.ndarray, rows) -> None:
        """The rows ``rows`` (a bool mask) only, finished at once."""
        m = np.maximum.reduce(raw, axis=1, keepdims=True)
        bad = ~np.isfinite(m[:, 0])
        m[bad] = 0.0
        w = np.exp(raw - m)
        total = np.add.reduce(w, axis=1, keepdims=True)
        w /= total
        raw -= m + np.log(total)
        if bad.any():                              # all -inf or NaN: no particle is preferred
            raw[bad], w[bad] = -np.log(self.n_particles), 1.0 / self.n_particles
        self._log_w()
        self._log_weights[rows], self._weights[rows] = raw, w
        self._uniform_rows[rows] = bad

    def effective_sample_size(self) -> np.ndarray:
        """``(B,)`` Kish's ESS of each filter (a batched matrix product: the core's ``np.dot``, row by row)."""
        w = self._weights
        return 1.0 / np.matmul(w[:, None, :], w[:, :, None])[:, 0, 0]

    def resample(self, force: bool = False) -> np.ndarray:
        """Resample every filter whose ESS < ``ess_threshold * N`` (all if ``force``); returns the
        ``(B,)`` bool mask of the filters that did. (As in the core, ``ess_threshold = 1`` still asks the
        ESS: exactly uniform weights are not resampled.)"""
        if force:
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
        w = self._weights[rows]
        if self.resampler == "systematic":
            # counts, not indices: np.repeat gathers the resampled particles in one pass
            u = (np.array([[self.rng[r].random()] for r in np.arange(self.n_filters)[rows]]) if self.streams
                 else self.rng.random((len(w), 1)))
            new = np.repeat(p[rows].reshape(-1, d), systematic_counts(w, u).ravel(), axis=0)
        else:
            if self.streams:
                idx = np.stack([KERNELS[self.resampler](w[i], self.rng[r], self.n_particles)
                                for i, r in enumerate(np.arange(self.n_filters)[rows])])
            else:
                idx = batch_indices(self.resampler, w, self.rng)
            idx += np.arange(self.n_filters)[rows][:, None] * self.n_particles   # flat particle numbers
            new = np.take(p.reshape(-1, d), idx.ravel(), axis=0)
        if every:
            self._particles = new.reshape(p.shape)
        else:
            self._particles[rows] = new.reshape(len(rows), self.n_particles, d)
        self._set_uniform(rows)
        return which

    def estimate(self) -> np.ndarray:
        """``(B, D)`` posterior means (a batched matrix product: several times faster than einsum here,
        and the core's ``np.dot`` row by row)."""
        return np.matmul(self._weights[:, None, :], self._particles)[:, 0]

    def step(self, observations, dt, mask=None) -> np.ndarray:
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


def _systematic_rows(weights: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Systematic resampling of each row with its offset ``u`` (``(R, 1)`` in [0, 1)): the indices of
    :func:`~algorithms.filters.resampling.systematic_counts`."""
    r, n = weights.shape
    return np.repeat(np.tile(np.arange(n), r), systematic_counts(weights, u).ravel()).reshape(r, n)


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

