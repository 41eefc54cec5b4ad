"""Candidate extraction of the x-z tracker: connected components of depth slices (section 3.3.2).

The depth image is cut into slices ``slice_width_m`` deep; each slice mask is
dilated by ``close_px`` (invalid edge pixels and thin limbs would cut a person
into pieces) and labelled (``cv2.connectedComponentsWithStats``); components
large enough for a person at that depth become candidates (:class:`Candidate`);
the same blob seen in two overlapping slices counts once. A blob wider than
``split_ratio`` person widths (two people side by side, a person merged with
an occluder) is split into person-wide hypotheses. Half-resolution boxes, see
:mod:`algorithms.tracking.xz.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from algorithms.tracking.xz.geometry import ImageGrid, iou, mode_depth
from algorithms.tracking.xz.params import XZTrackerParams
from algorithms.tracking.xz.size import TargetSize

MIN_SIZE_DEPTH_M = 0.5
"""Depth (m) below which a slice is sized as if it were at this depth (nothing nearer is a whole person)."""


@dataclass
class Candidate:
    """One observation hypothesis: ``box`` half-resolution ``(x0, y0, x1, y1)`` (exclusive ends), mean depth
    ``z`` (m), lateral position ``x`` (m), ``n_px`` its pixels; after scoring ``ll_app`` its appearance
    log-likelihood and ``partial`` whether it was matched as a visible part of the target."""

    box: np.ndarray
    z: float
    x: float
    n_px: int
    ll_app: float = 0.0
    partial: bool = False


class SliceExtractor:
    """Candidates of the depth slices; ``ref_fill`` is the share of the target's box its own pixels fill."""

    def __init__(self, params: XZTrackerParams, grid: ImageGrid, size: TargetSize, ref_fill: float):
        self.p, self.grid, self.size, self.ref_fill = params, grid, size, ref_fill
        kw, kh = params.close_px
        self.kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * kw + 1, 2 * kh + 1)) if kw or kh else None
        self.kpad = (kw, kh)

    def extract(self, D, z_lo, z_hi, step, roi=None) -> list[Candidate]:
        """Connected components of the slices centred from ``z_lo`` to ``z_hi`` every ``step`` (m), within the
        half-resolution column range ``roi`` (default: the whole image); deduplicated."""
        p = self.p
        c_off = 0
        if roi is not None:
            c_off = roi[0]
            D = D[:, roi[0]:roi[1]]
        cols = self.grid.cols[:, c_off:c_off + D.shape[1]]
        cands = []
        centres = np.arange(z_lo, z_hi + 1e-6, step)
        centres = centres[(centres > p.min_depth_m - p.slice_width_m / 2) & (centres < p.max_depth_m)]
        for c in centres:
            cands += self._slice(D, cols, c, c_off)
        return self.dedup(cands)

    def _slice(self, D, cols, c, c_off) -> list[Candidate]:
        """The large enough components of the slice centred on depth ``c`` (m) of ``D`` (``c_off`` its first
        column in the image)."""
        p, s = self.p, self.grid.s
        lo, hi = c - p.slice_width_m / 2, c + p.slice_width_m / 2
        mask = ((D > max(lo, 1e-3)) & (D < hi)).astype(np.uint8)
        # close the gaps that invalid edge pixels and thin limbs leave (neck, legs) before labelling
        grown = cv2.dilate(mask, self.kernel) if self.kernel is not None else mask
        n, lab, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
        if n <= 1:
            return []
        h_e, w_e = self.size.at(max(c, MIN_SIZE_DEPTH_M))
        min_area = p.min_blob_fraction * self.ref_fill * h_e * w_e / (s * s)
        on = mask.astype(bool)
        lab_on = lab[on]
        area = np.bincount(lab_on, minlength=n).astype(float)
        keep = np.nonzero(area[1:] >= min_area)[0] + 1
        if keep.size == 0:
            return []
        zsum = np.bincount(lab_on, weights=D[on], minlength=n)
        usum = np.bincount(lab_on, weights=cols[on], minlength=n)
        kx, ky = self.kpad
        out = []
        for j in keep:
            x, y, w, h = stats[j, :4]
            # the component's box without the dilation's margin
            box = np.array([min(x + kx, D.shape[1] - 1), min(y + ky, D.shape[0] - 1),
                            max(x + w - kx, x + kx + 1), max(y + h - ky, y + ky + 1)])
            box[[0, 2]] += c_off
            z = zsum[j] / area[j]
            out.append(Candidate(box, float(z), float(self.grid.x_of(usum[j] / area[j], z)), int(area[j])))
        return out

    def dedup(self, cands: list[Candidate]) -> list[Candidate]:
        """Largest first; a candidate near an earlier one in depth and box is dropped."""
        cands.sort(key=lambda c: -c.n_px)
        out = []
        for c in cands:
            if any(abs(c.z - o.z) < self.p.dedup_depth_m and iou(c.box, o.box) > self.p.dedup_iou for o in out):
                continue
            out.append(c)
        return out

    def split(self, D, c: Candidate) -> list[Candidate]:
        """Split a blob wider than ``split_ratio`` person widths into person-wide hypotheses."""
        p, s = self.p, self.grid.s
        _, w_e = self.size.at(c.z)
        w_e /= s
        bw = c.box[2] - c.box[0]
        if bw <= p.split_ratio * w_e:
            return [c]
        out = []
        n = int(np.ceil((bw - w_e) / (w_e / 2))) + 1
        for k in range(n):
            x0 = int(round(c.box[0] + min(k * w_e / 2, bw - w_e)))
            box = np.array([x0, c.box[1], int(round(x0 + w_e)), c.box[3]])
            pd = D[box[1]:box[3], box[0]:box[2]]
            m = np.abs(pd - c.z) < p.band_m
            if m.sum() < p.split_min_fill * c.n_px / n:
                continue
            zm = mode_depth(pd[m])                   # a merged blob may hold two depths: take the mode's
            m = np.abs(pd - zm) < p.band_m
            npx = int(m.sum())
            if npx < p.split_min_fill * c.n_px / n:
                continue
            z = float(pd[m].mean())
            cols = np.nonzero(m.any(axis=0))[0]
            uc = box[0] + 0.5 * (cols.min() + cols.max() + 1)
            out.append(Candidate(box, z, float(self.grid.x_of(uc, z)), npx))
        return out or [c]

    def plausible(self, c: Candidate, xp, zp, gate) -> bool:
        """Cheap pre-gate on a whole blob: depth within ``gate`` (m) of the prediction ``(xp, zp)`` (m), lateral
        extent reaching the gate, not much taller (nor much shorter) than a person."""
        if abs(c.z - zp) > gate:
            return False
        h_e, _ = self.size.at(c.z)
        bh = (c.box[3] - c.box[1]) * self.grid.s
        if bh > self.p.gate_size_max * h_e or bh < self.p.min_height_ratio * h_e:
            return False
        xl, xr = self.grid.x_of(c.box[0], c.z), self.grid.x_of(c.box[2], c.z)
        return xl - gate <= xp <= xr + gate
