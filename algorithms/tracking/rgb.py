"""RGB baselines for the §3 experiment: an x-y colour-histogram particle filter and OpenCV's MIL tracker.

Both implement :class:`~algorithms.tracking.base.Tracker`: they take an
:class:`~sensors.records.RGBDFrame` (they use only ``color``; the depth only
to report an x-z position) and return a
:class:`~algorithms.tracking.base.TrackState` like the x-z tracker, so the
experiment scores them the same way. Neither has an "occluded" state: they
always report a box (status ``"tracking"``), which is exactly what the
Princeton scoring penalises on fully occluded frames.

:class:`ColorHistogramPF` is the classical colour-based particle filter
(Pérez et al. 2002; Nummiaro et al. 2003) on the project's particle-filter
core: state ``[u, u_dot, v, v_dot, log_s]`` (image centre in px, px/s, and
log box scale), constant-velocity motion with white acceleration noise
(:class:`~algorithms.filters.motion.ScaleConstantVelocity`), an HSV histogram
(``h_bins x s_bins`` hue-saturation plus ``v_bins`` value bins for the
unsaturated pixels) of each particle's box, likelihood
``exp(-d_B^2 / 2 sigma^2)`` with the Bhattacharyya distance ``d_B`` to the
reference histogram (:class:`~algorithms.filters.likelihoods.HistogramBoxLikelihood`).
Histograms are computed for all particles at once from a fixed ``grid x grid``
sampling of every box (one ``np.bincount``).
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from algorithms.filters.likelihoods import HistogramBoxLikelihood, box_histograms
from algorithms.filters.motion import ScaleConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.base import TrackState
from sensors.records import RGBDFrame


def hsv_bins(color_rgb: np.ndarray, h_bins: int = 10, s_bins: int = 10, v_bins: int = 10,
             s_min: float = 0.1, v_min: float = 0.2) -> np.ndarray:
    """Per-pixel bin index of the Pérez HSV histogram (``h_bins*s_bins + v_bins`` bins): uint8 when the bins
    fit in a byte, else int32. A pixel with saturation ``>= s_min`` and value ``>= v_min`` (fractions of 255)
    is chromatic, bin ``h_bin * s_bins + s_bin``; any other gets ``h_bins * s_bins + v_bin``."""
    hsv = cv2.cvtColor(np.ascontiguousarray(color_rgb), cv2.COLOR_RGB2HSV)   # H 0..179, S, V 0..255
    bins, ok, lut = _hsv_tables(int(h_bins), int(s_bins), int(v_bins), float(s_min), float(v_min))
    if lut is not None:
        # each channel mapped by its own table in one pass: H to h_bin * s_bins, S and V to their bins with
        # bit 7 set at or above their minimum -- then byte arithmetic decides each pixel's bin
        a, b, c = cv2.split(cv2.LUT(hsv, lut))
        chromatic = cv2.bitwise_and(b, c) >= 128
        return np.where(chromatic, cv2.add(a, cv2.bitwise_and(b, 127)),
                        cv2.add(cv2.bitwise_and(c, 127), h_bins * s_bins))
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    return np.where(ok[s, 0] & ok[v, 1], bins[h, 0] + bins[s, 1], h_bins * s_bins + bins[v, 2])


@functools.lru_cache(maxsize=8)
def _hsv_tables(h_bins: int, s_bins: int, v_bins: int, s_min: float, v_min: float):
    """:func:`hsv_bins`'s tables over the 256 values of a channel: ``(256, 3)`` int32 ``h_bin * s_bins`` (of H),
    ``s_bin`` (of S) and ``v_bin`` (of V); ``(256, 2)`` bool ``S >= s_min``, ``V >= v_min``; and the same packed as
    one ``(1, 256, 3)`` uint8 ``cv2.LUT`` table (the flags in bit 7), or ``None`` when the bins do not fit a byte."""
    x = np.arange(256)
    bins = np.stack([np.minimum(x * h_bins // 180, h_bins - 1) * s_bins, np.minimum(x * s_bins // 256, s_bins - 1),
                     np.minimum(x * v_bins // 256, v_bins - 1)], axis=1).astype(np.int32)
    ok = np.stack([x >= s_min * 255, x >= v_min * 255], axis=1)
    lut = None
    if h_bins * s_bins + v_bins <= 256 and s_bins <= 128 and v_bins <= 128:
        lut = bins.astype(np.uint8)[None].copy()
        lut[0, :, 1:] += 128 * ok.astype(np.uint8)
        lut.flags.writeable = False
    for t in (bins, ok):
        t.flags.writeable = False
    return bins, ok, lut


def box_to_xz(depth_m: np.ndarray, intrinsics, box) -> tuple[float, float] | None:
    """Camera-frame (x, z) in m of an image box: median valid depth of its central half, centre column."""
    if box is None:
        return None
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    a, b = int(max(0, x0 + w / 4)), int(min(depth_m.shape[1], x1 - w / 4))
    c, d = int(max(0, y0 + h / 4)), int(min(depth_m.shape[0], y1 - h / 4))
    patch = depth_m[c:d, a:b]
    vals = patch[patch > 0]
    if vals.size == 0:
        return None
    z = float(np.median(vals))
    return (0.5 * (x0 + x1) - intrinsics.cx) / intrinsics.fx * z, z


class ColorHistogramPF:
    """Classical x-y colour-histogram particle filter (baseline).

    ``n_particles``; ``accel_std_pxps2`` (px/s^2) white acceleration of the box
    centre; ``scale_std`` per-step random walk of the log box scale;
    ``sigma`` of the likelihood ``exp(-d_B^2 / 2 sigma^2)`` (``d_B`` in [0, 1]);
    ``grid`` the ``grid x grid`` sampling of each box; ``h_bins``, ``s_bins``,
    ``v_bins`` the HSV histogram's bins; ``model_update_rate`` (per frame) the
    blending of the reference histogram towards the estimate's (0 = fixed).
    """

    def __init__(self, *, n_particles: int = 200, accel_std_pxps2: float = 600.0, scale_std: float = 0.01,
                 sigma: float = 0.2, grid: int = 12, h_bins: int = 10, s_bins: int = 10, v_bins: int = 10,
                 model_update_rate: float = 0.0, rng: np.random.Generator | None = None, seed: int = 0):
        self.n_particles, self.accel_std, self.scale_std, self.sigma = n_particles, accel_std_pxps2, scale_std, sigma
        self.grid, self.h_bins, self.s_bins, self.v_bins = grid, h_bins, s_bins, v_bins
        self.n_bins = h_bins * s_bins + v_bins
        self.model_update_rate = model_update_rate
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.pf: ParticleFilter | None = None
        self.likelihood: HistogramBoxLikelihood | None = None

    def _hist(self, bins_img, u, v, w, h) -> np.ndarray:
        """The histogram of one box (centre ``u, v``, size ``w x h``, px)."""
        return box_histograms(bins_img, np.array([u]), np.array([v]), np.array([w]), np.array([h]), self.grid,
                              self.n_bins)[0]

    def init(self, frame: RGBDFrame, box_xyxy) -> "ColorHistogramPF":
        x0, y0, x1, y1 = (float(v) for v in box_xyxy)
        self.w0, self.h0 = max(x1 - x0, 2.0), max(y1 - y0, 2.0)
        self.t = frame.t
        bins_img = hsv_bins(frame.color, self.h_bins, self.s_bins, self.v_bins)
        uc, vc = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        ref = self._hist(bins_img, uc, vc, self.w0, self.h0)
        self.likelihood = HistogramBoxLikelihood(ref, (self.w0, self.h0), self.sigma, self.grid)
        self.pf = ParticleFilter(ScaleConstantVelocity(self.accel_std, self.scale_std), self.likelihood,
                                 n_particles=self.n_particles, resampler="systematic", ess_threshold=0.5, rng=self.rng)
        self.pf.initialize_gaussian([uc, 0.0, vc, 0.0, 0.0], [2.0, 20.0, 2.0, 20.0, 0.01])
        self.size = frame.color.shape[1], frame.color.shape[0]
        return self

    def update(self, frame: RGBDFrame) -> TrackState:
        if self.pf is None:
            raise RuntimeError("init() first")
        dt = frame.t - self.t
        dt = dt if dt > 0 else 1.0 / 30.0
        self.t = frame.t
        bins_img = hsv_bins(frame.color, self.h_bins, self.s_bins, self.v_bins)
        self.pf.predict(dt)
        self.pf.update(bins_img)
        self.pf.resample()
        u, _, v, _, ls = self.pf.estimate()
        s = float(np.exp(ls))
        w, h = self.w0 * s, self.h0 * s
        box = (u - w / 2, v - h / 2, u + w / 2, v + h / 2)
        if self.model_update_rate > 0:
            self.likelihood.blend(self._hist(bins_img, u, v, w, h), self.model_update_rate)
        box = tuple(float(b) for b in np.clip(box, 0, [self.size[0], self.size[1]] * 2))
        return TrackState(box, box_to_xz(frame.depth_m, frame.intrinsics, box), "tracking")


def opencv_tracker_available(name: str = "MIL") -> bool:
    """Whether this OpenCV build has ``Tracker<name>`` (e.g. ``"MIL"``)."""
    return hasattr(cv2, f"Tracker{name}") or hasattr(cv2, f"Tracker{name}_create")


class OpenCVTracker:
    """An OpenCV single-object RGB tracker (default ``"MIL"``: Babenko et al.'s multiple-instance learning).

    Uses ``cv2.TrackerMIL.create()`` (OpenCV >= 4.5) or ``cv2.TrackerMIL_create()``.
    A failed update gives status ``"lost"`` and no box.
    """

    def __init__(self, name: str = "MIL", seed: int = 0, *, search_window_px: int | None = None,
                 track_in_radius_px: float | None = None):
        """``search_window_px``, ``track_in_radius_px`` (MIL only; None: OpenCV's 25 px and 4 px): the size of
        the window searched for the target each frame and the radius positive samples are drawn in."""
        cls = getattr(cv2, f"Tracker{name}", None)
        self.mil_params = None
        if search_window_px is not None or track_in_radius_px is not None:
            if name != "MIL":
                raise ValueError("search_window_px and track_in_radius_px are MIL parameters")
            self.mil_params = cv2.TrackerMIL_Params()
            if search_window_px is not None:
                self.mil_params.samplerSearchWinSize = float(search_window_px)
            if track_in_radius_px is not None:
                self.mil_params.samplerTrackInRadius = float(track_in_radius_px)
        make = getattr(cls, "create", None) if cls is not None else None
        make = make or getattr(cv2, f"Tracker{name}_create", None)
        if make is None:
            raise RuntimeError(f"this OpenCV build ({cv2.__version__}) has no Tracker{name}")
        self.name, self._make, self.seed = name, make, int(seed)
        self.tracker = None

    def init(self, frame: RGBDFrame, box_xyxy) -> "OpenCVTracker":
        x0, y0, x1, y1 = (float(v) for v in box_xyxy)
        cv2.setRNGSeed(self.seed)   # MIL samples with OpenCV's global RNG: seed it for reproducible runs
        self.tracker = self._make(self.mil_params) if self.mil_params is not None else self._make()
        bgr = cv2.cvtColor(np.ascontiguousarray(frame.color), cv2.COLOR_RGB2BGR)
        w, h = max(int(round(x1 - x0)), 2), max(int(round(y1 - y0)), 2)
        self.tracker.init(bgr, (int(round(x0)), int(round(y0)), w, h))
        return self

    def update(self, frame: RGBDFrame) -> TrackState:
        if self.tracker is None:
            raise RuntimeError("init() first")
        bgr = cv2.cvtColor(np.ascontiguousarray(frame.color), cv2.COLOR_RGB2BGR)
        ok, (x, y, w, h) = self.tracker.update(bgr)
        if not ok:
            return TrackState(None, None, "lost")
        box = (float(x), float(y), float(x + w), float(y + h))
        return TrackState(box, box_to_xz(frame.depth_m, frame.intrinsics, box), "tracking")
