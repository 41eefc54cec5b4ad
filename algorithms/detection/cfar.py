"""Constant-false-alarm-rate detection on radar range profiles (section 4.4).

Both detectors work on *power* (``|profile|^2``, square-law detector) and set
the threshold of each cell under test (CUT) from ``train`` training cells on
each side, skipping ``guard`` cells next to the CUT (the target's own main
lobe). For noise whose power is exponentially distributed and independent
from cell to cell, the threshold multipliers below give exactly the design
false-alarm probability ``pfa``:

* **CA-CFAR** (cell averaging): threshold ``T = alpha * mean(training)`` with
  ``alpha = N (pfa^(-1/N) - 1)`` for ``N`` training cells (Finn & Johnson).
  Near the ends of the profile fewer cells exist; ``N`` and ``alpha`` follow
  the cells actually available.
* **OS-CFAR** (ordered statistic, Rohling 1983): ``T = alpha * X_(k)``, the
  ``k``-th smallest training cell, with ``alpha`` solving
  ``pfa = prod_{i=0}^{k-1} (N - i) / (N - i + alpha)``; default
  ``k = round(0.75 N)``. Robust to a second strong target in the training
  window (CA-CFAR's masking). Ends of the profile are mirrored.

A pulse-compressed profile sampled finer than the noise decorrelation length
(oversampled, windowed) has correlated neighbouring cells, which makes the
CA estimate noisier and the real false-alarm rate higher than designed;
``stride`` takes every ``stride``-th cell as a training cell (cells
``guard + 1, guard + 1 + stride, ...`` from the CUT) so the training cells are
nearly independent again.

Arrays may be ``(..., n_bins)``; the CFAR runs along the last axis.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.ndimage
import scipy.optimize

from sensors.errors import InputError
from sensors.records import RadarDetection


def _check_common(power, guard, train, pfa, stride, where) -> np.ndarray:
    try:
        p = np.asarray(power, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, "power", "expected an array of numbers") from None
    if p.ndim == 0 or p.shape[-1] == 0:
        raise InputError(where, "power", f"expected a non-empty array (..., n_bins), got shape {p.shape}")
    if not np.all(np.isfinite(p)) or np.any(p < 0):
        raise InputError(where, "power", "expected finite powers >= 0 (|profile|^2), got NaN, infinity or a negative value")
    for name, val, lo in (("guard", guard, 0), ("train", train, 1), ("stride", stride, 1)):
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < lo:
            raise InputError(where, name, f"expected an integer >= {lo}, got {val!r}")
    if not (isinstance(pfa, (int, float)) and 0.0 < float(pfa) < 1.0):
        raise InputError(where, "pfa", f"expected a probability in (0, 1), got {pfa!r}")
    return p


def _offsets(guard: int, train: int, stride: int) -> np.ndarray:
    return guard + 1 + stride * np.arange(train)


def _kernel(guard: int, train: int, stride: int) -> np.ndarray:
    """Symmetric 0/1 kernel marking the training cells around a centre cell."""
    off = _offsets(guard, train, stride)
    half = int(off[-1])
    k = np.zeros(2 * half + 1)
    k[half + off] = 1.0
    k[half - off] = 1.0
    return k


def ca_alpha(n_train, pfa: float):
    """CA-CFAR multiplier of the training *mean* for ``n_train`` independent cells."""
    n = np.asarray(n_train, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(n > 0, n * (pfa ** (-1.0 / np.maximum(n, 1)) - 1.0), np.inf)


def os_alpha(n_train: int, k: int, pfa: float) -> float:
    """OS-CFAR multiplier of the ``k``-th smallest of ``n_train`` cells (Rohling)."""
    i = np.arange(k)

    def log_pfa(alpha):
        return float(np.sum(np.log(n_train - i) - np.log(n_train - i + alpha))) - math.log(pfa)

    hi = 1.0
    while log_pfa(hi) > 0:
        hi *= 2.0
    return float(scipy.optimize.brentq(log_pfa, 0.0, hi, xtol=1e-12, rtol=1e-12))


def ca_cfar(power, *, guard: int = 4, train: int = 16, pfa: float = 1e-4, stride: int = 1):
    """Cell-averaging CFAR. Returns ``(threshold, detections)``, both shaped like ``power``.

    ``power`` is the square-law profile ``|x|^2``; ``threshold`` is in the
    same (power) units; ``detections`` is ``power > threshold``.
    """
    p = _check_common(power, guard, train, pfa, stride, "ca_cfar")
    return _ca_core(p, guard, train, pfa, stride)


def _ca_core(p: np.ndarray, guard: int, train: int, pfa: float, stride: int):
    n = p.shape[-1]
    a = guard + 1
    span = a + stride * (train - 1)  # farthest training cell from the CUT
    # strided running sums: C[x] = p[x] + C[x - stride]; a run of `train` cells spaced `stride`
    # starting at x is C[x + stride (train - 1)] - C[x - stride]
    lead = span + stride
    length = lead + n + span
    length += (-length) % stride
    padded = np.zeros(p.shape[:-1] + (length,))
    padded[..., lead:lead + n] = p
    csum = np.cumsum(padded.reshape(p.shape[:-1] + (length // stride, stride)), axis=-2).reshape(padded.shape)
    centre = lead + np.arange(n)

    def run(start):  # sum of the train cells start, start + stride, ...
        return csum[..., start + stride * (train - 1)] - csum[..., start - stride]

    total = run(centre + a) + run(centre - span)
    count = _ca_count(n, guard, train, stride)
    factor = np.where(count > 0, pfa ** (-1.0 / np.maximum(count, 1.0)) - 1.0, np.inf)  # alpha / N
    thr = total * factor
    return thr, p > thr


_COUNT_CACHE: dict = {}


def _ca_count(n: int, guard: int, train: int, stride: int) -> np.ndarray:
    """Number of training cells that exist (inside the profile) for each CUT."""
    key = (n, guard, train, stride)
    if key not in _COUNT_CACHE:
        if len(_COUNT_CACHE) > 64:
            _COUNT_CACHE.clear()
        off = _offsets(guard, train, stride)
        i = np.arange(n)[:, None]
        _COUNT_CACHE[key] = ((i + off < n).sum(axis=1) + (i - off >= 0).sum(axis=1)).astype(float)
    return _COUNT_CACHE[key]


def os_cfar(power, *, guard: int = 4, train: int = 16, k: int | None = None, pfa: float = 1e-4, stride: int = 1):
    """Ordered-statistic CFAR. Returns ``(threshold, detections)``, both shaped like ``power``.

    ``k`` (1-based, ``1 <= k <= 2 * train``) selects the ``k``-th smallest of
    the ``2 * train`` training cells; default ``round(0.75 * 2 * train)``.
    """
    p = _check_common(power, guard, train, pfa, stride, "os_cfar")
    n = 2 * train
    if k is None:
        k = max(1, int(round(0.75 * n)))
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or not 1 <= k <= n:
        raise InputError("os_cfar", "k", f"expected an integer in [1, {n}] (2 * train), got {k!r}")
    ker = _kernel(guard, train, stride).astype(bool)
    # Always filter a 2-D (rows, n_bins) array: scipy >= 1.14's fast 1-D rank_filter path ignores the
    # holes of a footprint (guard cells and CUT), found here on scipy 1.17 -- the N-D path is correct.
    p2 = p.reshape(-1, p.shape[-1])
    kth = scipy.ndimage.rank_filter(p2, rank=int(k) - 1, footprint=ker[None, :], mode="mirror").reshape(p.shape)
    thr = _os_alpha_cached(n, int(k), float(pfa)) * kth
    return thr, p > thr


def os_threshold_at(power, cells, *, guard: int = 4, train: int = 16, k: int | None = None, pfa: float = 1e-4,
                    stride: int = 1) -> np.ndarray:
    """The :func:`os_cfar` threshold of a 1-D ``power`` at the cell indices ``cells`` only.

    Identical to ``os_cfar(power, ...)[0][cells]`` (same mirrored ends), at a
    cost proportional to ``len(cells)``.
    """
    p = _check_common(power, guard, train, pfa, stride, "os_threshold_at")
    if p.ndim != 1:
        raise InputError("os_threshold_at", "power", f"expected a 1-D profile, got shape {p.shape}")
    n2 = 2 * train
    if k is None:
        k = max(1, int(round(0.75 * n2)))
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or not 1 <= k <= n2:
        raise InputError("os_threshold_at", "k", f"expected an integer in [1, {n2}] (2 * train), got {k!r}")
    cells = np.asarray(cells, dtype=np.intp)
    if cells.size == 0:
        return np.zeros(0)
    off = _offsets(guard, train, stride)
    idx = cells[:, None] + np.concatenate([-off[::-1], off])[None, :]
    n = p.shape[0]
    if n > 1:  # scipy.ndimage 'mirror': reflect about the end samples (d c b | a b c d | c b a)
        period = 2 * (n - 1)
        idx = np.mod(idx, period)
        idx = np.where(idx >= n, period - idx, idx)
    else:
        idx = np.zeros_like(idx)
    kth = np.partition(p[idx], int(k) - 1, axis=1)[:, int(k) - 1]
    return _os_alpha_cached(n2, int(k), float(pfa)) * kth


_ALPHA_CACHE: dict = {}


def _os_alpha_cached(n: int, k: int, pfa: float) -> float:
    key = (n, k, pfa)
    if key not in _ALPHA_CACHE:
        if len(_ALPHA_CACHE) > 256:
            _ALPHA_CACHE.clear()
        _ALPHA_CACHE[key] = os_alpha(n, k, pfa)
    return _ALPHA_CACHE[key]


class CFARDetector:
    """Turns a range profile into a list of returns: CFAR, then one peak per target.

    Parameters
    ----------
    method : "ca" | "os"
    guard, train, stride : int
        Guard cells and training cells per side, training-cell spacing (bins).
    pfa : float
        Design false-alarm probability per cell.
    k : int or None
        OS-CFAR order (ignored by CA).
    min_range_m : float
        Detections nearer than this (m) are dropped (the transmit leakage zone).
    max_detections : int or None
        Keep only the strongest this many returns.
    sidelobe_db, sidelobe_extent_m : float or None
        Sidelobe blanking: a peak more than ``sidelobe_db`` (dB, amplitude)
        below a stronger peak within ``sidelobe_extent_m`` (m) is taken for
        that peak's range sidelobe and dropped. ``None`` (default) disables it.
        CA-CFAR rarely needs it (the strong peak raises the training mean);
        OS-CFAR does, as the order statistic ignores the single strong cell.

    :meth:`detect` keeps every cell that exceeds its CFAR threshold *and* is a
    local maximum of the profile (so two targets 0.3 m apart inside one
    above-threshold run give two returns), and refines each peak's range by
    fitting a parabola to the log-magnitude of the peak and its two
    neighbours (exact for a Gaussian-shaped main lobe; error well below a
    bin). The returned amplitude is the interpolated peak magnitude (linear,
    in the profile's units).
    """

    def __init__(self, method: str = "ca", guard: int = 4, train: int = 16, pfa: float = 1e-4, k: int | None = None,
                 stride: int = 1, min_range_m: float = 0.0, max_detections: int | None = None,
                 sidelobe_db: float | None = None, sidelobe_extent_m: float = 1.5):
        if method not in ("ca", "os"):
            raise InputError("CFARDetector", "method", f"expected 'ca' or 'os', got {method!r}")
        if not (isinstance(min_range_m, (int, float)) and math.isfinite(min_range_m) and min_range_m >= 0):
            raise InputError("CFARDetector", "min_range_m", f"expected a number >= 0 m, got {min_range_m!r}")
        if max_detections is not None and (not isinstance(max_detections, int) or max_detections < 1):
            raise InputError("CFARDetector", "max_detections", f"expected a positive integer or None, got {max_detections!r}")
        for name, val in (("sidelobe_db", sidelobe_db), ("sidelobe_extent_m", sidelobe_extent_m)):
            if val is not None and not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise InputError("CFARDetector", name, f"expected a number > 0 or None, got {val!r}")
        # validate the numeric CFAR parameters once, on a dummy profile
        _check_common(np.ones(1), guard, train, pfa, stride, "CFARDetector")
        self.method = method
        self.guard = guard
        self.train = train
        self.pfa = pfa
        self.k = k
        self.stride = stride
        self.min_range_m = float(min_range_m)
        self.max_detections = max_detections
        self.sidelobe_db = sidelobe_db
        self._checked_bins = None
        self.sidelobe_extent_m = sidelobe_extent_m

    def get_params(self) -> dict:
        return {"method": self.method, "guard": self.guard, "train": self.train, "pfa": self.pfa, "k": self.k,
                "stride": self.stride, "min_range_m": self.min_range_m, "max_detections": self.max_detections,
                "sidelobe_db": self.sidelobe_db, "sidelobe_extent_m": self.sidelobe_extent_m}

    def threshold(self, profile) -> np.ndarray:
        """The CFAR threshold as a *magnitude* (same units as ``profile``), for plots like Fig. 31."""
        power = np.square(np.asarray(profile, dtype=float))
        thr, _ = self._cfar(power)
        return np.sqrt(thr)

    def _cfar(self, power):
        if self.method == "ca":
            return ca_cfar(power, guard=self.guard, train=self.train, pfa=self.pfa, stride=self.stride)
        return os_cfar(power, guard=self.guard, train=self.train, k=self.k, pfa=self.pfa, stride=self.stride)

    def detect_arrays(self, range_bins_m, profile) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`detect` but returns ``(ranges_m, amplitudes)`` arrays, sorted by range."""
        mag = np.asarray(profile, dtype=float)
        bins = np.asarray(range_bins_m, dtype=float)
        if mag.ndim != 1 or bins.shape != mag.shape:
            raise InputError("CFARDetector.detect", "profile",
                             f"expected 1-D profile and range_bins_m of equal length, got shapes {mag.shape} and {bins.shape}")
        if mag.size < 3:
            raise InputError("CFARDetector.detect", "profile", f"expected at least 3 bins, got {mag.size}")
        if bins is not self._checked_bins:  # a radar passes the same bin array every scan: check it once
            if not np.all(np.isfinite(bins)) or np.any(np.diff(bins) <= 0):
                raise InputError("CFARDetector.detect", "range_bins_m", "expected finite, strictly increasing bin ranges (m)")
            self._checked_bins = bins
        if not (np.isfinite(mag.sum()) and mag.min() >= 0):
            raise InputError("CFARDetector.detect", "profile", "expected finite magnitudes >= 0")
        power = mag * mag
        local_max = (mag[1:-1] >= mag[:-2]) & (mag[1:-1] > mag[2:])
        if self.method == "ca":
            _, hit = _ca_core(power, self.guard, self.train, self.pfa, self.stride)
            idx = np.flatnonzero(hit[1:-1] & local_max) + 1
        else:  # OS threshold evaluated only where a detection is possible (local maxima): same result, faster
            idx = np.flatnonzero(local_max) + 1
            thr = os_threshold_at(power, idx, guard=self.guard, train=self.train, k=self.k, pfa=self.pfa,
                                  stride=self.stride)
            idx = idx[power[idx] > thr]
        if idx.size == 0:
            return np.zeros(0), np.zeros(0)
        # parabolic interpolation of log-magnitude around each peak
        eps = 1e-300
        ym, y0, yp = (np.log(mag[idx - 1] + eps), np.log(mag[idx] + eps), np.log(mag[idx + 1] + eps))
        den = ym - 2.0 * y0 + yp
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where(den < 0, 0.5 * (ym - yp) / den, 0.0)
        delta = np.clip(delta, -0.5, 0.5)
        step = np.where(delta >= 0, bins[np.minimum(idx + 1, bins.size - 1)] - bins[idx], bins[idx] - bins[idx - 1])
        ranges = bins[idx] + delta * step
        amps = np.exp(y0 - 0.25 * (ym - yp) * delta)
        keep = ranges >= self.min_range_m
        ranges, amps = ranges[keep], amps[keep]
        if self.sidelobe_db is not None and ranges.size > 1:
            ratio = 10.0 ** (-self.sidelobe_db / 20.0)
            near = np.abs(ranges[:, None] - ranges[None, :]) <= self.sidelobe_extent_m
            dominated = near & (amps[:, None] < ratio * amps[None, :])
            keep = ~dominated.any(axis=1)
            ranges, amps = ranges[keep], amps[keep]
        if self.max_detections is not None and ranges.size > self.max_detections:
            top = np.sort(np.argsort(-amps, kind="stable")[: self.max_detections])
            ranges, amps = ranges[top], amps[top]
        return ranges, amps

    def detect(self, range_bins_m, profile) -> tuple[RadarDetection, ...]:
        """One :class:`sensors.RadarDetection` per detected target, sorted by range."""
        ranges, amps = self.detect_arrays(range_bins_m, profile)
        return tuple(RadarDetection(float(r), float(a)) for r, a in zip(ranges.tolist(), amps.tolist()))
