import numpy as np
import pytest

from algorithms.filters.likelihoods import RobustPointLikelihood
from algorithms.filters.motion import FeedbackVelocityModel, FixedLinearModel
from algorithms.tracking.ir_array import IRArrayTracker, make_tracker
from sim.indoor.walks import LineRunConfig, synthetic_line_run


def test_feedback_correction_follows_eqs_5_to_7():
    m = FeedbackVelocityModel(coeff=0.5)
    m.start((0.5, 0.1))                 # bounds: |0.5|/2 = 0.25 m (x), |0.1|/2 = 0.05 m (y)
    # lag (0.3, -0.4): difference 0.5; x lags by more than 0.25 -> faster, y is ahead -> slower
    np.testing.assert_allclose(m.correction((1.3, 1.6), (1.0, 2.0)), [0.25, -0.25])
    m.feedback((1.3, 1.6), (1.0, 2.0))
    np.testing.assert_allclose(m.velocity, [0.75, -0.15])
    # within the bounds -> unchanged
    m2 = FeedbackVelocityModel(coeff=0.5)
    m2.start((0.5, 0.1))
    np.testing.assert_allclose(m2.correction((1.2, 2.04), (1.0, 2.0)), [0.0, 0.0])
    # the magnitude is the full 2-D difference even for one axis: lag (-0.3, 0.04)
    np.testing.assert_allclose(m2.correction((0.7, 2.04), (1.0, 2.0)), [-0.5 * np.hypot(0.3, 0.04), 0.0])
    # coefficient scales it linearly
    m3 = FeedbackVelocityModel(coeff=1.0)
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


def test_feedback_catches_up_a_wrong_initial_velocity():
    """Straight walk at 0.6 m/s, filters started at half that speed: the feedback one catches up."""
    rng = np.random.default_rng(0)
    t = np.arange(100) * 0.25
    truth = np.column_stack([-7.5 + 0.6 * t, 2.5 - 0.01 * t])
    obs = truth + rng.standard_normal(truth.shape) * [0.05, 0.1]
    errors = {}
    for kind in ("fixed", "feedback"):
        tr = make_tracker(kind, coeff=0.6, rng=np.random.default_rng(100), position_std_m=0.1, velocity_std_mps=0.3)
        tr.start(t[0], obs[0], (0.3, 0.0))
        est = np.array([tr.step(tk, o) for tk, o in zip(t[1:], obs[1:])])
        assert est.shape == (99, 4) and np.isfinite(est).all()
        errors[kind] = np.hypot(est[:, 0] - truth[1:, 0], est[:, 2] - truth[1:, 1]).mean()
    assert errors["feedback"] < errors["fixed"]
    assert errors["feedback"] < 0.15


def test_tracker_run_on_a_synthetic_line_is_deterministic_and_finite():
    run = synthetic_line_run(np.random.default_rng(4), LineRunConfig())
    assert len(run.t) == 100 and np.all(np.diff(run.t) > 0)
    i, j = run.init_indices()
    assert not run.noise[i] and not run.noise[j]
    outs = []
    for _ in range(2):
        tr = make_tracker("feedback", coeff=0.6, rng=np.random.default_rng(9))
        outs.append(tr.run(run.t, run.obs, init=(i, j)))
    np.testing.assert_array_equal(outs[0], outs[1])
    assert np.isnan(outs[0][:j]).all() and np.isfinite(outs[0][j:]).all()
    assert isinstance(tr, IRArrayTracker) and tr.pf.n_particles == 500


def test_make_tracker_rejects_unknown_kind():
    with pytest.raises(ValueError):
        make_tracker("nope")
