"""PersonFollowing-v0: the Gymnasium contract, reproduction, dynamics, rewards and bad input."""

from __future__ import annotations

import tomllib
import warnings

import gymnasium as gym
import numpy as np
import pytest

import sim.envs
from sensors.errors import InputError
from sim.envs.person_following import PersonFollowingEnv
from tests.conftest import REPO

TINY = {"image_size": (32, 24), "render_size": (32, 24)}


@pytest.fixture
def env():
    e = PersonFollowingEnv(image=True, depth=True, render_mode="rgb_array", **TINY)
    yield e
    e.close()


def _write(tmp_path, text: str):
    path = tmp_path / "s.toml"
    rig = (REPO / "scenarios" / "rigs" / "sec2_5.toml").as_posix()
    path.write_text(f'[scenario]\nname = "t"\nduration_s = 5.0\nrig = "{rig}"\n' + text)
    return path


TARGET = """
[[person]]
id = "target"
[person.trajectory]
kind = "stationary"
position_m = [0.0, 3.0]
"""


def test_check_env_passes(env):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=False)
    obs, info = env.reset(seed=0)
    assert set(obs) == {"ir", "image", "depth"}
    assert obs["image"].shape == (24, 32, 3) and obs["image"].dtype == np.uint8
    assert obs["depth"].dtype == np.uint16 and obs["depth"].max() > 1000      # walls metres away, in mm
    assert 1.5 < info["target_distance_m"] < 3.0 and info["target_visible"]


def test_make_registers_and_default_is_ir_only():
    e = gym.make(sim.envs.PERSON_FOLLOWING_ID)
    try:
        obs, _ = e.reset(seed=1)
        assert set(obs) == {"ir"} and obs["ir"].shape == (5,)
    finally:
        e.close()


def test_entry_point_names_the_registration_function():
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())
    target = meta["project"]["entry-points"]["gymnasium.envs"]["depthfusion"]
    module, func = target.split(":")
    assert getattr(__import__(module, fromlist=[func]), func) is sim.envs.register_envs


def _rollout(env, seed, n=12):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = [obs["ir"].copy(), obs["image"].copy()]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample() * 0 + rng.uniform(-0.2, 0.5, 2).astype(np.float32))
        out += [obs["ir"].copy(), obs["image"].copy(), np.array([r]), info["target_xy_m"].copy()]
        if term or trunc:
            break
    return out


def test_reset_seed_reproduces_exactly(env):
    a, b, c = _rollout(env, 7), _rollout(env, 7), _rollout(env, 8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_ir_readings_do_not_depend_on_whether_the_camera_renders(env):
    ir_only = PersonFollowingEnv(image=False, **TINY)
    try:
        a = _rollout(env, 7)
        obs, _ = ir_only.reset(seed=7)
        b, rng = [obs["ir"].copy()], np.random.default_rng(99)
        for _ in range(12):
            obs, r, term, trunc, info = ir_only.step(rng.uniform(-0.2, 0.5, 2).astype(np.float32))
            b += [obs["ir"].copy(), np.array([r]), info["target_xy_m"].copy()]
            if term or trunc:
                break
    finally:
        ir_only.close()
    with_camera = [a[0]] + [x for k, x in enumerate(a[2:]) if k % 4 != 1]      # drop the images
    assert len(with_camera) == len(b) > 12
    assert all(np.array_equal(x, y) for x, y in zip(with_camera, b))          # IR, reward, target: identical
    assert len({float(v) for x in b[::3] for v in x}) > 5                      # and the IR really varies


def test_bad_actions_name_the_field(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[0\]"):
        env.step(np.array([5.0, 0.0], np.float32))
    with pytest.raises(ValueError, match=r"action\[1\].*finite"):
        env.step(np.array([0.0, np.nan], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_unknown_options_are_errors(env):
    with pytest.raises(ValueError, match="'colour'"):
        PersonFollowingEnv(colour=True)
    with pytest.raises(ValueError, match="'spawn'"):
        env.reset(seed=0, options={"spawn": 1})
    with pytest.raises(ValueError, match="image_size"):
        PersonFollowingEnv(image_size=(0, 10))


def test_scenario_without_target_is_an_input_error(tmp_path):
    path = _write(tmp_path, TARGET.replace('"target"', '"someone"'))
    with pytest.raises(InputError, match="person: no person with id 'target'"):
        PersonFollowingEnv(scenario=path)


def test_driving_into_the_target_terminates_with_a_collision(tmp_path):
    e = PersonFollowingEnv(scenario=_write(tmp_path, TARGET))
    try:
        e.reset(seed=0)
        for k in range(40):
            _, r, term, trunc, info = e.step(np.array([1.2, 0.0], np.float32))
            if term:
                break
        assert term and not trunc and info["collision"] == "target" and r < -5
        assert 2.3 < info["robot_pose"][1] < 3.0            # stopped about a footprint before the person
    finally:
        e.close()


def test_time_limit_truncates_and_reward_peaks_at_the_follow_distance(tmp_path):
    text = TARGET.replace("[0.0, 3.0]", "[0.0, 1.5]") + "\n[task]\ntime_limit_s = 0.5\n[task.randomize]\nstart_m = 0.0\n"
    e = PersonFollowingEnv(scenario=_write(tmp_path, text))
    try:
        e.reset(seed=0)
        steps = 0
        while True:
            _, r, term, trunc, info = e.step(np.zeros(2, np.float32))
            steps += 1
            if term or trunc:
                break
        assert trunc and not term and steps == 5
        assert r > 1.3                               # at 1.5 m, centred: close to 1 + 0.5
    finally:
        e.close()


def test_close_disconnects_the_pybullet_client():
    from sim._pybullet import p

    e = PersonFollowingEnv()
    client = e.client
    assert p.getConnectionInfo(client)["isConnected"]
    e.close()
    assert not p.getConnectionInfo(client)["isConnected"]


def test_render_rgb_array(env):
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (24, 32, 3) and img.dtype == np.uint8 and img.std() > 0


def test_async_vector_env():
    venv = gym.vector.AsyncVectorEnv([lambda: gym.make(sim.envs.PERSON_FOLLOWING_ID)] * 2)
    try:
        obs, _ = venv.reset(seed=[1, 1])
        assert np.array_equal(obs["ir"][0], obs["ir"][1])
        obs, r, term, trunc, info = venv.step(np.zeros((2, 2), np.float32))
        assert obs["ir"].shape == (2, 5) and r.shape == (2,)
    finally:
        venv.close()


def test_default_rig_is_the_shipped_sec2_5_rig():
    from scenarios import load_rig
    from sensors.rig import Rig
    from sim.envs.following_config import SEC2_5_RIG

    assert Rig.model_validate(SEC2_5_RIG) == load_rig("sec2_5")


def test_a_person_walking_into_a_standing_robot_ends_with_a_contact_not_a_collision(tmp_path):
    walk = """
[[person]]
id = "target"
[person.trajectory]
kind = "straight"
start_m = [0.0, 2.0]
heading_deg = -90.0
speed_mps = 1.0
[task.randomize]
start_m = 0.0
heading_deg = 0.0
speed_scale = [1.0, 1.0]
"""
    e = PersonFollowingEnv(scenario=_write(tmp_path, walk))
    try:
        e.reset(seed=0)
        for k in range(25):
            _, r, term, _, info = e.step(np.zeros(2, np.float32))
            if term:
                break
        assert term and info["contact"] == "target" and info["collision"] == "" and r > -5
        assert 1.3 < k * 0.1 < 1.7                   # 2 m at 1 m/s, less both radii
    finally:
        e.close()
