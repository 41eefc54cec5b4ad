"""The two parts that differ between trackers built on the one particle-filter core.

Particles are an ``(N, D)`` float array whose columns the motion model
defines (e.g. ``[x, vx, y, vy]`` in m and m/s).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class MotionModel(Protocol):
    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        """Move ``(N, D)`` particles forward by ``dt`` seconds (may update in place)."""
        ...


class Likelihood(Protocol):
    def log_likelihood(self, particles: np.ndarray, observation) -> np.ndarray:
        """``(N,)`` log p(observation | particle), up to a constant: a new array, which the filter core
        may overwrite."""
        ...


def standard_normal(rng, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` with standard normal draws from ``rng``: one generator for the whole array, or a
    sequence of generators, one per leading row (a batch of filters that each keep their own random
    stream, :mod:`algorithms.filters.batch`), row ``b`` drawn from ``rng[b]`` exactly as a lone filter
    with that generator would draw it."""
    if isinstance(rng, np.random.Generator):
        return rng.standard_normal(out=out)
    for g, row in zip(rng, out, strict=True):
        g.standard_normal(out=row)
    return out
