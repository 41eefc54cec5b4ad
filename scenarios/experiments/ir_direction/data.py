"""Synthetic labelled instances for section 2.3 (motion-direction classification).

One *instance* is a 10 s indoor scenario on the section 2.3 rig
(``scenarios/rigs/sec2_3.toml``: three forward-looking IR sensors at
x = 0.1524 / 0.3048 / 0.4572 m, 0.7376 m up) in a room whose back wall is at
y = 3.81 m (12.5 ft), with one person performing one motion class:

==========================  =========  ==========================================
class                       heading    path
==========================  =========  ==========================================
``away``                    90 deg     in front of the array, walks away 1.6-2.2 m
``towards``                 -90 deg    in front of the array, walks towards it
``left_to_right``           0 deg      crosses the beams at y = 1.45-3.5 m
``right_to_left``           180 deg    crosses the beams at y = 1.45-3.5 m
``diagonal_left_to_right``  -45 deg    rightwards while approaching, crossing the
                                       array's centre line at y = 1.6-2.65 m
``diagonal_right_to_left``  135 deg    leftwards while receding, same band
``stationary``              --         stands in front at y = 1.15-3.5 m
==========================  =========  ==========================================

(World frame = rig frame: x right, y forward, z up, metres; headings CCW
from +x.) People vary in height (1.5-1.95 m), shoulder width (0.38-0.52 m)
and torso depth (0.2-0.32 m); speeds are uniform in 0.5-1.8 m/s; walkers in
front of the array stand 0-0.15 m either side of its centre; the motion
happens at a random time between 3.0 and 6.5 s (people stand still, out of the
beams or at their start point, before and after). Ranges on the diagonals are
limited by the wall: a 45 deg walk through the beams must start and end
inside the room.

**From an instance to one feature vector.** As in the dissertation, which
took "the cluster of the motion" from the second in which the person made the
move, the instance's *motion window* is the 1 s window centred on the middle
of the motion (the crossing of the array's centre line; the middle of the
walk; the middle of the run for ``stationary``), known from the scenario. The
pipeline (background filter, Eq. 2, Eq. 3) runs on that window and the
super-cluster with the most readings (ties: the nearest) is the instance's cluster; its two
slopes are the feature vector. An instance whose window holds no cluster is
*missed* (counted as an error when testing). This is an oracle (the
experiment's secondary row); the headline end-to-end path
(:mod:`.end_to_end`) gets the whole 10 s recording of every instance
(``make_dataset(..., keep_logs=True)``) and finds the motion without truth.

All randomness comes from one ``numpy.random.Generator`` seeded by the caller;
each instance also gets its own simulator seed drawn from it, so the data set
is a deterministic function of ``(seed, per_class)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from algorithms.classification.ir_direction import LABELS, DirectionPipeline, PipelineParams
from scenarios import rig_path
from scenarios.parallel import parallel_map
from sensors.formats.irlog import IRLog
from sensors.rig import Rig

RIG_PATH = rig_path("sec2_3")
"""The section 2.3 rig file."""

WALL_Y_M = 3.81
"""The back wall's distance (m, 12.5 ft) from the array."""

DURATION_S = 10.0
"""Length (s) of one instance."""

ARRAY_CENTRE_X_M = 0.3048
"""Lateral position (m) of the array's middle sensor, the centre line walkers cross."""

HEADING_DEG = {
    "away": 90.0,
    "towards": -90.0,
    "left_to_right": 0.0,
    "right_to_left": 180.0,
    "diagonal_left_to_right": -45.0,
    "diagonal_right_to_left": 135.0,
}
"""Walking direction (deg, CCW from +x) of every moving class."""


def load_rig() -> Rig:
    """The section 2.3 rig."""
    return Rig.load(RIG_PATH)


@dataclass
class InstanceSpec:
    """What one instance is: its class, the scenario, the time (s) of the middle of its motion, the
    simulator's seed and the drawn person/path parameters (SI units, for the record)."""

    label: str
    scenario: object            # sim.indoor.config.IndoorScenario
    motion_mid_s: float
    sim_seed: int
    params: dict = field(default_factory=dict)


def make_instance(label: str, rng: np.random.Generator, index: int = 0, duration_s: float = DURATION_S) -> InstanceSpec:
    """Draw one instance of class ``label`` (see the module docstring)."""
    from sim.indoor.config import IndoorScenario, Person, Room, ScenarioMeta, Stationary, Straight

    if label not in LABELS:
        raise ValueError(f"unknown label {label!r}")
    xc = ARRAY_CENTRE_X_M
    height = float(rng.uniform(1.5, 1.95))
    shoulder = float(rng.uniform(0.38, 0.52))
    depth = float(rng.uniform(0.2, 0.32))
    speed = float(rng.uniform(0.5, 1.8))
    t_mid = float(rng.uniform(3.0, 6.5))
    params: dict = {"height_m": height, "shoulder_width_m": shoulder, "torso_depth_m": depth}
    if label == "stationary":
        pos = (xc + float(rng.uniform(-0.15, 0.15)), float(rng.uniform(1.15, 3.5)))
        traj = Stationary(kind="stationary", position_m=pos, heading_deg=float(rng.uniform(-180, 180)))
        t_mid = duration_s / 2.0
        params.update(position_m=pos)
    elif label in ("away", "towards"):
        dist = float(rng.uniform(1.6, 2.2))
        near = float(rng.uniform(1.15, 3.5 - dist))
        x = xc + float(rng.uniform(-0.15, 0.15))
        y0 = near if label == "away" else near + dist
        start_time = t_mid - dist / (2.0 * speed)
        traj = Straight(kind="straight", start_m=(x, y0), heading_deg=HEADING_DEG[label], speed_mps=speed,
                        distance_m=dist, start_time_s=max(0.0, start_time))
        t_mid = max(0.0, start_time) + dist / (2.0 * speed)
        params.update(speed_mps=speed, start_m=(x, y0), distance_m=dist)
    elif label in ("left_to_right", "right_to_left"):
        yc = float(rng.uniform(1.45, 3.5))
        half = 1.2
        sgn = 1.0 if label == "left_to_right" else -1.0
        start = (xc - sgn * half, yc)
        traj = Straight(kind="straight", start_m=start, heading_deg=HEADING_DEG[label], speed_mps=speed,
                        distance_m=2 * half, start_time_s=t_mid - half / speed)
        params.update(speed_mps=speed, start_m=start, crossing_y_m=yc)
    else:
        yc = float(rng.uniform(1.6, 2.65))
        a = 0.9                                       # lateral (and longitudinal) half-extent of the walk, m
        if label == "diagonal_left_to_right":         # rightwards while approaching
            start = (xc - a, yc + a)
        else:                                         # leftwards while receding
            start = (xc + a, yc - a)
        half_len = a * math.sqrt(2.0)
        traj = Straight(kind="straight", start_m=start, heading_deg=HEADING_DEG[label], speed_mps=speed,
                        distance_m=2 * half_len, start_time_s=t_mid - half_len / speed)
        params.update(speed_mps=speed, start_m=start, crossing_y_m=yc)
    person = Person(id="p1", height_m=height, shoulder_width_m=shoulder, torso_depth_m=depth, trajectory=traj)
    scenario = IndoorScenario(
        scenario=ScenarioMeta(name=f"ir-direction-{label}-{index}", duration_s=duration_s, label=label),
        room=Room(x_min_m=-3.0, x_max_m=3.6, y_min_m=-1.0, y_max_m=WALL_Y_M),
        person=[person],
    )
    return InstanceSpec(label, scenario, t_mid, int(rng.integers(0, 2**31 - 1)), params)


def make_instances(per_class: int, seed: int) -> list[InstanceSpec]:
    """``per_class`` instances of every class, classes interleaved, from one seeded generator."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(per_class):
        for label in LABELS:
            out.append(make_instance(label, rng, i))
    return out


def simulate(spec: InstanceSpec, rig: Rig) -> IRLog:
    """Run one instance in the PyBullet simulator; its IR log."""
    from sim.indoor.simulation import run_scenario

    readings, _truth = run_scenario(spec.scenario, rig, seed=spec.sim_seed, progress=False)
    return IRLog.from_readings(readings)


def motion_feature(log: IRLog, motion_mid_s: float, pipeline: DirectionPipeline):
    """The instance's cluster: the biggest super-cluster of the 1 s window
    centred on ``motion_mid_s``; ``None`` if the window holds none."""
    w = pipeline.params.window_s
    cs = pipeline.clusters_between(log, motion_mid_s - w / 2.0, motion_mid_s + w / 2.0)
    if not cs:
        return None
    return max(cs, key=lambda c: (len(c), -c.mean_range_m))


def _simulate_one(spec: InstanceSpec, rig_dict: dict, params_dict: dict, keep_log: bool = False):
    """Simulate one instance and featurise its motion window: its ``[x-t, y-t]`` slopes (m/s), or ``None``
    if missed; with ``keep_log`` the pair ``(slopes, IRLog)`` (the whole recording, for the end-to-end path)."""
    rig = Rig.from_dict(rig_dict)
    log = simulate(spec, rig)
    pipe = DirectionPipeline(rig, PipelineParams(**params_dict))
    c = motion_feature(log, spec.motion_mid_s, pipe)
    feat = None if c is None else c.features.tolist()
    return (feat, log) if keep_log else feat


def oracle_features(logs, specs, rig: Rig, params: PipelineParams | None = None) -> np.ndarray:
    """The motion-window slopes (``(n, 2)``, m/s; NaN rows = missed) of recorded ``logs`` -- the
    truth-centred window of :func:`motion_feature` -- under ``params`` (to re-featurise without re-simulating)."""
    pipe = DirectionPipeline(rig, params or PipelineParams())
    out = np.full((len(logs), 2), math.nan)
    for i, (log, spec) in enumerate(zip(logs, specs)):
        c = motion_feature(log, spec.motion_mid_s, pipe)
        if c is not None:
            out[i] = c.features
    return out


def _to_array(feats) -> np.ndarray:
    return np.array([[math.nan, math.nan] if f is None else f for f in feats], dtype=float).reshape(-1, 2)


def make_dataset(per_class: int, seed: int, rig: Rig | None = None, params: PipelineParams | None = None,
                 progress: bool = False, workers: int = 1, keep_logs: bool = False):
    """Simulate and featurise ``7 * per_class`` instances drawn from ``seed``.

    Returns ``(X, y, specs)``: ``X`` an ``(n, 2)`` float array of slopes
    (m/s; NaN rows for missed instances), ``y`` the labels, ``specs`` the
    :class:`InstanceSpec` list; with ``keep_logs`` also a fourth item, the
    whole 10 s ``IRLog`` of every instance (what the end-to-end path sees).
    ``rig`` defaults to the section 2.3 rig, ``params`` to
    :class:`PipelineParams`. ``workers > 1`` simulates in that many processes
    (:func:`scenarios.parallel.parallel_map`; results are identical: every
    instance has its own seed).
    """
    rig = rig or load_rig()
    params = params or PipelineParams()
    specs = make_instances(per_class, seed)
    jobs = [(s, rig.to_dict(), params.to_dict(), keep_logs) for s in specs]
    out = parallel_map(_simulate_one, jobs, workers=workers, progress=progress,
                       desc="ir-direction: simulating", unit="run")
    y = np.array([s.label for s in specs])
    if keep_logs:
        return _to_array([f for f, _ in out]), y, specs, [log for _, log in out]
    return _to_array(out), y, specs
