"""The randomised highway scenario generator (scenarios/authoring/generate_highway.py): deterministic from a
seed, valid scenario files the simulator reads, splits that never share a scenario, parameters that vary."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.authoring import generate_highway as gh
from sim.highway.config import load_scenario


def test_deterministic_from_seed_split_and_block():
    a = gh.generate_split(3, "heldout", 6, block=1)
    assert a == gh.generate_split(3, "heldout", 6, block=1)
    assert a != gh.generate_split(3, "heldout", 6, block=2)
    assert a != gh.generate_split(4, "heldout", 6, block=1)
    # a longer split starts with the shorter one (one stream, drawn in order)
    assert gh.generate_split(3, "heldout", 8, block=1)[:6] == a
    with pytest.raises(ValueError, match="unknown split"):
        gh.split_stream(0, "test")


def test_tuning_and_heldout_share_no_scenario():
    tuning = gh.generate_split(0, "tuning", 40)
    held = [d for b in range(5) for d in gh.generate_split(0, "heldout", 12, b)]
    seeds_t = {d["scenario"]["seed"] for d in tuning}
    seeds_h = {d["scenario"]["seed"] for d in held}
    assert len(seeds_t) == 40 and len(seeds_h) == 60 and not seeds_t & seeds_h
    strip = [{k: v for k, v in d.items() if k != "scenario"} for d in tuning]
    assert not any({k: v for k, v in d.items() if k != "scenario"} in strip for d in held)


def test_written_files_load_as_the_same_scenarios(tmp_path):
    data = gh.generate_split(0, "heldout", 5)
    paths = gh.write_scenarios(data, tmp_path)
    assert [p.name for p in paths] == [f"gen_heldout_s0_b0_{i:03d}.toml" for i in range(5)]
    for p, d in zip(paths, data):
        assert load_scenario(p).model_dump() == gh.as_scenario(d).model_dump()
    assert gh.main(["--seed", "0", "--split", "tuning", "-n", "2", "--out", str(tmp_path / "cli")]) == 0
    assert sorted(x.name for x in (tmp_path / "cli").iterdir()) == ["gen_tuning_s0_b0_000.toml",
                                                                   "gen_tuning_s0_b0_001.toml"]


def test_parameters_vary_within_their_declared_ranges():
    scs = [gh.as_scenario(d) for d in gh.generate_split(0, "heldout", 60)]
    dens = np.array([s.traffic.density_per_km_lane for s in scs])
    h = np.array([s.sensor_rig.camera[0].position_m[2] for s in scs])
    pitch = np.array([s.sensor_rig.camera[0].pitch_deg for s in scs])
    assert gh.DENSITY_PER_KM_LANE[0] <= dens.min() and dens.max() <= gh.DENSITY_PER_KM_LANE[1]
    assert np.ptp(dens) > 15.0
    assert gh.CAMERA_HEIGHT_M[0] <= h.min() and h.max() <= gh.CAMERA_HEIGHT_M[1] and np.ptp(h) > 0.5
    assert gh.CAMERA_PITCH_DEG[0] <= pitch.min() and pitch.max() <= gh.CAMERA_PITCH_DEG[1]
    assert pitch.min() < -2.0 and pitch.max() > 0.5
    assert {s.traffic.staged for s in scs} == {"none", "truck_behind_car", "car_behind_truck"}
    assert {s.road.lanes for s in scs} == set(gh.LANES)
    mixes = [set(s.traffic.class_mix) for s in scs]
    assert {"car"} in mixes and any({"truck", "bus"} <= m for m in mixes)
    assert 0 < sum(s.radar.missing_returns for s in scs) < 60


def test_a_generated_scenario_simulates_with_its_own_camera():
    from scenarios.experiments.radar_vision.harness import make_scenario_simulator

    sc = gh.as_scenario(gh.generate_split(0, "heldout", 1)[0])
    sim = make_scenario_simulator(sc, np.random.default_rng(0))
    cam = sc.sensor_rig.camera[0]
    assert sim.camera.extrinsics.position_m[2] == pytest.approx(cam.position_m[2])
    seen = 0
    for _ in range(4):
        scene = sim.next_scene(sc.scenario.name)
        seen += sum(g.image.box_xyxy is not None for g in scene.truths)
    sim.close()
    assert seen > 0
