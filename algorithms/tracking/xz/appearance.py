"""Appearance and size models of the §3 x-z tracker.

* :class:`SizeByDepth` -- the lookup table "average human image size at each
  depth" (§3.3.2) with interpolation inside the table and a pinhole
  (``size ~ a / z + b``) extrapolation outside it;
* normalised colour histograms (rg chromaticity, so a global dimming of the
  light leaves them unchanged) and 50-bin normalised depth histograms
  (Fig. 18c), compared by the Bhattacharyya distance ``sqrt(1 - rho)``
  (:func:`algorithms.filters.likelihoods.bhattacharyya_distance`);
* :class:`PartModel` -- the part-based template (a grid of parts over the
  target's box, one colour histogram per part) used to associate partly
  visible targets with the model learnt before occlusion (§3.3.3).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraIntrinsics
from sensors.validation import dumps_strict


class SizeByDepth:
    """Image height and width (px) of an average person as a function of depth ``z`` (m).

    ``fit(depths_m, heights_px, widths_px)`` averages the samples in
    ``bin_m``-wide depth bins into a table; ``predict(z)`` interpolates the
    table linearly and, outside its depth range, extrapolates with the
    least-squares pinhole law ``s(z) = a / z + b`` anchored at the table's end
    (so the curve is continuous). ``from_pinhole`` builds the table from a
    pinhole camera and an average person's metric size instead of data.
    """

    def __init__(self, bin_m: float = 0.25):
        self.bin_m = float(bin_m)
        self.depths_m_: np.ndarray | None = None
        self.heights_px_: np.ndarray | None = None
        self.widths_px_: np.ndarray | None = None
        self.coef_h_: np.ndarray | None = None
        self.coef_w_: np.ndarray | None = None

    def fit(self, depths_m, heights_px, widths_px) -> "SizeByDepth":
        z = np.asarray(depths_m, dtype=float).ravel()
        h = np.asarray(heights_px, dtype=float).ravel()
        w = np.asarray(widths_px, dtype=float).ravel()
        if not (z.size == h.size == w.size) or z.size < 2:
            raise ValueError("depths, heights and widths need the same length >= 2")
        ok = np.isfinite(z) & np.isfinite(h) & np.isfinite(w) & (z > 0)
        z, h, w = z[ok], h[ok], w[ok]
        b = np.floor(z / self.bin_m).astype(np.int64)
        keys, inv, cnt = np.unique(b, return_inverse=True, return_counts=True)
        self.depths_m_ = np.bincount(inv, z) / cnt
        self.heights_px_ = np.bincount(inv, h) / cnt
        self.widths_px_ = np.bincount(inv, w) / cnt
        A = np.column_stack([1.0 / z, np.ones_like(z)])
        if len(keys) >= 2:
            self.coef_h_ = np.linalg.lstsq(A, h, rcond=None)[0]
            self.coef_w_ = np.linalg.lstsq(A, w, rcond=None)[0]
        else:  # one depth bin: pure 1/z law through it
            self.coef_h_ = np.array([float(np.mean(h * z)), 0.0])
            self.coef_w_ = np.array([float(np.mean(w * z)), 0.0])
        return self

    @classmethod
    def from_pinhole(cls, intrinsics: CameraIntrinsics, height_m: float = 1.70, width_m: float = 0.50,
                     depths_m=None) -> "SizeByDepth":
        """The table of an average person (``height_m`` x ``width_m``, m) seen by a pinhole camera."""
        z = np.arange(0.5, 4.76, 0.25) if depths_m is None else np.asarray(depths_m, dtype=float)
        return cls().fit(z, intrinsics.fy * height_m / z, intrinsics.fx * width_m / z)

    def _one(self, z, table, coef):
        z = np.asarray(z, dtype=float)
        zt = self.depths_m_
        inside = np.interp(z, zt, table)
        model = lambda q: coef[0] / q + coef[1]
        lo = table[0] * model(z) / model(zt[0])
        hi = table[-1] * model(z) / model(zt[-1])
        out = np.where(z < zt[0], lo, np.where(z > zt[-1], hi, inside))
        return np.maximum(out, 1.0)

    def predict(self, z_m):
        """``(height_px, width_px)`` at depth(s) ``z_m`` (m)."""
        if self.depths_m_ is None:
            raise RuntimeError("fit() first")
        return self._one(z_m, self.heights_px_, self.coef_h_), self._one(z_m, self.widths_px_, self.coef_w_)

    # persistence (JSON, never pickle) -------------------------------------------
    def to_dict(self) -> dict:
        return {"bin_m": self.bin_m, "depths_m": self.depths_m_.tolist(), "heights_px": self.heights_px_.tolist(),
                "widths_px": self.widths_px_.tolist(), "coef_h": self.coef_h_.tolist(), "coef_w": self.coef_w_.tolist()}

    @classmethod
    def from_dict(cls, d: dict, where: str = "size model") -> "SizeByDepth":
        try:
            m = cls(float(d["bin_m"]))
            m.depths_m_ = np.asarray(d["depths_m"], float)
            m.heights_px_ = np.asarray(d["heights_px"], float)
            m.widths_px_ = np.asarray(d["widths_px"], float)
            m.coef_h_ = np.asarray(d["coef_h"], float)
            m.coef_w_ = np.asarray(d["coef_w"], float)
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(where, str(e), "expected bin_m, depths_m, heights_px, widths_px, coef_h, coef_w") from None
        if not (m.depths_m_.size == m.heights_px_.size == m.widths_px_.size >= 1):
            raise InputError(where, "depths_m", "table columns must have the same non-zero length")
        return m

    def save(self, path) -> None:
        Path(path).write_text(dumps_strict(self.to_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path) -> "SizeByDepth":
        try:
            d = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise InputError(str(path), "", f"readable JSON size model expected ({e})") from None
        return cls.from_dict(d, str(path))


# --- histograms -------------------------------------------------------------------

def chroma_bins(color: np.ndarray, bins: int = 8, min_intensity: float = 40.0) -> np.ndarray:
    """Per-pixel rg-chromaticity bin index (``-1`` for pixels too dark to have a colour).

    ``color`` ``(..., 3)`` uint8 RGB; the index is ``r_bin * bins + g_bin`` with
    ``r = R / (R + G + B)``, ``g = G / (R + G + B)``.
    """
    c = np.asarray(color, dtype=np.float32)
    # the channel sum written out: numpy's reduction over a length-3 axis is several times slower (same sum,
    # same order of additions)
    s = c[..., 0] + c[..., 1] + c[..., 2]
    safe = np.maximum(s, 1.0)
    r = np.minimum((c[..., 0] / safe * bins).astype(np.int32), bins - 1)
    g = np.minimum((c[..., 1] / safe * bins).astype(np.int32), bins - 1)
    idx = r * bins + g
    return np.where(s >= min_intensity, idx, -1)


def masked_hist(bin_idx: np.ndarray, mask: np.ndarray, n_bins: int) -> np.ndarray:
    """Normalised histogram of ``bin_idx[mask]`` (entries ``< 0`` ignored); uniform if empty."""
    b = bin_idx[mask]
    b = b[b >= 0]
    if b.size == 0:
        return np.full(n_bins, 1.0 / n_bins)
    h = np.bincount(b, minlength=n_bins).astype(float)
    return h / h.sum()


def depth_hist(depths: np.ndarray, centre_m: float, half_range_m: float = 0.5, bins: int = 50) -> np.ndarray:
    """Normalised ``bins``-bin histogram of the depths (m) within ``centre_m +- half_range_m``."""
    d = np.asarray(depths, dtype=np.float32).ravel()
    d = d[(d > 0) & (np.abs(d - centre_m) < half_range_m)]
    if d.size == 0:
        return np.full(bins, 1.0 / bins)
    h = np.bincount(((d - (centre_m - half_range_m)) / (2 * half_range_m) * bins).astype(np.int64).clip(0, bins - 1),
                    minlength=bins).astype(float)
    return h / h.sum()


class PartModel:
    """A ``rows x cols`` grid of parts over the target box, a colour histogram and a pixel count per part."""

    def __init__(self, rows: int = 3, cols: int = 2, n_bins: int = 64):
        self.rows, self.cols, self.n_bins = int(rows), int(cols), int(n_bins)
        self.hists_: np.ndarray | None = None      # (P, B)
        self.counts_: np.ndarray | None = None     # (P,) target pixels per part, per unit box area

    def part_labels(self, h: int, w: int) -> np.ndarray:
        """``(h, w)`` int map of part index for a box of ``h x w`` pixels."""
        r = np.minimum((np.arange(h) * self.rows) // max(h, 1), self.rows - 1)
        c = np.minimum((np.arange(w) * self.cols) // max(w, 1), self.cols - 1)
        return r[:, None] * self.cols + c[None, :]

    def describe(self, bin_idx: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-part histograms ``(P, B)`` and target-pixel fractions ``(P,)`` of one box (arrays cropped to it)."""
        h, w = mask.shape
        P, B = self.rows * self.cols, self.n_bins
        lab = self.part_labels(h, w)
        ok = mask & (bin_idx >= 0)
        flat = (lab * B + np.where(ok, bin_idx, 0))[ok]
        hist = np.bincount(flat, minlength=P * B).astype(float).reshape(P, B)
        tot = hist.sum(axis=1, keepdims=True)
        hist = np.where(tot > 0, hist / np.maximum(tot, 1), 1.0 / B)
        area = np.bincount(lab.ravel(), minlength=P).astype(float)
        frac = np.bincount(lab[mask], minlength=P) / np.maximum(area, 1)
        return hist, frac

    def fit(self, bin_idx, mask) -> "PartModel":
        self.hists_, self.counts_ = self.describe(bin_idx, mask)
        return self

    def update(self, bin_idx, mask, rate: float) -> None:
        h, c = self.describe(bin_idx, mask)
        self.hists_ = (1 - rate) * self.hists_ + rate * h
        self.counts_ = (1 - rate) * self.counts_ + rate * c

    def match(self, bin_idx, mask, min_visible: float = 0.3) -> tuple[float, int]:
        """Mean Bhattacharyya coefficient over the parts that are visible (``>= min_visible`` of the
        reference pixel fraction), and how many parts were visible."""
        h, c = self.describe(bin_idx, mask)
        vis = c >= min_visible * np.maximum(self.counts_, 1e-6)
        vis &= self.counts_ > 0.05
        if not vis.any():
            return 0.0, 0
        rho = np.sum(np.sqrt(h[vis] * self.hists_[vis]), axis=1)
        return float(rho.mean()), int(vis.sum())
