"""The simulation loop: determinism, tick timing, ground truth, rig pose, extra sensors, lifetime."""

import math

import numpy as np
import pytest

from sensors.records import GroundTruth, IRReading
from sensors.rig import IRSensorModel, Rig
from sensors.source import Source, iter_records
from sim._pybullet import p
from sim.indoor import config
from sim.indoor.simulation import IndoorSimulation, SimSensor, run_scenario
from sim.indoor.trajectory import compile_trajectory

RIG = Rig(name="sec2.3", ir_sensor=[dict(name=f"ir{i}", position_m=(x, 0.0, 0.7376)) for i, x in enumerate((0.1524, 0.3048, 0.4572))])


def scenario(duration=10.0, people=None):
    people = people if people is not None else [
        dict(id="walker", trajectory=dict(kind="zigzag", start_m=(-2.0, 2.0), heading_deg=0, speed_mps=1.0, amplitude_m=0.4)),
        dict(id="stopper", height_m=1.6, trajectory=dict(kind="stop_and_go", start_m=(0.3, 1.2), heading_deg=90, speed_mps=0.8)),
    ]
    return config.IndoorScenario.model_validate(dict(
        scenario=dict(name="sim", duration_s=duration, seed=11), room=dict(y_max_m=3.81),
        occluder=[dict(kind="pillar", position_m=(1.2, 2.5), radius_m=0.2)], person=people))


def test_same_seed_same_records_bit_for_bit_and_other_seeds_differ():
    a = run_scenario(scenario(), RIG, seed=3)
    b = run_scenario(scenario(), RIG, seed=3)
    c = run_scenario(scenario(), RIG, seed=4)
    assert a == b
    assert [r.voltage_v for r in a[0]] == [r.voltage_v for r in b[0]]
    assert [r.voltage_v for r in a[0]] != [r.voltage_v for r in c[0]]
    assert a[1] == c[1]                                          # the truth does not depend on the seed


def test_reset_replays_and_default_seed_is_the_scenarios():
    with IndoorSimulation(scenario(2.0), RIG) as sim:
        sim.reset(seed=11)
        first = [sim.step() for _ in range(20)]
        sim.reset()                                              # scenario.seed = 11
        again = [sim.step() for _ in range(20)]
    assert first == again


def test_tick_timing_and_per_sensor_offsets():
    with IndoorSimulation(scenario(10.0), RIG) as sim:
        assert isinstance(sim, Source)
        assert sim.reset(seed=0) is RIG
        ticks = []
        while (tick := sim.step()) is not None:
            ticks.append(tick)
            assert sim.time_s == pytest.approx((len(ticks) - 1) * 0.1)
        assert sim.step() is None
    assert len(ticks) == 100                                     # 10 s at 10 Hz
    for k, tick in enumerate(ticks):
        irs = [r for r in tick if isinstance(r, IRReading)]
        gts = [r for r in tick if isinstance(r, GroundTruth)]
        assert [r.sensor for r in irs] == ["ir0", "ir1", "ir2"]
        np.testing.assert_allclose([r.t for r in irs], [k * 0.1, k * 0.1 + 0.001, k * 0.1 + 0.002], atol=1e-9)
        assert [g.object_id for g in gts] == ["walker", "stopper"]
        assert all(g.t == pytest.approx(k * 0.1) for g in gts)
        assert all(math.isfinite(r.range_m) and math.isfinite(r.voltage_v) for r in irs)


def test_sample_rate_comes_from_the_rig():
    rig = RIG.model_copy(update={"ir_model": IRSensorModel(sample_rate_hz=25.0)})
    irs, gts = run_scenario(scenario(2.0), rig, seed=0)
    assert len(gts) == 2 * 50 and len(irs) == 3 * 50
    assert np.diff(sorted({g.t for g in gts})) == pytest.approx(0.04)


def test_ground_truth_matches_the_trajectory_and_the_rig_frame():
    rig = Rig(name="moved", pose_m=(1.0, -0.5, 0.0), yaw_deg=30.0, ir_sensor=[dict(name="a", position_m=(0, 0, 0.74))])
    sc = scenario(3.0)
    _, gts = run_scenario(sc, rig, seed=0)
    walker = compile_trajectory(sc.person[0].trajectory)
    inv = rig.pose.inverse()
    for g in gts:
        if g.object_id != "walker":
            continue
        pos, vel, hdg, _ = walker.evaluate(g.t)
        np.testing.assert_allclose(g.position_m, (*pos, 0.0), atol=1e-12)
        np.testing.assert_allclose(g.velocity_mps, (*vel, 0.0), atol=1e-12)
        assert g.heading_rad == pytest.approx(float(hdg))
        np.testing.assert_allclose(g.position_rig_m, inv.apply(g.position_m), atol=1e-12)
        assert g.size_m == (0.25, 0.45, 1.75) and g.cls == "person"
        lo, hi = np.array(g.bbox_min_m), np.array(g.bbox_max_m)
        assert np.all(lo[:2] < pos) and np.all(pos < hi[:2])
        assert hi[2] == pytest.approx(1.75, abs=0.01) and lo[2] < 0.06


def test_rig_pose_turns_the_beams():
    """Yawed +90 deg the beams face world -x: the left wall at x = -3 m."""
    rig = Rig(yaw_deg=90.0, ir_model=IRSensorModel(spurious_probability=0.0), ir_sensor=[dict(name="a", position_m=(0, 0, 0.74))])
    sc = config.IndoorScenario.model_validate(dict(scenario=dict(name="r", duration_s=1.0), room=dict(x_min_m=-3.0)))
    irs, _ = run_scenario(sc, rig, seed=0)
    assert np.median([r.range_m for r in irs]) == pytest.approx(3.0, abs=0.08)


class PoseProbe:
    """A fake extra sensor: reports where the person's body is when sampled."""

    def __init__(self, period_s, body_of, name="probe"):
        self.name = name
        self.period_s = period_s
        self.body_of = body_of
        self.times = []

    def sample(self, client, t, rng):
        self.times.append(t)
        xyz, _ = p.getBasePositionAndOrientation(self.body_of(), physicsClientId=client)
        rng.random()
        return [GroundTruth(t, self.name, "probe", tuple(xyz), 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))]


def test_extra_sensors_sample_on_their_own_period_with_the_scene_posed():
    sc = scenario(2.0)
    holder = {}
    fast = PoseProbe(1 / 30, lambda: holder["sim"].scene.humans[0].body)
    slow = PoseProbe(0.25, lambda: holder["sim"].scene.humans[0].body, name="slow")
    assert isinstance(fast, SimSensor)
    with IndoorSimulation(sc, RIG, extra_sensors=[fast, slow]) as sim:
        holder["sim"] = sim
        sim.reset(seed=1)
        ticks = []
        while (tick := sim.step()) is not None:
            ticks.append(tick)
    assert len(fast.times) == 60 and len(slow.times) == 8       # 2 s at 30 Hz and 4 Hz
    walker = compile_trajectory(sc.person[0].trajectory)
    for k, tick in enumerate(ticks):
        probes = [r for r in tick if isinstance(r, GroundTruth) and r.cls == "probe"]
        ts = [r.t for r in probes]
        assert ts == sorted(ts)
        assert all(k * 0.1 - 1e-12 <= t < (k + 1) * 0.1 for t in ts)   # records due in this IR period
        for r in probes:
            np.testing.assert_allclose(r.position_m[:2], walker.position(r.t), atol=1e-9)
    # a slow sensor leaves some ticks without records of its own
    with_slow = [k for k, tick in enumerate(ticks) if any(isinstance(r, GroundTruth) and r.object_id == "slow" for r in tick)]
    assert with_slow == [0, 2, 5, 7, 10, 12, 15, 17]             # 0, 0.25, 0.5 ... s fall in these IR periods
    assert all(3 <= sum(isinstance(r, GroundTruth) and r.object_id == "probe" for r in tick) <= 4 for tick in ticks)


def test_extra_sensor_randomness_is_part_of_the_seeded_stream():
    def run(extra):
        with IndoorSimulation(scenario(1.0), RIG, extra_sensors=extra) as sim:
            return [r for r in iter_records(sim, seed=2) if isinstance(r, IRReading)]
    alone = run([])
    with_probe = run([PoseProbe(0.05, lambda: 0)])
    assert alone == run([])
    assert alone != with_probe                                   # the probe drew from the same generator
    assert with_probe == run([PoseProbe(0.05, lambda: 0)])


def test_several_simulations_at_once_and_close():
    a = IndoorSimulation(scenario(1.0), RIG)
    b = IndoorSimulation(scenario(1.0, people=[]), RIG)
    assert a.client != b.client
    a.reset(seed=0)
    b.reset(seed=0)
    interleaved_a = []
    while (ta := a.step()) is not None:
        interleaved_a += ta
        b.step()
    a.close()
    b.close()
    alone = []
    with IndoorSimulation(scenario(1.0), RIG) as c:
        alone = list(iter_records(c, seed=0))
        client = c.client
    assert interleaved_a == alone
    assert not p.isConnected(physicsClientId=client)
    with pytest.raises(RuntimeError):
        c.step()


def test_step_before_reset_is_an_error():
    with IndoorSimulation(scenario(1.0), RIG) as sim:
        with pytest.raises(RuntimeError, match="reset"):
            sim.step()


def test_progress_bar_does_not_change_results(capsys):
    quiet = run_scenario(scenario(1.0), RIG, seed=9)
    loud = run_scenario(scenario(1.0), RIG, seed=9, progress=True)
    assert quiet == loud
    assert capsys.readouterr().out == ""                         # the bar goes to stderr


def test_benchmark_entries_report_the_contract_keys():
    from scenarios.bench.indoor import BENCHMARKS, ir_array_sim

    assert set(BENCHMARKS) == {"ir_array_sim", "ir_scenario_cost"}
    r = ir_array_sim(duration_s=1.0)
    assert {"value", "unit", "target", "meets_target", "ratio", "realtime_ratio"} <= set(r)
    assert r["value"] > 0 and r["realtime_ratio"] == pytest.approx(r["value"] / 10.0)
