"""Two-step gating and appearance scoring of the x-z tracker's candidates (section 3.3.2-3.3.3).

:class:`TargetModel` is the reference appearance: the rg-chromaticity colour
histogram and the 50-bin depth histogram (Fig. 18c) of the target's own
pixels, and a :class:`~algorithms.tracking.xz.appearance.PartModel` of its
parts, blended towards new views while it is unoccluded.

:class:`Gate` scores candidates: step 1 keeps those near the prediction in the
x-z plane whose size fits a person at their depth; step 2 compares their
appearance with the reference -- whole histograms, or, for a blob much smaller
than a person with evidence of occlusion, the visible parts of a full-size box
aligned to the blob's left or right edge (part-based template matching). Each
survivor gets ``ll_app``, the appearance factor of Eq. 26.
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.likelihoods import bhattacharyya_distance
from algorithms.tracking.xz.appearance import PartModel, depth_hist, masked_hist
from algorithms.tracking.xz.candidates import Candidate
from algorithms.tracking.xz.geometry import ImageGrid
from algorithms.tracking.xz.params import XZTrackerParams
from algorithms.tracking.xz.size import TargetSize

MIN_REF_FILL = 0.05
"""Smallest share of its box the target's pixels are taken to fill (a box drawn far too large)."""
MIN_VALID_STRIP = 0.1
"""Share of valid depth pixels a side strip needs to say anything about what is beside a blob."""


class TargetModel:
    """The target's reference histograms, parts and fill (share of its box its own pixels cover)."""

    def __init__(self, params: XZTrackerParams):
        self.p = params
        self.n_color_bins = params.color_bins * params.color_bins

    def describe(self, D, C, box, z):
        """``(colour histogram, depth histogram, own-pixel mask)`` of half box ``box`` whose target is at depth
        ``z`` (m): its pixels within ``band_m`` of ``z``."""
        x0, y0, x1, y1 = box
        pd = D[y0:y1, x0:x1]
        m = np.abs(pd - z) < self.p.band_m
        return masked_hist(C[y0:y1, x0:x1], m, self.n_color_bins), depth_hist(
            pd[m], z, self.p.depth_hist_half_range_m, self.p.depth_bins), m

    def fit(self, D, C, box, z) -> "TargetModel":
        """The reference from the target in half box ``box`` at depth ``z`` (m)."""
        x0, y0, x1, y1 = box
        self.color, self.depth, m = self.describe(D, C, box, z)
        self.parts = PartModel(self.p.part_rows, self.p.part_cols, self.n_color_bins).fit(C[y0:y1, x0:x1], m)
        self.fill = max(float(m.mean()), MIN_REF_FILL)
        return self

    def update(self, D, C, box, z, rate: float) -> None:
        """Blend the reference towards the target's view in half box ``box`` at depth ``z`` (m)."""
        ch, dh, m = self.describe(D, C, box, z)
        self.color = (1 - rate) * self.color + rate * ch
        self.depth = (1 - rate) * self.depth + rate * dh
        self.parts.update(C[box[1]:box[3], box[0]:box[2]], m, rate)


class Gate:
    """Two-step gating of candidates against the prediction and the :class:`TargetModel`."""

    def __init__(self, params: XZTrackerParams, grid: ImageGrid, size: TargetSize, model: TargetModel):
        self.p, self.grid, self.size, self.model = params, grid, size, model

    def score(self, D, C, cands, xp, zp, occluded: bool, gate: float) -> list[Candidate]:
        """The candidates passing both steps for prediction ``(xp, zp)`` (m) and x-z gate ``gate`` (m), each with
        its ``ll_app``; ``occluded``: the target is known to be (partly) hidden."""
        out = []
        for c in cands:
            scored = self._score_one(D, C, c, xp, zp, occluded, gate)
            if scored is not None:
                out.append(scored)
        return out

    def _score_one(self, D, C, c: Candidate, xp, zp, occluded, gate) -> Candidate | None:
        p, s = self.p, self.grid.s
        # step 1: position and size
        if np.hypot(c.x - xp, c.z - zp) > gate:
            return None
        h_e, w_e = self.size.at(c.z)
        bw, bh = (c.box[2] - c.box[0]) * s, (c.box[3] - c.box[1]) * s
        area_ratio = c.n_px * s * s / max(self.model.fill * h_e * w_e, 1.0)
        if area_ratio > p.gate_size_max or bh > p.gate_size_max * h_e:
            return None
        # a blob much smaller than a person counts as a visible *part* only with evidence of occlusion
        # (Eq. 21 fired, or nearer pixels / the image border right beside it)
        small = (bw < p.part_width_ratio * w_e or area_ratio < p.part_area_ratio) and (
            occluded or self.hidden_side(D, c) is not None)
        if area_ratio < p.gate_size_min and not occluded:
            return None
        # step 2: appearance
        if small:
            return self._score_part(D, C, c, xp, zp)
        ch, dh, _ = self.model.describe(D, C, c.box, c.z)
        d_col = float(bhattacharyya_distance(ch, self.model.color))
        d_dep = float(bhattacharyya_distance(dh, self.model.depth))
        if d_col > p.color_gate or d_dep > p.depth_gate:
            return None
        c.ll_app = self._ll(d_col, d_dep)
        return c

    def _ll(self, d_col, d_dep) -> float:
        return -d_col ** 2 / (2 * self.p.sigma_color ** 2) - d_dep ** 2 / (2 * self.p.sigma_depth ** 2)

    def _score_part(self, D, C, c: Candidate, xp, zp) -> Candidate | None:
        """Part-based template matching against the pre-occlusion model, for both alignments (the visible
        part is the left or the right part of the person); among those that match, the one nearest the
        prediction (a person's parts are often left-right symmetric) on the side away from the hidden one."""
        p, s = self.p, self.grid.s
        up = self.grid.u_of(xp, zp) / s
        best = None
        hidden = self.hidden_side(D, c)
        for side, hb in zip(("left", "right"), self.amodal_half(c, ("left", "right"))):
            b = self.grid.clip_half(hb * s)
            if b is None:
                continue
            pd = D[b[1]:b[3], b[0]:b[2]]
            m = np.abs(pd - c.z) < p.band_m
            rho, nvis = self.model.parts.match(C[b[1]:b[3], b[0]:b[2]], m, p.part_min_visible)
            if nvis == 0 or rho < p.part_match_thresh:
                continue
            dist = abs(0.5 * (hb[0] + hb[2]) - up)
            if hidden is not None:   # align the full box away from the hidden side
                dist += 0.0 if (hidden == "left") == (side == "right") else 1e6
            if best is None or dist < best[3]:
                best = (rho, nvis, b, dist)
        if best is None:
            return None
        rho, nvis, b, _ = best
        uc = 0.5 * (b[0] + b[2])
        c = Candidate(c.box, c.z, float(self.grid.x_of(uc, c.z)), c.n_px, partial=True)
        d_col = np.sqrt(max(0.0, 1 - rho))
        _, dh, _ = self.model.describe(D, C, c.box, c.z)
        d_dep = float(bhattacharyya_distance(dh, self.model.depth))
        c.ll_app = self._ll(d_col, d_dep)
        return c

    def hidden_side(self, D, c: Candidate) -> str | None:
        """Which side of a partly visible blob is hidden: ``"left"``, ``"right"`` or None, from the share of
        nearer pixels (or the image border) in thin strips beside it."""
        x0, y0, x1, y1 = c.box
        k = self.p.side_strip_px
        fr = []
        for a, b in ((x0 - k, x0), (x1, x1 + k)):
            if a < 0 or b > D.shape[1]:
                fr.append(1.0)      # the image border hides it
                continue
            strip = D[y0:y1, max(a, 0):b]
            valid = strip > 0
            nv = int(valid.sum())
            # share of the *valid* pixels beside the blob that are nearer (edge pixels are often invalid)
            near = float((valid & (strip < c.z - self.p.occ_margin_m)).sum())
            fr.append(near / nv if nv >= MIN_VALID_STRIP * strip.size else 0.0)
        if fr[0] > fr[1] + self.p.hidden_side_margin:
            return "left"
        if fr[1] > fr[0] + self.p.hidden_side_margin:
            return "right"
        return None

    def amodal_half(self, c: Candidate, sides) -> list[np.ndarray]:
        """Full-size hypotheses (half-resolution float boxes) for a partly visible blob, aligned to its left
        edge (``"left"``: the visible part is the person's left part) or its right edge."""
        s = self.grid.s
        _, w_e = self.size.at(c.z)
        bf = self.size.box_from_xz(c.x, c.z)
        vy0, vy1 = bf[1] / s, bf[3] / s
        w2 = w_e / s
        boxes = []
        for side in sides:
            x0 = c.box[0] if side == "left" else c.box[2] - w2
            boxes.append(np.array([x0, vy0, x0 + w2, vy1]))
        return boxes
