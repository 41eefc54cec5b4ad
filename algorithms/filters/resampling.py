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


def systematic_counts(weights: np.ndarray, u, cum: np.ndarray | None = None, below: np.ndarray | None = None,
                      out: np.ndarray | None = None) -> np.ndarray:
    """Copies of each particle under systematic resampling of normalised weights ``(..., N)`` (one filter,
    or a row per filter) with offset ``u`` in [0, 1) (a float, or ``(R, 1)`` one per row), in O(N): particle
    ``i`` is drawn once for every position ``(u + j) / N`` in ``[c_(i-1), c_i)``, and ``ceil(N c_i - u)``
    positions lie below ``c_i`` -- the particles ``searchsorted`` on the positions would pick. Every row's
    counts sum to ``N``. ``cum`` (``(..., N + 1)`` floats), ``below`` (``(..., N + 1)`` ints) and ``out``
    (``(..., N)`` ints) are optional buffers (a filter stepping many times keeps its own)."""
    n = weights.shape[-1]
    if cum is None:
        cum = np.empty(weights.shape[:-1] + (n + 1,))
    if below is None:
        below = np.empty(cum.shape, dtype=np.intp)
    cum[..., 0] = 0.0
    c = cum[..., 1:]
    np.add.accumulate(weights, axis=-1, out=c)
    c *= n
    c -= u
    np.ceil(c, out=c)                                # >= 0 already: N c - u > -1
    c[..., -1] = n                                   # every position lies below the last cumulative sum
    if (u if isinstance(u, float) else float(np.min(u))) < 1e-6:   # only then can rounding (a cumulative sum
        np.minimum(c, n, out=c)                      # ~1e-13 above one) push a count past N
    np.copyto(below, cum, casting="unsafe")          # exact: whole numbers
    return np.subtract(below[..., 1:], below[..., :-1], out=out)

