"""The §3 occlusion-handling tracker in the horizontal-depth (x-z) frame.

State ``[X, Xdot, Z, Zdot]``: ``X`` lateral and ``Z`` depth of the target in
the camera optical frame (m), velocities in m/s, propagated by Eqs. 22-25 on
the project's one :class:`~algorithms.filters.particle_filter.ParticleFilter`.

One frame (numbers refer to the dissertation):

1. ground plane removed (RANSAC, §3.3.2; fitted on the first frame, the
   camera is static), images downsampled by ``downsample``;
2. particles propagated (Eqs. 22-25); predicted depth ``z_p``;
3. occluder tracks (small particle filters on the same core) updated from
   their own depth slices;
4. occlusion check (Eq. 21): ratio of the non-zero pixels of the target's
   predicted box that lie nearer than ``z_p - occ_margin_m``; above
   ``thresh_occ`` the target is (partly) occluded and an occluder track is
   started on the nearer blob;
5. candidates extracted in depth slices ``z_p + [slice_min_m, slice_max_m]``
   every ``slice_step_m`` (connected components, ``cv2.connectedComponentsWithStats``);
   blobs wider than ``split_ratio`` times the size-by-depth width split into
   hypotheses of that width; blobs owned by an occluder track dropped;
6. gating, step 1: x-z distance to the prediction and size against the
   size-by-depth table; step 2: Bhattacharyya distance of colour and 50-bin
   depth histograms to the reference model -- or, while occluded, part-based
   template matching of the visible parts against the pre-occlusion model;
7. every particle votes for the observation maximising Eq. 26; the majority
   observation re-weights the particles; residual resampling; posterior mean;
8. reference model updated (``model_update_rate``) only while unoccluded; when
   fully occluded nothing is output (status ``"occluded"``), the particles are
   kept behind the occluders (their image span is the prior of the target);
   after ``frame_thresh`` frames the target is ``"lost"`` and searched for in
   the whole depth range by appearance.

Patch size by depth: :class:`~algorithms.tracking.xz.appearance.SizeByDepth` built from
the pinhole model of an average person (1.70 m x 0.50 m; not learnt from the
scenarios' ground truth), rescaled to the target's own box at initialisation
and then by a running mean of its unoccluded patches (``size_update_rate``);
``size_model=`` takes a table learnt with ``SizeByDepth.fit`` instead.

Additions beyond the text of §3, each a parameter: colours are grey-world
normalised before the rg-chromaticity histograms (``gray_world``: a sudden
change of the light's intensity or tint leaves them unchanged); slice masks
are dilated by ``close_px`` before labelling (invalid edge pixels and thin
limbs would cut a person into pieces); when the chosen observation lies far
from every particle a ``reseed_fraction`` of them is re-drawn around it
(sensor resetting); on entering full occlusion the particles' velocities are
set to the target's velocity fitted over the last ``velocity_window``
unoccluded frames, and the velocity noise is scaled by
``occluded_noise_scale`` while it stays hidden.

Output box: the depth-segmented patch while the target is unoccluded; its
visible part (the target-depth pixels inside its predicted box, what the
Princeton benchmark annotates) while partly occluded; None while fully
occluded or lost. ``xz_m`` is the posterior mean, with ``depth_offset_m``
(half a body's thickness) added to the depth of the visible surface so that
it refers to the body's vertical axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from algorithms.geometry.ground_plane import GroundPlaneRemover
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.filters.resampling import log_normalise
from algorithms.tracking.xz.appearance import (PartModel, SizeByDepth, bhattacharyya_distance, chroma_bins, depth_hist,
                                  masked_hist)
from sensors.records import RGBDFrame


@dataclass
class TrackState:
    """One tracker output: ``box_xyxy`` (px, full resolution) or None when the target is not visible;
    ``xz_m`` its camera-frame (x, z) in m or None; ``status`` ``"tracking"``, ``"occluded"`` or ``"lost"``;
    ``occluder_boxes`` the boxes (px) of the occluder tracks."""

    box_xyxy: tuple | None
    xz_m: tuple | None
    status: str
    occluder_boxes: list = field(default_factory=list)


class XZMotion:
    """Eqs. 22-25: positions advance with the previous velocity; speed magnitudes get N(0, sigma^2) (m/s)
    per step, signs kept; plus an optional small position jitter ``sigma_pos_m`` (m)."""

    def __init__(self, sigma_vx: float = 0.15, sigma_vz: float = 0.15, sigma_pos_m: float = 0.01,
                 max_speed_mps: float = 2.5):
        self.sigma_vx, self.sigma_vz, self.sigma_pos_m, self.max_speed = sigma_vx, sigma_vz, sigma_pos_m, max_speed_mps

    def propagate(self, p, dt, rng):
        n = p.shape[0]
        p[:, 0] += p[:, 1] * dt
        p[:, 2] += p[:, 3] * dt
        if self.sigma_pos_m > 0:
            p[:, (0, 2)] += self.sigma_pos_m * rng.standard_normal((n, 2))
        for col, s in ((1, self.sigma_vx), (3, self.sigma_vz)):
            sign = np.where(p[:, col] < 0, -1.0, 1.0)
            p[:, col] = sign * (np.abs(p[:, col]) + s * rng.standard_normal(n))
            np.clip(p[:, col], -self.max_speed, self.max_speed, out=p[:, col])
        return p


class XZPositionLikelihood:
    """The particle-dependent factor of Eq. 26: ``exp(-d_Euc^2 / 2 sigma_3^2)`` in the x-z plane (m)."""

    def __init__(self, sigma_m: float = 0.12):
        self.sigma_m = sigma_m

    def log_likelihood(self, particles, observation):
        dx = particles[:, 0] - observation[0]
        dz = particles[:, 2] - observation[1]
        return -(dx * dx + dz * dz) / (2 * self.sigma_m ** 2)


@dataclass
class _Cand:
    box: np.ndarray          # (4,) half-res x0, y0, x1, y1 (exclusive)
    z: float                 # mean depth (m)
    x: float                 # lateral (m)
    n_px: int
    ll_app: float = 0.0
    partial: bool = False


class _OccluderTrack:
    def __init__(self, x, z, box, rng, n_particles):
        self.pf = ParticleFilter(XZMotion(0.2, 0.2, 0.02), XZPositionLikelihood(0.15), n_particles=n_particles,
                                 resampler="residual", ess_threshold=1.0, rng=rng)
        self.pf.initialize_gaussian([x, 0.0, z, 0.0], [0.05, 0.3, 0.05, 0.3])
        self.box = np.asarray(box, float)
        self.missed = 0
        self.idle = 0

    @property
    def xz(self):
        e = self.pf.estimate()
        return float(e[0]), float(e[2])


def _mode_depth(vals, bin_m: float = 0.05) -> float:
    """Mode of depth values (m) on ``bin_m`` bins, refined by the mean within one bin of it."""
    v = np.asarray(vals, dtype=np.float32)
    lo = float(v.min())
    idx = ((v - lo) / bin_m).astype(np.int64)
    k = int(np.argmax(np.bincount(idx)))
    sel = np.abs(idx - k) <= 1
    return float(v[sel].mean())


class XZTracker:
    """The §3 x-z particle-filter tracker with occlusion handling. Every threshold is a parameter.

    Units: metres, seconds, pixels of the full-resolution image for boxes.
    """

    def __init__(self, *, n_particles: int = 300, sigma_vx: float = 0.05, sigma_vz: float = 0.05,
                 init_speed_std_mps: float = 0.5, reseed_fraction: float = 0.3,
                 sigma_pos_m: float = 0.01, max_speed_mps: float = 2.5,
                 slice_min_m: float = -1.0, slice_max_m: float = 2.0, slice_step_m: float = 0.25,
                 slice_width_m: float = 0.5, min_depth_m: float = 0.4, max_depth_m: float = 4.6,
                 downsample: int = 2, ground_threshold_m: float = 0.05, ground_iterations: int = 200,
                 band_m: float = 0.3, min_blob_fraction: float = 0.06,
                 gate_xz_m: float = 0.6, gate_growth_mps: float = 1.0, gate_size_min: float = 0.25,
                 gate_size_max: float = 2.5, split_ratio: float = 1.4,
                 color_gate: float = 0.6, depth_gate: float = 0.8,
                 sigma_color: float = 0.2, sigma_depth: float = 0.35, sigma_xz_m: float = 0.12,
                 occ_margin_m: float = 0.3, thresh_occ: float = 0.1, full_visible_fraction: float = 0.15,
                 part_rows: int = 3, part_cols: int = 2, part_match_thresh: float = 0.75,
                 part_min_visible: float = 0.3, part_width_ratio: float = 0.6, part_area_ratio: float = 0.5,
                 close_px: tuple = (1, 3), side_strip_px: int = 8,
                 model_update_rate: float = 0.05, size_update_rate: float = 0.1,
                 visible_search_ratio: float = 0.25, visible_min_px: int = 30, visible_band_m: float = 0.2,
                 visible_line_fraction: float = 0.0,
                 frame_thresh: int = 45, velocity_window: int = 15, occluded_noise_scale: float = 0.3,
                 min_height_ratio: float = 0.25, roi_margin_m: float = 0.8, max_missed: int = 3, max_occluders: int = 3,
                 occluder_particles: int = 100, occluder_keep_frames: int = 20,
                 color_bins: int = 8, gray_world: bool = True, depth_bins: int = 50,
                 depth_hist_half_range_m: float = 0.5,
                 depth_offset_m: float = 0.1, person_height_m: float = 1.70, person_width_m: float = 0.50,
                 size_model: SizeByDepth | None = None, rng: np.random.Generator | None = None, seed: int = 0):
        loc = dict(locals())
        loc.pop("self")
        loc.pop("rng")
        self.params = loc
        for k, v in loc.items():
            setattr(self, k, v)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.s = int(downsample)
        self.n_color_bins = color_bins * color_bins
        self.ground = GroundPlaneRemover(threshold_m=ground_threshold_m, iterations=ground_iterations, rng=self.rng)
        self.pf: ParticleFilter | None = None

    # --- geometry -----------------------------------------------------------------
    def _size(self, z):
        h, w = self.size.predict(z)
        return h * self.h_scale, w * self.w_scale

    def box_from_xz(self, x, z) -> np.ndarray:
        """Amodal full-resolution box (px) of a target at (x, z) m."""
        K = self.K
        z = max(float(z), 0.3)
        uc = K.fx * x / z + K.cx
        vc = K.fy * self.y_c / z + K.cy
        h, w = self._size(z)
        return np.array([uc - w / 2, vc - h / 2, uc + w / 2, vc + h / 2], float)

    def _clip_half(self, box_full) -> np.ndarray | None:
        s = self.s
        b = np.array([np.floor(box_full[0] / s), np.floor(box_full[1] / s), np.ceil(box_full[2] / s),
                      np.ceil(box_full[3] / s)])
        b = np.clip(b, 0, [self.w2, self.h2, self.w2, self.h2]).astype(int)
        if b[2] - b[0] < 1 or b[3] - b[1] < 1:
            return None
        return b

    def _x_of(self, u_half, z):
        return (u_half * self.s - self.K.cx) / self.K.fx * z

    # --- preprocessing --------------------------------------------------------------
    def _prep(self, frame: RGBDFrame):
        s = self.s
        d = np.ascontiguousarray(frame.depth_m[::s, ::s], dtype=np.float32)
        if self.ground.fitted:
            d = np.where(self.ground.floor_mask(d, frame.intrinsics, s), np.float32(0), d)
        d = np.where((d < self.min_depth_m) | (d > self.max_depth_m), np.float32(0), d)
        c = frame.color[::s, ::s]
        if self.gray_world:
            # grey-world normalisation: divide each channel by its frame mean, so a global change of the
            # light's intensity or tint (a diagonal colour transform) leaves the chromaticities unchanged
            c = c.astype(np.float32)
            m = c.reshape(-1, 3).mean(axis=0) + 1e-3
            c *= m.mean() / m
        cbin = chroma_bins(c, self.color_bins)
        return d, cbin

    # --- models ---------------------------------------------------------------------
    def _describe(self, D, C, box, z):
        x0, y0, x1, y1 = box
        pd = D[y0:y1, x0:x1]
        m = np.abs(pd - z) < self.band_m
        return masked_hist(C[y0:y1, x0:x1], m, self.n_color_bins), depth_hist(
            pd[m], z, self.depth_hist_half_range_m, self.depth_bins), m

    # --- public API -----------------------------------------------------------------
    def init(self, frame: RGBDFrame, box_xyxy) -> "XZTracker":
        """Start on the user-selected ``box_xyxy`` (px, full resolution)."""
        self.K = frame.intrinsics
        self.h2 = (self.K.height + self.s - 1) // self.s
        self.w2 = (self.K.width + self.s - 1) // self.s
        try:
            self.ground.fit(frame)
        except ValueError:
            pass
        kw, kh = self.close_px
        self._kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * kw + 1, 2 * kh + 1)) if kw or kh else None
        self._kpad = (kw, kh)
        self._cols = np.broadcast_to(np.arange(self.w2, dtype=np.float64), (self.h2, self.w2))
        D, C = self._prep(frame)
        self.size = self.size_model or SizeByDepth.from_pinhole(self.K, self.person_height_m, self.person_width_m)
        self.h_scale = self.w_scale = 1.0
        bx = np.asarray(box_xyxy, float)
        hb = self._clip_half(bx)
        if hb is None:
            raise ValueError(f"init box {tuple(bx)} lies outside the image")
        x0, y0, x1, y1 = hb
        patch = D[y0:y1, x0:x1]
        vals = patch[patch > 0]
        if vals.size < 10:
            raise ValueError("init box holds too few valid depth pixels")
        # mode of the depth values (5 cm bins), refined by the mean around it (step i of the algorithm)
        hist, edges = np.histogram(vals, bins=np.arange(self.min_depth_m, self.max_depth_m + 0.05, 0.05))
        k = int(np.argmax(hist))
        zm = 0.5 * (edges[k] + edges[k + 1])
        z0 = float(vals[np.abs(vals - zm) < 0.15].mean())
        uc = 0.5 * (bx[0] + bx[2])
        vc = 0.5 * (bx[1] + bx[3])
        x0m = (uc - self.K.cx) / self.K.fx * z0
        self.y_c = (vc - self.K.cy) / self.K.fy * z0
        h_t, w_t = self.size.predict(z0)
        self.w_scale = float(np.clip((bx[2] - bx[0]) / w_t, 0.4, 2.5))
        touches = bx[1] <= 1 or bx[3] >= self.K.height - 1
        self.h_scale = self.w_scale if touches else float(np.clip((bx[3] - bx[1]) / h_t, 0.4, 2.5))
        # reference model
        cref, dref, m = self._describe(D, C, hb, z0)
        self.ref_color, self.ref_depth = cref, dref
        self.parts = PartModel(self.part_rows, self.part_cols, self.n_color_bins).fit(C[y0:y1, x0:x1], m)
        self.ref_fill = max(float(m.mean()), 0.05)
        self.pf = ParticleFilter(XZMotion(self.sigma_vx, self.sigma_vz, self.sigma_pos_m, self.max_speed_mps),
                                 XZPositionLikelihood(self.sigma_xz_m), n_particles=self.n_particles,
                                 resampler="residual", ess_threshold=1.0, rng=self.rng)
        v = self.init_speed_std_mps
        self.pf.initialize_gaussian([x0m, 0.0, z0, 0.0], [0.03, v, 0.05, v])
        self.occluders: list[_OccluderTrack] = []
        self._history = [(frame.t, x0m, z0)]
        self.t = frame.t
        self.n_full = 0
        self.n_missed = 0
        self.status = "tracking"
        return self

    # candidates -------------------------------------------------------------------
    def _roi(self, x_m, z_lo, z_hi, half_width_m):
        """Half-resolution column range seeing lateral positions ``x_m +- half_width_m`` at depths
        ``z_lo..z_hi`` (m)."""
        zs = np.array([max(z_lo, self.min_depth_m), max(z_hi, self.min_depth_m)])
        us = np.concatenate([self.K.fx * (x_m - half_width_m) / zs, self.K.fx * (x_m + half_width_m) / zs]) + self.K.cx
        c0 = int(np.clip(np.floor(us.min() / self.s), 0, self.w2))
        c1 = int(np.clip(np.ceil(us.max() / self.s) + 1, 0, self.w2))
        return (c0, c1) if c1 - c0 >= 4 else None

    def _extract(self, D, z_lo, z_hi, step, roi=None):
        """Connected components of the depth slices with centres from ``z_lo`` to ``z_hi`` (m), within the
        half-resolution column range ``roi`` (default: the whole image); deduplicated."""
        c_off = 0
        if roi is not None:
            c_off = roi[0]
            D = D[:, roi[0]:roi[1]]
        cands = []
        centres = np.arange(z_lo, z_hi + 1e-6, step)
        centres = centres[(centres > self.min_depth_m - self.slice_width_m / 2) & (centres < self.max_depth_m)]
        for c in centres:
            lo, hi = c - self.slice_width_m / 2, c + self.slice_width_m / 2
            mask = ((D > max(lo, 1e-3)) & (D < hi)).astype(np.uint8)
            # close the gaps that invalid edge pixels and thin limbs leave (neck, legs) before labelling
            grown = cv2.dilate(mask, self._kernel) if self._kernel is not None else mask
            n, lab, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
            if n <= 1:
                continue
            h_e, w_e = self._size(max(c, 0.5))
            min_area = self.min_blob_fraction * self.ref_fill * h_e * w_e / (self.s * self.s)
            on = mask.astype(bool)
            lab_on = lab[on]
            area = np.bincount(lab_on, minlength=n).astype(float)
            keep = np.nonzero(area[1:] >= min_area)[0] + 1
            if keep.size == 0:
                continue
            zsum = np.bincount(lab_on, weights=D[on], minlength=n)
            usum = np.bincount(lab_on, weights=self._cols[:, c_off:c_off + D.shape[1]][on], minlength=n)
            kx, ky = self._kpad
            for j in keep:
                x, y, w, h = stats[j, :4]
                box = np.array([min(x + kx, D.shape[1] - 1), min(y + ky, D.shape[0] - 1),
                                max(x + w - kx, x + kx + 1), max(y + h - ky, y + ky + 1)])
                box[[0, 2]] += c_off
                z = zsum[j] / area[j]
                cands.append(_Cand(box, float(z), float(self._x_of(usum[j] / area[j], z)), int(area[j])))
        return self._dedup(cands)

    @staticmethod
    def _iou(a, b):
        ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
        iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
        inter = ix * iy
        u = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
        return inter / u if u > 0 else 0.0

    def _dedup(self, cands):
        cands.sort(key=lambda c: -c.n_px)
        out = []
        for c in cands:
            if any(abs(c.z - o.z) < 0.2 and self._iou(c.box, o.box) > 0.6 for o in out):
                continue
            out.append(c)
        return out

    def _split(self, D, c: _Cand):
        """Split a blob wider than ``split_ratio`` person widths into person-wide hypotheses."""
        _, w_e = self._size(c.z)
        w_e /= self.s
        bw = c.box[2] - c.box[0]
        if bw <= self.split_ratio * w_e:
            return [c]
        out = []
        n = int(np.ceil((bw - w_e) / (w_e / 2))) + 1
        for k in range(n):
            x0 = int(round(c.box[0] + min(k * w_e / 2, bw - w_e)))
            box = np.array([x0, c.box[1], int(round(x0 + w_e)), c.box[3]])
            pd = D[box[1]:box[3], box[0]:box[2]]
            m = np.abs(pd - c.z) < self.band_m
            if m.sum() < 0.3 * c.n_px / n:
                continue
            zm = _mode_depth(pd[m])                  # a merged blob may hold two depths: take the mode's
            m = np.abs(pd - zm) < self.band_m
            npx = int(m.sum())
            if npx < 0.3 * c.n_px / n:
                continue
            z = float(pd[m].mean())
            cols = np.nonzero(m.any(axis=0))[0]
            uc = box[0] + 0.5 * (cols.min() + cols.max() + 1)
            out.append(_Cand(box, z, float(self._x_of(uc, z)), npx))
        return out or [c]

    def _plausible(self, c: _Cand, xp, zp, gate):
        """Cheap pre-gate on a whole blob: depth near the prediction, lateral extent reaching the gate,
        not much taller than a person."""
        if abs(c.z - zp) > gate:
            return False
        h_e, _ = self._size(c.z)
        bh = (c.box[3] - c.box[1]) * self.s
        if bh > self.gate_size_max * h_e or bh < self.min_height_ratio * h_e:
            return False
        xl, xr = self._x_of(c.box[0], c.z), self._x_of(c.box[2], c.z)
        return xl - gate <= xp <= xr + gate

    def _hidden_side(self, D, c: _Cand):
        """Which side of a partly visible blob is hidden: ``"left"``, ``"right"`` or None, from the share of
        nearer pixels (or the image border) in thin strips beside it."""
        x0, y0, x1, y1 = c.box
        k = self.side_strip_px
        fr = []
        for a, b in ((x0 - k, x0), (x1, x1 + k)):
            if a < 0 or b > D.shape[1]:
                fr.append(1.0)      # the image border hides it
                continue
            strip = D[y0:y1, max(a, 0):b]
            valid = strip > 0
            nv = int(valid.sum())
            # share of the *valid* pixels beside the blob that are nearer (edge pixels are often invalid)
            fr.append(float((valid & (strip < c.z - self.occ_margin_m)).sum()) / nv if nv >= 0.1 * strip.size else 0.0)
        if fr[0] > fr[1] + 0.2:
            return "left"
        if fr[1] > fr[0] + 0.2:
            return "right"
        return None

    def _owned_by_occluder(self, c: _Cand):
        for o in self.occluders:
            ox, oz = o.xz
            ob = self._clip_half(o.box)
            if ob is None:
                continue
            if abs(c.z - oz) < self.band_m + 0.1 and self._iou(c.box, ob) > 0.3:
                return True
        return False

    def _amodal_half(self, c: _Cand, D, C, side_hint):
        """Full-size hypotheses (half-res boxes) for a partly visible blob, aligned to its left or right edge."""
        h_e, w_e = self._size(c.z)
        bf = self.box_from_xz(c.x, c.z)
        vy0, vy1 = bf[1] / self.s, bf[3] / self.s
        w2 = w_e / self.s
        boxes = []
        for side in side_hint:
            if side == "left":   # visible part is the left part of the person
                x0 = c.box[0]
            else:
                x0 = c.box[2] - w2
            boxes.append(np.array([x0, vy0, x0 + w2, vy1]))
        return boxes

    def _gate_and_score(self, D, C, cands, xp, zp, occluded, gate):
        """Two-step gating; returns the candidates that pass with their appearance log-likelihood."""
        out = []
        for c in cands:
            # step 1: position and size
            if np.hypot(c.x - xp, c.z - zp) > gate:
                continue
            h_e, w_e = self._size(c.z)
            bw, bh = (c.box[2] - c.box[0]) * self.s, (c.box[3] - c.box[1]) * self.s
            area_ratio = c.n_px * self.s * self.s / max(self.ref_fill * h_e * w_e, 1.0)
            if area_ratio > self.gate_size_max or bh > self.gate_size_max * h_e:
                continue
            # a blob much smaller than a person counts as a visible *part* only with evidence of occlusion
            # (Eq. 21 fired, or nearer pixels / the image border right beside it)
            small = (bw < self.part_width_ratio * w_e or area_ratio < self.part_area_ratio) and (
                occluded or self._hidden_side(D, c) is not None)
            if area_ratio < self.gate_size_min and not occluded:
                continue
            # step 2: appearance
            if small:
                # part-based template matching against the pre-occlusion model
                # both alignments (visible part = left or right part of the person); among those that
                # match, the one nearest the prediction (the parts of a person are often left-right symmetric)
                up = (self.K.fx * xp / max(zp, 0.3) + self.K.cx) / self.s
                best = None
                hidden = self._hidden_side(D, c)
                for side, hb in zip(("left", "right"), self._amodal_half(c, D, C, ("left", "right"))):
                    b = self._clip_half(hb * self.s)
                    if b is None:
                        continue
                    pd = D[b[1]:b[3], b[0]:b[2]]
                    m = np.abs(pd - c.z) < self.band_m
                    rho, nvis = self.parts.match(C[b[1]:b[3], b[0]:b[2]], m, self.part_min_visible)
                    if nvis == 0 or rho < self.part_match_thresh:
                        continue
                    dist = abs(0.5 * (hb[0] + hb[2]) - up)
                    if hidden is not None:   # align the full box away from the hidden side
                        dist += 0.0 if (hidden == "left") == (side == "right") else 1e6
                    if best is None or dist < best[3]:
                        best = (rho, nvis, b, dist)
                if best is None:
                    continue
                rho, nvis, b, _ = best
                uc = 0.5 * (b[0] + b[2])
                c = _Cand(c.box, c.z, float(self._x_of(uc, c.z)), c.n_px, partial=True)
                d_col = np.sqrt(max(0.0, 1 - rho))
                _, dh, _ = self._describe(D, C, c.box, c.z)
                d_dep = float(bhattacharyya_distance(dh, self.ref_depth))
            else:
                ch, dh, _ = self._describe(D, C, c.box, c.z)
                d_col = float(bhattacharyya_distance(ch, self.ref_color))
                d_dep = float(bhattacharyya_distance(dh, self.ref_depth))
                if d_col > self.color_gate or d_dep > self.depth_gate:
                    continue
            c.ll_app = -d_col ** 2 / (2 * self.sigma_color ** 2) - d_dep ** 2 / (2 * self.sigma_depth ** 2)
            out.append(c)
        return out

    # occluders --------------------------------------------------------------------
    def _update_occluders(self, D, dt, target_box_half):
        keep = []
        for o in self.occluders:
            o.pf.predict(dt)
            ox, oz = o.xz
            cands = self._extract(D, oz - 0.25, oz + 0.25, 0.25,
                                  self._roi(ox, oz - 0.5, oz + 0.5, 0.5 + self.roi_margin_m))
            # whole bodies rather than pieces (a head, an arm) when there are any
            h_o = self._size(max(oz, 0.5))[0]
            big = [c for c in cands if (c.box[3] - c.box[1]) * self.s >= 0.4 * h_o]
            best, bd = None, 0.5
            for c in big or cands:
                d = np.hypot(c.x - ox, c.z - oz)
                if d < bd:
                    best, bd = c, d
            if best is not None:
                o.pf.update((best.x, best.z))
                o.pf.resample()
                o.box = best.box.astype(float) * self.s
                o.missed = 0
            else:
                o.missed += 1
                ex, ez = o.xz
                h, w = self._size(ez)
                uc = self.K.fx * ex / max(ez, 0.3) + self.K.cx
                o.box = np.array([uc - w / 2, o.box[1], uc + w / 2, o.box[3]])
            ob = self._clip_half(o.box)
            overl = ob is not None and target_box_half is not None and self._iou(ob, target_box_half) > 0
            o.idle = 0 if overl else o.idle + 1
            if o.missed <= 10 and o.idle <= self.occluder_keep_frames:
                keep.append(o)
        self.occluders = keep

    def _start_occluder(self, D, box_half, zp):
        x0, y0, x1, y1 = box_half
        pd = D[y0:y1, x0:x1]
        near = pd[(pd > 0) & (pd < zp - self.occ_margin_m)]
        if near.size < 10:
            return
        zo = float(np.median(near))
        for o in self.occluders:
            if abs(o.xz[1] - zo) < 0.4:
                return
        if len(self.occluders) >= self.max_occluders:
            return
        cands = [c for c in self._extract(D, zo, zo, 0.25) if self._iou(c.box, box_half) > 0]
        if not cands:
            return
        c = max(cands, key=lambda c: (c.box[3] - c.box[1]) * (c.box[2] - c.box[0]))
        self.occluders.append(_OccluderTrack(c.x, c.z, c.box.astype(float) * self.s, self.rng,
                                             self.occluder_particles))

    def _occluder_prior(self, zp):
        """Log-prior over particles during full occlusion: behind some occluder's image span, farther than it."""
        p = self.pf.particles
        ll = np.full(len(p), -4.0)
        uc = self.K.fx * p[:, 0] / np.maximum(p[:, 2], 0.3) + self.K.cx
        _, w_e = self._size(zp)
        for o in self.occluders:
            ox, oz = o.xz
            inside = (uc > o.box[0] - 0.35 * w_e) & (uc < o.box[2] + 0.35 * w_e) & (p[:, 2] > oz + 0.1)
            ll = np.where(inside, 0.0, ll)
        return ll

    def _coast_velocity(self):
        """On entering full occlusion: set every particle's velocity to the target's velocity fitted
        (least squares) over the last ``velocity_window`` unoccluded frames, so the hidden target coasts
        on its pre-occlusion motion rather than on velocities disturbed by partial views."""
        h = np.array(self._history[-self.velocity_window:], float)
        if len(h) < 5 or np.ptp(h[:, 0]) <= 0:
            return
        t = h[:, 0] - h[:, 0].mean()
        vx = float(np.dot(t, h[:, 1] - h[:, 1].mean()) / np.dot(t, t))
        vz = float(np.dot(t, h[:, 2] - h[:, 2].mean()) / np.dot(t, t))
        p = self.pf.particles
        n = len(p)
        p[:, 1] = vx + 0.05 * self.rng.standard_normal(n)
        p[:, 3] = vz + 0.05 * self.rng.standard_normal(n)

    def _visible_extent(self, D, amodal_full, z):
        """Box (px) of the pixels within ``band_m`` of depth ``z`` inside ``amodal_full`` widened by
        ``visible_search_ratio`` on each side -- what the Princeton benchmark annotates while a target is
        partly hidden; None if fewer than ``visible_min_px`` (half-resolution) such pixels are found."""
        w = amodal_full[2] - amodal_full[0]
        wide = amodal_full + np.array([-1, 0, 1, 0]) * self.visible_search_ratio * w
        b = self._clip_half(wide)
        if b is None:
            return None
        pd = D[b[1]:b[3], b[0]:b[2]]
        # asymmetric band: whatever is nearer than the target by more than 3/4 of the band is an occluder
        m = (pd > z - 0.75 * self.visible_band_m) & (pd < z + self.visible_band_m)
        if m.sum() < self.visible_min_px:
            return None
        # extent of the rows / columns holding at least ``visible_line_fraction`` of the fullest one's pixels
        cs, rs = m.sum(axis=0), m.sum(axis=1)
        cols = np.nonzero(cs >= max(1, self.visible_line_fraction * cs.max()))[0]
        rows = np.nonzero(rs >= max(1, self.visible_line_fraction * rs.max()))[0]
        s = self.s
        return np.array([(b[0] + cols[0]) * s, (b[1] + rows[0]) * s, (b[0] + cols[-1] + 1) * s,
                         (b[1] + rows[-1] + 1) * s], float)

    def _update_size(self, box, z):
        """Running mean (rate ``size_update_rate``) of the target's own size relative to the size-by-depth
        table, from unoccluded patches that do not touch the image border."""
        a = self.size_update_rate
        if a <= 0 or box[0] <= 2 or box[1] <= 2 or box[2] >= self.K.width - 3 or box[3] >= self.K.height - 3:
            return
        h_t, w_t = self.size.predict(z)
        self.w_scale = (1 - a) * self.w_scale + a * float(np.clip((box[2] - box[0]) / w_t, 0.3, 3.0))
        self.h_scale = (1 - a) * self.h_scale + a * float(np.clip((box[3] - box[1]) / h_t, 0.3, 3.0))
        vc = 0.5 * (box[1] + box[3])
        self.y_c = (1 - a) * self.y_c + a * (vc - self.K.cy) / self.K.fy * z

    def _reseed(self, obs):
        """Sensor resetting: if the chosen observation lies far (> 2 sigma_3) from every particle, replace
        ``reseed_fraction`` of them by samples around it (velocities kept), so the cloud can follow."""
        p = self.pf.particles
        d2 = (p[:, 0] - obs[0]) ** 2 + (p[:, 2] - obs[1]) ** 2
        if d2.min() < (2 * self.sigma_xz_m) ** 2 or self.reseed_fraction <= 0:
            return
        n = max(1, int(self.reseed_fraction * len(p)))
        idx = self.rng.choice(len(p), n, replace=False)
        p[idx, 0] = obs[0] + 0.5 * self.sigma_xz_m * self.rng.standard_normal(n)
        p[idx, 2] = obs[1] + 0.5 * self.sigma_xz_m * self.rng.standard_normal(n)

    # the step -----------------------------------------------------------------------
    def update(self, frame: RGBDFrame) -> TrackState:
        if self.pf is None:
            raise RuntimeError("init() first")
        dt = frame.t - self.t
        if not dt > 0:
            dt = 1.0 / 30.0
        self.t = frame.t
        D, C = self._prep(frame)
        k = self.occluded_noise_scale if self.n_full > 0 else 1.0
        self.pf.motion_model.sigma_vx, self.pf.motion_model.sigma_vz = self.sigma_vx * k, self.sigma_vz * k
        self.pf.predict(dt)
        est = self.pf.estimate()
        xp, zp = float(est[0]), float(est[2])
        pbox_full = self.box_from_xz(xp, zp)
        pbox = self._clip_half(pbox_full)
        self._update_occluders(D, dt, pbox)

        # occlusion check, Eq. 21
        occ_ratio, vis_frac = 0.0, 0.0
        if pbox is not None:
            x0, y0, x1, y1 = pbox
            pd = D[y0:y1, x0:x1]
            nz = pd > 0
            n_nz = int(nz.sum())
            near = int((nz & (pd < zp - self.occ_margin_m)).sum())
            occ_ratio = near / n_nz if n_nz else 0.0
            full_area = max((pbox_full[2] - pbox_full[0]) * (pbox_full[3] - pbox_full[1]) / self.s ** 2, 1.0)
            vis_frac = float((np.abs(pd - zp) < self.band_m).sum()) / (self.ref_fill * full_area)
            if occ_ratio > self.thresh_occ:
                self._start_occluder(D, pbox, zp)
        occluded = occ_ratio > self.thresh_occ

        # candidates
        searching = self.n_full > self.frame_thresh
        if searching:
            raw = self._extract(D, self.min_depth_m, self.max_depth_m, self.slice_step_m)
            gate = np.inf
        else:
            gate = self.gate_xz_m + self.gate_growth_mps * dt * (self.n_full + self.n_missed)
            raw = self._extract(D, zp + self.slice_min_m, zp + self.slice_max_m, self.slice_step_m,
                                self._roi(xp, zp + self.slice_min_m, zp + self.slice_max_m, gate + self.roi_margin_m))
        cands = []
        for c in raw:
            if not self._plausible(c, xp, zp, gate):
                continue
            for h in self._split(D, c):
                if not self._owned_by_occluder(h):
                    cands.append(h)
        cands = self._gate_and_score(D, C, cands, xp, zp, occluded or self.n_full > 0, gate)

        if cands:
            if searching:
                best = max(cands, key=lambda c: c.ll_app)
                v = self.init_speed_std_mps
                self.pf.initialize_gaussian([best.x, 0.0, best.z, 0.0], [0.05, v, 0.05, v])
                cands = [best]
            obs = np.array([[c.x, c.z] for c in cands])
            ll_app = np.array([c.ll_app for c in cands])
            p = self.pf.particles
            d2 = (p[:, 0, None] - obs[None, :, 0]) ** 2 + (p[:, 2, None] - obs[None, :, 1]) ** 2
            L = ll_app[None, :] - d2 / (2 * self.sigma_xz_m ** 2)
            votes = np.bincount(np.argmax(L, axis=1), minlength=len(cands))
            win = int(np.argmax(votes))
            chosen = cands[win]
            self._reseed(obs[win])
            self.pf.update(obs[win])
            self.pf.resample(force=True)
            self.n_full = 0
            self.n_missed = 0
            est = self.pf.estimate()
            status = "occluded" if (occluded or chosen.partial) else "tracking"
            if chosen.partial or occluded:
                # output the visible part of the target: its depth's pixels inside the (widened) amodal box.
                # Its depth: the mode near the filtered depth inside the predicted box (not the candidate's
                # mean depth, which a blob merged with a near occluder would bias).
                amodal = self.box_from_xz(est[0], est[2])
                ab = self._clip_half(amodal)
                pd = D[ab[1]:ab[3], ab[0]:ab[2]] if ab is not None else np.zeros(0, np.float32)
                sel = pd[np.abs(pd - est[2]) < self.visible_band_m]
                z_vis = _mode_depth(sel) if sel.size >= self.visible_min_px else chosen.z
                box = self._visible_extent(D, self.box_from_xz(est[0], z_vis), z_vis)
                if box is None:                                  # only a sliver left: fully occluded
                    status = "occluded"
            else:
                box = chosen.box.astype(float) * self.s           # the depth-segmented patch itself
                self._update_size(box, chosen.z)
            if status == "tracking":
                self._history.append((frame.t, float(est[0]), float(est[2])))
                del self._history[:-self.velocity_window]
                hb = self._clip_half(box)
                if hb is not None and self.model_update_rate > 0:
                    ch, dh, m = self._describe(D, C, hb, chosen.z)
                    a = self.model_update_rate
                    self.ref_color = (1 - a) * self.ref_color + a * ch
                    self.ref_depth = (1 - a) * self.ref_depth + a * dh
                    self.parts.update(C[hb[1]:hb[3], hb[0]:hb[2]], m, a)
        else:
            fully = occluded and vis_frac < self.full_visible_fraction
            if fully or self.n_full > 0:
                if self.n_full == 0:
                    self._coast_velocity()
                self.n_full += 1
                if self.occluders:
                    # the occluders' image spans are the prior of the hidden target (weights, not an observation)
                    self.pf.log_weights = log_normalise(self.pf.log_weights + self._occluder_prior(zp))
                    self.pf.resample()
                status = "lost" if self.n_full > self.frame_thresh else "occluded"
                box = None
            else:
                self.n_missed += 1
                est = self.pf.estimate()
                if self.n_missed > self.max_missed:
                    status, box = "lost", None
                else:
                    status, box = "tracking", self.box_from_xz(est[0], est[2])
        self.status = status
        est = self.pf.estimate()
        xz = None if box is None else (float(est[0]), float(est[2] + self.depth_offset_m))
        if box is not None:
            box = np.clip(box, 0, [self.K.width, self.K.height, self.K.width, self.K.height])
            box = tuple(float(v) for v in box)
        return TrackState(box, xz, status, [tuple(float(v) for v in o.box) for o in self.occluders])
