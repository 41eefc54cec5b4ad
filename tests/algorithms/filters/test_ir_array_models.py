"""The section 2.4 parts of :mod:`algorithms.filters`: the feedback and fixed motion models, the robust point likelihood."""

import numpy as np

from algorithms.filters.likelihoods import RobustPointLikelihood
from algorithms.filters.motion import FeedbackVelocityModel, FixedLinearModel


def test_feedback_correction_follows_eqs_5_to_7():
    m = FeedbackVelocityModel(coeff=0.5, position_std_m=0.05)
    m.start((0.5, 0.1))                 # bounds: |0.5|/2 = 0.25 m (x), |0.1|/2 = 0.05 m (y)
    # lag (0.3, -0.4): difference 0.5; x lags by more than 0.25 -> faster, y is ahead -> slower
    np.testing.assert_allclose(m.correction((1.3, 1.6), (1.0, 2.0)), [0.25, -0.25])
    m.feedback((1.3, 1.6), (1.0, 2.0))
    np.testing.assert_allclose(m.velocity, [0.75, -0.15])
    # within the bounds -> unchanged
    m2 = FeedbackVelocityModel(coeff=0.5, position_std_m=0.05)
    m2.start((0.5, 0.1))
    np.testing.assert_allclose(m2.correction((1.2, 2.04), (1.0, 2.0)), [0.0, 0.0])
    # the magnitude is the full 2-D difference even for one axis: lag (-0.3, 0.04)
    np.testing.assert_allclose(m2.correction((0.7, 2.04), (1.0, 2.0)), [-0.5 * np.hypot(0.3, 0.04), 0.0])
    # coefficient scales it linearly
    m3 = FeedbackVelocityModel(coeff=1.0, position_std_m=0.05)
    m3.start((0.5, 0.1))
    np.testing.assert_allclose(m3.correction((1.3, 1.6), (1.0, 2.0)), [0.5, -0.5])


def test_feedback_propagate_uses_model_velocity():
    m = FeedbackVelocityModel(coeff=0.6, position_std_m=0.0)
    m.start((0.4, -0.2))
    p = np.zeros((500, 4))
    m.propagate(p, 0.5, np.random.default_rng(0))
    np.testing.assert_allclose(p[:, 0], 0.2)
    np.testing.assert_allclose(p[:, 2], -0.1)
    np.testing.assert_allclose(p[:, 1], 0.4)
    np.testing.assert_allclose(p[:, 3], -0.2)
    m.velocity = np.array([1.0, 0.0])
    m.propagate(p, 0.1, np.random.default_rng(0))
    np.testing.assert_allclose(p[:, 0], 0.3)


def test_fixed_model_draws_velocity_noise_about_v0():
    m = FixedLinearModel(velocity_std_mps=0.2, position_std_m=0.0)
    m.start((0.6, 0.0))
    p = np.zeros((20000, 4))
    m.propagate(p, 1.0, np.random.default_rng(1))
    assert abs(p[:, 1].mean() - 0.6) < 0.01 and abs(p[:, 1].std() - 0.2) < 0.01
    np.testing.assert_allclose(p[:, 0], p[:, 1])              # moved by its own velocity for 1 s
    before = m.velocity.copy()
    m.feedback((5.0, 5.0), (0.0, 0.0))
    np.testing.assert_array_equal(m.velocity, before)         # never corrected


def test_likelihood_outlier_floor_keeps_weights_finite():
    lik = RobustPointLikelihood(std_m=0.1, outlier_prob=0.1)
    p = np.zeros((100, 4))
    p[:, 0] = np.linspace(-0.5, 0.5, 100)
    ll_near = lik.log_likelihood(p, (0.0, 0.0))
    ll_far = lik.log_likelihood(p, (50.0, 50.0))
    assert np.isfinite(ll_far).all() and np.ptp(ll_far) < 1e-9   # a wild peak carries no information
    assert np.argmax(ll_near) in (49, 50)
    no_floor = RobustPointLikelihood(std_m=0.1, outlier_prob=0.0)
    d = np.hypot(p[:, 0], p[:, 2]) / 0.1
    np.testing.assert_allclose(np.diff(no_floor.log_likelihood(p, (0.0, 0.0))), np.diff(-0.5 * d * d), atol=1e-12)
