"""The dissertation's synthetic set-up for the section 2.4 tracker: points on a straight line across a line of sensors.

"2-D points were sampled, enacting motion along a straight line. White noise
was added to the sampled points along with some random peaks representing
noise. Each recording had 100 observations mimicking an array network of 100
infrared sensors." Our reading of it, with the noise levels chosen from the
text and the sensor (documented in :class:`LineRunConfig`, not tuned to any
result): a person walks at 1-3 ft/s along a straight line across a line of
100 sensors 0.15 m apart (the section 2.4 array's spacing, "more than 15 cm"),
slightly slanted; each sensor reports one observation, (sensor lateral
position, range), when the person crosses its beam; white noise on both
coordinates; with a fixed probability an observation is a noise peak: a range
uniform over the sensor's 1-5.5 m interval.

No sensor physics and no engine: the observations are points, not readings.
Units: seconds, metres, metres per second; x along the line of sensors, y
forward (range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sensors.units import FT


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
