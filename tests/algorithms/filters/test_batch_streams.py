"""A batch whose filters each keep their own generator is B lone filters, bit for bit: the same draws,
the same arithmetic row by row -- whatever the resampler, the ESS threshold, a missing observation, or
filters dropped part-way."""

import numpy as np
import pytest

from algorithms.filters.batch import BatchParticleFilter
from algorithms.filters.likelihoods import GaussianPositionLikelihood, RobustPointLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.filters.resampling import RESAMPLERS


def _observations(b, steps, seed=0):
    rng = np.random.default_rng(seed)
    x0 = rng.normal(0, 1, (b, 2))
    t = np.arange(1, steps + 1) * 0.1
    z = x0[:, None, :] + 0.5 * t[None, :, None] + rng.normal(0, 0.1, (b, steps, 2))
    z[rng.random((b, steps)) < 0.15] = np.nan                 # some steps without a measurement
    return x0, z


@pytest.mark.parametrize("resampler", sorted(RESAMPLERS))
@pytest.mark.parametrize("ess", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("likelihood", ["gaussian", "robust"])
def test_a_batch_of_streams_is_its_lone_filters_bit_for_bit(resampler, ess, likelihood):
    b, n, steps = 5, 120, 40
    x0, z = _observations(b, steps)
    make_lik = ((lambda: GaussianPositionLikelihood((0, 2), 0.1)) if likelihood == "gaussian"
                else (lambda: RobustPointLikelihood((0.1, 0.15), 0.1)))
    seeds = [[7, k] for k in range(b)]
    batch = BatchParticleFilter(ConstantVelocity(0.5), make_lik(), n_filters=b, n_particles=n,
                                resampler=resampler, ess_threshold=ess,
                                rng=[np.random.default_rng(s) for s in seeds])
    mean = np.column_stack([x0[:, 0], np.full(b, 0.5), x0[:, 1], np.full(b, 0.5)])
    batch.initialize_gaussian(mean, [0.2, 0.1, 0.2, 0.1])
    lone = [ParticleFilter(ConstantVelocity(0.5), make_lik(), n_particles=n, resampler=resampler,
                           ess_threshold=ess, rng=np.random.default_rng(s)).initialize_gaussian(mean[i], [0.2, 0.1, 0.2, 0.1])
            for i, s in enumerate(seeds)]
    est_b, est_l = [], []
    for k in range(steps):
        est_b.append(batch.step(z[:, k], 0.1))
        est_l.append([pf.step(None if np.isnan(z[i, k, 0]) else z[i, k], 0.1) for i, pf in enumerate(lone)])
    np.testing.assert_array_equal(np.array(est_b), np.array(est_l))
    np.testing.assert_array_equal(batch.log_weights, np.stack([pf.log_weights for pf in lone]))
    np.testing.assert_array_equal(batch.particles, np.stack([pf.particles for pf in lone]))


def test_keep_drops_filters_and_the_rest_go_on_as_before():
    b, n = 4, 80
    x0, z = _observations(b, 30, seed=1)
    z = np.nan_to_num(z, nan=0.0)
    mean = np.column_stack([x0[:, 0], np.zeros(b), x0[:, 1], np.zeros(b)])
    batch = BatchParticleFilter(ConstantVelocity(0.5), RobustPointLikelihood(0.1, 0.1), n_filters=b, n_particles=n,
                                rng=[np.random.default_rng(k) for k in range(b)]).initialize_gaussian(mean, 0.2)
    lone = [ParticleFilter(ConstantVelocity(0.5), RobustPointLikelihood(0.1, 0.1), n_particles=n,
                           rng=np.random.default_rng(k)).initialize_gaussian(mean[k], 0.2) for k in range(b)]
    for k in range(30):
        if k == 10:
            batch.keep([3, 0])                      # filters 1 and 2 end; order is the caller's
            lone = [lone[3], lone[0]]
        rows = [3, 0] if k >= 10 else list(range(b))
        got = batch.step(z[rows, k], 0.1)
        np.testing.assert_array_equal(got, np.stack([pf.step(z[r, k], 0.1) for pf, r in zip(lone, rows)]))
    assert batch.n_filters == 2
    with pytest.raises(ValueError, match="one generator per filter"):
        BatchParticleFilter(ConstantVelocity(), RobustPointLikelihood(0.1, 0.1), n_filters=3, rng=[np.random.default_rng()])
