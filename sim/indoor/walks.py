"""Data for the section 2.4 experiments: synthetic line runs and simulated 10-sensor array walks.

Two generators:

* :func:`synthetic_line_run` -- the dissertation's synthetic set-up for the
  tracker ("2-D points were sampled, enacting motion along a straight line.
  White noise was added to the sampled points along with some random peaks
  representing noise. Each recording had 100 observations mimicking an
  array network of 100 infrared sensors"). Our reading of it, with the noise
  levels chosen from the text and the sensor (documented in
  :class:`LineRunConfig`, not tuned to any result): a person walks at 1-3 ft/s
  along a straight line across a line of 100 sensors 0.15 m apart (the
  section 2.4 array's spacing, "more than 15 cm"), slightly slanted; each
  sensor reports one observation, (sensor lateral position, range), when the
  person crosses its beam; white noise on both coordinates; with a fixed
  probability an observation is a noise peak: a range uniform over the
  sensor's 1-5.5 m interval.

* :func:`array_walk_scenario` / :func:`simulate_walk` -- people walking
  across the 10-sensor section 2.4 rig (``scenarios/rigs/sec2_4.toml``) in
  the PyBullet indoor simulator (``sim.indoor.simulation.run_scenario``), on
  straight lines with slight deviations at 1-3 ft/s, at varied distances and
  in both directions. If the simulator cannot be imported,
  :func:`simulate_walk` falls back to :func:`geometric_walk`, a 2-D ray model
  of the same rig (an elliptical body footprint, a 13-ray 3.5 deg beam with
  mixed edge returns, Eq. 1 voltage noise, 10-bit ADC, spurious readings);
  the result says which source produced it.

:func:`label_peaks` gives ground-truth labels: a peak is a true-motion peak if
a person's body entered or left that sensor's beam within ``tolerance_s`` of
it (from the ground truth).

Units: seconds, metres, metres per second; rig frame x right, y forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sensors.records import GroundTruth, IRReading
from sensors.rig import Rig
from sensors.sharp import range_to_voltage_v, voltage_to_range_m

FT = 0.3048


# --- (a) the dissertation's synthetic set-up ------------------------------------

@dataclass(frozen=True)
class LineRunConfig:
    """Parameters of the synthetic line runs (SI units).

    ``speed_mps`` 1-3 ft/s (the text's walking speed); ``mid_range_m`` range
    of the line's midpoint; ``slant_deg`` the line's angle to the array;
    ``noise_std_m`` white noise (x, y): 5 cm laterally (a 3.5 deg beam is
    12-21 cm wide at 2-3.5 m, the crossing is known to about a quarter of
    it) and 10 cm in range (a few per cent of range, the Sharp sensor's
    typical scatter); ``noise_peak_prob`` the share of observations that are
    noise peaks (range uniform in ``[min_range_m, max_range_m]``).
    """

    n_sensors: int = 100
    spacing_m: float = 0.15
    speed_mps: tuple[float, float] = (1 * FT, 3 * FT)
    mid_range_m: tuple[float, float] = (2.0, 3.5)
    slant_deg: float = 4.0
    noise_std_m: tuple[float, float] = (0.05, 0.10)
    noise_peak_prob: float = 0.1
    min_range_m: float = 1.0
    max_range_m: float = 5.5


@dataclass
class LineRun:
    """One track: observation times ``t`` (s), observed points ``obs`` (K, 2) m,
    true points ``truth`` (K, 2) m, and ``noise`` (K,) which observations are noise peaks."""

    t: np.ndarray
    obs: np.ndarray
    truth: np.ndarray
    noise: np.ndarray

    def init_indices(self) -> tuple[int, int]:
        """The first two true-motion observations (initialise the tracker from them)."""
        good = np.flatnonzero(~self.noise)
        return int(good[0]), int(good[1])


def synthetic_line_run(rng: np.random.Generator, cfg: LineRunConfig = LineRunConfig()) -> LineRun:
    """One synthetic run of ``cfg.n_sensors`` observations (see the module docstring)."""
    n = cfg.n_sensors
    speed = rng.uniform(*cfg.speed_mps)
    direction = 1.0 if rng.random() < 0.5 else -1.0
    slant = math.radians(rng.uniform(-cfg.slant_deg, cfg.slant_deg))
    y_mid = rng.uniform(*cfg.mid_range_m)
    xs = (np.arange(n) - (n - 1) / 2) * cfg.spacing_m          # sensor lateral positions
    if direction < 0:
        xs = xs[::-1]
    vx = direction * speed * math.cos(slant)
    vy = speed * math.sin(slant)
    t = (xs - xs[0]) / vx                                       # crossing times
    truth = np.column_stack([xs, y_mid + (xs - 0.0) * (vy / vx)])
    obs = truth + rng.standard_normal((n, 2)) * np.asarray(cfg.noise_std_m)
    noise = rng.random(n) < cfg.noise_peak_prob
    obs[noise, 1] = rng.uniform(cfg.min_range_m, cfg.max_range_m, int(noise.sum()))
    obs[noise, 0] = truth[noise, 0]
    if (~noise).sum() < 2:                                      # practically impossible; keep the run usable
        noise[:2] = False
        obs[:2] = truth[:2]
    return LineRun(t, obs, truth, noise)


# --- (b) the 10-sensor array walks --------------------------------------------------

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


def _waypoints(p: WalkParams, n_legs: int = 4) -> np.ndarray:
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
    pts = _waypoints(p)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)) / p.speed_mps) + 1.0


def array_walk_scenario(p: WalkParams, rig: Rig, name: str = "sec2_4_walk"):
    """The :class:`sim.indoor.config.IndoorScenario` of one walk (imports ``sim`` lazily)."""
    from sim.indoor import config

    pts = _waypoints(p)
    room = config.Room(x_min_m=-4.0, x_max_m=4.0, y_min_m=-1.0,
                       y_max_m=(p.wall_m if p.wall_m is not None else 7.0), walls=p.wall_m is not None)
    person = config.Person(id="p1", height_m=p.height_m, shoulder_width_m=p.shoulder_width_m,
                           torso_depth_m=p.torso_depth_m,
                           trajectory=config.Waypoints(kind="waypoints", points_m=[tuple(q) for q in pts],
                                                       speeds_mps=[p.speed_mps], start_time_s=0.5))
    return config.IndoorScenario(scenario=config.ScenarioMeta(name=name, duration_s=walk_duration_s(p) + 0.5),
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


def simulate_walk(p: WalkParams, rig: Rig, seed: int, source: str = "auto") -> WalkRun:
    """Simulate one walk. ``source``: ``"pybullet"``, ``"geometric"`` or ``"auto"``
    (PyBullet when the simulator imports, else the geometric model)."""
    if source == "auto":
        source = "pybullet" if pybullet_available() else "geometric"
    if source == "pybullet":
        from sim.indoor.simulation import run_scenario

        readings, truth = run_scenario(array_walk_scenario(p, rig), rig, seed=seed, progress=False)
        return _from_records(readings, truth, rig, "pybullet", p)
    if source == "geometric":
        return geometric_walk(p, rig, np.random.default_rng(seed))
    raise ValueError(f"unknown source {source!r}")


def geometric_walk(p: WalkParams, rig: Rig, rng: np.random.Generator, burst_prob: float = 0.0) -> WalkRun:
    """The fallback 2-D ray model of one walk (see the module docstring).

    Every ``1 / sample_rate_hz`` s each sensor casts ``rays_per_beam`` rays
    over its beam width; a ray returns the nearest hit of the body footprint
    (an ellipse of semi-axes torso_depth/2 along and shoulder_width/2 across
    the heading) or of the wall; the reading is the mean of the ray ranges
    weighted by returned power ~ 1/r^2 (mixed returns at edges give
    in-between readings), a ray without a hit counts as ``max_ray_length_m``. Voltage = inverse Eq. 1 + Gaussian noise, 10-bit
    ADC, back through Eq. 1. Spurious readings: single (probability
    ``spurious_probability``) and bursts of 2-4 readings (``burst_prob`` per
    reading) at a random in-range value.
    """
    m = rig.ir_model
    dt = 1.0 / m.sample_rate_hz
    pts = _waypoints(p)
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    start_t = 0.5
    duration = walk_duration_s(p) + 0.5
    times = np.arange(0.0, duration, dt)
    dist = np.clip((times - start_t) * p.speed_mps, 0.0, cum[-1])
    k = np.clip(np.searchsorted(cum, dist, side="right") - 1, 0, len(seg) - 1)
    frac = (dist - cum[k]) / seg_len[k]
    centre = pts[k] + seg[k] * frac[:, None]
    heading = np.arctan2(seg[k, 1], seg[k, 0])
    a_along, a_across = p.torso_depth_m / 2, p.shoulder_width_m / 2
    xs = np.array([s.position_m[0] for s in rig.ir_sensor])
    ys = np.array([s.position_m[1] for s in rig.ir_sensor])
    half = math.radians(m.beam_width_deg) / 2
    ang = np.linspace(-half, half, m.rays_per_beam)
    dirs = np.stack([-np.sin(ang), np.cos(ang)], axis=1)                       # (R, 2)
    # ray-ellipse intersection in the body frame, all ticks x sensors x rays at once
    o = np.stack([xs, ys], axis=1)[None, :, None, :] - centre[:, None, None, :]  # (T, S, 1, 2)
    c, s = np.cos(heading)[:, None, None], np.sin(heading)[:, None, None]
    ox = (o[..., 0] * c + o[..., 1] * s) / a_along
    oy = (-o[..., 0] * s + o[..., 1] * c) / a_across
    dx = (dirs[None, None, :, 0] * c + dirs[None, None, :, 1] * s) / a_along
    dy = (-dirs[None, None, :, 0] * s + dirs[None, None, :, 1] * c) / a_across
    A = dx * dx + dy * dy
    B = 2 * (ox * dx + oy * dy)
    C = ox * ox + oy * oy - 1
    disc = B * B - 4 * A * C
    with np.errstate(invalid="ignore"):
        hit = (-B - np.sqrt(disc)) / (2 * A)
    far = m.max_ray_length_m if p.wall_m is None else p.wall_m
    body = np.where((disc >= 0) & (hit > 0), hit, np.inf)
    wall = (far - ys)[None, :, None] / dirs[None, None, :, 1] if p.wall_m is not None else np.full_like(body, m.max_ray_length_m)
    ray = np.minimum(np.minimum(body, wall), m.max_ray_length_m)
    w = 1.0 / np.maximum(ray, 0.1) ** 2                                        # returned power ~ 1/r^2
    true_range = (w * ray).sum(axis=2) / w.sum(axis=2)                         # (T, S)
    volt = range_to_voltage_v(np.maximum(true_range, 0.3)) + m.voltage_noise_v * rng.standard_normal(true_range.shape)
    lsb = m.adc_vref_v / (2 ** m.adc_bits)
    volt = np.round(volt / lsb) * lsb
    rng_m = np.asarray(voltage_to_range_m(volt), dtype=float)
    rng_m = np.where(np.isfinite(rng_m), rng_m, m.max_ray_length_m)
    spur = rng.random(rng_m.shape) < m.spurious_probability
    burst = rng.random(rng_m.shape) < burst_prob
    blen = rng.integers(2, 5, size=rng_m.shape)
    for ti, si in zip(*np.nonzero(burst)):
        spur[ti:ti + blen[ti, si], si] = True
    val = rng.uniform(m.min_range_m, m.max_range_m, rng_m.shape)
    # a burst holds one value (a consistent wrong reading), single spikes vary
    rng_m = np.where(spur, val, rng_m)
    for ti, si in zip(*np.nonzero(burst)):
        rng_m[ti:ti + blen[ti, si], si] = val[ti, si] + 0.01 * rng.standard_normal(min(blen[ti, si], len(times) - ti))
    T, S = rng_m.shape
    # body extent across x for the labels: ellipse's x half-extent
    half_x = np.sqrt((a_along * np.cos(heading)) ** 2 + (a_across * np.sin(heading)) ** 2)
    half_y = np.sqrt((a_along * np.sin(heading)) ** 2 + (a_across * np.cos(heading)) ** 2)
    return WalkRun(np.repeat(times, S), np.tile(np.arange(S), T), rng_m.reshape(-1), times, centre,
                   centre[:, 1] - half_y, np.column_stack([centre[:, 0] - half_x, centre[:, 0] + half_x]),
                   "geometric", p)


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


def label_peaks(peaks, run: WalkRun, lateral_m, tolerance_s: float = 0.5, **kw) -> np.ndarray:
    """1 where a peak lies within ``tolerance_s`` (s) of a beam entry/exit at its own sensor, else 0."""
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
    return np.column_stack([np.interp(t, run.truth_t, run.truth_xy[:, 0]), np.interp(t, run.truth_t, run.truth_xy[:, 1])])
