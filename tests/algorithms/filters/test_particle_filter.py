import numpy as np
import pytest

from algorithms.filters.likelihoods import GaussianPositionLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.filters.resampling import KERNELS, RESAMPLERS, effective_sample_size, log_normalise, residual_resample


@pytest.mark.parametrize("name", sorted(RESAMPLERS))
def test_resamplers_are_unbiased(name):
    """Mean offspring count of each particle equals N * w_i (over many repeats)."""
    rng = np.random.default_rng(1)
    w = rng.random(20) ** 3
    w /= w.sum()
    counts = np.zeros(20)
    reps = 4000
    for _ in range(reps):
        idx = RESAMPLERS[name](w, rng)
        assert idx.shape == (20,)
        counts += np.bincount(idx, minlength=20)
    np.testing.assert_allclose(counts / reps, 20 * w, atol=0.08)


def test_residual_keeps_deterministic_copies():
    rng = np.random.default_rng(0)
    w = np.array([0.5, 0.25, 0.125, 0.125])
    idx = residual_resample(w, rng)
    counts = np.bincount(idx, minlength=4)
    # floor(4 w) = [2, 1, 0, 0] copies are certain; the fourth is drawn from residuals [0, 0, .5, .5]
    assert counts[0] == 2 and counts[1] == 1 and counts[2] + counts[3] == 1


def test_ess_bounds():
    assert effective_sample_size(np.ones(10)) == pytest.approx(10)
    assert effective_sample_size(np.eye(10)[3]) == pytest.approx(1)


def test_log_normalise_survives_underflow():
    lw = log_normalise(np.array([-1e4, -1e4 - 1.0, -2e4]))
    assert np.exp(lw).sum() == pytest.approx(1.0)
    assert np.argmax(lw) == 0


def test_filter_tracks_constant_velocity_target():
    rng = np.random.default_rng(5)
    pf = ParticleFilter(ConstantVelocity(0.3), GaussianPositionLikelihood((0, 2), 0.1), n_particles=400, rng=rng)
    pf.initialize_gaussian([0, 1.0, 2, 0.0], [0.2, 0.3, 0.2, 0.3])
    errs = []
    for k in range(1, 60):
        t = k * 0.1
        truth = np.array([1.0 * t, 2.0])
        obs = truth + rng.normal(0, 0.1, 2)
        est = pf.step(obs if k % 7 else None, 0.1)
        errs.append(np.hypot(*(est[[0, 2]] - truth)))
    assert np.mean(errs[20:]) < 0.1


def test_bad_parameters_rejected():
    with pytest.raises(ValueError):
        ParticleFilter(ConstantVelocity(), GaussianPositionLikelihood(), resampler="magic")
    with pytest.raises(ValueError):
        ParticleFilter(ConstantVelocity(), GaussianPositionLikelihood(), n_particles=0)


def _filter(seed=0, n=50):
    pf = ParticleFilter(ConstantVelocity(0.3), GaussianPositionLikelihood((0, 2), 0.1), n_particles=n,
                        rng=np.random.default_rng(seed))
    return pf.initialize_gaussian([0, 1.0, 2, 0.0], [0.2, 0.3, 0.2, 0.3])


def test_state_is_read_only_from_outside():
    pf = _filter()
    for name in ("particles", "log_weights", "motion_model", "likelihood", "n_particles", "rng"):
        with pytest.raises(AttributeError):
            setattr(pf, name, None)
    with pytest.raises(ValueError):
        pf.particles[0, 0] = 1.0                       # a read-only view
    with pytest.raises(ValueError):
        pf.log_weights[0] = 0.0
    before = pf.particles.copy()
    pf.predict(0.1)
    assert not np.array_equal(pf.particles, before)    # the filter itself still moves them


def test_add_log_prior_reweights_and_normalises():
    pf = _filter()
    prior = np.where(np.arange(50) < 10, 0.0, -4.0)
    lw = pf.log_weights.copy()
    pf.add_log_prior(prior)
    np.testing.assert_array_equal(pf.log_weights, log_normalise(lw + prior))
    assert pf.weights.sum() == pytest.approx(1.0)
    assert pf.weights[:10].sum() > 0.9


def test_set_column_overwrites_some_particles_and_keeps_the_weights():
    pf = _filter()
    pf.update([0.0, 2.0])
    lw = pf.log_weights.copy()
    pf.set_column(1, 5.0)
    assert (pf.particles[:, 1] == 5.0).all()
    idx = np.array([3, 7])
    pf.set_column(0, [10.0, 11.0], idx)
    assert pf.particles[3, 0] == 10.0 and pf.particles[7, 0] == 11.0 and pf.particles[4, 0] != 10.0
    np.testing.assert_array_equal(pf.log_weights, lw)


def test_the_same_draws_in_the_same_order():
    """The filter consumes the run's generator exactly as the textbook bootstrap filter does: the initial
    draws, the motion noise, the resampling draws -- nothing else, in that order."""
    pf = _filter(seed=7)
    rng = np.random.default_rng(7)
    p = np.array([0, 1.0, 2, 0.0]) + np.array([0.2, 0.3, 0.2, 0.3]) * rng.standard_normal((50, 4))
    np.testing.assert_array_equal(pf.particles, p)
    pf.predict(0.1)
    p = ConstantVelocity(0.3).propagate(p, 0.1, rng)
    np.testing.assert_array_equal(pf.particles, p)
    pf.update([0.05, 2.0])
    lw = log_normalise(np.full(50, -np.log(50)) + GaussianPositionLikelihood((0, 2), 0.1).log_likelihood(p, [0.05, 2.0]))
    np.testing.assert_allclose(pf.log_weights, lw, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pf.weights, np.exp(lw), rtol=1e-12)
    assert pf.weights.sum() == pytest.approx(1.0, abs=1e-12)
    w = pf.weights.copy()
    assert pf.resample(force=True)
    p = p[KERNELS["systematic"](w, rng, 50)]
    np.testing.assert_array_equal(pf.particles, p)
    np.testing.assert_allclose(pf.estimate(), p.mean(axis=0), rtol=1e-12)
