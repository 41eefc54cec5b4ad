"""Section 2.5's motion models and camera likelihood on the particle-filter core."""

import math

import numpy as np
import pytest

from algorithms.filters.likelihoods import ColourHOGLikelihood
from algorithms.filters.motion import ConstantAcceleration, OmnidirectionalMotion


def test_omnidirectional_steps_are_bounded_by_speed_times_dt_in_every_direction():
    rng = np.random.default_rng(0)
    p = np.zeros((20000, 2))
    OmnidirectionalMotion(0.0, 0.45).propagate(p, 0.1, rng)
    step = np.hypot(p[:, 0], p[:, 1])
    assert step.max() <= 0.045 + 1e-12 and step.min() < 0.001
    assert np.mean(step) == pytest.approx(0.0225, rel=0.02)              # uniform speed: mean v_max dt / 2
    heading = np.arctan2(p[:, 1], p[:, 0])
    counts, _ = np.histogram(heading, bins=8, range=(-math.pi, math.pi))
    assert counts.min() > 0.9 * counts.mean()                            # any direction equally
    assert abs(p[:, 0].mean()) < 1e-3 and abs(p[:, 1].mean()) < 1e-3


def test_omnidirectional_scales_with_dt_and_rests_at_zero_dt():
    m = OmnidirectionalMotion(0.2, 0.4)
    p = np.ones((1000, 2))
    m.propagate(p, 0.0, np.random.default_rng(0))
    assert (p == 1).all()
    m.propagate(p, 1.0, np.random.default_rng(0))
    step = np.hypot(p[:, 0] - 1, p[:, 1] - 1)
    assert step.min() >= 0.2 - 1e-12 and step.max() <= 0.4 + 1e-12
    with pytest.raises(ValueError):
        OmnidirectionalMotion(0.5, 0.4)


def test_constant_acceleration_is_eq_15_without_noise():
    p = np.array([[10.0, 2.0, 4.0, -5.0, 1.0, -2.0]])
    ConstantAcceleration((0.0, 0.0, 0.0)).propagate(p, 0.5, np.random.default_rng(0))
    f = np.array([[1, 0.5, 0.125], [0, 1, 0.5], [0, 0, 1]])
    np.testing.assert_allclose(p[0, :3], f @ [10.0, 2.0, 4.0])
    np.testing.assert_allclose(p[0, 3:], f @ [-5.0, 1.0, -2.0])


def test_constant_acceleration_noise_is_white_per_sqrt_second():
    m = ConstantAcceleration((10.0, 20.0, 40.0))
    spreads = []
    for dt in (0.04, 0.16):
        p = np.zeros((40000, 6))
        m.propagate(p, dt, np.random.default_rng(1))
        spreads.append(p.std(axis=0))
    np.testing.assert_allclose(spreads[1] / spreads[0], 2.0, rtol=0.03)
    np.testing.assert_allclose(spreads[0][:3], np.array([10.0, 20.0, 40.0]) * 0.2, rtol=0.03)


def test_colour_hog_likelihood_eq_18_and_19():
    lik = ColourHOGLikelihood(sigma_color=0.1, sigma_hog=0.2, sigma_px=10.0)
    parts = np.zeros((3, 6))
    parts[:, 0] = [100.0, 110.0, 100.0]
    parts[:, 3] = [50.0, 50.0, 70.0]
    dc, dh = np.array([0.1, 0.2, 0.0]), np.array([0.2, 0.0, 0.4])
    eq19 = lik.log_likelihood(parts, (dc, dh, None))
    np.testing.assert_allclose(eq19, -dc ** 2 / 0.02 - dh ** 2 / 0.08)
    eq18 = lik.log_likelihood(parts, (dc, dh, (100.0, 50.0)))
    np.testing.assert_allclose(eq18 - eq19, [0.0, -100 / 200, -400 / 200])
