"""The moving platform: its path, the rig's pose and jitter, what the IR sees from it, its truth, bad paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensors.errors import InputError
from sensors.records import GroundTruth, IRReading
from sensors.rig import Rig
from sim.indoor import config
from sim.indoor.platform import PlatformPath, RigMotion, check_platform
from sim.indoor.simulation import run_scenario

RIG = Rig(name="r", ir_sensor=[dict(name="ir_center", position_m=(0.0, 0.0, 0.7315))],
          camera=[dict(name="c920", kind="rgb", position_m=(0.0, -0.5, 1.1515))])
NO_JITTER = dict(roll_deg_per_mps=0, pitch_deg_per_mps=0, yaw_deg_per_mps=0, height_m_per_mps=0)


def platform(**kw) -> config.Platform:
    return config.Platform.model_validate({"points_m": [(0.0, 0.0), (0.0, 2.0), (1.0, 2.0)], "speeds_mps": [0.5],
                                           **kw})


def scenario(pf=None, people=(), duration=8.0, **room) -> config.IndoorScenario:
    return config.IndoorScenario.model_validate(dict(
        scenario=dict(name="pf", duration_s=duration, seed=4), room=dict(x_min_m=-2, x_max_m=2, y_min_m=-1.5,
                                                                         y_max_m=5.0, **room),
        platform=pf, person=list(people)))


def test_path_drives_turns_on_the_spot_and_pauses():
    path = PlatformPath(platform(pauses_s=[1.0, 0.5, 0.0], turn_rate_deg_s=90.0))
    # wait 1 s facing the first leg (+y), drive 2 m at 0.5 m/s, dwell 0.5 s, turn right by 90 deg in 1 s, drive 1 m
    np.testing.assert_allclose(path.times, [0.0, 1.0, 5.0, 5.5, 6.5, 8.5])
    xy, heading, vel, rate = path.evaluate(np.array([0.5, 3.0, 5.2, 6.0, 7.5, 20.0]))
    np.testing.assert_allclose(xy, [[0, 0], [0, 1.0], [0, 2], [0, 2], [0.5, 2], [1, 2]], atol=1e-12)
    np.testing.assert_allclose(heading, [math.pi / 2, math.pi / 2, math.pi / 2, math.pi / 4, 0, 0], atol=1e-12)
    np.testing.assert_allclose(vel, [[0, 0], [0, 0.5], [0, 0], [0, 0], [0.5, 0], [0, 0]], atol=1e-12)
    np.testing.assert_allclose(rate, [0, 0, 0, -math.pi / 2, 0, 0], atol=1e-12)


def test_static_rig_pose_is_the_rigs_and_a_moving_one_follows_the_path():
    static = RigMotion(RIG, None, seed=0)
    assert static.rig_pose(3.0) == RIG.pose and not static.moving
    m = RigMotion(RIG, platform(jitter=NO_JITTER), seed=0)
    pose = m.rig_pose(3.0)                                  # 1.5 m up the first leg, heading +y
    np.testing.assert_allclose(pose.position_m, (0.0, 1.5, 0.0), atol=1e-12)
    np.testing.assert_allclose(np.asarray(pose.rotation), np.eye(3), atol=1e-12)
    pose = m.rig_pose(8.0)                                  # on the second leg, heading +x: rig +y is world +x
    np.testing.assert_allclose(np.asarray(pose.rotation) @ [0, 1, 0], [1, 0, 0], atol=1e-12)
    # the camera, 0.5 m behind the sensors, trails the platform
    np.testing.assert_allclose(pose.apply([0.0, -0.5, 1.1515])[:2], [pose.position_m[0] - 0.5, 2.0], atol=1e-12)


def test_jitter_is_zero_standing_bounded_moving_and_seeded():
    pf = platform(pauses_s=[1.0, 0.0, 0.0])
    m = RigMotion(RIG, pf, seed=3)
    _, _, _, still = m.state(0.5)                           # waiting at the start
    assert (still == 0).all()
    assert m.rig_pose(0.5).position_m == pytest.approx((0.0, 0.0, 0.0))
    js = np.array([m.state(t)[3] for t in np.arange(1.1, 4.9, 0.05)])
    assert np.abs(js).max(axis=0).min() > 0                 # every channel shakes while driving
    bound = m.jitter.bound * pf.jitter.amplitudes * 0.5     # at 0.5 m/s
    assert (np.abs(js) <= bound + 1e-15).all()
    again = np.array([RigMotion(RIG, pf, seed=3).state(t)[3] for t in np.arange(1.1, 4.9, 0.05)])
    other = np.array([RigMotion(RIG, pf, seed=4).state(t)[3] for t in np.arange(1.1, 4.9, 0.05)])
    assert np.array_equal(js, again) and not np.array_equal(js, other)


def test_platform_truth_matches_the_trajectory():
    m = RigMotion(RIG, platform(), seed=1)
    g = m.truth(3.0, frame=90)
    assert g.object_id == "platform" and g.cls == "robot" and g.frame == 90
    assert g.position_m[:2] == pytest.approx((0.0, 1.5))
    assert g.velocity_mps == pytest.approx((0.0, 0.5, 0.0))
    assert abs(g.heading_rad - math.pi / 2) < 0.05 and abs(g.position_m[2]) < 0.02
    assert set(g.extra) == {"roll_rad", "pitch_rad"}
    # its origin in the rig frame of that moment is (nearly) the rig origin (the rig sits on it)
    assert g.position_rig_m == pytest.approx((0.0, 0.0, 0.0), abs=0.02)


def test_a_wall_comes_nearer_as_the_robot_drives_towards_it():
    pf = config.Platform(points_m=[(0.0, -0.5), (0.0, 2.5)], speeds_mps=[0.5], start_time_s=1.0, jitter=NO_JITTER)
    ir, truth = run_scenario(scenario(pf, duration=7.0), RIG, seed=0)
    assert all(isinstance(r, IRReading) for r in ir)
    t = np.array([r.t for r in ir])
    r = np.array([r.range_m for r in ir])
    wall = 5.0 - (-0.5 + 0.5 * np.clip(t - 1.0, 0, 6.0))      # front wall at y = 5: 5.5 m at first, 2.5 m at the end
    ok = (wall > 1.2) & (wall < 5.2)                          # inside the sensor's valid range
    assert np.median(np.abs(r[ok] - wall[ok])) < 0.15
    assert r[t > 6.5].mean() < r[(t > 1.0) & (t < 1.5)].mean() - 2.0
    robot = [g for g in truth if g.object_id == "platform"]
    assert len(robot) == 70 and all(isinstance(g, GroundTruth) and g.cls == "robot" for g in robot)
    assert [g.position_m[1] for g in robot[::10]] == pytest.approx([-0.5, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0])


def test_people_are_in_the_moving_rig_frame():
    pf = config.Platform(points_m=[(0.0, 0.0), (0.0, 2.0)], speeds_mps=[1.0], jitter=NO_JITTER)
    person = dict(id="p", trajectory=dict(kind="stationary", position_m=(0.5, 4.0)))
    _, truth = run_scenario(scenario(pf, [person], duration=3.0), RIG, seed=0)
    p = {round(g.t, 3): g for g in truth if g.object_id == "p"}
    assert p[0.0].position_rig_m == pytest.approx((0.5, 4.0, 0.0))
    assert p[1.5].position_rig_m == pytest.approx((0.5, 2.5, 0.0))
    assert p[2.5].position_rig_m == pytest.approx((0.5, 2.0, 0.0))
    assert p[2.5].position_m == pytest.approx((0.5, 4.0, 0.0))


@pytest.mark.parametrize("pf, occ, expected", [
    (dict(points_m=[(0.0, 0.0), (0.0, 6.0)]), [], "through a wall"),
    (dict(points_m=[(0.0, 0.0), (1.9, 0.0)]), [], "through a wall"),
    (dict(points_m=[(0.0, -1.1), (0.0, 1.0)]), [], "carries sensor 'c920' through a wall"),
    (dict(points_m=[(0.0, 0.0), (0.0, 3.0)]), [dict(id="crate", position_m=(0.1, 2.0))], "occluder 'crate'"),
    (dict(points_m=[(-1.0, 0.0), (1.0, 0.0)]), [dict(kind="pillar", position_m=(0.0, 0.2))], "occluder 'occluder0'"),
])
def test_bad_paths_are_one_line_errors(pf, occ, expected):
    sc = config.IndoorScenario.model_validate(dict(
        scenario=dict(name="pf"), room=dict(x_min_m=-2, x_max_m=2, y_min_m=-1.5, y_max_m=5.0),
        platform={"speeds_mps": [0.5], **pf}, occluder=occ))
    with pytest.raises(InputError) as err:
        check_platform(sc, RIG, "s.toml")
    msg = str(err.value)
    assert msg.startswith("s.toml: platform.points_m: the leg from point 0") and expected in msg and "\n" not in msg
