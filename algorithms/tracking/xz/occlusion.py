"""Occlusion handling of the x-z tracker (section 3.3.3): the Eq. 21 check, occluder tracks, the
visible part of a partly hidden target, and its coasting velocity while fully hidden.

* :func:`occlusion_check` -- Eq. 21: the share of the valid pixels of the
  target's predicted box nearer than ``z_p - occ_margin_m``, and the visible
  share of the target;
* :class:`Occluders` -- small particle filters (:class:`OccluderTrack`, on the
  same core, :class:`~algorithms.filters.motion.XZMotion`) following the
  nearer blobs that hide the target; their blobs are never the target's
  candidates, and while the target is fully hidden their image spans are its
  prior (:meth:`Occluders.log_prior`);
* :class:`VisiblePart` -- the box of the target-depth pixels inside its
  (widened) amodal box: what the Princeton benchmark annotates while a target
  is partly hidden;
* :func:`fitted_velocity` -- the least-squares velocity over the last
  unoccluded frames, on which the hidden target coasts.

Depths and positions in m, full boxes in px, half boxes in downsampled px
(:mod:`algorithms.tracking.xz.geometry`).
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.likelihoods import XZPositionLikelihood
from algorithms.filters.motion import XZMotion
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.xz.candidates import MIN_SIZE_DEPTH_M, Candidate, SliceExtractor
from algorithms.tracking.xz.geometry import NEAR_M, ImageGrid, iou, mode_depth
from algorithms.tracking.xz.params import XZTrackerParams
from algorithms.tracking.xz.size import TargetSize

NEAR_BAND_SHARE = 0.75
"""The visible part's depth band is asymmetric: whatever is nearer than the target by more than this share
of ``visible_band_m`` belongs to an occluder."""


def occlusion_check(D, pbox, pbox_full, zp, params: XZTrackerParams, s: int, ref_fill: float) -> tuple[float, float]:
    """``(occlusion ratio, visible fraction)`` of the target predicted at depth ``zp`` (m) in half box ``pbox``
    (full box ``pbox_full``, px): Eq. 21's share of the valid pixels nearer than ``zp - occ_margin_m``, and the
    pixels within ``band_m`` of ``zp`` over those the target would fill unoccluded. ``(0, 0)`` if no box."""
    if pbox is None:
        return 0.0, 0.0
    x0, y0, x1, y1 = pbox
    pd = D[y0:y1, x0:x1]
    nz = pd > 0
    n_nz = int(nz.sum())
    near = int((nz & (pd < zp - params.occ_margin_m)).sum())
    occ_ratio = near / n_nz if n_nz else 0.0
    full_area = max((pbox_full[2] - pbox_full[0]) * (pbox_full[3] - pbox_full[1]) / s ** 2, 1.0)
    vis_frac = float((np.abs(pd - zp) < params.band_m).sum()) / (ref_fill * full_area)
    return occ_ratio, vis_frac


class OccluderTrack:
    """One occluder's particle filter (``[X, Xdot, Z, Zdot]``), its last box (px) and how long it has gone
    without a blob (``missed``) and away from the target (``idle``), in frames."""

    def __init__(self, x, z, box, rng: np.random.Generator, params: XZTrackerParams):
        p = params
        self.motion = XZMotion(p.occluder_sigma_v_mps, p.occluder_sigma_v_mps, p.occluder_sigma_pos_m,
                               p.occluder_max_speed_mps)
        self.pf = ParticleFilter(self.motion, XZPositionLikelihood(p.occluder_sigma_xz_m),
                                 n_particles=p.occluder_particles, resampler="residual", ess_threshold=1.0, rng=rng)
        pos, v = p.occluder_init_pos_std_m, p.occluder_init_speed_std_mps
        self.pf.initialize_gaussian([x, 0.0, z, 0.0], [pos, v, pos, v])
        self.box = np.asarray(box, float)
        self.missed = 0
        self.idle = 0

    @property
    def xz(self) -> tuple[float, float]:
        """The posterior mean ``(x, z)`` (m)."""
        e = self.pf.estimate()
        return float(e[0]), float(e[2])


class Occluders:
    """The occluder tracks of one target (at most ``max_occluders``)."""

    def __init__(self, params: XZTrackerParams, grid: ImageGrid, size: TargetSize, extractor: SliceExtractor,
                 rng: np.random.Generator):
        self.p, self.grid, self.size, self.extractor, self.rng = params, grid, size, extractor, rng
        self.tracks: list[OccluderTrack] = []

    def __len__(self) -> int:
        return len(self.tracks)

    def boxes(self) -> tuple[tuple[float, ...], ...]:
        """The tracks' boxes (px)."""
        return tuple(tuple(float(v) for v in o.box) for o in self.tracks)

    def update(self, D, dt: float, target_box_half) -> None:
        """Predict every track by ``dt`` (s), follow its blob, drop the stale ones (``target_box_half``: the
        target's predicted half box, or None)."""
        keep = []
        for o in self.tracks:
            o.pf.predict(dt)
            self._follow(o, D)
            ob = self.grid.clip_half(o.box)
            overl = ob is not None and target_box_half is not None and iou(ob, target_box_half) > 0
            o.idle = 0 if overl else o.idle + 1
            if o.missed <= self.p.occluder_max_missed and o.idle <= self.p.occluder_keep_frames:
                keep.append(o)
        self.tracks = keep

    def _follow(self, o: OccluderTrack, D) -> None:
        """Update track ``o`` with the nearest blob in its own depth slices, or coast it."""
        p, s = self.p, self.grid.s
        ox, oz = o.xz
        cands = self.extractor.extract(
            D, oz - p.occluder_slice_half_m, oz + p.occluder_slice_half_m, p.occluder_slice_step_m,
            self.grid.roi(ox, oz - p.occluder_roi_depth_m, oz + p.occluder_roi_depth_m,
                          p.occluder_roi_half_width_m + p.roi_margin_m))
        # whole bodies rather than pieces (a head, an arm) when there are any
        h_o = self.size.at(max(oz, MIN_SIZE_DEPTH_M))[0]
        big = [c for c in cands if (c.box[3] - c.box[1]) * s >= p.occluder_body_height_ratio * h_o]
        best, bd = None, p.occluder_gate_m
        for c in big or cands:
            d = np.hypot(c.x - ox, c.z - oz)
            if d < bd:
                best, bd = c, d
        if best is not None:
            o.pf.update((best.x, best.z))
            o.pf.resample()
            o.box = best.box.astype(float) * s
            o.missed = 0
        else:
            o.missed += 1
            ex, ez = o.xz
            h, w = self.size.at(ez)
            uc = self.grid.u_of(ex, ez)
            o.box = np.array([uc - w / 2, o.box[1], uc + w / 2, o.box[3]])

    def start(self, D, box_half, zp: float) -> None:
        """Start a track on the nearer blob hiding the target's predicted half box ``box_half`` (target depth
        ``zp``, m), unless one follows that depth already or there are ``max_occluders``."""
        p = self.p
        x0, y0, x1, y1 = box_half
        pd = D[y0:y1, x0:x1]
        near = pd[(pd > 0) & (pd < zp - p.occ_margin_m)]
        if near.size < p.occluder_min_px:
            return
        zo = float(np.median(near))
        for o in self.tracks:
            if abs(o.xz[1] - zo) < p.occluder_merge_depth_m:
                return
        if len(self.tracks) >= p.max_occluders:
            return
        cands = [c for c in self.extractor.extract(D, zo, zo, p.occluder_slice_step_m) if iou(c.box, box_half) > 0]
        if not cands:
            return
        c = max(cands, key=lambda c: (c.box[3] - c.box[1]) * (c.box[2] - c.box[0]))
        self.tracks.append(OccluderTrack(c.x, c.z, c.box.astype(float) * self.grid.s, self.rng, p))

    def owns(self, c: Candidate) -> bool:
        """Whether candidate ``c`` is an occluder's blob (near its depth and overlapping its box)."""
        p = self.p
        for o in self.tracks:
            ox, oz = o.xz
            ob = self.grid.clip_half(o.box)
            if ob is None:
                continue
            if abs(c.z - oz) < p.band_m + p.occluder_owned_depth_m and iou(c.box, ob) > p.occluder_owned_iou:
                return True
        return False

    def log_prior(self, particles: np.ndarray, zp: float) -> np.ndarray:
        """``(N,)`` log-prior of the fully hidden target's particles: 0 behind some occluder's image span
        (farther than it), ``occluder_prior_outside`` elsewhere."""
        p, K = self.p, self.grid.K
        ll = np.full(len(particles), p.occluder_prior_outside)
        uc = K.fx * particles[:, 0] / np.maximum(particles[:, 2], NEAR_M) + K.cx
        _, w_e = self.size.at(zp)
        for o in self.tracks:
            ox, oz = o.xz
            inside = ((uc > o.box[0] - p.occluder_prior_margin_ratio * w_e)
                      & (uc < o.box[2] + p.occluder_prior_margin_ratio * w_e)
                      & (particles[:, 2] > oz + p.occluder_prior_behind_m))
            ll = np.where(inside, 0.0, ll)
        return ll


class VisiblePart:
    """The box (px) of the visible part of a partly hidden target."""

    def __init__(self, params: XZTrackerParams, grid: ImageGrid, size: TargetSize):
        self.p, self.grid, self.size = params, grid, size

    def box(self, D, x: float, z: float, fallback_z: float) -> np.ndarray | None:
        """The visible part of the target at ``(x, z)`` (m, filtered): its depth is the mode near ``z`` inside
        the amodal box (not the candidate's mean depth ``fallback_z``, which a blob merged with a near
        occluder would bias; that is used only when too few pixels are near ``z``). None if only a sliver
        is left."""
        ab = self.grid.clip_half(self.size.box_from_xz(x, z))
        pd = D[ab[1]:ab[3], ab[0]:ab[2]] if ab is not None else np.zeros(0, np.float32)
        sel = pd[np.abs(pd - z) < self.p.visible_band_m]
        z_vis = mode_depth(sel) if sel.size >= self.p.visible_min_px else fallback_z
        return self.extent(D, self.size.box_from_xz(x, z_vis), z_vis)

    def extent(self, D, amodal_full, z) -> np.ndarray | None:
        """Box (px) of the pixels within ``visible_band_m`` of depth ``z`` (m) inside ``amodal_full`` (px) widened
        by ``visible_search_ratio`` on each side; None if fewer than ``visible_min_px`` such pixels."""
        p, s = self.p, self.grid.s
        w = amodal_full[2] - amodal_full[0]
        wide = amodal_full + np.array([-1, 0, 1, 0]) * p.visible_search_ratio * w
        b = self.grid.clip_half(wide)
        if b is None:
            return None
        pd = D[b[1]:b[3], b[0]:b[2]]
        m = (pd > z - NEAR_BAND_SHARE * p.visible_band_m) & (pd < z + p.visible_band_m)
        if m.sum() < p.visible_min_px:
            return None
        # extent of the rows / columns holding at least ``visible_line_fraction`` of the fullest one's pixels
        cs, rs = m.sum(axis=0), m.sum(axis=1)
        cols = np.nonzero(cs >= max(1, p.visible_line_fraction * cs.max()))[0]
        rows = np.nonzero(rs >= max(1, p.visible_line_fraction * rs.max()))[0]
        return np.array([(b[0] + cols[0]) * s, (b[1] + rows[0]) * s, (b[0] + cols[-1] + 1) * s,
                         (b[1] + rows[-1] + 1) * s], float)


def fitted_velocity(history, window: int, min_frames: int) -> tuple[float, float] | None:
    """Least-squares ``(vx, vz)`` (m/s) over the last ``window`` entries ``(t, x, z)`` (s, m) of ``history``;
    None with fewer than ``min_frames`` entries or no time span."""
    h = np.array(history[-window:], float)
    if len(h) < min_frames or np.ptp(h[:, 0]) <= 0:
        return None
    t = h[:, 0] - h[:, 0].mean()
    vx = float(np.dot(t, h[:, 1] - h[:, 1].mean()) / np.dot(t, t))
    vz = float(np.dot(t, h[:, 2] - h[:, 2].mean()) / np.dot(t, t))
    return vx, vz
