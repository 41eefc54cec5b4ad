"""The §3 occlusion-handling tracker in the horizontal-depth (x-z) frame.

State ``[X, Xdot, Z, Zdot]``: ``X`` lateral and ``Z`` depth of the target in
the camera optical frame (m), velocities in m/s, propagated by Eqs. 22-25
(:class:`~algorithms.filters.motion.XZMotion`) on the project's one
:class:`~algorithms.filters.particle_filter.ParticleFilter`, which the tracker
drives through its public methods only. Every parameter is a field of
:class:`~algorithms.tracking.xz.params.XZTrackerParams`.

One frame (numbers refer to the dissertation):

1. ground plane removed (RANSAC, §3.3.2; fitted on the first frame, the
   camera is static), images downsampled by ``downsample``
   (:mod:`~algorithms.tracking.xz.preprocess`);
2. particles propagated (Eqs. 22-25); predicted depth ``z_p``;
3. occluder tracks (small particle filters on the same core) updated from
   their own depth slices (:mod:`~algorithms.tracking.xz.occlusion`);
4. occlusion check (Eq. 21): ratio of the non-zero pixels of the target's
   predicted box that lie nearer than ``z_p - occ_margin_m``; above
   ``thresh_occ`` the target is (partly) occluded and an occluder track is
   started on the nearer blob;
5. candidates extracted in depth slices ``z_p + [slice_min_m, slice_max_m]``
   every ``slice_step_m`` (:mod:`~algorithms.tracking.xz.candidates`); blobs
   wider than ``split_ratio`` times the size-by-depth width split into
   hypotheses of that width; blobs owned by an occluder track dropped;
6. gating (:mod:`~algorithms.tracking.xz.gating`), step 1: x-z distance to
   the prediction and size against the size-by-depth table; step 2:
   Bhattacharyya distance of colour and 50-bin depth histograms to the
   reference model -- or, while occluded, part-based template matching of the
   visible parts against the pre-occlusion model;
7. every particle votes for the observation maximising Eq. 26; the majority
   observation re-weights the particles; residual resampling; posterior mean;
8. reference model updated (``model_update_rate``) only while unoccluded; when
   fully occluded nothing is output (status ``"occluded"``), the particles are
   kept behind the occluders (their image span is the prior of the target);
   after ``frame_thresh`` frames the target is ``"lost"`` and searched for in
   the whole depth range by appearance.

Patch size by depth (:mod:`~algorithms.tracking.xz.size`): a
:class:`~algorithms.tracking.xz.appearance.SizeByDepth` table built from the
pinhole model of an average person (``person_height_m`` x ``person_width_m``;
not learnt from the scenarios' ground truth), rescaled to the target's own box
at initialisation and then by a running mean of its unoccluded patches
(``size_update_rate``); ``size_model=`` takes a table learnt with
``SizeByDepth.fit`` instead.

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

import numpy as np

from algorithms.filters.likelihoods import XZPositionLikelihood
from algorithms.filters.motion import XZMotion
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.base import TrackState
from algorithms.tracking.xz.appearance import SizeByDepth
from algorithms.tracking.xz.candidates import Candidate, SliceExtractor
from algorithms.tracking.xz.gating import Gate, TargetModel
from algorithms.tracking.xz.geometry import ImageGrid
from algorithms.tracking.xz.occlusion import Occluders, VisiblePart, fitted_velocity, occlusion_check
from algorithms.tracking.xz.params import XZTrackerParams
from algorithms.tracking.xz.preprocess import FramePreparer
from algorithms.tracking.xz.size import TargetSize
from sensors.errors import InputError
from sensors.records import RGBDFrame

INIT_MIN_PX = 10
"""Valid depth pixels the initial box must hold (half-resolution)."""
INIT_BIN_M = 0.05
"""Depth histogram bin (m) of the initial box; the target's depth is the mean within ``INIT_WINDOW_M`` of its mode."""
INIT_WINDOW_M = 0.15
DEFAULT_DT_S = 1.0 / 30.0
"""Time step (s) assumed when a frame's time does not advance (the Kinect's frame period)."""


class XZTracker:
    """The §3 x-z particle-filter tracker with occlusion handling (a :class:`~algorithms.tracking.base.Tracker`).

    ``params`` every threshold (:class:`XZTrackerParams`; units there); ``size_model`` a learnt
    size-by-depth table (default: the pinhole model of an average person); ``rng`` the run's
    generator, or a fresh one from ``seed``. Boxes are full-resolution pixels.
    """

    def __init__(self, params: XZTrackerParams | None = None, *, size_model: SizeByDepth | None = None,
                 rng: np.random.Generator | None = None, seed: int = 0):
        self.params = params if params is not None else XZTrackerParams()
        self.size_model = size_model
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.prepare = FramePreparer(self.params, self.rng)
        self.pf: ParticleFilter | None = None
        self.status = "lost"

    # --- start ----------------------------------------------------------------------
    def init(self, frame: RGBDFrame, box_xyxy) -> "XZTracker":
        """Start on the user-selected ``box_xyxy`` (px, full resolution)."""
        p = self.params
        K = frame.intrinsics
        self.grid = ImageGrid(K, p.downsample, p.min_depth_m)
        self.prepare.fit_floor(frame)
        D, C = self.prepare(frame)
        table = self.size_model or SizeByDepth.from_pinhole(K, p.person_height_m, p.person_width_m)
        self.size = TargetSize(table, K)
        bx = np.asarray(box_xyxy, float)
        hb = self.grid.clip_half(bx)
        if hb is None:
            raise InputError("init box", None, f"{tuple(float(v) for v in bx)} lies outside the image")
        z0 = self._init_depth(D, hb)
        x0m = (0.5 * (bx[0] + bx[2]) - K.cx) / K.fx * z0
        self.size.start(bx, z0)
        self.model = TargetModel(p).fit(D, C, hb, z0)
        self.extractor = SliceExtractor(p, self.grid, self.size, self.model.fill)
        self.gate = Gate(p, self.grid, self.size, self.model)
        self.visible = VisiblePart(p, self.grid, self.size)
        self.motion = XZMotion(p.sigma_vx, p.sigma_vz, p.sigma_pos_m, p.max_speed_mps)
        self.pf = ParticleFilter(self.motion, XZPositionLikelihood(p.sigma_xz_m), n_particles=p.n_particles,
                                 resampler="residual", ess_threshold=1.0, rng=self.rng)
        v = p.init_speed_std_mps
        self.pf.initialize_gaussian([x0m, 0.0, z0, 0.0], [p.init_x_std_m, v, p.init_z_std_m, v])
        self.occluders = Occluders(p, self.grid, self.size, self.extractor, self.rng)
        self._history = [(frame.t, x0m, z0)]
        self.t = frame.t
        self.n_full = 0
        self.n_missed = 0
        self.status = "tracking"
        return self

    def _init_depth(self, D, hb) -> float:
        """The target's depth (m) in the initial half box: the mode of its depths, refined by the mean
        around it (step i of the algorithm)."""
        p = self.params
        x0, y0, x1, y1 = hb
        patch = D[y0:y1, x0:x1]
        vals = patch[patch > 0]
        if vals.size < INIT_MIN_PX:
            raise InputError("init box", None, "holds too few valid depth pixels")
        hist, edges = np.histogram(vals, bins=np.arange(p.min_depth_m, p.max_depth_m + INIT_BIN_M, INIT_BIN_M))
        k = int(np.argmax(hist))
        zm = 0.5 * (edges[k] + edges[k + 1])
        return float(vals[np.abs(vals - zm) < INIT_WINDOW_M].mean())

    # --- one frame ------------------------------------------------------------------
    def update(self, frame: RGBDFrame) -> TrackState:
        """Track the target into ``frame``."""
        if self.pf is None:
            raise RuntimeError("init() first")
        p = self.params
        dt = frame.t - self.t
        if not dt > 0:
            dt = DEFAULT_DT_S
        self.t = frame.t
        D, C = self.prepare(frame)
        self.motion.scale_velocity_noise(p.occluded_noise_scale if self.n_full > 0 else 1.0)
        self.pf.predict(dt)
        est = self.pf.estimate()
        xp, zp = float(est[0]), float(est[2])
        pbox_full = self.size.box_from_xz(xp, zp)
        pbox = self.grid.clip_half(pbox_full)
        self.occluders.update(D, dt, pbox)
        occ_ratio, vis_frac = occlusion_check(D, pbox, pbox_full, zp, p, self.grid.s, self.model.fill)
        occluded = occ_ratio > p.thresh_occ
        if occluded:
            self.occluders.start(D, pbox, zp)
        searching = self.n_full > p.frame_thresh
        cands = self._candidates(D, C, xp, zp, dt, occluded, searching)
        if cands:
            status, box = self._observe(D, C, cands, occluded, searching, frame.t)
        else:
            status, box = self._unobserved(occluded, vis_frac, zp)
        self.status = status
        return self._output(box, status)

    def _candidates(self, D, C, xp, zp, dt, occluded, searching) -> list[Candidate]:
        """Scored candidates around the prediction ``(xp, zp)`` (m) -- or anywhere while searching."""
        p = self.params
        if searching:
            raw = self.extractor.extract(D, p.min_depth_m, p.max_depth_m, p.slice_step_m)
            gate = np.inf
        else:
            gate = p.gate_xz_m + p.gate_growth_mps * dt * (self.n_full + self.n_missed)
            z_lo, z_hi = zp + p.slice_min_m, zp + p.slice_max_m
            raw = self.extractor.extract(D, z_lo, z_hi, p.slice_step_m,
                                         self.grid.roi(xp, z_lo, z_hi, gate + p.roi_margin_m))
        cands = []
        for c in raw:
            if not self.extractor.plausible(c, xp, zp, gate):
                continue
            cands += [h for h in self.extractor.split(D, c) if not self.occluders.owns(h)]
        return self.gate.score(D, C, cands, xp, zp, occluded or self.n_full > 0, gate)

    def _observe(self, D, C, cands, occluded, searching, t) -> tuple[str, np.ndarray | None]:
        """Weight by the majority candidate; ``(status, box)``; learn from unoccluded views."""
        p = self.params
        if searching:
            best = max(cands, key=lambda c: c.ll_app)
            v = p.init_speed_std_mps
            self.pf.initialize_gaussian([best.x, 0.0, best.z, 0.0], [p.search_pos_std_m, v, p.search_pos_std_m, v])
            cands = [best]
        chosen, obs = self._vote(cands)
        self._reseed(obs)
        self.pf.update(obs)
        self.pf.resample(force=True)
        self.n_full = 0
        self.n_missed = 0
        est = self.pf.estimate()
        status = "occluded" if (occluded or chosen.partial) else "tracking"
        if chosen.partial or occluded:
            # output the visible part of the target
            box = self.visible.box(D, est[0], est[2], chosen.z)
            if box is None:                                  # only a sliver left: fully occluded
                status = "occluded"
        else:
            box = chosen.box.astype(float) * self.grid.s     # the depth-segmented patch itself
            self.size.update(box, chosen.z, p.size_update_rate)
        if status == "tracking":
            self._history.append((t, float(est[0]), float(est[2])))
            del self._history[:-p.velocity_window]
            hb = self.grid.clip_half(box)
            if hb is not None and p.model_update_rate > 0:
                self.model.update(D, C, hb, chosen.z, p.model_update_rate)
        return status, box

    def _vote(self, cands) -> tuple[Candidate, np.ndarray]:
        """Every particle votes for the candidate maximising Eq. 26; the winner and its ``(x, z)`` (m)."""
        obs = np.array([[c.x, c.z] for c in cands])
        ll_app = np.array([c.ll_app for c in cands])
        x = self.pf.particles
        d2 = (x[:, 0, None] - obs[None, :, 0]) ** 2 + (x[:, 2, None] - obs[None, :, 1]) ** 2
        L = ll_app[None, :] - d2 / (2 * self.params.sigma_xz_m ** 2)
        votes = np.bincount(np.argmax(L, axis=1), minlength=len(cands))
        win = int(np.argmax(votes))
        return cands[win], obs[win]

    def _reseed(self, obs) -> None:
        """Sensor resetting: if the chosen observation ``obs`` (m) lies far from every particle, replace
        ``reseed_fraction`` of them by samples around it (velocities kept), so the cloud can follow."""
        p = self.params
        x = self.pf.particles
        d2 = (x[:, 0] - obs[0]) ** 2 + (x[:, 2] - obs[1]) ** 2
        if d2.min() < (p.reseed_gate_sigmas * p.sigma_xz_m) ** 2 or p.reseed_fraction <= 0:
            return
        n = max(1, int(p.reseed_fraction * len(x)))
        idx = self.rng.choice(len(x), n, replace=False)
        self.pf.set_column(0, obs[0] + p.reseed_spread_sigmas * p.sigma_xz_m * self.rng.standard_normal(n), idx)
        self.pf.set_column(2, obs[1] + p.reseed_spread_sigmas * p.sigma_xz_m * self.rng.standard_normal(n), idx)

    def _unobserved(self, occluded, vis_frac, zp) -> tuple[str, np.ndarray | None]:
        """No candidate: fully hidden (coast behind the occluders), missed, or lost; ``(status, box)``."""
        p = self.params
        fully = occluded and vis_frac < p.full_visible_fraction
        if fully or self.n_full > 0:
            if self.n_full == 0:
                self._coast()
            self.n_full += 1
            if len(self.occluders):
                # the occluders' image spans are the prior of the hidden target (weights, not an observation)
                self.pf.add_log_prior(self.occluders.log_prior(self.pf.particles, zp))
                self.pf.resample()
            return ("lost" if self.n_full > p.frame_thresh else "occluded"), None
        self.n_missed += 1
        est = self.pf.estimate()
        if self.n_missed > p.max_missed:
            return "lost", None
        return "tracking", self.size.box_from_xz(est[0], est[2])

    def _coast(self) -> None:
        """On entering full occlusion: every particle's velocity <- the target's velocity fitted over the
        last unoccluded frames, so the hidden target coasts on its pre-occlusion motion rather than on
        velocities disturbed by partial views."""
        p = self.params
        v = fitted_velocity(self._history, p.velocity_window, p.coast_min_frames)
        if v is None:
            return
        n = self.pf.n_particles
        self.pf.set_column(1, v[0] + p.coast_speed_std_mps * self.rng.standard_normal(n))
        self.pf.set_column(3, v[1] + p.coast_speed_std_mps * self.rng.standard_normal(n))

    def _output(self, box, status) -> TrackState:
        est = self.pf.estimate()
        xz = None if box is None else (float(est[0]), float(est[2] + self.params.depth_offset_m))
        if box is not None:
            K = self.grid.K
            box = tuple(float(v) for v in np.clip(box, 0, [K.width, K.height, K.width, K.height]))
        return TrackState(box, xz, status, self.occluders.boxes())
