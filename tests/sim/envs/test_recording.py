"""RecordDataset: rollouts become ordinary datasets that ``sensors.Dataset`` and ``track`` read."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from sensors.formats.dataset import Dataset
from sim.envs.person_following import PersonFollowingEnv
from sim.envs.recording import RecordDataset
from tests.conftest import run_cli


def _episode(env, seed, steps):
    env.reset(seed=seed)
    for _ in range(steps):
        env.step(np.array([0.2, 0.05], np.float32))


def test_person_following_episodes_are_datasets(tmp_path):
    env = RecordDataset(PersonFollowingEnv(image=True, image_size=(160, 120)), tmp_path / "roll")
    try:
        _episode(env, 3, 8)
        _episode(env, 4, 2)
    finally:
        env.close()
    assert [p.name for p in env.paths] == ["episode_0000", "episode_0001"]
    ds = Dataset(env.paths[0])
    assert ds.seed == 3 and ds.camera_sensors() == ["c920"]
    frames = list(ds.camera_frames("c920"))
    assert len(frames) == 9 and frames[0].image.shape == (120, 160, 3)
    assert len(ds.ir_readings()) == 9 * 5
    truth = ds.ground_truth()
    target = [g for g in truth if g.object_id == "target"]
    assert len(target) == 9 and all(g.image is not None and g.image.box_xyxy is not None for g in target)
    assert {g.object_id for g in truth} == {"target", "platform"}
    rows = list(csv.DictReader(open(env.paths[0] / "episode.csv")))
    assert len(rows) == 8 and float(rows[0]["action_0"]) == pytest.approx(0.2)
    gen = json.loads((env.paths[0] / "manifest.json").read_text())["generator"]
    assert gen["steps"] == 8 and gen["reset_seed"] == 3
    assert ds.rig.camera[0].width == 160                     # the rig as rendered


def test_track_runs_on_a_rollout(tmp_path, capsys):
    env = RecordDataset(PersonFollowingEnv(image=True, image_size=(160, 120)), tmp_path / "roll")
    try:
        _episode(env, 1, 6)
    finally:
        env.close()
    status, out, err = run_cli(["track", env.paths[0], "--tracker", "fused", "--json"], capsys)
    assert status == 0, err
    result = json.loads(out)
    assert len(result["boxes"]) >= 5


def test_existing_episode_directory_is_not_overwritten(tmp_path):
    (tmp_path / "episode_0000").mkdir()
    env = RecordDataset(PersonFollowingEnv(), tmp_path)
    try:
        with pytest.raises(FileExistsError):
            env.reset(seed=0)
    finally:
        env.close()


def test_highway_radar_episode_is_a_dataset_associate_reads(tmp_path, capsys):
    import gymnasium as gym

    import sim.envs
    from algorithms.detection.cfar import CFARDetector

    env = RecordDataset(gym.make(sim.envs.HIGHWAY_RADAR_ID, config={"vehicles_count": 6, "duration": 2}, image=True,
                                 detector=lambda r: CFARDetector(method="os", **r.cfar_params())), tmp_path)
    try:
        env.reset(seed=0)
        env.step(1)
        env.step(1)
    finally:
        env.close()
    ds = Dataset(env.paths[0])
    scans = list(ds.radar_scans())
    assert len(scans) == 3 and scans[0].profile.shape == scans[0].range_bins_m.shape
    assert any(s.detections for s in scans)
    assert {g.frame for g in ds.ground_truth()} == {0, 1, 2}
    assert any(g.radar is not None and g.radar.returns and g.radar.range_m > 0 for g in ds.ground_truth())
    assert ds.camera_sensors() == ["front"]
    status, out, err = run_cli(["associate", env.paths[0]], capsys)
    assert status == 0, err
    assert "3 frames" in out


def test_highway_vehicle_ids_are_stable_across_runs():
    import gymnasium as gym

    import sim.envs

    ids = []
    for _ in range(2):
        env = gym.make(sim.envs.HIGHWAY_RADAR_ID, config={"vehicles_count": 5, "duration": 2})
        env.reset(seed=2)
        ids.append([g.object_id for g in env.unwrapped.observation_type.last_truth])
        env.close()
    assert ids[0] == ids[1] and ids[0][0] == "v0"
