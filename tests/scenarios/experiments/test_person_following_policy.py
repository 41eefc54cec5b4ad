"""The followers' IR point: odometry carry, the speed gate, the camera-ray gate and the mode checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.experiments import person_following as pf
from scenarios.experiments.person_following import policy
from scenarios.experiments.person_following.policy import Follower, IRPointKeeper, carried, points_on_ray
from sim.envs.following_world import drive
from tests.conftest import run_cli


def _world_to_rig(p_world, pose):
    """A world point in the rig frame (x right, y forward) of a robot at ``pose`` = (x, y, heading)."""
    x, y, h = pose
    d = np.asarray(p_world, dtype=float) - (x, y)
    fwd = np.array([math.cos(h), math.sin(h)])
    right = np.array([math.sin(h), -math.cos(h)])
    return np.array([d @ right, d @ fwd])


@pytest.mark.parametrize("v, w", [(0.8, 0.0), (0.0, 1.2), (0.6, -0.9), (-0.3, 0.4)])
def test_carried_matches_the_simulators_exact_arc(v, w):
    pose0, target = (0.3, -0.2, 1.1), (1.0, 2.5)
    p = _world_to_rig(target, pose0)
    pose = pose0
    for _ in range(7):                                  # seven 0.1 s steps
        pose = drive(*pose, v, w, 0.1)
        p = carried(p, v, w, 0.1)
    np.testing.assert_allclose(p, _world_to_rig(target, pose), atol=1e-9)


def test_carried_by_hand():
    np.testing.assert_allclose(carried((0.0, 2.0), 1.0, 0.0, 1.0), (0.0, 1.0), atol=1e-12)
    # a quarter turn left in place: the point ahead is now on the right
    np.testing.assert_allclose(carried((0.0, 2.0), 0.0, math.pi / 2, 1.0), (2.0, 0.0), atol=1e-12)


def test_tracker_mode_is_the_trackers_estimate():
    k = IRPointKeeper("tracker", (0.0, 2.0), 0.0)
    out = k.step(0.1, (1.0, 0.0), (0.3, 1.7), 0.0)     # no new gate: still the estimate, never carried
    np.testing.assert_array_equal(out, (0.3, 1.7))


def test_carried_mode_rides_out_stale_rounds_and_takes_gated_ones():
    k = IRPointKeeper("carried", (0.0, 2.0), 0.0)
    k.step(0.1, (0.5, 0.0), (0.0, 2.0), 0.0)            # stale: the tracker's estimate is ignored
    np.testing.assert_allclose(k.point, (0.0, 1.95))
    assert k.age_s == pytest.approx(0.1)
    k.step(0.1, (0.5, 0.0), (0.1, 2.0), 0.2)            # gated, within the speed gate of the carried (0, 1.9)
    np.testing.assert_allclose(k.point, (0.1, 2.0))
    assert k.age_s == 0.0


def test_speed_gate_rejects_a_jump_a_person_cannot_make_and_widens_with_age():
    k = IRPointKeeper("carried", (0.0, 1.0), 0.0)
    jump = (0.0, 2.0)                                   # +1 m: 10 m/s over one 0.1 s step
    steps = 0
    while not np.allclose(k.point, jump):                # the same reading passes the tracker's gate each step
        steps += 1
        k.step(0.1, (0.0, 0.0), jump, 0.1 * steps)
        assert steps < 20, "the gate never widened"
        if not np.allclose(k.point, jump):
            np.testing.assert_allclose(k.point, (0.0, 1.0))   # rejected: the point stays
    assert steps == math.ceil((1.0 - policy.GATE_M) / (policy.V_MAX_MPS * 0.1))
    assert steps > 1


def test_ray_mode_takes_points_on_the_ray_only():
    k = IRPointKeeper("ray", (0.0, 2.0), 0.0)
    on = points_on_ray([[0.05, 2.1], [1.5, 2.0], [0.0, -1.0]], (0.0, -0.5), (0.0, 1.0), 0.25)
    np.testing.assert_allclose(on, [[0.05, 2.1]])      # off the ray and behind the camera are dropped
    k.step(0.1, (0.0, 0.0), (9.0, 9.0), 0.0, on)        # the stale tracker estimate is not a candidate
    np.testing.assert_allclose(k.point, (0.05, 2.1))
    with pytest.raises(ValueError, match="tracker, carried, ray"):
        IRPointKeeper("sonar", (0, 1), 0.0)


def test_followers_modes():
    limits = (-0.3, 1.2, 1.5)
    assert Follower("fused", None, "c920", limits, 1.5).ir_point_mode == policy.IR_POINT["fused"]
    assert Follower("ir_only", None, "c920", limits, 1.5).ir_point_mode == policy.IR_POINT["ir_only"]
    with pytest.raises(ValueError, match="fused only"):
        Follower("ir_only", None, "c920", limits, 1.5, ir_point="ray")
    with pytest.raises(ValueError, match="is not one of"):
        Follower("fused", None, "c920", limits, 1.5, ir_point="psychic")


def test_ray_mode_is_for_the_fused_follower_in_the_config_and_cli(capsys):
    with pytest.raises(ValueError, match="needs the camera"):
        pf.Config(ir_point="ray", followers=("fused", "ir_only"))
    status, _, err = run_cli(["experiment", "person-following", "--ir-point", "ray", "--followers", "ir_only"],
                             capsys)
    assert status == 2 and "ir_point" in err


def test_tracker_mode_drives_on_the_trackers_own_estimate_and_ray_mode_does_not():
    """Closed loop on a pillars episode: in ``tracker`` mode the fused follower's IR point is the tracker's
    estimate every step; in ``ray`` mode it leaves it at some step (the ray's readings, the carry)."""
    from sim.envs.person_following import PersonFollowingEnv

    differ = {}
    for mode in ("tracker", "ray"):
        env = PersonFollowingEnv(scenario=_scenario("pillars"), image=True, image_size=(128, 96))
        try:
            _, info = env.reset(seed=3)
            target = next(g for g in env.records["truth"] if g.target)
            pol = Follower("fused", env.rig, env.cam.camera.name, (-0.3, 1.2, 1.5), 1.5, seed=3, ir_point=mode)
            pol.start(env.records["t"], env.records["frame"], target.image.box_xyxy,
                      tuple(float(v) for v in info["target_rig_m"]))
            gaps = []
            for _ in range(40):
                v, w = pol.act(env.records["t"], env.records["frame"], env.records["ir"])
                gaps.append(float(np.hypot(*(pol.ir_point - np.asarray(pol.last_state.ir_point_rig_m)))))
                env.step(np.array([v, w], np.float32))
            differ[mode] = max(gaps)
        finally:
            env.close()
    assert differ["tracker"] == 0.0
    assert differ["ray"] > 0.01


def test_ir_only_follower_keeps_the_ir_only_trackers_estimate_without_a_camera_frame():
    """Open loop on a pillars episode: the IR-only follower, given no frame, holds at every step the estimate
    and freshness that :class:`IROnlyTracker` gives on the same readings (with the frames)."""
    from algorithms.tracking import ir_camera as ic
    from sim.envs.person_following import PersonFollowingEnv

    env = PersonFollowingEnv(scenario=_scenario("pillars"), image=True, image_size=(128, 96))
    try:
        _, info = env.reset(seed=5)
        rec = env.records
        target = next(g for g in rec["truth"] if g.target)
        point = tuple(float(v) for v in info["target_rig_m"])
        pol = Follower("ir_only", env.rig, env.cam.camera.name, (-0.3, 1.2, 1.5), 1.5, seed=5)
        pol.start(rec["t"], None, None, point)
        ref = ic.IROnlyTracker(env.rig, camera=env.cam.camera.name, params=policy.scaled_params(128), seed=5)
        ref.init(rec["frame"], target.image.box_xyxy, point_rig_m=point)
        fresh, rng = [], np.random.default_rng(1)
        for _ in range(60):
            rec = env.records
            pol.act(rec["t"], None, rec["ir"])
            state = ref.update(rec["frame"], rec["ir"])
            assert pol.last_state.ir_point_rig_m == state.ir_point_rig_m
            assert pol.last_state.ir_fresh == state.ir_fresh
            fresh.append(state.ir_fresh)
            _, _, term, trunc, _ = env.step(np.array([rng.uniform(0, 0.8), rng.uniform(-0.5, 0.5)], np.float32))
            if term or trunc:
                break
    finally:
        env.close()
    assert len(fresh) > 30 and any(fresh)


def _scenario(kind):
    from scenarios.experiments.person_following.run import scenario_path

    return scenario_path(kind)


class _Ramp:
    """A stand-in IR tracker whose estimate walks straight away at ``speed`` m/s, always fresh."""

    def __init__(self, speed):
        self.speed, self.t = speed, 0.0

    def update(self, ir):
        self.t += 0.1
        return (0.0, 4.0 + self.speed * self.t)

    def fresh(self, t):
        return True

    @property
    def estimate_rig_m(self):
        return (0.0, 4.0 + self.speed * self.t)

    @property
    def last_gated_s(self):
        return self.t


@pytest.mark.parametrize("speed", [0.6, -0.3])
def test_feed_forward_learns_the_radial_speed_and_off_is_the_plain_proportional_law(speed):
    """On a target whose range grows at ``speed`` m/s while the robot holds still, the feed-forward converges
    to that speed (the range's rate plus the robot's zero speed) and the command is k_v (r - d) + s; with it
    off the command is k_v (r - d)."""
    cmds = {}
    for ff in (0.0, 1.0):
        pol = Follower("ir_only", None, "c920", (-50.0, 50.0, 1.5), 1.5, ir_point="tracker", feed_forward_s=ff)
        pol.ir, pol._t = _Ramp(speed), 0.0
        pol.keeper = policy.IRPointKeeper("tracker", (0.0, 4.0), 0.0)
        for k in range(1, 80):
            pol._command = (0.0, 0.0)          # the robot holds still: the range's rate is the target's speed
            v, w = pol.act(0.1 * k, None, ())
        cmds[ff] = v, pol.radial_speed, pol.ir_point[1]
    r = cmds[0.0][2]
    assert cmds[0.0][0] == pytest.approx(policy.K_V * (r - 1.5)) and cmds[0.0][1] == 0.0
    assert cmds[1.0][1] == pytest.approx(speed, abs=0.01)
    assert cmds[1.0][0] == pytest.approx(policy.K_V * (r - 1.5) + cmds[1.0][1])


def test_feed_forward_rejects_an_impossible_time_constant():
    with pytest.raises(ValueError, match="feed_forward_s"):
        Follower("ir_only", None, "c920", (0, 1, 1), 1.5, feed_forward_s=-1.0)
    with pytest.raises(ValueError, match="feed_forward_s"):
        Follower("ir_only", None, "c920", (0, 1, 1), 1.5, feed_forward_s=float("nan"))
