"""Resamplers and weight arithmetic of the particle-filter core.

Each resampler returns ``n`` (default ``N``) indices into the particle array:

* :func:`multinomial_resample` -- i.i.d. draws, the textbook baseline;
* :func:`systematic_resample` -- one uniform offset, lowest variance in practice;
* :func:`stratified_resample` -- one uniform draw per stratum;
* :func:`residual_resample` -- ``floor(N w_i)`` deterministic copies, the rest
  drawn from the *normalised* residuals ``N w_i - floor(N w_i)``. (FilterPy's
  version draws from unnormalised ``w_i - floor(N w_i)/N`` residuals through
  a cumulative sum that does not end at one, which biases it; this one does not.)
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def _normalised(weights: np.ndarray) -> np.ndarray:
    w = np.asarray(weights, dtype=float)
    total = w.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError("weights must be finite, non-negative and not all zero")
    return w / total


def _search(cumulative: np.ndarray, positions: np.ndarray) -> np.ndarray:
    idx = np.searchsorted(cumulative, positions, side="right")
    return np.minimum(idx, len(cumulative) - 1)


def multinomial_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    return _search(np.cumsum(w), rng.random(n))


def systematic_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    positions = (rng.random() + np.arange(n)) / n
    return _search(np.cumsum(w), positions)


def stratified_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    positions = (rng.random(n) + np.arange(n)) / n
    return _search(np.cumsum(w), positions)


def residual_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    n = len(w) if n is None else n
    scaled = n * w
    copies = np.floor(scaled).astype(np.int64)
    deterministic = np.repeat(np.arange(len(w)), copies)
    remaining = n - int(copies.sum())
    if remaining == 0:
        return deterministic
    residual = scaled - copies
    drawn = multinomial_resample(residual, rng, remaining)
    return np.concatenate([deterministic, drawn])


RESAMPLERS: dict[str, Callable] = {
    "multinomial": multinomial_resample,
    "systematic": systematic_resample,
    "stratified": stratified_resample,
    "residual": residual_resample,
}


def effective_sample_size(weights) -> float:
    """Kish's ESS, ``1 / sum(w_i^2)`` of the normalised weights (between 1 and N)."""
    w = _normalised(weights)
    return float(1.0 / np.dot(w, w))


def log_normalise(log_w: np.ndarray) -> np.ndarray:
    """Shift log-weights so that ``sum(exp(log_w)) == 1`` (log-sum-exp)."""
    m = np.max(log_w)
    if not np.isfinite(m):
        return np.full_like(log_w, -np.log(len(log_w)))
    return log_w - (m + np.log(np.sum(np.exp(log_w - m))))
