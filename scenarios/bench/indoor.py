"""Speed of the indoor IR simulation, for ``depthfusion bench``.

:func:`ir_array_sim` -- steady-state ticks per second of the section 2.4 rig
(10 Sharp sensors 0.20 m apart, 0.75 m high) with 3 walking people (scene
construction reported separately); target >= 1,000 ticks/s, i.e. 100x the
sensor's 10 Hz.
:func:`ir_scenario_cost` -- wall-clock seconds per simulated second of a
section 2.3-like 10 s scenario (3 sensors, 1 person), construction included.

Both return the benchmark dict of :mod:`scenarios.bench` (``value``,
``unit``, ``target``, ``meets_target``, ``ratio``/``realtime_ratio``, ``note``).
The rigs are built here (``sim`` does not read ``scenarios/``) and match the
shipped ``scenarios/rigs/sec2_4.toml`` / ``sec2_3.toml`` geometry.
"""

from __future__ import annotations

import time

from sensors.rig import Rig
from sim.indoor import config
from sim.indoor.simulation import IndoorSimulation, run_scenario


def sec2_4_rig() -> Rig:
    return Rig(name="sec2.4", ir_sensor=[dict(name=f"ir{i}", position_m=(-0.9 + 0.2 * i, 0.0, 0.75)) for i in range(10)])


def sec2_3_rig() -> Rig:
    return Rig(name="sec2.3", ir_sensor=[dict(name=f"ir{i}", position_m=(x, 0.0, 0.7376)) for i, x in enumerate((0.1524, 0.3048, 0.4572))])


def three_walkers(duration_s: float) -> config.IndoorScenario:
    return config.IndoorScenario.model_validate(dict(
        scenario=dict(name="bench_three_walkers", duration_s=duration_s),
        room=dict(x_min_m=-3.0, x_max_m=3.0, y_max_m=5.0),
        person=[
            dict(id="a", trajectory=dict(kind="zigzag", start_m=(-2.5, 1.5), heading_deg=0, speed_mps=0.9, amplitude_m=0.3)),
            dict(id="b", trajectory=dict(kind="waypoints", points_m=[(2.5, 2.5), (-2.5, 2.0), (2.5, 3.0)], speeds_mps=[1.1], pauses_s=[0, 1.0, 0])),
            dict(id="c", trajectory=dict(kind="stop_and_go", start_m=(-2.5, 3.5), heading_deg=0, speed_mps=0.7)),
        ],
    ))


def ir_array_sim(duration_s: float = 60.0) -> dict:
    """Steady-state ticks per second, section 2.4 rig + 3 walking people.

    ``value`` is ticks / wall-clock time of the stepping loop; scene
    construction (PyBullet connect + bodies) is timed separately and given in
    the note with the figure including it."""
    rig = sec2_4_rig()
    sc = three_walkers(duration_s)
    t0 = time.perf_counter()
    with IndoorSimulation(sc, rig) as sim:
        sim.reset(seed=0)
        t1 = time.perf_counter()
        n = 0
        while sim.step() is not None:
            n += 1
        t2 = time.perf_counter()
    rate = n / (t2 - t1)
    hz = rig.ir_model.sample_rate_hz
    return {
        "value": rate,
        "unit": "ticks/s",
        "target": ">= 1000",
        "meets_target": rate >= 1000.0,
        "ratio": rate / hz,
        "realtime_ratio": rate / hz,
        "note": (f"{n} ticks; x real time at {hz:g} Hz; construction {1e3 * (t1 - t0):.0f} ms "
                 f"({n / (t2 - t0):.0f} ticks/s including it)"),
    }


def ir_scenario_cost(repeats: int = 5) -> dict:
    """Seconds of wall clock per simulated second, 10 s section 2.3 scenario, 1 walker (best of ``repeats``)."""
    rig = sec2_3_rig()
    sc = config.IndoorScenario.model_validate(dict(
        scenario=dict(name="bench_one_walker", duration_s=10.0), room=dict(y_max_m=3.81),
        person=[dict(id="p", trajectory=dict(kind="straight", start_m=(-2.0, 2.0), heading_deg=0, speed_mps=1.0))],
    ))
    best = float("inf")
    for seed in range(repeats):
        t0 = time.perf_counter()
        run_scenario(sc, rig, seed)
        best = min(best, time.perf_counter() - t0)
    per_sim_s = best / sc.scenario.duration_s
    return {
        "value": per_sim_s,
        "unit": "s per simulated s",
        "target": "<= 0.05",
        "meets_target": per_sim_s <= 0.05,
        "ratio": 1.0 / per_sim_s,
        "realtime_ratio": 1.0 / per_sim_s,
        "note": f"10 s scenario in {best:.3f} s incl. construction (brief: well under 0.5 s)",
    }


BENCHMARKS = {"ir_array_sim": ir_array_sim, "ir_scenario_cost": ir_scenario_cost}
