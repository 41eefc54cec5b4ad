"""Trajectories: every kind at known times, stops, pauses, vectorisation."""

import math

import numpy as np
import pydantic
import pytest

from sim.indoor import config
from sim.indoor.trajectory import _random_walk_knots, compile_trajectory, random_walk_knots

_TA = pydantic.TypeAdapter(config.Trajectory)


def path(**kw):
    return compile_trajectory(_TA.validate_python(kw))


def test_stationary_stays_put_with_its_heading():
    f = path(kind="stationary", position_m=(1.0, 2.0), heading_deg=30)
    t = np.linspace(0, 20, 41)
    np.testing.assert_allclose(f.position(t), np.tile([1.0, 2.0], (41, 1)))
    np.testing.assert_allclose(f.velocity(t), 0.0)
    np.testing.assert_allclose(f.heading(t), math.radians(30))
    np.testing.assert_allclose(f.distance(t), 0.0)


def test_straight_positions_speed_heading_and_stop_after_distance():
    f = path(kind="straight", start_m=(0.5, 1.0), heading_deg=90, speed_mps=1.2, distance_m=2.4, start_time_s=1.0)
    np.testing.assert_allclose(f.position(0.5), [0.5, 1.0])           # before its start
    np.testing.assert_allclose(f.velocity(0.5), [0.0, 0.0])
    np.testing.assert_allclose(f.position(2.0), [0.5, 2.2])
    np.testing.assert_allclose(f.velocity(2.0), [0.0, 1.2], atol=1e-12)
    np.testing.assert_allclose(f.heading(2.0), math.pi / 2)
    np.testing.assert_allclose(f.position(10.0), [0.5, 3.4])          # stopped after 2.4 m
    np.testing.assert_allclose(f.velocity(10.0), [0.0, 0.0])
    np.testing.assert_allclose(f.heading(10.0), math.pi / 2)          # keeps its heading
    np.testing.assert_allclose(f.distance(10.0), 2.4)


@pytest.mark.parametrize("heading", [0.0, 45.0, 135.0, -90.0, 180.0])
def test_straight_any_heading(heading):
    f = path(kind="straight", start_m=(0.0, 0.0), heading_deg=heading, speed_mps=0.8)
    h = math.radians(heading)
    np.testing.assert_allclose(f.position(5.0), [4.0 * math.cos(h), 4.0 * math.sin(h)], atol=1e-12)
    assert math.isclose(math.cos(f.heading(3.0) - h), 1.0, abs_tol=1e-12)
    np.testing.assert_allclose(f.speed(3.0), 0.8)


def test_waypoints_with_speeds_and_pauses():
    f = path(kind="waypoints", points_m=[(0, 0), (2, 0), (2, 1)], speeds_mps=[1.0, 0.5], pauses_s=[1.0, 2.0, 0.0])
    # dwell 1 s at the first point, 2 s leg, 2 s dwell, 2 s leg, then rest
    np.testing.assert_allclose(f.position(0.5), [0, 0])
    np.testing.assert_allclose(f.velocity(0.5), [0, 0])
    np.testing.assert_allclose(f.heading(0.5), 0.0)                    # facing the first leg
    np.testing.assert_allclose(f.position(2.0), [1, 0])
    np.testing.assert_allclose(f.velocity(2.0), [1, 0])
    for t in (3.0, 4.0, 4.99):                                          # the pause at (2, 0)
        np.testing.assert_allclose(f.position(t), [2, 0], atol=1e-12)
        np.testing.assert_allclose(f.velocity(t), [0, 0])
        np.testing.assert_allclose(f.heading(t), 0.0)                  # keeps the last heading
    np.testing.assert_allclose(f.position(6.0), [2, 0.5])
    np.testing.assert_allclose(f.velocity(6.0), [0, 0.5], atol=1e-12)
    np.testing.assert_allclose(f.heading(6.0), math.pi / 2)
    np.testing.assert_allclose(f.position(30.0), [2, 1])
    np.testing.assert_allclose(f.heading(30.0), math.pi / 2)
    np.testing.assert_allclose(f.distance(30.0), 3.0)


def test_waypoints_single_speed_for_all_legs():
    f = path(kind="waypoints", points_m=[(0, 0), (0, 3), (3, 3)], speeds_mps=[1.5])
    np.testing.assert_allclose(f.position(2.0), [0, 3])
    np.testing.assert_allclose(f.position(3.0), [1.5, 3])


def test_stop_and_go_stops_and_resumes():
    f = path(kind="stop_and_go", start_m=(-2.0, 2.0), heading_deg=0, speed_mps=1.0, walk_s=1.5, stop_s=1.0)
    t = np.arange(0, 10, 0.05)
    v = f.speed(t)
    phase = np.mod(t, 2.5)
    assert np.all(v[phase < 1.5 - 1e-9] == pytest.approx(1.0))
    assert np.all(v[phase > 1.5 + 1e-9] == 0.0)
    # does not move while stopped; distance = speed x time walked
    np.testing.assert_allclose(f.position(1.6), f.position(2.4))
    np.testing.assert_allclose(f.position(3.0), [-2.0 + 2.0, 2.0])
    np.testing.assert_allclose(f.distance(5.0), 3.0)
    np.testing.assert_allclose(f.heading(t), 0.0)


def test_zigzag_shape_and_speed():
    A, wl = 0.5, 2.0
    f = path(kind="zigzag", start_m=(0.0, 1.0), heading_deg=0, speed_mps=1.0, amplitude_m=A, wavelength_m=wl)
    t = np.linspace(0, 20, 2001)
    pos = f.position(t)
    lateral = pos[:, 1] - 1.0
    assert lateral.max() == pytest.approx(A, abs=1e-2)
    assert lateral.min() == pytest.approx(-A, abs=1e-2)
    np.testing.assert_allclose(f.speed(t), 1.0)                        # speed along the legs
    k = math.sqrt(1 + (4 * A / wl) ** 2)
    np.testing.assert_allclose(pos[-1, 0], 20.0 / k)                   # slower progress along the heading
    # peaks at quarter wavelengths: lateral(x = wl/4) = +A, lateral(3 wl/4) = -A
    tq = (wl / 4) * k
    np.testing.assert_allclose(f.position(tq)[1] - 1.0, A, atol=1e-9)
    np.testing.assert_allclose(f.position(3 * tq)[1] - 1.0, -A, atol=1e-9)
    # alternating legs of +-atan(4A/wl)
    hd = np.degrees(f.heading([0.2 * tq, 2.0 * tq]))
    np.testing.assert_allclose(hd, [45.0, -45.0], atol=1e-9)


def test_sudden_turn():
    f = path(kind="sudden_turn", start_m=(0.0, 1.0), heading_deg=0, speed_mps=1.0, turn_after_s=2.0, turn_deg=90)
    np.testing.assert_allclose(f.heading(1.0), 0.0)
    np.testing.assert_allclose(f.heading(2.5), math.pi / 2)
    np.testing.assert_allclose(f.position(2.0), [2.0, 1.0])
    np.testing.assert_allclose(f.position(4.0), [2.0, 3.0])
    np.testing.assert_allclose(f.distance(4.0), 4.0)


KINDS = [
    dict(kind="stationary", position_m=(1.0, 2.0)),
    dict(kind="straight", start_m=(0, 1), heading_deg=20, speed_mps=1.1, distance_m=3.0),
    dict(kind="waypoints", points_m=[(0, 0), (1, 1), (2, 0)], speeds_mps=[0.7, 1.4], pauses_s=[0.5, 1.0, 0.0]),
    dict(kind="zigzag", start_m=(0, 1), heading_deg=-30, speed_mps=1.3, amplitude_m=0.3, wavelength_m=1.7),
    dict(kind="stop_and_go", start_m=(0, 1), heading_deg=120, speed_mps=0.9, start_time_s=0.7),
    dict(kind="sudden_turn", start_m=(0, 1), heading_deg=10, speed_mps=1.0, turn_deg=-135, turn_after_s=1.3),
]


@pytest.mark.parametrize("spec", KINDS, ids=[k["kind"] for k in KINDS])
def test_velocity_distance_and_shapes_are_consistent(spec):
    f = path(**spec)
    t = np.linspace(0, 8, 1601)
    pos, vel, hdg, dist = f.evaluate(t)
    # velocity is the derivative of position (centred differences, away from kinks)
    dt = t[1] - t[0]
    fd = (pos[2:] - pos[:-2]) / (2 * dt)
    smooth = np.linalg.norm(vel[2:] - vel[:-2], axis=1) < 1e-9
    np.testing.assert_allclose(fd[smooth], vel[1:-1][smooth], atol=1e-6)
    # distance walked is the integral of speed, never decreasing
    speed = np.linalg.norm(vel, axis=1)
    assert np.all(np.diff(dist) >= -1e-12)
    np.testing.assert_allclose(dist[-1], np.sum(speed[:-1]) * dt, atol=0.05)
    # heading points along the velocity while moving
    moving = speed > 1e-9
    np.testing.assert_allclose(np.cos(hdg[moving]) * speed[moving], vel[moving, 0], atol=1e-9)
    # vectorised over any shape
    grid = t[:12].reshape(3, 4)
    assert f.position(grid).shape == (3, 4, 2)
    assert f.heading(grid).shape == (3, 4)
    np.testing.assert_allclose(f.position(grid)[1, 2], f.position(grid[1, 2]))


def test_random_walk_is_seeded_erratic_and_stays_in_its_bounds():
    def walk(seed, **kw):
        return config.RandomWalk(kind="random_walk", start_m=(0.0, 3.0), bounds_m=((-1.0, 1.0), (2.0, 4.5)),
                                 speed_mps=(0.3, 1.0), leg_s=(0.5, 1.5), duration_s=20.0, seed=seed, **kw)

    t = np.arange(0.0, 25.0, 0.05)
    a, b, c = (compile_trajectory(walk(s)) for s in (1, 1, 2))
    pa = a.position(t)
    assert np.array_equal(pa, b.position(t)) and not np.array_equal(pa, c.position(t))
    assert (pa[:, 0] >= -1.0 - 1e-9).all() and (pa[:, 0] <= 1.0 + 1e-9).all()
    assert (pa[:, 1] >= 2.0 - 1e-9).all() and (pa[:, 1] <= 4.5 + 1e-9).all()
    speed = a.speed(t[t < 20.0])
    assert speed.max() <= 1.0 + 1e-9 and (speed[speed > 0] >= 0.3 - 1e-9).mean() > 0.9
    turns = np.abs(np.diff(np.unwrap(a.heading(t[t < 20.0]))))
    assert (turns > np.radians(20)).sum() >= 8                # many sudden changes of heading
    assert (a.speed(np.array([20.5, 24.0])) == 0).all()       # stands after duration_s
    with pytest.raises(Exception):
        config.RandomWalk(kind="random_walk", start_m=(5.0, 3.0), bounds_m=((-1.0, 1.0), (2.0, 4.5)))
    with pytest.raises(Exception):
        config.RandomWalk(kind="random_walk", start_m=(0.0, 3.0), speed_mps=(1.0, 0.5))


def test_random_walk_knots_are_drawn_once_per_walk_and_read_only():
    # a dataset's chunks each build their scene: the knots of one walk must not be drawn again per chunk
    walk = config.RandomWalk(kind="random_walk", start_m=(0.0, 3.0), bounds_m=((-1.0, 1.0), (2.0, 4.5)),
                             duration_s=300.0, seed=7)
    same = config.RandomWalk(kind="random_walk", start_m=(0.0, 3.0), bounds_m=((-1.0, 1.0), (2.0, 4.5)),
                             duration_s=300.0, seed=7)
    times, points = random_walk_knots(walk)
    assert random_walk_knots(same)[0] is times               # equal settings: the cached knots
    fresh_t, fresh_p = _random_walk_knots(walk)
    assert np.array_equal(times, fresh_t) and np.array_equal(points, fresh_p)
    assert times[-1] == pytest.approx(300.0) and len(times) > 100
    assert not times.flags.writeable and not points.flags.writeable
    assert random_walk_knots(walk.model_copy(update={"seed": 8}))[0] is not times
    t = np.linspace(0.0, 300.0, 1001)
    assert np.array_equal(compile_trajectory(walk).position(t), compile_trajectory(same).position(t))
