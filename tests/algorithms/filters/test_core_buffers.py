"""The core's buffered fast paths pick exactly what the plain formulas pick: counts-based systematic
resampling vs ``searchsorted``, normalised log-weights made on first read vs at once, the Gaussian
likelihood column by column vs the (N, k) formula, constant-velocity noise drawn into a kept buffer."""

import numpy as np
import pytest

from algorithms.filters.batch import BatchParticleFilter
from algorithms.filters.likelihoods import GaussianPositionLikelihood, RobustPointLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.filters.resampling import systematic_counts as _systematic_counts
from algorithms.filters.resampling import systematic_counts as batch_counts  # the same function on (R, N) rows
from algorithms.filters.resampling import KERNELS, log_normalise


def _weights(n, seed, power=6):
    w = np.random.default_rng(seed).random(n) ** power
    return w / w.sum()


@pytest.mark.parametrize("seed", range(20))
def test_systematic_counts_pick_what_searchsorted_picks(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 700))
    w = _weights(n, seed, power=int(rng.integers(1, 30)))
    if seed % 4 == 0:
        w[:] = 0.0
        w[rng.integers(n)] = 1.0                   # one live particle
    u = float(rng.random()) if seed != 1 else 0.0  # u = 0: the guarded rounding branch
    counts = _systematic_counts(w, u, np.empty(n + 1), np.empty(n + 1, np.intp), np.empty(n, np.intp))
    assert counts.sum() == n and counts.min() >= 0
    want = np.minimum(np.searchsorted(np.cumsum(w), (np.arange(n) + u) / n, side="right"), n - 1)
    np.testing.assert_array_equal(np.repeat(np.arange(n), counts), want)
    batch = batch_counts(np.stack([w, w[::-1]]), np.array([[u], [u]]))
    np.testing.assert_array_equal(batch[0], counts)
    assert batch[1].sum() == n


def test_resampling_draws_and_picks_as_the_systematic_kernel():
    pf = ParticleFilter(ConstantVelocity(0.3), GaussianPositionLikelihood((0, 2), 0.1), n_particles=300,
                        ess_threshold=1.0, rng=np.random.default_rng(3))
    pf.initialize_gaussian([0, 1.0, 2, 0.0], 0.3)
    pf.update([0.1, 2.0])
    p, w = pf.particles.copy(), pf.weights.copy()
    rng = np.random.default_rng(3)
    rng.bit_generator.state = pf.rng.bit_generator.state
    assert pf.resample()
    np.testing.assert_array_equal(pf.particles, p[KERNELS["systematic"](w, rng, 300)])
    np.testing.assert_array_equal(pf.weights, np.full(300, 1 / 300))


def test_log_weights_made_on_first_read_equal_the_eager_ones():
    """An update on non-uniform weights, a prior and a read all see log_normalise of the running sum."""
    lik = RobustPointLikelihood(0.1, 0.1)
    pf = ParticleFilter(ConstantVelocity(0.3), lik, n_particles=200, ess_threshold=0.0,
                        rng=np.random.default_rng(0)).initialize_gaussian([0, 0.5, 2, 0], 0.2)
    want = np.full(200, -np.log(200))
    for k, z in enumerate(([0.0, 2.0], [0.05, 2.02], [0.1, 1.95])):
        pf.predict(0.1)
        ll = lik.log_likelihood(pf.particles, z)
        pf.update(z)
        want = log_normalise(want + ll)
        if k == 1:
            prior = -np.abs(pf.particles[:, 0])
            pf.add_log_prior(prior)
            want = log_normalise(want + prior)
    np.testing.assert_allclose(pf.log_weights, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pf.weights, np.exp(want), rtol=1e-12)
    assert pf.log_weights is not None and np.exp(pf.log_weights).sum() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("columns,std", [((0, 2), 0.1), ((0, 2), (0.1, 0.3)), ((0, 1, 3), 0.2), ((3, 0, 1), (1.0, 0.5, 2.0))])
def test_gaussian_likelihood_column_by_column_is_the_vector_formula(columns, std):
    rng = np.random.default_rng(1)
    p = rng.normal(size=(7, 50, 4))
    obs = rng.normal(size=(7, len(columns)))
    lik = GaussianPositionLikelihood(columns, std)
    d = p[..., list(columns)] - obs[:, None, :]
    if np.ndim(std) == 0:                          # the formula as it was, (N, k) at once
        want = (d * d).sum(axis=-1) * (-0.5 / std ** 2)
    else:
        d = d / np.asarray(std, dtype=float)
        want = -0.5 * (d * d).sum(axis=-1)
    np.testing.assert_array_equal(lik.log_likelihood(p, obs), want)                 # batched
    np.testing.assert_array_equal(lik.log_likelihood(p[2], obs[2]), want[2])        # one filter


def test_constant_velocity_buffers_follow_the_particle_shape():
    """One model moving a single filter's (N, D) and a batch's (B, N, D) particles moves them as a fresh
    model would, whichever shape came first, and as the textbook formula says."""
    for std in (0.4, [0.3, 0.6]):
        cv = ConstantVelocity(std)
        for shape in [(40, 4), (3, 40, 4), (40, 4)]:
            p = np.random.default_rng(2).normal(size=shape)
            got = cv.propagate(p.copy(), 0.1, np.random.default_rng(5))
            np.testing.assert_array_equal(got, ConstantVelocity(std).propagate(p.copy(), 0.1, np.random.default_rng(5)))
            a = np.random.default_rng(5).standard_normal(shape[:-1] + (2,)) * np.asarray(std)
            np.testing.assert_allclose(got[..., 1::2], p[..., 1::2] + a * 0.1, rtol=1e-12)
            np.testing.assert_allclose(got[..., 0::2], p[..., 0::2] + p[..., 1::2] * 0.1 + a * 0.005, rtol=1e-12)
    cv = ConstantVelocity(0.4)
    cv.propagate(np.zeros((40, 4)), 0.1, np.random.default_rng(0))
    assert cv.propagate(np.zeros((40, 6)), 0.1, np.random.default_rng(0)).shape == (40, 6)   # three axes


def test_batch_log_weights_owed_until_read():
    pf = BatchParticleFilter(ConstantVelocity(0.5), GaussianPositionLikelihood((0, 2), 0.1), n_filters=3,
                             n_particles=100, ess_threshold=0.0, rng=np.random.default_rng(0))
    pf.initialize_gaussian([0, 0, 0, 0], [1, 0.1, 1, 0.1])
    want = np.full((3, 100), -np.log(100))
    for z in ([[0.0, 0.0], [0.5, 0.5], [1.0, -1.0]], [[0.1, 0.0], [0.4, 0.6], [0.9, -1.0]]):
        ll = pf.likelihood.log_likelihood(pf.particles, np.array(z))
        pf.update(z)
        want = np.stack([log_normalise(r) for r in want + ll])
    np.testing.assert_allclose(pf.log_weights, want, atol=1e-12)
    np.testing.assert_allclose(pf.weights, np.exp(want), rtol=1e-10)
    assert pf.resample(force=True).all()
    np.testing.assert_array_equal(pf.log_weights, np.full((3, 100), -np.log(100)))
