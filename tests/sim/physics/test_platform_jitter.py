"""The platform vibration model: zero standing, bounded and speed-scaled when moving, seeded."""

import math

import numpy as np
import pytest

from sim.physics.platform_jitter import JitterModel, PlatformJitter


def test_unit_signals_have_unit_rms_and_stay_within_the_bound():
    m = JitterModel(PlatformJitter(), seed=1)
    u = m.unit(np.arange(0.0, 200.0, 0.005))
    assert u.shape[-1] == 4
    np.testing.assert_allclose(np.sqrt((u ** 2).mean(axis=0)), 1.0, atol=0.1)
    assert np.abs(u).max() <= m.bound


def test_zero_when_standing_and_proportional_to_speed():
    m = JitterModel(PlatformJitter(), seed=2)
    t = np.linspace(0, 5, 101)
    assert (m.offsets(t, np.zeros_like(t)) == 0).all()
    slow, fast = m.offsets(t, np.full_like(t, 0.5)), m.offsets(t, np.full_like(t, 1.0))
    np.testing.assert_allclose(fast, 2 * slow)
    amp = PlatformJitter().amplitudes
    assert (np.abs(fast) <= m.bound * amp + 1e-15).all()
    # a 1 m/s default: roll / pitch of a degree or so, millimetres of height
    rms = np.sqrt((m.offsets(np.arange(0, 100, 0.01), np.ones(10000)) ** 2).mean(axis=0))
    assert rms == pytest.approx(amp, rel=0.15)
    assert math.degrees(rms[1]) == pytest.approx(1.5, rel=0.15)


def test_seeded_and_switchable():
    t = np.linspace(0, 3, 31)
    a = JitterModel(PlatformJitter(), seed=5).offsets(t, np.ones_like(t))
    b = JitterModel(PlatformJitter(), seed=5).offsets(t, np.ones_like(t))
    c = JitterModel(PlatformJitter(), seed=6).offsets(t, np.ones_like(t))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    off = PlatformJitter(roll_deg_per_mps=0, pitch_deg_per_mps=0, yaw_deg_per_mps=0, height_m_per_mps=0)
    assert (JitterModel(off, seed=5).offsets(t, np.ones_like(t)) == 0).all()


def test_bad_parameters():
    import pydantic

    for bad in ({"band_hz": (5.0, 1.0)}, {"roll_deg_per_mps": -1.0}, {"pitch_deg_per_mps": float("nan")},
                {"components": 0}):
        with pytest.raises(pydantic.ValidationError):
            PlatformJitter(**bad)
