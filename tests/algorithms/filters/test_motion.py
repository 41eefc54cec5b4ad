import numpy as np
import pytest

from algorithms.filters.motion import ScaleConstantVelocity, XZMotion


def test_xz_motion_keeps_speed_sign():
    rng = np.random.default_rng(0)
    p = np.tile([0.0, 1.0, 2.0, -0.5], (1000, 1))
    XZMotion(0.01, 0.01, 0.0, 2.5).propagate(p, 0.1, rng)
    assert p[:, 0].mean() == pytest.approx(0.1, abs=1e-3) and p[:, 2].mean() == pytest.approx(1.95, abs=1e-3)
    assert (p[:, 1] > 0).all() and (p[:, 3] < 0).all()


def test_xz_motion_clips_speed_and_scales_its_noise():
    m = XZMotion(0.2, 0.2, 0.0, 1.0)
    p = np.tile([0.0, 0.9, 2.0, 0.0], (4000, 1))
    m.propagate(p, 0.1, np.random.default_rng(0))
    assert np.abs(p[:, 1]).max() <= 1.0 and np.abs(p[:, 3]).max() <= 1.0
    spread = p[:, 3].std()
    m.scale_velocity_noise(0.25)
    q = np.tile([0.0, 0.0, 2.0, 0.0], (4000, 1))
    m.propagate(q, 0.1, np.random.default_rng(0))
    assert q[:, 3].std() == pytest.approx(0.25 * spread, rel=0.05)
    m.scale_velocity_noise(1.0)
    r = np.tile([0.0, 0.0, 2.0, 0.0], (4000, 1))
    m.propagate(r, 0.1, np.random.default_rng(0))
    np.testing.assert_array_equal(r[:, 3], p[:, 3])          # scale 1 restores the configured noise


def test_scale_constant_velocity_walks_the_log_scale():
    p = np.tile([100.0, 10.0, 50.0, 0.0, 0.0], (2000, 1))
    ScaleConstantVelocity(0.0, 0.05).propagate(p, 0.5, np.random.default_rng(0))
    assert p[:, 0] == pytest.approx(105.0) and p[:, 2] == pytest.approx(50.0)
    assert p[:, 4].std() == pytest.approx(0.05, rel=0.1)


@pytest.mark.parametrize("shape", [(500, 4), (3, 200, 4), (100, 6)])
def test_constant_velocity_is_the_textbook_step_in_any_memory_layout(shape):
    """x + v dt + a dt^2 / 2 and v + a dt with a = accel_std * N(0, 1), bit for bit, whether the particles are
    C-contiguous (the flat even/odd views) or not (column views)."""
    from algorithms.filters.motion import ConstantVelocity

    p = np.random.default_rng(0).normal(size=shape)
    dt, s = 0.1, 0.7
    a = np.random.default_rng(5).standard_normal(shape[:-1] + (shape[-1] // 2,)) * s
    expected = p.copy()
    expected[..., 0::2] += (a * (0.5 * dt) + p[..., 1::2]) * dt
    expected[..., 1::2] += a * dt
    for particles in (p.copy(), np.asfortranarray(p.copy()), p.copy()[..., ::-1][..., ::-1]):
        out = ConstantVelocity(s).propagate(particles, dt, np.random.default_rng(5))
        assert np.array_equal(out, expected)
