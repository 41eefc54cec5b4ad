"""The batched particle filter: each row is its own filter (weights, ESS, resampling), the batched
resamplers keep the single-row resamplers' guarantees, and a batch tracks as well as separate filters."""

import numpy as np
import pytest

from algorithms.filters.batch import BatchParticleFilter, batch_indices
from algorithms.filters.likelihoods import GaussianPositionLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.filters.resampling import RESAMPLERS


def _batch(b=4, n=200, ess=1.0, resampler="systematic", seed=0):
    return BatchParticleFilter(ConstantVelocity(0.5), GaussianPositionLikelihood((0, 2), 0.1), n_filters=b,
                               n_particles=n, resampler=resampler, ess_threshold=ess,
                               rng=np.random.default_rng(seed))


def _weights(r, n, seed=3):
    w = np.random.default_rng(seed).random((r, n)) ** 4
    return w / w.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_batched_resamplers_keep_rows_apart_and_follow_the_weights(name):
    rng = np.random.default_rng(1)
    r, n = 5, 400
    w = _weights(r, n)
    w[2] = 0.0
    w[2, 17] = 1.0                                       # a row with one live particle
    idx = batch_indices(name, w, rng)
    assert idx.shape == (r, n) and idx.min() >= 0 and idx.max() < n
    assert np.all(idx[2] == 17)
    counts = np.stack([np.bincount(row, minlength=n) for row in idx])
    if name == "systematic":
        assert np.all(np.abs(counts - n * w) < 1.0)
    if name == "residual":
        assert np.all(counts >= np.floor(n * w))
    # over many draws every row's mean counts are N w (5 standard errors of a multinomial count)
    total = np.zeros((r, n))
    for _ in range(200):
        total += np.stack([np.bincount(row, minlength=n) for row in batch_indices(name, w, rng)])
    assert np.all(np.abs(total / 200 - n * w) <= 0.05 + 5 * np.sqrt(n * w / 200))


def test_systematic_rows_equal_the_single_row_search():
    """The O(N) counting form of systematic resampling picks exactly what ``searchsorted`` picks."""
    from algorithms.filters.batch import _systematic_rows

    w = _weights(6, 300)
    u = np.random.default_rng(4).random((6, 1))
    got = _systematic_rows(w, u)
    for row in range(6):
        c = np.cumsum(w[row])
        c[-1] = 1.0
        want = np.minimum(np.searchsorted(c, (u[row, 0] + np.arange(300)) / 300, side="right"), 299)
        np.testing.assert_array_equal(got[row], want)


def test_unobserved_rows_keep_their_weights_and_only_low_ess_rows_resample():
    pf = _batch(b=3, n=100, ess=0.5).initialize_gaussian([0, 0, 0, 0], [1, 0.1, 1, 0.1])
    before = pf.log_weights.copy()
    obs = np.array([[0.0, 0.0], [np.nan, np.nan], [0.0, 0.0]])
    pf.update(obs, mask=[True, True, False])
    np.testing.assert_array_equal(pf.log_weights[1:], before[1:])
    assert not np.allclose(pf.log_weights[0], before[0])
    np.testing.assert_allclose(pf.weights.sum(axis=1), 1.0)
    ess = pf.effective_sample_size()
    assert ess[0] < 50 and ess[1] == pytest.approx(100) and ess[2] == pytest.approx(100)
    p_before = pf.particles.copy()
    assert pf.resample().tolist() == [True, False, False]
    np.testing.assert_array_equal(pf.particles[1:], p_before[1:])
    np.testing.assert_allclose(pf.weights[0], 0.01)


def test_a_batch_tracks_like_separate_filters():
    """30 constant-velocity targets: the batch's mean error matches 30 separate core filters' (both well
    under the 10 cm measurement noise), and each row's estimate follows its own target."""
    rng = np.random.default_rng(0)
    b, steps, dt = 30, 60, 0.1
    x0 = np.column_stack([rng.normal(0, 3, b), rng.normal(0, 1, b), rng.normal(0, 3, b), rng.normal(0, 1, b)])
    t = np.arange(1, steps + 1) * dt
    truth = np.stack([x0[:, 0, None] + x0[:, 1, None] * t, x0[:, 2, None] + x0[:, 3, None] * t], axis=-1)
    z = truth + rng.normal(0, 0.1, truth.shape)
    batch = _batch(b=b, n=300, ess=0.5).initialize_gaussian(x0, 0.05)
    est_b = np.stack([batch.step(z[:, k], dt) for k in range(steps)], axis=1)
    est_s = []
    for i in range(b):
        pf = ParticleFilter(ConstantVelocity(0.5), GaussianPositionLikelihood((0, 2), 0.1), n_particles=300,
                            ess_threshold=0.5, rng=np.random.default_rng(i)).initialize_gaussian(x0[i], 0.05)
        est_s.append([pf.step(z[i, k], dt) for k in range(steps)])
    est_s = np.array(est_s)
    err_b = np.hypot(*(est_b[..., [0, 2]] - truth).transpose(2, 0, 1))
    err_s = np.hypot(*(est_s[..., [0, 2]] - truth).transpose(2, 0, 1))
    assert err_b.mean() < 0.08 and err_s.mean() < 0.08
    assert abs(err_b.mean() - err_s.mean()) < 0.2 * err_s.mean()
    assert err_b[:, -10:].mean(axis=1).max() < 0.2                 # no row follows another's target


def test_same_seed_same_batch_and_bad_shapes():
    runs = []
    for _ in range(2):
        pf = _batch(seed=5).initialize_gaussian([0, 1, 0, 1], 0.1)
        runs.append(pf.step(np.zeros((4, 2)), 0.1))
    np.testing.assert_array_equal(runs[0], runs[1])
    with pytest.raises(ValueError, match="observation rows"):
        pf.update(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="particles"):
        _batch().initialize(np.zeros((4, 10, 4)))
    with pytest.raises(ValueError, match="resampler"):
        _batch(resampler="nope")
