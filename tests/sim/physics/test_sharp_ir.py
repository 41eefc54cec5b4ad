"""The Sharp GP2Y0A710K0F model: beam, spot-centroid mixing, voltage law,
out-of-range behaviour, noise statistics, ADC, and beam geometry in a scene."""

import math

import numpy as np
import pytest

from sensors.rig import IRSensorModel, Rig
from sensors.sharp import range_to_voltage_v, voltage_to_range_m
from sim.indoor import config
from sim.indoor.simulation import IndoorSimulation, run_scenario
from sim.physics.sharp_ir import (
    adc_quantise_v,
    beam_pattern,
    clean_voltage_v,
    effective_distance,
    sensor_readout,
    spurious_band_v,
)

QUIET = dict(voltage_noise_v=0.0, spurious_probability=0.0)
SEC23_X = (0.1524, 0.3048, 0.4572)
SEC23_Z = 0.7376
WALL_Y = 3.81


def sec23_rig(**model):
    return Rig(name="sec2.3", ir_model=IRSensorModel(**model),
               ir_sensor=[dict(name=f"ir{i}", position_m=(x, 0.0, SEC23_Z)) for i, x in enumerate(SEC23_X)])


def scenario(people=(), occluders=(), duration=1.0, **room):
    room = {"y_max_m": WALL_Y, **room}
    return config.IndoorScenario.model_validate(dict(scenario=dict(name="t", duration_s=duration), room=room,
                                                     person=list(people), occluder=list(occluders)))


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


# --- beam geometry in the scene --------------------------------------------------------
SLIM = dict(shoulder_width_m=0.30, torso_depth_m=0.20, height_m=1.75)


def _footprint_fraction(sensor_x, half_width, lo, hi):
    """Fraction of a beam footprint [x - hw, x + hw] inside [lo, hi]."""
    a, b = sensor_x - half_width, sensor_x + half_width
    return max(0.0, min(b, hi) - max(a, lo)) / (b - a)


@pytest.mark.parametrize("y", [1.5, 2.5])
def test_person_seen_by_exactly_the_sensors_whose_beams_it_crosses(y):
    rig = sec23_rig(spurious_probability=0.0)
    half = y * math.tan(math.radians(rig.ir_model.beam_width_deg / 2))
    checked = {"person": set(), "wall": set()}
    for xc in np.arange(-0.4, 0.9, 0.05):
        p = dict(id="p", trajectory=dict(kind="stationary", position_m=(float(xc), y), heading_deg=-90), **SLIM)
        irs, gts = run_scenario(scenario([p], duration=0.5), rig, seed=5)
        lo, hi = gts[0].bbox_min_m[0], gts[0].bbox_max_m[0]
        assert hi - lo == pytest.approx(SLIM["shoulder_width_m"], abs=0.01)
        for i, x in enumerate(SEC23_X):
            reading = np.median([r.range_m for r in irs if r.sensor == f"ir{i}"])
            frac = _footprint_fraction(x, half, lo, hi)
            if frac == 1.0:
                assert y - SLIM["torso_depth_m"] / 2 - 0.06 < reading < y + 0.06, (xc, i, reading)
                checked["person"].add(i)
            elif frac == 0.0:
                assert reading == pytest.approx(WALL_Y, abs=0.2), (xc, i, reading)
                checked["wall"].add(i)
    assert checked["person"] == checked["wall"] == {0, 1, 2}


def test_edge_mixing_gives_in_between_readings():
    """A row of sensors sweeping across a box edge: box, then in-between values, then the wall."""
    xs = np.round(np.arange(-0.10, 0.1001, 0.01), 3)
    rig = Rig(ir_model=IRSensorModel(**QUIET, rays_per_beam=60),
              ir_sensor=[dict(name=f"s{i}", position_m=(float(x), 0.0, SEC23_Z)) for i, x in enumerate(xs)])
    box = dict(kind="box", position_m=(-0.5, 1.75), size_m=(1.0, 0.5, 1.5))   # front face y = 1.5, edge at x = 0
    irs, _ = run_scenario(scenario(occluders=[box], duration=0.1), rig, seed=0)
    r = np.array([x.range_m for x in irs])
    assert r[0] == pytest.approx(1.5, abs=0.01)                  # fully on the box
    assert r[-1] == pytest.approx(WALL_Y, abs=0.06)              # fully on the wall
    assert np.all(np.diff(r) >= -1e-9)                           # monotonic across the edge
    between = (r > 1.6) & (r < WALL_Y - 0.2)
    assert between.sum() >= 3                                    # genuinely in-between readings
    centre = r[np.argmin(np.abs(xs))]                            # half the beam on each surface
    assert 1.6 < centre < (1.5 + WALL_Y) / 2                     # pulled towards the near surface (1/d^2)


def test_walker_crossing_makes_a_dip_with_edge_values():
    rig = sec23_rig()
    p = dict(id="p", trajectory=dict(kind="straight", start_m=(-1.5, 2.0), heading_deg=0, speed_mps=1.0))
    irs, _ = run_scenario(scenario([p], duration=3.5), rig, seed=2)
    for i, x in enumerate(SEC23_X):
        r = np.array([q.range_m for q in irs if q.sensor == f"ir{i}"])
        t = np.array([q.t for q in irs if q.sensor == f"ir{i}"])
        near = r < 2.2
        assert near.any()
        # the dip happens when the walker passes in front of this sensor (x = -1.5 + t)
        assert np.all(np.abs(-1.5 + t[near] - x) < 0.45)


def test_out_of_range_in_the_scene():
    one = Rig(ir_model=IRSensorModel(spurious_probability=0.0), ir_sensor=[dict(name="a", position_m=(0, 0, SEC23_Z))])
    close, _ = run_scenario(scenario(duration=1.0, y_max_m=0.5), one, seed=1)
    assert all(r.range_m > 1.2 for r in close)                   # fold-back: a wall at 0.5 m reads farther
    touching, _ = run_scenario(scenario(duration=1.0, y_max_m=0.03), one, seed=1)
    assert all(r.range_m > 5.5 for r in touching)                # ... and one at 3 cm reads as far
    far, _ = run_scenario(scenario(duration=1.0, y_max_m=8.0), one, seed=1)
    assert np.median([r.range_m for r in far]) > 6.0             # beyond range: large, unreliable
    none, _ = run_scenario(scenario(duration=1.0, walls=False), one, seed=1)
    v = np.median([r.voltage_v for r in none])
    assert v == pytest.approx(one.ir_model.no_return_voltage_v, abs=0.01)


def test_more_rays_than_one_pybullet_batch():
    rig = Rig(ir_model=IRSensorModel(rays_per_beam=200, **QUIET),
              ir_sensor=[dict(name=f"s{i}", position_m=(-1.0 + 0.02 * i, 0.0, 0.5)) for i in range(100)])
    with IndoorSimulation(scenario(duration=0.1), rig) as sim:
        sim.reset(seed=0)
        irs = sim.step()
        assert sim.ir.ray_from.shape[0] == 20000 > 16383
    np.testing.assert_allclose([r.range_m for r in irs], WALL_Y, atol=0.06)
