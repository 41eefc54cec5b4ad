"""The Sharp array in the PyBullet scene: which sensors see a person, edge mixing, out-of-range, ray batches."""

import math

import numpy as np
import pytest

from sensors.rig import IRSensorModel, Rig
from sim.indoor import config
from sim.indoor.simulation import IndoorSimulation, run_scenario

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


def test_readings_are_stamped_by_the_multiplexed_adc():
    rig = Rig(ir_sensor=[dict(name=f"s{i}", position_m=(0.2 * i, 0.0, 0.5)) for i in range(4)])
    irs, _ = run_scenario(scenario(duration=0.2), rig, seed=0)
    np.testing.assert_allclose([r.t for r in irs], [0.0, 0.001, 0.002, 0.003, 0.1, 0.101, 0.102, 0.103])


def test_set_rig_pose_moves_and_turns_every_ray():
    from sensors.records import Pose
    from sim._pybullet import p
    from sim.indoor.ir import SharpIRArray

    rig = sec23_rig()
    client = p.connect(p.DIRECT)
    try:
        arr = SharpIRArray(rig, client)
        static = (arr.origins.copy(), arr.directions.copy(), arr.axial.copy(), arr._to_arr.copy())
        arr.set_rig_pose(rig.pose)                       # the static pose again: the very same rays
        for a, b in zip(static, (arr.origins, arr.directions, arr.axial, arr._to_arr)):
            assert np.array_equal(a, b)
        moved = Pose.from_yaw((1.0, 2.0, 0.0), math.radians(90))
        arr.set_rig_pose(moved)
        np.testing.assert_allclose(arr.origins, moved.apply(static[0]), atol=1e-12)
        np.testing.assert_allclose(arr.axes, [[-1.0, 0.0, 0.0]] * 3, atol=1e-12)   # beams now along world -x
        np.testing.assert_allclose(arr.axial, static[2], atol=1e-12)                # a rotation keeps the axial share
    finally:
        p.disconnect(physicsClientId=client)
