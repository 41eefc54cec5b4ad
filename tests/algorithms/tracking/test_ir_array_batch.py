"""Section 2.4's trackers run as one batch give each lone tracker's estimates bit for bit."""

import numpy as np
import pytest

from algorithms.filters.motion import FeedbackVelocityModel, feedback_corrections
from algorithms.tracking.ir_array import IRArrayParams, initial_pair, make_tracker
from algorithms.tracking.ir_array_batch import run_trackers


def _stream(rng, k):
    """An irregular walk: repeated time stamps (dt = 0), noise peaks, its own length and start."""
    n = int(rng.integers(8, 60))
    t = np.sort(rng.choice(np.arange(0, 12, 0.05), n, replace=True))
    truth = np.column_stack([-2 + (0.3 + 0.1 * k) * t, 2.0 + 0.05 * t])
    obs = truth + 0.08 * rng.standard_normal(truth.shape)
    peaks = rng.random(n) < 0.1
    obs[peaks] += rng.normal(0, 1.5, (peaks.sum(), 2))
    init = initial_pair(t, obs)
    return t, obs, init if init is not None else (0, 1)


@pytest.mark.parametrize("kind,values", [("feedback", [0.1, 0.6, 1.0, 0.0, 0.3, 0.6, 2.0]),
                                         ("fixed", [0.1, 0.3, 2.0, 0.0, 0.5, 1.0, 3.0])])
def test_batched_trackers_are_the_lone_trackers_bit_for_bit(kind, values):
    rng = np.random.default_rng(4)
    streams = [_stream(rng, k) for k in range(len(values))]
    params = IRArrayParams(n_particles=150, position_std_m=0.1, velocity_std_mps=0.3)
    seeds = [[3, k, 9] for k in range(len(values))]
    got = run_trackers(kind, params, values, streams, [np.random.default_rng(s) for s in seeds])
    for (t, obs, init), v, s, g in zip(streams, values, seeds, got):
        p = params if kind == "feedback" else IRArrayParams(n_particles=150, position_std_m=0.1, velocity_std_mps=v)
        want = make_tracker(kind, p, coeff=v, rng=np.random.default_rng(s)).run(t, obs, init=init)
        np.testing.assert_array_equal(g, want)
    assert len({len(g) for g in got}) > 1                 # streams of different lengths ended apart


def test_the_batched_feedback_rule_is_the_lone_one():
    rng = np.random.default_rng(0)
    obs, pred, v0 = rng.normal(size=(50, 2)), rng.normal(size=(50, 2)), rng.normal(0, 0.5, (50, 2))
    v0[:5] = 0.0
    coeff = rng.random(50)
    got = feedback_corrections(obs, pred, v0, coeff, 1.0)
    for b in range(50):
        m = FeedbackVelocityModel(coeff=coeff[b], position_std_m=0.1)
        m.start(v0[b])
        np.testing.assert_array_equal(got[b], m.correction(obs[b], pred[b]))
    assert (got != 0).any() and (got == 0).any()


def test_bad_batches_are_refused():
    rng = np.random.default_rng(1)
    s = _stream(rng, 0)
    with pytest.raises(ValueError, match="kind"):
        run_trackers("magic", IRArrayParams(), [0.1], [s], [rng])
    with pytest.raises(ValueError, match="one value and one generator"):
        run_trackers("fixed", IRArrayParams(), [0.1, 0.2], [s], [rng])
    assert run_trackers("fixed", IRArrayParams(), [], [], []) == []


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_a_stream_with_a_nan_runs_alone_and_gives_the_lone_figures():
    rng = np.random.default_rng(2)
    streams = [_stream(rng, k) for k in range(3)]
    t, obs, init = streams[1]
    obs = obs.copy()
    obs[init[1] + 2] = np.nan
    streams[1] = (t, obs, init)
    params = IRArrayParams(n_particles=100)
    got = run_trackers("feedback", params, [0.6] * 3, streams, [np.random.default_rng(k) for k in range(3)])
    for k, (t, obs, init) in enumerate(streams):
        want = make_tracker("feedback", params, coeff=0.6, rng=np.random.default_rng(k)).run(t, obs, init=init)
        np.testing.assert_array_equal(got[k], want)
