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
    return np.minimum(idx, len(cumulative) - 1, out=idx)


def _multinomial(w: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    return _search(np.cumsum(w), rng.random(n))


def _systematic(w: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    return _search(np.cumsum(w), _grid(n) + rng.random() / n)


def _stratified(w: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    return _search(np.cumsum(w), _grid(n) + rng.random(n) / n)


def _residual(w: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    scaled = n * w
    copies = np.floor(scaled).astype(np.int64)
    deterministic = np.repeat(np.arange(len(w)), copies)
    remaining = n - int(copies.sum())
    if remaining == 0:
        return deterministic
    residual = scaled - copies
    drawn = _multinomial(residual / residual.sum(), rng, remaining)
    return np.concatenate([deterministic, drawn])


_GRIDS: dict[int, np.ndarray] = {}


def _grid(n: int) -> np.ndarray:
    """``arange(n) / n``, made once per ``n`` (read-only): the strata of systematic/stratified draws."""
    g = _GRIDS.get(n)
    if g is None:
        g = np.arange(n) / n
        g.flags.writeable = False
        _GRIDS[n] = g
    return g


def multinomial_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    return _multinomial(w, rng, len(w) if n is None else n)


def systematic_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    return _systematic(w, rng, len(w) if n is None else n)


def stratified_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    return _stratified(w, rng, len(w) if n is None else n)


def residual_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    w = _normalised(weights)
    return _residual(w, rng, len(w) if n is None else n)


RESAMPLERS: dict[str, Callable] = {
    "multinomial": multinomial_resample,
    "systematic": systematic_resample,
    "stratified": stratified_resample,
    "residual": residual_resample,
}
"""The resamplers by name; each normalises the weights it is given."""

KERNELS: dict[str, Callable] = {
    "multinomial": _multinomial,
    "systematic": _systematic,
    "stratified": _stratified,
    "residual": _residual,
}
"""The same resamplers for weights that are already normalised (the filter core keeps them so)."""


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
