"""Walking humans: body geometry, gait that follows speed, scene construction."""


import numpy as np
import pytest

from sim._pybullet import p
from sim.indoor import config
from sim.indoor.humans import JOINTS, LINK_NAMES, Human, gait_angles
from sim.indoor.scene import Scene


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(physicsClientId=c)


def person(traj, **kw):
    return config.Person.model_validate(dict(id=kw.pop("id", "p"), trajectory=traj, **kw))


def hip_cycles(h: Human, t: np.ndarray) -> tuple[float, np.ndarray]:
    angles = []
    for tt in t:
        h.pose_at(tt)
        angles.append(h.joint_angles())
    a = np.array(angles)
    hip = a[:, 2]
    crossings = np.sum((hip[:-1] < 0) & (hip[1:] >= 0))   # one upward zero crossing per gait cycle
    return crossings, a


def test_body_has_all_parts_and_matches_its_size(client):
    h = Human(person(dict(kind="stationary", position_m=(1.0, 2.0), heading_deg=90), height_m=1.8, shoulder_width_m=0.5, torso_depth_m=0.26), client)
    assert p.getNumJoints(h.body, physicsClientId=client) == len(LINK_NAMES) == 8
    names_joint = [p.getJointInfo(h.body, j, physicsClientId=client)[2] for j in JOINTS]
    assert all(t == p.JOINT_REVOLUTE for t in names_joint)
    h.pose_at(0.0)
    lo, hi = h.aabb()
    assert hi[2] == pytest.approx(1.8, abs=0.005)                # head top at the stature
    assert lo[2] == pytest.approx(0.0, abs=0.005)                # feet on the floor
    assert hi[0] - lo[0] == pytest.approx(0.5, abs=0.005)        # facing +y: x is the shoulder width
    assert hi[1] - lo[1] <= 0.26 + 1e-6                          # depth within the torso depth
    assert (lo[0] + hi[0]) / 2 == pytest.approx(1.0, abs=1e-6)
    head = p.getLinkState(h.body, 0, physicsClientId=client)[0]
    assert head[2] > 1.6 and head[2] < 1.8


def test_heading_turns_the_body(client):
    h = Human(person(dict(kind="stationary", position_m=(0.0, 0.0), heading_deg=0)), client)
    h.pose_at(0.0)
    lo, hi = h.aabb()
    assert hi[1] - lo[1] == pytest.approx(0.45, abs=0.005)       # facing +x: y is the width


def test_gait_swings_while_walking_and_is_still_when_standing(client):
    h = Human(person(dict(kind="stop_and_go", start_m=(-2, 2), heading_deg=0, speed_mps=1.2, walk_s=2.0, stop_s=2.0)), client)
    t = np.arange(0, 8, 0.02)
    _, a = hip_cycles(h, t)
    walking = np.mod(t, 4.0) < 2.0
    assert np.abs(a[walking, 2]).max() > 0.25                    # hips swing (rad)
    assert np.abs(a[walking, 0]).max() > 0.2                     # arms swing
    assert a[walking, 4].max() > 0.5                             # knee bends in swing
    np.testing.assert_allclose(a[~walking], 0.0, atol=1e-9)      # stands straight
    # left and right in anti-phase; arms against the legs
    np.testing.assert_allclose(a[:, 2], -a[:, 3], atol=1e-9)
    assert np.corrcoef(a[walking, 0], a[walking, 2])[0, 1] < -0.99


def test_cadence_grows_with_speed(client):
    t = np.arange(0, 10, 0.01)
    slow = Human(person(dict(kind="straight", start_m=(0, 0), heading_deg=0, speed_mps=0.6), id="a"), client)
    fast = Human(person(dict(kind="straight", start_m=(0, 1), heading_deg=0, speed_mps=1.2), id="b"), client)
    n_slow, _ = hip_cycles(slow, t)
    n_fast, _ = hip_cycles(fast, t)
    stride = 0.83 * 1.75
    assert n_slow == pytest.approx(0.6 * 10 / stride, abs=1)
    assert n_fast == pytest.approx(1.2 * 10 / stride, abs=1)
    assert n_fast > 1.7 * n_slow
    # amplitude grows with speed too
    assert np.abs(gait_angles(0.3 * stride, 1.2, 1.75)[2]) > np.abs(gait_angles(0.3 * stride, 0.6, 1.75)[2])


def test_taller_people_take_longer_strides():
    d = np.linspace(0, 10, 2001)
    short = gait_angles(d, 1.0, 1.5)[:, 2]
    tall = gait_angles(d, 1.0, 2.0)[:, 2]
    cyc = lambda a: np.sum((a[:-1] < 0) & (a[1:] >= 0))
    assert cyc(short) > cyc(tall)


def test_scene_builds_room_occluders_and_people(client):
    sc = config.IndoorScenario.model_validate(dict(
        scenario=dict(name="s"),
        room=dict(x_min_m=-2, x_max_m=2, y_min_m=-1, y_max_m=4),
        occluder=[dict(kind="box", id="crate", position_m=(1.0, 2.0), size_m=(0.4, 0.6, 1.0), yaw_deg=0),
                  dict(kind="pillar", position_m=(-1.0, 2.0), radius_m=0.15, size_m=(1, 1, 2.0))],
        person=[person(dict(kind="stationary", position_m=(0, 1)), id="a").model_dump(),
                person(dict(kind="stationary", position_m=(0, 3)), id="b").model_dump()],
    ))
    s = Scene(sc, client)
    assert len(s.walls) == 4 and len(s.occluders) == 2 and [h.id for h in s.humans] == ["a", "b"]
    lo, hi = p.getAABB(s.occluders[0][1], physicsClientId=client)
    np.testing.assert_allclose(lo, (0.8, 1.7, 0.0), atol=1e-6)
    np.testing.assert_allclose(hi, (1.2, 2.3, 1.0), atol=1e-6)
    lo, hi = p.getAABB(s.occluders[1][1], physicsClientId=client)
    np.testing.assert_allclose(hi[2], 2.0, atol=1e-6)
    np.testing.assert_allclose((hi[0] - lo[0]) / 2, 0.15, atol=1e-3)
    # the front wall's inner face is the room bound
    res = p.rayTestBatch([(0.0, 1.5, 0.5)], [(0.0, 11.5, 0.5)], physicsClientId=client)
    assert s.body_names[res[0][0]] == "wall" and res[0][3][1] == pytest.approx(4.0, abs=1e-6)
    up = p.rayTestBatch([(0.5, 0.0, 1.0)], [(0.5, 0.0, 5.0)], physicsClientId=client)[0]
    assert s.body_names[up[0]] == "ceiling" and up[3][2] == pytest.approx(sc.room.height_m, abs=1e-6)
    assert set(s.background) == {s.floor, *s.walls, s.ceiling}
    floor_hit = p.rayTestBatch([(0.5, 0.0, 1.0)], [(0.5, 0.0, -1.0)], physicsClientId=client)[0]
    assert s.body_names[floor_hit[0]] == "floor" and floor_hit[3][2] == pytest.approx(0.0, abs=1e-6)


def test_rays_see_people_after_they_move(client):
    """The broad phase is refreshed after kinematic moves (bullet3 #2881)."""
    sc = config.IndoorScenario.model_validate(dict(
        scenario=dict(name="s"), room=dict(walls=False),
        person=[person(dict(kind="straight", start_m=(-3, 2), heading_deg=0, speed_mps=1.0), id="w").model_dump()],
    ))
    s = Scene(sc, client)
    hits = []
    for t in np.arange(0, 6, 0.5):
        s.pose_at(t)
        r = p.rayTestBatch([(0, 0, 1.2)], [(0, 10, 1.2)], physicsClientId=client)[0]
        hits.append(r[0] == s.humans[0].body)
    # torso half-depth 0.125 m: seen exactly while |x| <= 0.125 (t = 3.0)
    assert hits == [abs(-3 + t) <= 0.125 for t in np.arange(0, 6, 0.5)]
    assert any(hits)


def test_each_gait_angle_moves_the_limb_it_names(client):
    """Facing +x, a positive left-hip angle swings the left leg (on +y) forward (+x) and leaves the right
    one; a left-knee angle moves only the left shin, backwards; likewise on the right (link boxes' centres)."""
    h = Human(person(dict(kind="stationary", position_m=(0.0, 0.0), heading_deg=0)), client)
    h.pose_at(0.0)
    order = ("l_shoulder", "r_shoulder", "l_hip", "r_hip", "l_knee", "r_knee")

    def centres():
        return {n: np.mean(p.getAABB(h.body, LINK_NAMES.index(n), physicsClientId=client), axis=0)
                for n in ("l_arm", "r_arm", "l_thigh", "r_thigh", "l_shin", "r_shin")}

    rest = centres()
    assert rest["l_thigh"][1] > 0 > rest["r_thigh"][1] and rest["l_shin"][1] > 0 > rest["r_shin"][1]
    moves = {"l_hip": ("l_thigh", +1, {"l_thigh", "l_shin"}), "r_hip": ("r_thigh", +1, {"r_thigh", "r_shin"}),
             "l_knee": ("l_shin", -1, {"l_shin"}), "r_knee": ("r_shin", -1, {"r_shin"}),
             "l_shoulder": ("l_arm", +1, {"l_arm"}), "r_shoulder": ("r_arm", +1, {"r_arm"})}
    for joint, (link, sign, expected) in moves.items():
        angles = np.zeros(6)
        angles[order.index(joint)] = 0.5
        p.resetJointStatesMultiDof(h.body, JOINTS, [[a] for a in angles], physicsClientId=client)
        now = centres()
        moved = {n for n in now if np.linalg.norm(now[n] - rest[n]) > 1e-6}
        assert moved == expected, (joint, moved)
        assert np.sign(now[link][0] - rest[link][0]) == sign, joint
