"""The 2-D geometric walk: its analytic ray caster, and its readings through the one Sharp model against PyBullet's."""

import math

import numpy as np
import pytest

from scenarios import load_rig
from sensors.rig import IRSensorModel, Rig
from sim.indoor import walks
from sim.indoor.geometric import array_rays, body_path, ellipse_hits, geometric_walk, wall_hits
from sim.indoor.walks import WalkParams
from sim.physics.sharp_ir import beam_pattern

QUIET = dict(voltage_noise_v=0.0, spurious_probability=0.0)
AWAY = dict(x_start_m=-3.8, x_end_m=-3.2, y_start_m=2.0, y_end_m=2.0, speed_mps=0.5)
"""A walk that never enters a beam of the section 2.4 rig (its sensors are at x = -0.9 .. 0.9 m)."""


@pytest.fixture(scope="module")
def rig():
    return load_rig("sec2_4")


def one_sensor(yaw_deg=0.0, **model):
    return Rig(ir_model=IRSensorModel(**model), ir_sensor=[dict(name="a", position_m=(0.0, 0.0, 0.75), yaw_deg=yaw_deg)])


# --- the caster ----------------------------------------------------------------------
def test_rays_are_the_beam_patterns_horizontal_directions(rig):
    origins, dirs, reach, axial = array_rays(rig)
    pattern = beam_pattern(rig.ir_model)
    assert dirs.shape == (10, pattern.shape[0], 2) and origins.shape == (10, 2)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=2), 1.0)
    np.testing.assert_allclose(dirs[3] * reach[:, None], pattern[:, :2])          # same rays, projected
    np.testing.assert_allclose(axial, dirs[..., 1])                              # beams along +y
    assert np.all(axial > math.cos(math.radians(1.75)) - 1e-12)


def test_ellipse_and_wall_hits_are_analytic():
    origins = np.zeros((1, 2))
    dirs = np.array([[[0.0, 1.0], [math.sin(0.5), math.cos(0.5)], [0.0, -1.0]]])
    centre = np.array([[0.0, 3.0], [0.3, 3.0]])
    heading = np.array([0.0, math.pi / 2])                     # first: long axis across x; second: along y
    s = ellipse_hits(origins, dirs, centre, heading, (0.4, 0.2))
    assert s.shape == (2, 1, 3)
    assert s[0, 0, 0] == pytest.approx(3.0 - 0.2)              # the near side of the across-x semi-axis
    assert np.isinf(s[0, 0, 1]) and np.isinf(s[0, 0, 2])       # off to the side; behind the sensor
    assert np.isinf(s[1, 0, 0])                                # the turned ellipse spans x = 0.1 .. 0.5 only
    np.testing.assert_allclose(wall_hits(origins, dirs, 4.0)[0, :2], [4.0, 4.0 / math.cos(0.5)])
    assert np.isinf(wall_hits(origins, dirs, 4.0)[0, 2]) and np.isinf(wall_hits(origins, dirs, None)).all()


def test_body_path_stands_walks_and_stands():
    p = WalkParams(x_start_m=-1.0, x_end_m=1.0, y_start_m=2.0, y_end_m=2.0, speed_mps=0.5, wobble_m=0.0)
    t = np.array([0.0, walks.START_DELAY_S, walks.START_DELAY_S + 2.0, 100.0])
    centre, heading = body_path(p, t)
    np.testing.assert_allclose(centre, [[-1.0, 2.0], [-1.0, 2.0], [0.0, 2.0], [1.0, 2.0]], atol=1e-12)
    np.testing.assert_allclose(heading, 0.0)


def test_a_yawed_sensor_casts_its_rays_its_own_way():
    p = WalkParams(x_start_m=-2.2, x_end_m=-2.2001, y_start_m=0.0, y_end_m=0.0, speed_mps=0.5, wobble_m=0.0,
                   torso_depth_m=0.3, shoulder_width_m=0.3, wall_m=4.0)
    left = geometric_walk(p, one_sensor(yaw_deg=90.0, **QUIET), np.random.default_rng(0))
    ahead = geometric_walk(p, one_sensor(**QUIET), np.random.default_rng(0))
    assert np.median(left.range_m) == pytest.approx(2.2 - 0.15, abs=0.06)       # turned to -x: the body
    assert np.median(ahead.range_m) == pytest.approx(4.0, abs=0.1)              # straight on: the wall


# --- the readings, through the shared Sharp model ---------------------------------------------
def test_wall_readings_match_the_pybullet_array_draw_for_draw(rig):
    """The same seed, nothing but a wall at 4.5 m in the beams: the same noise, spurious readings and ADC
    codes as the PyBullet array (the two casters agree on the wall to float precision)."""
    p = WalkParams(**AWAY, wall_m=4.5)
    geo = walks.simulate_walk(p, rig, seed=7, source="geometric")
    pb = walks.simulate_walk(p, rig, seed=7, source="pybullet")
    np.testing.assert_array_equal(geo.sensor, pb.sensor)
    np.testing.assert_allclose(geo.t, pb.t, atol=1e-9)                          # multiplexed stamps too
    assert np.mean(geo.range_m == pb.range_m) > 0.99
    for s in range(10):
        g, b = geo.range_m[geo.sensor == s], pb.range_m[pb.sensor == s]
        assert np.median(g) == pytest.approx(np.median(b), abs=0.01)
        assert np.std(g) == pytest.approx(np.std(b), rel=0.05)


def test_wall_readout_statistics_match_across_seeds(rig):
    """Different seeds: the readout statistics of a wall at the same range agree (Eq. 1 noise ~10 cm at 5 m)."""
    p = WalkParams(**{**AWAY, "speed_mps": 0.02}, wall_m=5.0)                    # 30 s of readings
    geo = walks.simulate_walk(p, rig, seed=1, source="geometric").range_m
    pb = walks.simulate_walk(p, rig, seed=2, source="pybullet").range_m
    geo, pb = geo[np.abs(geo - 5.0) < 1.0], pb[np.abs(pb - 5.0) < 1.0]      # spurious readings aside
    assert len(geo) > 2500 and len(pb) > 2500
    assert np.mean(geo) == pytest.approx(np.mean(pb), abs=0.01)
    assert 0.05 < np.std(geo) < 0.2 and np.std(geo) == pytest.approx(np.std(pb), rel=0.1)


def test_no_hit_is_a_no_return_as_in_pybullet(rig):
    p = WalkParams(**AWAY)                                          # no wall, body out of every beam
    geo = walks.simulate_walk(p, rig, seed=4, source="geometric")
    pb = walks.simulate_walk(p, rig, seed=4, source="pybullet")
    assert np.mean(geo.range_m == pb.range_m) > 0.99
    assert np.median(geo.range_m) > rig.ir_model.max_range_m


def test_a_person_in_the_beam_reads_the_near_surface():
    p = WalkParams(x_start_m=0.0, x_end_m=0.01, y_start_m=2.0, y_end_m=2.0, speed_mps=0.01, wobble_m=0.0,
                   torso_depth_m=0.25, shoulder_width_m=0.45, wall_m=4.5)
    run = geometric_walk(p, one_sensor(spurious_probability=0.0), np.random.default_rng(0))
    assert np.median(run.range_m) == pytest.approx(2.0 - 0.45 / 2, abs=0.02)   # walking along x: shoulders across
    np.testing.assert_allclose(run.truth_near_y, 2.0 - 0.45 / 2)


def test_an_edge_gives_in_between_readings():
    """Sensors sweeping across the body's side edge: the body, then values in between, then the wall."""
    xs = np.round(np.arange(-0.12, 0.1201, 0.02), 3)
    rig = Rig(ir_model=IRSensorModel(**QUIET, rays_per_beam=60),
              ir_sensor=[dict(name=f"s{i}", position_m=(float(x), 0.0, 0.75)) for i, x in enumerate(xs)])
    # a wide, shallow body facing the array (walking along y), centred 2 m to the left: its right edge at
    # x = 0 and its front at y = 1.5 m
    p = WalkParams(x_start_m=-2.0, x_end_m=-2.0, y_start_m=1.6, y_end_m=1.6001, speed_mps=0.001, wobble_m=0.0,
                   torso_depth_m=0.2, shoulder_width_m=4.0, wall_m=3.81)
    run = geometric_walk(p, rig, np.random.default_rng(0))
    r = np.array([np.median(run.range_m[run.sensor == i]) for i in range(len(xs))])
    assert r[0] < 1.6 and r[-1] == pytest.approx(3.81, abs=0.06)             # the body's curved side; the wall
    assert np.all(np.diff(r) >= -0.02)                                        # monotonic across the edge
    assert ((r > 1.7) & (r < 3.81 - 0.2)).sum() >= 3                          # genuinely in-between readings
    centre = r[np.argmin(np.abs(xs))]                                         # half the beam on each surface
    assert 1.7 < centre < (1.6 + 3.81) / 2                                    # pulled towards the near one (1/d^2)


def test_a_crossing_dips_the_same_sensors_at_the_same_times_as_pybullet(rig):
    p = WalkParams(x_start_m=-1.8, x_end_m=1.8, y_start_m=2.2, y_end_m=2.4, speed_mps=0.6, wall_m=4.5)
    geo = walks.simulate_walk(p, rig, seed=3, source="geometric")
    pb = walks.simulate_walk(p, rig, seed=3, source="pybullet")
    for s in range(10):
        tg = geo.t[(geo.sensor == s) & (geo.range_m < 3.5)]
        tb = pb.t[(pb.sensor == s) & (pb.range_m < 3.5)]
        assert len(tg) >= 3 and len(tb) >= 3
        assert np.median(tg) == pytest.approx(np.median(tb), abs=0.3)
        dg = geo.range_m[(geo.sensor == s) & (geo.range_m < 3.5)]
        assert np.median(dg) == pytest.approx(np.median(pb.range_m[(pb.sensor == s) & (pb.range_m < 3.5)]), abs=0.2)

