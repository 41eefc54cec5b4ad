"""Single highway scenes (sim/highway/scenes.py) and the ego sensors they share with HighwaySource (sim/highway/ego.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.detection.cfar import CFARDetector
from sim.highway.config import load_scenario
from sim.highway.scenes import SceneSimulator
from sim.highway.source import HighwaySource
from tests.conftest import REPO

TYPES = ("same_size_cars", "occluded_vehicle")


def _simulator(seed: int, **kw) -> SceneSimulator:
    scenarios = {k: load_scenario(REPO / "scenarios" / "highway" / f"{k}.toml") for k in TYPES}
    return SceneSimulator(scenarios, np.random.default_rng(seed),
                          make_detector=lambda radar: CFARDetector(method="os", **radar.cfar_params()), **kw)


def test_earlier_scans_move_the_vehicles_by_their_relative_velocity():
    sim = _simulator(5, radar_scans=3)
    try:
        scene = sim.next_scene("same_size_cars")
    finally:
        sim.close()
    assert len(scene.earlier_scans) == 2
    assert [s.t for s in scene.earlier_scans] == pytest.approx([scene.t - 0.1, scene.t - 0.05])
    r, _ = scene.scan_returns()
    assert r.tolist() == [d.range_m for d in scene.scan.detections]
    # every vehicle return of the latest scan is found again 50 ms earlier within the gate
    prev = np.array([d.range_m for d in scene.earlier_scans[-1].detections])
    for true_r in scene.radar_true_ranges_m:
        assert np.min(np.abs(prev - true_r)) < 0.5


def test_scenes_cycle_episodes_and_are_deterministic():
    def draw():
        sim = _simulator(3)
        try:
            out = [sim.next_scene(st) for st in TYPES * 4]
            sim.restart_episodes()
            out.append(sim.next_scene(TYPES[0]))
        finally:
            sim.close()
        return out

    a, b = draw(), draw()
    for x, y in zip(a, b):
        assert x.scene_type == y.scene_type and x.t == y.t and x.radar_ids == y.radar_ids
        assert np.array_equal(x.scan.profile, y.scan.profile)
    assert a[-1].t == a[0].t  # a restarted episode starts at its first frame again
    hidden = [g for sc in a if sc.scene_type == "occluded_vehicle" for g in sc.truths if g.staged == "hidden"]
    assert hidden and all(g.image.visible_fraction < 0.05 for g in hidden)


def test_scene_and_source_see_the_same_radar_targets():
    """The scene harness and HighwaySource share EgoSensors: same ranges, azimuths and returning vehicles."""
    scenario = load_scenario(REPO / "scenarios" / "highway" / "occluded_vehicle.toml")
    src = HighwaySource(scenario, render=False)
    try:
        src.reset(seed=4)
        recs = src.step()
        truths = [r for r in recs if hasattr(r, "object_id")]
        ids, ranges, az, rcs = src.sensors.radar_targets(truths, src.traffic.ego_pose)
        returning = {g.object_id: g.radar for g in truths if g.radar.returns}
        beam = src.sensors.in_beam(az)
        assert {i for i, b in zip(ids, beam) if b} == set(returning)
        for i, r, a in zip(ids, ranges, az):
            if i in returning:
                assert r == pytest.approx(returning[i].range_m, abs=1e-9)
                assert a == pytest.approx(returning[i].azimuth_rad, abs=1e-12)
        assert rcs.shape == ranges.shape
    finally:
        src.close()
