"""Section 2.4: sliding-window peak extraction from the IR array's range streams.

Pipeline (the *Algorithm* box of section 2.4.3), per IR sensor:

1. slide a window of ``n`` readings over the sensor's stream with an overlap
   of ``n - 1`` (one window per reading, vectorised with
   :func:`numpy.lib.stride_tricks.sliding_window_view`);
2. drop readings outside ``[min_range_m, max_range_m]`` (NaN too);
3. if the standard deviation of what is left is below ``std_threshold_m``
   the window is kept and represented by the *histogram mode*: the readings
   are binned on a fixed grid of ``bin_width_m`` and the mean of the readings
   in the fullest bin is the window's value; otherwise the window is
   discarded. A window whose readings are (mostly) *beyond* ``max_range_m``
   -- an empty beam, the background "at a much farther distance" of Fig. 10 --
   is kept with the value ``max_range_m`` (``no_return_as_max=True``), so a
   person stepping into an empty beam still produces a gradient;
4. the gradient of the kept values over time (m/s) between consecutive kept
   windows, placed at the midpoint of their centre times;
5. a *peak* where ``|gradient| > peak_threshold_mps``. Consecutive flagged
   gradients of the same sign (one depth step seen across several windows)
   are merged into one peak at the steepest of them.

A peak's ``range_m`` is the *near* side of its depth step (the object's
range, whichever direction the step goes); its ``gradient_mps`` is signed
(negative: something appeared in the beam; positive: it left).

Units: seconds, metres, metres per second.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from sensors.errors import InputError


@dataclass
class Peaks:
    """Peaks of a sensor array, one entry per peak (all arrays of equal length).

    ``t`` (s), ``sensor`` (index into the array), ``lateral_m`` (the sensor's
    lateral position along the array, m), ``range_m`` (near side of the depth
    step, m), ``gradient_mps`` (signed, m/s).
    """

    t: np.ndarray
    sensor: np.ndarray
    lateral_m: np.ndarray
    range_m: np.ndarray
    gradient_mps: np.ndarray

    def __len__(self) -> int:
        return int(len(self.t))

    @classmethod
    def empty(cls) -> "Peaks":
        z = np.zeros(0)
        return cls(z.copy(), np.zeros(0, dtype=int), z.copy(), z.copy(), z.copy())

    @classmethod
    def concatenate(cls, parts: Sequence["Peaks"]) -> "Peaks":
        parts = list(parts)
        if not parts:
            return cls.empty()
        fields = ("t", "sensor", "lateral_m", "range_m", "gradient_mps")
        p = cls(*(np.concatenate([getattr(q, f) for q in parts]) for f in fields))
        return p.select(np.argsort(p.t, kind="stable"))

    def select(self, idx) -> "Peaks":
        return Peaks(self.t[idx], self.sensor[idx], self.lateral_m[idx], self.range_m[idx], self.gradient_mps[idx])

    def points(self) -> np.ndarray:
        """``(N, 2)`` observations for a tracker: (lateral_m, range_m)."""
        return np.column_stack([self.lateral_m, self.range_m])


@dataclass
class WindowValues:
    """Per-window output of the extractor for one sensor: centre time (s),
    value (m, NaN where discarded), and whether the window was kept."""

    t: np.ndarray
    value_m: np.ndarray
    kept: np.ndarray


class PeakExtractor:
    """Sliding-window peak extraction of section 2.4.3 (see the module docstring).

    Parameters
    ----------
    window
        ``n``, readings per window (overlap ``n - 1``); 10 Hz readings give
        ``n / 10`` s windows (the text: 0.1-0.5 s).
    std_threshold_m
        ``s``: a window whose in-range readings have a standard deviation at
        or above this (m) is discarded.
    peak_threshold_mps
        ``|dF/dt|`` above this (m/s) flags a peak.
    min_range_m, max_range_m
        The sensor's valid interval (m); readings outside it are filtered.
    bin_width_m
        Histogram bin width (m) of the mode estimate.
    min_valid
        Fewest in-range readings a window needs (default ``ceil(n / 2)``).
    no_return_as_max
        Keep beyond-range windows as ``max_range_m`` (see the module docstring).
    """

    def __init__(self, window: int = 5, std_threshold_m: float = 0.05, peak_threshold_mps: float = 1.0,
                 min_range_m: float = 1.0, max_range_m: float = 5.5, bin_width_m: float = 0.03,
                 min_valid: int | None = None, no_return_as_max: bool = True):
        if int(window) < 2:
            raise InputError("PeakExtractor", "window", f"expected an integer >= 2, got {window}")
        if std_threshold_m <= 0 or peak_threshold_mps <= 0 or bin_width_m <= 0:
            raise InputError("PeakExtractor", "thresholds",
                             "std_threshold_m, peak_threshold_mps and bin_width_m must be > 0")
        if min_range_m >= max_range_m:
            raise InputError("PeakExtractor", "min_range_m",
                             f"must be below max_range_m ({max_range_m}), got {min_range_m}")
        self.window = int(window)
        self.std_threshold_m = float(std_threshold_m)
        self.peak_threshold_mps = float(peak_threshold_mps)
        self.min_range_m = float(min_range_m)
        self.max_range_m = float(max_range_m)
        self.bin_width_m = float(bin_width_m)
        self.min_valid = int(np.ceil(self.window / 2)) if min_valid is None else int(min_valid)
        self.no_return_as_max = bool(no_return_as_max)

    # -- steps (i)-(iii): one value per window --------------------------------
    def window_values(self, t, range_m) -> WindowValues:
        """Windows of one sensor's stream: ``t`` (s) non-decreasing, ``range_m`` (m)."""
        t = np.asarray(t, dtype=float)
        r = np.asarray(range_m, dtype=float)
        n = self.window
        if len(t) < n:
            z = np.zeros(0)
            return WindowValues(z, z.copy(), np.zeros(0, dtype=bool))
        tw = sliding_window_view(t, n)
        rw = sliding_window_view(r, n)
        valid = np.isfinite(rw) & (rw >= self.min_range_m) & (rw <= self.max_range_m)
        beyond = ~np.isfinite(rw) | (rw > self.max_range_m)
        nv = valid.sum(axis=1)
        safe_nv = np.maximum(nv, 1)
        x = np.where(valid, rw, 0.0)
        mean = x.sum(axis=1) / safe_nv
        var = np.where(valid, (rw - mean[:, None]) ** 2, 0.0).sum(axis=1) / safe_nv
        std = np.sqrt(var)
        # histogram mode on a fixed grid: count equal bins among valid readings
        q = np.floor(np.where(valid, rw, 0.0) / self.bin_width_m).astype(np.int64)
        same = (q[:, :, None] == q[:, None, :]) & valid[:, :, None] & valid[:, None, :]
        counts = same.sum(axis=2)                       # (W, n) readings sharing each reading's bin
        best = np.argmax(counts, axis=1)                 # first fullest bin, in time order
        in_best = same[np.arange(len(best)), best]       # (W, n) readings in that bin
        mode_val = np.where(in_best, rw, 0.0).sum(axis=1) / np.maximum(in_best.sum(axis=1), 1)
        kept_valid = (nv >= self.min_valid) & (std < self.std_threshold_m)
        value = np.where(kept_valid, mode_val, np.nan)
        if self.no_return_as_max:
            empty = (nv < self.min_valid) & (beyond.sum(axis=1) >= self.min_valid)
            value = np.where(empty, self.max_range_m, value)
            kept = kept_valid | empty
        else:
            kept = kept_valid
        return WindowValues(tw.mean(axis=1), value, kept)

    # -- steps (iv)-(v): gradients and peaks -------------------------------------
    def extract_sensor(self, t, range_m):
        """Peaks of one sensor: ``(t_s, range_m, gradient_mps)`` arrays."""
        w = self.window_values(t, range_m)
        tk, vk = w.t[w.kept], w.value_m[w.kept]
        if len(tk) < 2:
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        dt = np.diff(tk)
        ok = dt > 0
        grad = np.zeros_like(dt)
        grad[ok] = np.diff(vk)[ok] / dt[ok]
        tg = 0.5 * (tk[1:] + tk[:-1])
        near = np.minimum(vk[1:], vk[:-1])
        flag = np.abs(grad) > self.peak_threshold_mps
        sign = np.sign(grad) * flag
        if not flag.any():
            z = np.zeros(0)
            return z, z.copy(), z.copy()
        # merge runs of consecutive flagged gradients of one sign
        idx = np.flatnonzero(flag)
        new_run = np.ones(len(idx), dtype=bool)
        new_run[1:] = (np.diff(idx) > 1) | (sign[idx[1:]] != sign[idx[:-1]])
        run_id = np.cumsum(new_run) - 1
        mag = np.abs(grad[idx])
        # steepest member of each run: sort by (run, -mag) and take the first
        order = np.lexsort((-mag, run_id))
        first = np.ones(len(order), dtype=bool)
        first[1:] = run_id[order[1:]] != run_id[order[:-1]]
        pick = idx[order[first]]
        # the near range of the whole run (the object's range)
        run_near = np.full(run_id.max() + 1, np.inf)
        np.minimum.at(run_near, run_id, near[idx])
        return tg[pick], run_near, grad[pick]

    def extract(self, t, sensor, range_m, lateral_m: Sequence[float]) -> Peaks:
        """Peaks of a whole array from column arrays of readings.

        ``t`` (s), ``sensor`` (integer index of each reading's sensor),
        ``range_m`` (m); ``lateral_m[i]`` is sensor ``i``'s position along the
        array (m, rig x).
        """
        t = np.asarray(t, dtype=float)
        sensor = np.asarray(sensor, dtype=int)
        r = np.asarray(range_m, dtype=float)
        lateral = np.asarray(lateral_m, dtype=float)
        parts = []
        for i in range(len(lateral)):
            m = sensor == i
            if not m.any():
                continue
            order = np.argsort(t[m], kind="stable")
            tp, rp, gp = self.extract_sensor(t[m][order], r[m][order])
            parts.append(Peaks(tp, np.full(len(tp), i, dtype=int), np.full(len(tp), lateral[i]), rp, gp))
        return Peaks.concatenate(parts)

    def extract_readings(self, readings: Iterable, sensor_names: Sequence[str], lateral_m: Sequence[float]) -> Peaks:
        """Peaks from :class:`sensors.IRReading` records (other records are ignored)."""
        lookup = {n: i for i, n in enumerate(sensor_names)}
        rows = [(r.t, lookup[r.sensor], r.range_m) for r in readings
                if hasattr(r, "range_m") and getattr(r, "sensor", None) in lookup]
        if not rows:
            return Peaks.empty()
        a = np.array(rows, dtype=float)
        return self.extract(a[:, 0], a[:, 1].astype(int), a[:, 2], lateral_m)
