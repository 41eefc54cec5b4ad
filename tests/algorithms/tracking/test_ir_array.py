"""The section 2.4 tracker: the particle-filter core with the feedback or the fixed motion model."""

import numpy as np
import pytest

from algorithms.filters.motion import FeedbackVelocityModel, FixedLinearModel
from algorithms.tracking.ir_array import IRArrayParams, IRArrayTracker, initial_pair, make_tracker
from sim.synthetic.line_run import LineRunConfig, synthetic_line_run


def test_feedback_catches_up_a_wrong_initial_velocity():
    """Straight walk at 0.6 m/s, filters started at half that speed: the feedback one catches up."""
    rng = np.random.default_rng(0)
    t = np.arange(100) * 0.25
    truth = np.column_stack([-7.5 + 0.6 * t, 2.5 - 0.01 * t])
    obs = truth + rng.standard_normal(truth.shape) * [0.05, 0.1]
    errors = {}
    for kind in ("fixed", "feedback"):
        tr = make_tracker(kind, IRArrayParams(position_std_m=0.1, velocity_std_mps=0.3), coeff=0.6,
                          rng=np.random.default_rng(100))
        tr.start(t[0], obs[0], (0.3, 0.0))
        est = np.array([tr.step(tk, o) for tk, o in zip(t[1:], obs[1:])])
        assert est.shape == (99, 4) and np.isfinite(est).all()
        errors[kind] = np.hypot(est[:, 0] - truth[1:, 0], est[:, 2] - truth[1:, 1]).mean()
    assert errors["feedback"] < errors["fixed"]
    assert errors["feedback"] < 0.15


def test_tracker_run_on_a_synthetic_line_is_deterministic_and_finite():
    run = synthetic_line_run(np.random.default_rng(4), LineRunConfig())
    assert len(run.t) == 100 and np.all(np.diff(run.t) > 0)
    i, j = initial_pair(run.t, run.obs)
    outs = []
    for _ in range(2):
        tr = make_tracker("feedback", coeff=0.6, rng=np.random.default_rng(9))
        outs.append(tr.run(run.t, run.obs, init=(i, j)))
    np.testing.assert_array_equal(outs[0], outs[1])
    assert np.isnan(outs[0][:j]).all() and np.isfinite(outs[0][j:]).all()
    assert isinstance(tr, IRArrayTracker) and tr.pf.n_particles == 500


def test_make_tracker_rejects_unknown_kind_and_a_missing_coefficient():
    with pytest.raises(ValueError):
        make_tracker("nope")
    with pytest.raises(ValueError, match="coeff"):
        make_tracker("feedback")


def test_make_tracker_builds_the_models_from_the_params():
    params = IRArrayParams(n_particles=50, position_std_m=0.2, velocity_std_mps=0.4, obs_std_m=(0.3, 0.2),
                           outlier_prob=0.05, init_std_m=0.3)
    fb = make_tracker("feedback", params, coeff=0.7)
    assert isinstance(fb.model, FeedbackVelocityModel) and fb.model.coeff == 0.7
    assert fb.model.position_std_m == 0.2 and fb.pf.n_particles == 50
    np.testing.assert_array_equal(fb.likelihood.std_m, [0.3, 0.2])
    assert fb.likelihood.outlier_prob == 0.05 and fb.init_std_m == 0.3
    fixed = make_tracker("fixed", params, coeff=0.7)
    assert isinstance(fixed.model, FixedLinearModel)
    assert fixed.model.velocity_std_mps == 0.4 and fixed.model.position_std_m == 0.2


def test_initial_pair_skips_an_implausible_jump_without_reading_truth():
    """Walker at 0.6 m/s, 0.25 s between detections; detection 1 is a noise peak 2 m off in range."""
    t = np.arange(6) * 0.25
    obs = np.column_stack([0.15 * np.arange(6), np.full(6, 2.5)])
    assert initial_pair(t, obs) == (0, 1)
    obs[1, 1] = 4.5                                     # 8 m/s from 0 to 1 and from 1 to 2
    assert initial_pair(t, obs) == (2, 3)
    # j is the next detection on *another* sensor, later in time
    assert initial_pair(t, obs, sensor=[0, 0, 0, 1, 1, 2]) == (0, 3)
    assert initial_pair(t, obs, sensor=[0, 1, 1, 1, 1, 1]) is None        # 0->1 too fast, then one sensor
    assert initial_pair(t[:1], obs[:1]) is None
    assert initial_pair(t, obs, max_speed_mps=10.0) == (0, 1)
