"""HighwayRadar-v0 and the RadarCamera observation type: contract, reproduction, other scenes, bad input."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import sim.envs
import sim.envs.highway_radar  # noqa: F401  (teaches highway-env the RadarCamera type)
from algorithms.detection.cfar import CFARDetector

SMALL = {"vehicles_count": 8, "duration": 3, "simulation_frequency": 5, "policy_frequency": 1}


def os_cfar(radar):
    return CFARDetector(method="os", **radar.cfar_params())


def _make(**kw):
    kw.setdefault("config", dict(SMALL))
    return gym.make(sim.envs.HIGHWAY_RADAR_ID, detector=os_cfar, **kw)


def test_observation_holds_profile_returns_and_boxes():
    env = _make()
    try:
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        n = obs["radar_returns_count"]
        assert n >= 1 and obs["camera_boxes_count"] >= 1
        ranges = obs["radar_returns"][:n, 0]
        assert np.all(np.diff(ranges) >= 0) and np.all(obs["radar_returns"][n:] == 0)
        # the nearest return is a vehicle of the scene: a true range within a few bins
        ot = env.unwrapped.observation_type
        true = np.sort(ot.sensors.radar_targets(ot.last_truth, _ego(env))[1])
        assert np.min(np.abs(true - ranges[0])) < 0.5
    finally:
        env.close()


def _ego(env):
    import math

    from sensors.records import Pose

    v = env.unwrapped.vehicle
    return Pose.from_yaw((float(v.position[0]), float(-v.position[1]), 0.0), -float(v.heading) - math.pi / 2)


def test_check_env_and_seeded_reproduction():
    from gymnasium.utils.env_checker import check_env

    env = _make()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_env(env.unwrapped, skip_render_check=True)
        runs = []
        for seed in (4, 4, 5):
            obs, _ = env.reset(seed=seed)
            obs2, *_ = env.step(1)
            runs.append(np.concatenate([obs["range_profile"], obs2["range_profile"]]))
        assert np.array_equal(runs[0], runs[1]) and not np.array_equal(runs[0], runs[2])
    finally:
        env.close()


def test_other_highway_env_scenes_take_the_observation_type():
    env = gym.make("merge-v1", config={"observation": {"type": "RadarCamera", "max_boxes": 4}})
    try:
        obs, _ = env.reset(seed=0)
        assert obs["camera_boxes"].shape == (4, 4) and obs["radar_returns_count"] == 0   # no detector given
        assert obs["range_profile"].max() > 10                                           # echoes still there
    finally:
        env.close()


def test_bad_options_name_the_field():
    with pytest.raises(ValueError, match="'radar_bins'"):
        gym.make("highway-v0", config={"observation": {"type": "RadarCamera", "radar_bins": 3}})
    with pytest.raises(ValueError, match="max_returns"):
        _make(max_returns=0)
    with pytest.raises(ValueError, match="'colour'"):
        gym.make(sim.envs.HIGHWAY_RADAR_ID, colour=True)
    env = _make()
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match="action"):
            env.step(7)                                  # DiscreteMetaAction has 5
        cont = _make(config={**SMALL, "action": {"type": "ContinuousAction"}})
        cont.reset(seed=0)
        with pytest.raises(ValueError, match="finite"):
            cont.step(np.array([np.nan, 0.0], np.float32))
        with pytest.raises(ValueError, match="not in the action space"):
            cont.step(np.array([3.0, 0.0], np.float32))
        cont.close()
    finally:
        env.close()


def test_image_render_and_close_release_the_renderer():
    env = _make(image=True, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert obs["image"].shape == (480, 640, 3) and obs["image"].std() > 0
    assert env.render().ndim == 3
    cam = env.unwrapped.observation_type.camera
    assert cam._renderer is not None
    env.close()
    assert cam._renderer is None


def test_async_vector_env():
    fns = [lambda: _make()] * 2
    venv = gym.vector.AsyncVectorEnv(fns)
    try:
        obs, _ = venv.reset(seed=[3, 3])
        assert np.array_equal(obs["range_profile"][0], obs["range_profile"][1])
        obs, r, *_ = venv.step(np.array([1, 1]))
        assert obs["range_profile"].shape[0] == 2 and r.shape == (2,)
    finally:
        venv.close()
