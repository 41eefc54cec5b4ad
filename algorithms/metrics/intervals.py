"""Confidence intervals for the headline figures: one definition the whole report uses.

* :func:`wilson` -- the Wilson score interval of a binomial proportion (``k``
  successes in ``n`` independent trials), the usual choice for accuracies and
  rates over a few dozen to a few thousand trials: unlike the normal ("Wald")
  interval it stays inside ``[0, 1]`` and keeps close to its nominal coverage
  when the rate is near 0 or 1;
* :func:`bootstrap_mean` -- the percentile bootstrap interval of a mean over
  independent units (scenes, walks, seeds), for figures that are not counts
  (a mean success, an error in metres);
* :func:`cluster_bootstrap_ratio` -- the same for a pooled rate ``sum(k) / sum(n)``
  whose trials come in correlated clusters (the peaks of one walk, the decisions
  of one scene): whole clusters are resampled, so the interval is not made
  falsely narrow by counting correlated trials as independent;
* :func:`spread` -- mean, standard deviation, median, 10th percentile, minimum
  and maximum of per-seed (or per-scene) values, for reporting a figure over
  several seeds;
* :func:`fmt_interval` -- ``"96.4 % [91.9, 98.5]"`` for a report.

Intervals are two-sided at ``level`` (default 0.95). Resampling is seeded, so
the same inputs give the same interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

LEVEL = 0.95
"""The default two-sided confidence level."""

BOOTSTRAP_RESAMPLES = 2000
"""Resamples for :func:`bootstrap_mean` (the percentile interval's Monte-Carlo error is ~0.5 % of its width)."""


def _z(level: float) -> float:
    """The standard normal quantile for a two-sided ``level`` interval."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"confidence level must be in (0, 1), got {level}")
    from statistics import NormalDist

    return NormalDist().inv_cdf(0.5 + level / 2.0)


def wilson(k: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` (fractions) of ``k`` successes in ``n`` trials.

    ``(nan, nan)`` when ``n == 0`` (no trials: no information).
    """
    k, n = int(k), int(n)
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    z = _z(level)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # k == 0 and k == n are exactly 0 and 1 in closed form; rounding must not move them.
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return (low, high)


def bootstrap_mean(values: Sequence[float], level: float = LEVEL, *, resamples: int = BOOTSTRAP_RESAMPLES,
                   seed: int = 0) -> tuple[float, float]:
    """The percentile bootstrap interval ``(low, high)`` of the mean of ``values`` (NaN entries dropped).

    ``(nan, nan)`` with no finite value; a single value gives the degenerate ``(v, v)``.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return (math.nan, math.nan)
    _z(level)
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, v.size, size=(resamples, v.size))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return (float(low), float(high))


def cluster_bootstrap_ratio(numerators: Sequence[float], denominators: Sequence[float], level: float = LEVEL, *,
                            resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval ``(low, high)`` of ``sum(numerators) / sum(denominators)``, resampling
    clusters (index ``i`` = one cluster with ``numerators[i]`` successes of ``denominators[i]`` trials).

    Resamples whose denominator sums to 0 are dropped; ``(nan, nan)`` if no cluster has a trial.
    """
    k = np.asarray(numerators, dtype=float)
    n = np.asarray(denominators, dtype=float)
    if k.shape != n.shape:
        raise ValueError(f"numerators and denominators differ in length ({k.size} vs {n.size})")
    if k.size == 0 or n.sum() <= 0:
        return (math.nan, math.nan)
    _z(level)
    idx = np.random.default_rng(seed).integers(0, k.size, size=(resamples, k.size))
    num, den = k[idx].sum(axis=1), n[idx].sum(axis=1)
    ok = den > 0
    ratio = num[ok] / den[ok]
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(ratio, [alpha, 1.0 - alpha])
    return (float(low), float(high))


def spread(values: Sequence[float]) -> dict:
    """``{n, mean, std, median, p10, min, max}`` of the finite ``values`` (``std`` with ddof=1; NaN if n < 2)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "median": math.nan, "p10": math.nan,
                "min": math.nan, "max": math.nan}
    return {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
            "median": float(np.median(v)), "p10": float(np.quantile(v, 0.1)),
            "min": float(v.min()), "max": float(v.max())}


def fmt_interval(value: float, interval: Sequence[float], *, percent: bool = True, digits: int = 1) -> str:
    """``"96.4 % [91.9, 98.5]"`` (``percent``: fractions shown as percentages) or ``"0.141 [0.120, 0.166]"``."""
    scale, unit = (100.0, " %") if percent else (1.0, "")
    if value is None or not math.isfinite(float(value)):
        return "n/a"
    lo, hi = interval
    if lo is None or hi is None or not (math.isfinite(float(lo)) and math.isfinite(float(hi))):
        return f"{value * scale:.{digits}f}{unit}"
    return f"{value * scale:.{digits}f}{unit} [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"


def as_list(interval, digits: int | None = None) -> list | None:
    """``[low, high]`` for a JSON document (rounded to ``digits`` if given); ``None`` when either end is
    missing or not finite (no trials, no data)."""
    if interval is None:
        return None
    lo, hi = interval
    if lo is None or hi is None or not (math.isfinite(float(lo)) and math.isfinite(float(hi))):
        return None
    lo, hi = float(lo), float(hi)
    return [lo, hi] if digits is None else [round(lo, digits), round(hi, digits)]


def point_only(value, interval, target: float, higher_is_better: bool = True) -> bool:
    """Whether ``value`` meets ``target`` but its ``interval`` reaches past it (the data cannot confirm the
    verdict): ``value >= target > low`` (or ``value <= target < high`` when lower is better)."""
    if value is None or interval is None or any(x is None for x in interval):
        return False
    lo, hi = (float(x) for x in interval)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return False
    return (value >= target > lo) if higher_is_better else (value <= target < hi)
