"""The dissertation's synthetic line runs for the section 2.4 tracker."""

import numpy as np

from sensors.units import FT
from sim.synthetic.line_run import LineRunConfig, synthetic_line_run


def test_a_run_crosses_every_sensor_once_in_time_order():
    cfg = LineRunConfig()
    run = synthetic_line_run(np.random.default_rng(4), cfg)
    assert run.obs.shape == run.truth.shape == (cfg.n_sensors, 2) and len(run.t) == cfg.n_sensors
    assert np.all(np.diff(run.t) > 0) and run.t[0] == 0.0
    np.testing.assert_allclose(np.abs(np.diff(run.truth[:, 0])), cfg.spacing_m)     # one observation per sensor
    speed = np.hypot(*np.diff(run.truth, axis=0).T) / np.diff(run.t)
    assert np.ptp(speed) < 1e-9 and 1 * FT <= speed[0] <= 3 * FT
    i, j = run.init_indices()
    assert i < j and not run.noise[i] and not run.noise[j]


def test_noise_peaks_and_white_noise_follow_the_config():
    cfg = LineRunConfig(n_sensors=20000, noise_peak_prob=0.1)
    run = synthetic_line_run(np.random.default_rng(0), cfg)
    assert abs(run.noise.mean() - 0.1) < 0.01
    peaks = run.obs[run.noise, 1]
    assert peaks.min() >= cfg.min_range_m and peaks.max() <= cfg.max_range_m
    resid = (run.obs - run.truth)[~run.noise]
    np.testing.assert_allclose(resid.std(axis=0), cfg.noise_std_m, rtol=0.05)
    np.testing.assert_array_equal(run.obs[run.noise, 0], run.truth[run.noise, 0])    # a noise peak keeps its sensor


def test_seeded():
    a = synthetic_line_run(np.random.default_rng(9))
    b = synthetic_line_run(np.random.default_rng(9))
    np.testing.assert_array_equal(a.obs, b.obs)
