"""The engine-free Sharp GP2Y0A710K0F model: beam, spot-centroid mixing, voltage law,
out-of-range behaviour, noise statistics, ADC, multiplexed read-out times."""

import math

import numpy as np
import pytest

from sensors.rig import IRSensorModel
from sensors.sharp import range_to_voltage_v, voltage_to_range_m
from sim.physics.sharp_ir import (
    MUX_INTERVAL_S,
    adc_quantise_v,
    beam_pattern,
    clean_voltage_v,
    effective_distance,
    mux_offsets_s,
    sensor_readout,
    spurious_band_v,
)

QUIET = dict(voltage_noise_v=0.0, spurious_probability=0.0)


def dv_dd(d_m):
    """|dV/dd| of Eq. (1) (V per m)."""
    return 109.43 / (d_m * 100 - 24.41) ** 2 * 100


# --- beam --------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 7, 13, 50])
def test_beam_pattern_fills_the_cone(n):
    m = IRSensorModel(rays_per_beam=n, beam_width_deg=3.5)
    d = beam_pattern(m)
    assert d.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    off_axis = np.degrees(np.arccos(np.clip(d[:, 1], -1, 1)))
    assert off_axis.max() <= 1.75 + 1e-9
    if n >= 7:
        assert off_axis.max() > 1.2                             # reaches out towards the rim
        assert (d[:, 0] > 0).any() and (d[:, 0] < 0).any() and (d[:, 2] > 0).any() and (d[:, 2] < 0).any()


def test_effective_distance_is_the_inverse_square_weighted_mean():
    d = np.array([[2.0] * 6 + [4.0] * 6 + [0.0]])
    hit = np.array([[True] * 12 + [False]])
    expected = (6 / 2 + 6 / 4) / (6 / 4 + 6 / 16)               # sum(w d) / sum(w), w = 1/d^2
    assert effective_distance(d, hit)[0] == pytest.approx(expected)
    assert 2.0 < expected < 3.0                                 # in between, pulled to the near surface
    assert np.isnan(effective_distance(d, np.zeros_like(hit))[0])


# --- voltage law and out-of-range behaviour ---------------------------------------
def test_voltage_follows_eq1_in_range_and_beyond():
    m = IRSensorModel(**QUIET)
    d = np.linspace(1.0, 12.0, 200)
    np.testing.assert_allclose(clean_voltage_v(d, m), range_to_voltage_v(d))
    np.testing.assert_allclose(voltage_to_range_m(clean_voltage_v(d, m)), d)
    far = clean_voltage_v(np.array([5.5, 7.0, 9.0, 12.0]), m)
    assert np.all(np.diff(far) < 0) and np.all(far > 1.155)      # keeps falling to the asymptote


def test_fold_back_below_minimum_range_reads_far():
    m = IRSensorModel(**QUIET)
    d = np.array([0.05, 0.3, 0.6, 0.9, 0.999])
    v = clean_voltage_v(d, m)
    assert np.all(np.diff(v) > 0)                                # falls as the object comes closer
    assert np.all(v < range_to_voltage_v(m.min_range_m))
    assert clean_voltage_v(0.0, m) == pytest.approx(m.no_return_voltage_v)
    vq, r = sensor_readout(d, m, np.random.default_rng(0))
    assert np.all(r > d) and np.all(r >= m.min_range_m - 0.01)  # reads farther than it is, inside the valid band ...
    assert r[0] > m.max_range_m                                  # ... and a very close one reads as far
    assert np.all(np.diff(r) < 0)                                # the closer, the farther it reads


def test_no_return_voltage():
    m = IRSensorModel(**QUIET)
    vq, r = sensor_readout(np.array([np.nan]), m, np.random.default_rng(0))
    assert vq[0] == pytest.approx(m.no_return_voltage_v, abs=m.adc_vref_v / 2**m.adc_bits)
    assert r[0] > m.max_range_m and math.isfinite(r[0])


def test_adc_codes_and_finite_ranges():
    m = IRSensorModel(adc_bits=10, adc_vref_v=5.0)
    lsb = 5.0 / 1024
    v = adc_quantise_v(np.array([-1.0, 0.5, 1.0, 1.156, 2.0003, 7.0]), m)
    np.testing.assert_allclose(v / lsb, np.round(v / lsb))
    assert v[-1] == pytest.approx(1023 * lsb)                    # top code
    assert np.all(v[:4] > 1.155)                                 # never at/below the asymptote
    assert v[4] == pytest.approx(round(2.0003 / lsb) * lsb)
    # a noisy stream touching the sensor still converts to finite ranges
    _, r = sensor_readout(np.zeros(5000), IRSensorModel(voltage_noise_v=0.2), np.random.default_rng(1))
    assert np.all(np.isfinite(r))


# --- noise statistics ------------------------------------------------------------
@pytest.mark.parametrize("d", [1.0, 2.0, 3.5, 5.0])
def test_noise_statistics_match_the_model(d):
    m = IRSensorModel(spurious_probability=0.0)
    n = 20000
    vq, r = sensor_readout(np.full(n, d), m, np.random.default_rng(42))
    np.testing.assert_array_equal(r, voltage_to_range_m(vq))   # the range is Eq. (1) of the voltage, exactly
    lsb = m.adc_vref_v / 2**m.adc_bits
    sigma_v = math.sqrt(m.voltage_noise_v**2 + lsb**2 / 12)      # Gaussian + quantisation
    assert np.std(vq) == pytest.approx(sigma_v, rel=0.1)
    assert np.mean(vq) == pytest.approx(range_to_voltage_v(d), abs=lsb / 2)
    sigma_r = sigma_v / dv_dd(d)                                 # first-order propagation through Eq. (1)
    assert np.std(r) == pytest.approx(sigma_r, rel=0.2)
    assert abs(np.median(r) - d) < max(0.5 * sigma_r, lsb / dv_dd(d))
    # the figures the brief asks for: a few cm near, ~10 cm far
    if d <= 2.0:
        assert np.std(r) < 0.03
    if d == 5.0:
        assert 0.05 < np.std(r) < 0.2


def test_spurious_readings_are_rare_and_in_band():
    m = IRSensorModel(voltage_noise_v=0.0, spurious_probability=0.05)
    n = 20000
    vq, r = sensor_readout(np.full(n, 2.0), m, np.random.default_rng(7))
    clean = adc_quantise_v(range_to_voltage_v(2.0), m)
    off = np.abs(vq - clean) > 0.02
    assert abs(off.mean() - 0.05 * (1 - 0.04 / (spurious_band_v(m)[1] - spurious_band_v(m)[0]))) < 4 * math.sqrt(0.05 * 0.95 / n)
    lo, hi = spurious_band_v(m)
    assert np.all(vq[off] >= lo - 0.005) and np.all(vq[off] <= hi + 0.005)
    assert np.all((r[off] > 0.9) & (r[off] < 13.0))


def test_readout_draws_a_fixed_amount_of_randomness():
    m = IRSensorModel()
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    sensor_readout(np.array([1.5, np.nan, 9.0]), m, a)
    sensor_readout(np.array([np.nan, np.nan, np.nan]), m, b)
    assert a.random() == b.random()


# --- timing ----------------------------------------------------------------------
def test_mux_offsets_fit_in_the_sample_period():
    np.testing.assert_allclose(mux_offsets_s(4, 10.0), np.arange(4) * MUX_INTERVAL_S)
    big = mux_offsets_s(200, 10.0)
    assert big[-1] < 0.1 and big[1] == pytest.approx(0.1 / 200)
    assert mux_offsets_s(0, 10.0).shape == (0,)
