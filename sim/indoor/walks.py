"""People walking across the section 2.4 10-sensor array: the walks, their simulation and ground-truth labels.

* :class:`WalkParams` / :func:`random_walk_params` -- one walk: a person on a
  straight line with slight deviations at 1-3 ft/s, at varied distances, in
  either direction, with an optional back wall;
* :func:`array_walk_scenario` / :func:`simulate_walk` -- the walk across the
  rig (``scenarios/rigs/sec2_4.toml``) in the PyBullet indoor simulator
  (``sim.indoor.simulation.run_scenario``), or in the engine-free 2-D ray
  caster :func:`sim.indoor.geometric.geometric_walk`; both read their IR
  sensors through the one Sharp model :mod:`sim.physics.sharp_ir`, and the
  result says which source produced it;
* :func:`simulate_walk_set` -- the set of walks both section 2.4 experiments
  use: every other walk with a back wall in range, bursts of wrong readings
  injected (:func:`inject_bursts`);
* :func:`label_peaks` -- ground-truth labels: a peak is a true-motion peak if
  a person's body entered or left that sensor's beam within ``tolerance_s``
  of it.

Units: seconds, metres, metres per second; rig frame x right, y forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sensors.records import GroundTruth, IRReading
from sensors.rig import Rig
from sensors.units import FT

WalkSource = Literal["auto", "pybullet", "geometric"]
"""Which simulator runs a walk: PyBullet, the 2-D geometric caster, or ``auto`` (PyBullet when it imports)."""
LABEL_TOLERANCE_S = 0.5
"""A peak within this time (s) of a beam entry/exit at its sensor is a true-motion peak."""
START_DELAY_S = 0.5
"""The person stands at the first waypoint this long (s) before walking."""
WALL_RANGE_M = (4.2, 5.3)
"""Range (m) of the back wall in the walks that have one: inside the sensor's range, where Eq. 1 noise is
~10-15 cm, so the far background makes noise peaks."""


@dataclass(frozen=True)
class WalkParams:
    """One walk across the array: lateral start/end (m), range at start/end (m),
    speed (m/s), a small sideways wobble (amplitude m), body dimensions (m),
    an optional back wall (m, ``None`` = none within range), and whether the
    person walks back again."""

    x_start_m: float
    x_end_m: float
    y_start_m: float
    y_end_m: float
    speed_mps: float
    wobble_m: float = 0.05
    height_m: float = 1.75
    shoulder_width_m: float = 0.45
    torso_depth_m: float = 0.25
    wall_m: float | None = None
    to_and_fro: bool = False          # walk across and back again (Fig. 10)


def random_walk_params(rng: np.random.Generator, wall_m: float | None = None) -> WalkParams:
    """Varied distance (1.3-3.5 m), speed (1-3 ft/s), direction and body size."""
    direction = 1.0 if rng.random() < 0.5 else -1.0
    y0 = rng.uniform(1.3, 3.5)
    y1 = float(np.clip(y0 + rng.uniform(-0.4, 0.4), 1.2, 3.8))
    x0 = -direction * rng.uniform(1.6, 2.0)
    return WalkParams(x_start_m=x0, x_end_m=-x0, y_start_m=y0, y_end_m=y1,
                      speed_mps=rng.uniform(1 * FT, 3 * FT), wobble_m=rng.uniform(0.0, 0.08),
                      height_m=rng.uniform(1.55, 1.95), shoulder_width_m=rng.uniform(0.38, 0.52),
                      torso_depth_m=rng.uniform(0.2, 0.32), wall_m=wall_m)


def waypoints(p: WalkParams, n_legs: int = 4) -> np.ndarray:
    """``(K, 2)`` the walk's polyline (m, rig frame): ``n_legs`` straight legs from start to end whose
    inner corners alternate ``wobble_m`` to either side, and for ``to_and_fro`` the way back."""
    s = np.linspace(0.0, 1.0, n_legs + 1)
    x = p.x_start_m + (p.x_end_m - p.x_start_m) * s
    y = p.y_start_m + (p.y_end_m - p.y_start_m) * s
    wob = p.wobble_m * np.where(np.arange(n_legs + 1) % 2 == 1, 1.0, -1.0)
    wob[0] = wob[-1] = 0.0
    pts = np.column_stack([x, y + wob])
    if p.to_and_fro:
        back = pts[::-1][1:].copy()
        back[:, 1] += 0.3                  # returns on a line 0.3 m further away
        pts = np.vstack([pts, back])
    return pts


def walk_duration_s(p: WalkParams) -> float:
    """Time (s) to walk the polyline at ``speed_mps``, plus 1 s standing at its end."""
    pts = waypoints(p)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)) / p.speed_mps) + 1.0


def scenario_duration_s(p: WalkParams) -> float:
    """Length (s) of the simulated walk: the :data:`START_DELAY_S` standing first, then the walk."""
    return walk_duration_s(p) + START_DELAY_S


def array_walk_scenario(p: WalkParams, rig: Rig, name: str = "sec2_4_walk"):
    """The :class:`sim.indoor.config.IndoorScenario` of one walk (imports ``sim`` lazily)."""
    from sim.indoor import config

    pts = waypoints(p)
    room = config.Room(x_min_m=-4.0, x_max_m=4.0, y_min_m=-1.0,
                       y_max_m=(p.wall_m if p.wall_m is not None else 7.0), walls=p.wall_m is not None)
    person = config.Person(id="p1", height_m=p.height_m, shoulder_width_m=p.shoulder_width_m,
                           torso_depth_m=p.torso_depth_m,
                           trajectory=config.Waypoints(kind="waypoints", points_m=[tuple(q) for q in pts],
                                                       speeds_mps=[p.speed_mps], start_time_s=START_DELAY_S))
    return config.IndoorScenario(scenario=config.ScenarioMeta(name=name, duration_s=scenario_duration_s(p)),
                                 rig=rig, room=room, person=[person])


@dataclass
class WalkRun:
    """A simulated walk: the readings as columns and the per-tick ground truth.

    ``t``/``sensor``/``range_m`` -- every reading (s, sensor index, m);
    ``truth_t`` (T,) s; ``truth_xy`` (T, 2) body centre in the rig frame (m);
    ``truth_near_y`` (T,) the body's nearest y (m, what the beams see);
    ``truth_x_extent`` (T, 2) the body's lateral extent [min, max] (m);
    ``source`` ``"pybullet"`` or ``"geometric"``.
    """

    t: np.ndarray
    sensor: np.ndarray
    range_m: np.ndarray
    truth_t: np.ndarray
    truth_xy: np.ndarray
    truth_near_y: np.ndarray
    truth_x_extent: np.ndarray
    source: str
    params: WalkParams | None = None
    extra: dict = field(default_factory=dict)


def _from_records(readings, truth, rig: Rig, source: str, params) -> WalkRun:
    lookup = {n: i for i, n in enumerate(rig.ir_names)}
    rs = [r for r in readings if isinstance(r, IRReading)]
    gts = sorted((g for g in truth if isinstance(g, GroundTruth)), key=lambda g: g.t)
    t_truth, xy, near_y, ext = [], [], [], []
    for g in gts:
        pos = g.position_rig_m if g.position_rig_m is not None else g.position_m
        if g.bbox_min_m is not None and g.bbox_max_m is not None:
            # world AABB -> rig frame (the rig frame coincides with the world unless moved)
            lo = np.asarray(g.bbox_min_m) - (np.asarray(g.position_m) - np.asarray(pos))
            hi = np.asarray(g.bbox_max_m) - (np.asarray(g.position_m) - np.asarray(pos))
            x_lo, x_hi, y_near = lo[0], hi[0], lo[1]
        else:
            length, width = g.size_m[0], g.size_m[1]
            c, s = abs(math.cos(g.heading_rad)), abs(math.sin(g.heading_rad))
            half_x = 0.5 * (length * c + width * s)
            half_y = 0.5 * (length * s + width * c)
            x_lo, x_hi, y_near = pos[0] - half_x, pos[0] + half_x, pos[1] - half_y
        t_truth.append(g.t)
        xy.append(pos[:2])
        near_y.append(y_near)
        ext.append((x_lo, x_hi))
    return WalkRun(np.array([r.t for r in rs]), np.array([lookup[r.sensor] for r in rs], dtype=int),
                   np.array([r.range_m for r in rs]), np.array(t_truth), np.array(xy, dtype=float).reshape(-1, 2),
                   np.array(near_y), np.array(ext, dtype=float).reshape(-1, 2), source, params)


def pybullet_available() -> bool:
    try:
        from sim.indoor.simulation import run_scenario  # noqa: F401
    except Exception:  # noqa: BLE001 -- any import failure means "not available"
        return False
    return True


def simulate_walk(p: WalkParams, rig: Rig, seed: int, source: WalkSource = "auto") -> WalkRun:
    """Simulate one walk with the random stream ``default_rng(seed)``. ``source``: ``"pybullet"``,
    ``"geometric"`` or ``"auto"`` (PyBullet when the simulator imports, else the geometric model)."""
    if source == "auto":
        source = "pybullet" if pybullet_available() else "geometric"
    if source == "pybullet":
        from sim.indoor.simulation import run_scenario

        readings, truth = run_scenario(array_walk_scenario(p, rig), rig, seed=seed, progress=False)
        return _from_records(readings, truth, rig, "pybullet", p)
    if source == "geometric":
        # imported here: the geometric caster builds on this module's WalkParams and WalkRun
        from sim.indoor.geometric import geometric_walk

        return geometric_walk(p, rig, np.random.default_rng(seed))
    raise ValueError(f"unknown source {source!r}")


def simulate_walk_set(n_walks: int, rig: Rig, seed: int, source: WalkSource = "auto", progress: bool = False,
                      desc: str = "walks") -> list[WalkRun]:
    """The section 2.4 walk set: ``n_walks`` random walks (:func:`random_walk_params`), every other one
    (the odd-numbered) with a back wall at a range uniform in :data:`WALL_RANGE_M` (m), each with
    bursts of wrong readings (:func:`inject_bursts`). One generator ``default_rng(seed)`` draws all of
    it in walk order, so walk ``k`` is the same whatever ``n_walks`` is."""
    from tqdm import tqdm

    rng = np.random.default_rng(seed)
    runs = []
    with tqdm(total=n_walks, disable=not progress, desc=desc, leave=False) as bar:
        for i in range(n_walks):
            wall = float(rng.uniform(*WALL_RANGE_M)) if i % 2 else None
            params = random_walk_params(rng, wall_m=wall)
            run = simulate_walk(params, rig, seed=int(rng.integers(2**31)), source=source)
            runs.append(inject_bursts(run, rng))
            bar.update()
    return runs


def inject_bursts(run: WalkRun, rng: np.random.Generator, rate_hz: float = 0.03, length=(2, 5),
                  min_range_m: float = 1.0, max_range_m: float = 5.5, jitter_m: float = 0.01) -> WalkRun:
    """Add *bursts* of consistent wrong readings to a walk (returns a new run).

    The simulator's spurious readings are single samples, which the sliding
    window removes by itself; the real array also shows short runs of
    consistent wrong values (cross-talk between neighbouring emitters,
    ambient IR), the "sudden noisy detections [that] dominate the majority of
    the observations in the sliding window" of section 2.4.3 that create
    false peaks. Each sensor starts a burst as a Poisson process of
    ``rate_hz`` (1/s); a burst lasts ``length`` readings (uniform integer in
    ``[lo, hi)``) at one value uniform in ``[min_range_m, max_range_m]`` plus
    ``jitter_m`` (m) white noise. Chosen once from the text; not tuned.
    """
    rng_m = run.range_m.copy()
    for s in np.unique(run.sensor):
        idx = np.flatnonzero(run.sensor == s)
        idx = idx[np.argsort(run.t[idx], kind="stable")]
        if len(idx) < 2:
            continue
        dt = float(np.median(np.diff(run.t[idx])))
        starts = np.flatnonzero(rng.random(len(idx)) < rate_hz * dt)
        for k in starts:
            n = int(rng.integers(length[0], length[1]))
            value = rng.uniform(min_range_m, max_range_m)
            sel = idx[k:k + n]
            rng_m[sel] = value + jitter_m * rng.standard_normal(len(sel))
    return WalkRun(run.t, run.sensor, rng_m, run.truth_t, run.truth_xy, run.truth_near_y, run.truth_x_extent,
                   run.source, run.params, {**run.extra, "bursts": True})


# --- ground-truth labels -------------------------------------------------------------

def lateral_positions(rig: Rig) -> np.ndarray:
    """``(S,)`` each IR sensor's position along the array (m, rig x), in rig order."""
    return np.array([s.position_m[0] for s in rig.ir_sensor])


def beam_events(run: WalkRun, lateral_m, min_range_m: float = 1.0, max_range_m: float = 5.5):
    """Times (s) at which the body entered or left each sensor's beam: a list of arrays per sensor.

    The body is in sensor ``i``'s beam while its lateral extent covers ``lateral_m[i]`` and its
    nearest y lies within the sensor's range interval; an event is a change, placed midway
    between the two ground-truth ticks."""
    lateral = np.asarray(lateral_m, dtype=float)
    inside = (run.truth_x_extent[:, 0:1] <= lateral[None, :]) & (lateral[None, :] <= run.truth_x_extent[:, 1:2])
    inside &= ((run.truth_near_y >= min_range_m) & (run.truth_near_y <= max_range_m))[:, None]
    events = []
    for i in range(len(lateral)):
        change = np.flatnonzero(np.diff(inside[:, i].astype(int)) != 0)
        events.append(0.5 * (run.truth_t[change] + run.truth_t[change + 1]))
    return events


def label_peaks(peaks, run: WalkRun, lateral_m, tolerance_s: float = LABEL_TOLERANCE_S, **kw) -> np.ndarray:
    """1 where a peak lies within ``tolerance_s`` (s) of a beam entry/exit at its own sensor, else 0.

    ``peaks`` is anything with per-peak arrays ``t`` (s) and ``sensor`` (index into ``lateral_m``) and
    a length, such as a detector's peak list; ``**kw`` go to :func:`beam_events`."""
    ev = beam_events(run, lateral_m, **kw)
    y = np.zeros(len(peaks), dtype=int)
    for k in range(len(peaks)):
        e = ev[int(peaks.sensor[k])]
        if len(e) and np.min(np.abs(e - peaks.t[k])) <= tolerance_s:
            y[k] = 1
    return y


def truth_at(run: WalkRun, t) -> np.ndarray:
    """``(K, 2)`` the point the beams see -- (body centre x, body's nearest y) -- at times ``t`` (s)."""
    t = np.asarray(t, dtype=float)
    return np.column_stack([np.interp(t, run.truth_t, run.truth_xy[:, 0]), np.interp(t, run.truth_t, run.truth_near_y)])


def centre_at(run: WalkRun, t) -> np.ndarray:
    """``(K, 2)`` the body centre (x, y) in the rig frame (m) at times ``t`` (s)."""
    t = np.asarray(t, dtype=float)
    return np.column_stack([np.interp(t, run.truth_t, run.truth_xy[:, 0]),
                            np.interp(t, run.truth_t, run.truth_xy[:, 1])])
