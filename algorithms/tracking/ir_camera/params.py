""":class:`IRCameraParams`: every setting of the section 2.5 trackers, with its unit, written once.

The experiment tunes some of them on seeds that are not the reported ones; nothing else in the package holds
a default of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from algorithms.filters.resampling import RESAMPLERS
from sensors.errors import InputError


@dataclass(frozen=True)
class IRCameraParams:
    """Settings of the IR tracker, the camera tracker, their features, the fusion and the failure handling.

    **Secondary IR tracker** (rig frame, m): ``ir_n_particles``; ``ir_min_speed_mps``/``ir_max_speed_mps`` the
    omnidirectional model's speed range (Eqs. 11-12; the text's 0-45 cm/s, m/s); ``ir_sigma_m`` the Gaussian
    likelihood's sigma (Eq. 13, m); ``ir_gate_m`` the gate radius around the last estimate (m), widened by
    ``ir_gate_growth_mps`` (m/s) times the time since a point last passed the gate (a target the IR missed
    for a while can be that much further away) up to ``ir_gate_max_m`` (m; beyond it the beams mostly meet
    walls and furniture); ``ir_stale_s`` (s): an estimate with no point through the gate for longer is stale
    -- the text uses the IR "if these estimates would belong to an object", so a stale estimate neither
    weights the camera's particles (Eq. 19 is used) nor places the lost-state search (which then goes round
    the camera tracker's last estimate); ``ir_init_std_m`` the spread of the initial particles around the
    user's point (m); ``ir_resampler`` (residual in the text) and ``ir_ess_threshold`` (fraction of the
    particles; 1 = resample at every IR update, as the algorithm box).

    **Primary camera tracker** (image, px): ``n_particles``; ``init_std_px`` the spread of the initial
    particles around the user's box centre (px); ``position_noise_px``, ``velocity_noise_pxps``,
    ``acceleration_noise_pxps2`` the white process noise of the constant-acceleration model (Eqs. 14-15;
    px/sqrt(s), px/s/sqrt(s), px/s^2/sqrt(s)); ``camera_resampler`` and ``camera_ess_threshold``.

    **Patch features** (the box is the user's initial box, fixed in size): the colour histogram is the Pérez
    HSV histogram (``hue_bins`` x ``sat_bins`` hue-saturation bins for pixels with saturation >= ``sat_min``
    and value >= ``val_min`` (fractions of full scale), ``val_bins`` value bins for the others) over a grid of
    ``color_cells`` = (columns, rows) sub-boxes, concatenated and normalised to sum 1; HOG is Dalal-Triggs
    style: ``hog_cells`` = (columns, rows) cells over the box, ``hog_bins`` unsigned orientation bins
    (0-180 deg, linear interpolation between neighbouring bins, gradient-magnitude weighted), blocks of
    ``hog_block_cells`` x ``hog_block_cells`` cells with stride one cell, L2-Hys normalised with clipping at
    ``hog_clip``, the concatenation normalised to sum 1.

    **Likelihoods** (Eqs. 18-19): ``sigma_color`` (s1) and ``sigma_hog`` (s2) on the Bhattacharyya
    distances (dimensionless, in [0, 1]); ``sigma_ir_px`` (s3, px) on the distance between a patch centre and
    the projected IR point.

    **Fusion and failure handling** (the algorithm box): a patch *matches* the reference when its distance
    ``d_ref = sqrt((d_color^2 + d_hog^2) / 2)`` is below ``thresh_match_ref``; ``patch_matches`` (Eq. 17, the
    fraction of matching particles) above ``thresh_patch_matches`` keeps the camera tracker on, and then
    ``ir_camera_overlap`` (Eq. 16, the fraction of particles whose patch contains the projected IR point)
    above ``thresh_ir_camera_overlap`` selects Eq. 18, else Eq. 19; otherwise the object is lost and each
    frame ``n_search_patches`` patches are drawn around the IR estimate (Gaussian, ``search_std_px`` px per
    axis, plus one at the estimate) until one has ``d_ref <= thresh_restart`` (a high match score: the camera
    tracker restarts there) or ``max_iterations`` frames pass (the object is reported lost; with
    ``quit_when_lost`` the search then stops for good, as the text's "quit", else it goes on).
    ``ir_centre_offset``: carry the IR estimate to the box centre by the rig-frame offset between the
    user's point and the initial box's centre (measured once at ``init``), so that the projected IR point
    is where the box centre should be; ``False`` uses the plain Eqs. 8-11 projection of the IR-plane point.
    ``default_dt_s`` (s) is the frame interval used when two frames carry the same time.
    """

    ir_n_particles: int = 500
    ir_min_speed_mps: float = 0.0
    ir_max_speed_mps: float = 0.45
    ir_sigma_m: float = 0.05
    ir_gate_m: float = 0.5
    ir_gate_growth_mps: float = 0.45
    ir_gate_max_m: float = 1.5
    ir_stale_s: float = 1.0
    ir_init_std_m: float = 0.05
    ir_resampler: str = "residual"
    ir_ess_threshold: float = 1.0

    n_particles: int = 300
    init_std_px: float = 4.0
    position_noise_px: float = 40.0
    velocity_noise_pxps: float = 150.0
    acceleration_noise_pxps2: float = 300.0
    camera_resampler: str = "systematic"
    camera_ess_threshold: float = 1.0

    hue_bins: int = 8
    sat_bins: int = 4
    val_bins: int = 4
    sat_min: float = 0.1
    val_min: float = 0.2
    color_cells: tuple[int, int] = (1, 2)
    hog_cells: tuple[int, int] = (3, 6)
    hog_bins: int = 9
    hog_block_cells: int = 2
    hog_clip: float = 0.2

    sigma_color: float = 0.1
    sigma_hog: float = 0.1
    sigma_ir_px: float = 25.0

    thresh_match_ref: float = 0.4
    thresh_patch_matches: float = 0.1
    thresh_ir_camera_overlap: float = 0.5
    thresh_restart: float = 0.33
    max_iterations: int = 30
    n_search_patches: int = 100
    search_std_px: float = 20.0
    quit_when_lost: bool = False
    ir_centre_offset: bool = True
    default_dt_s: float = 1.0 / 30.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, list):                        # e.g. read from TOML or JSON
                value = tuple(value)
                object.__setattr__(self, f.name, value)
            if f.name in ("ir_resampler", "camera_resampler"):
                _check(value in RESAMPLERS, f.name, f"expected one of {sorted(RESAMPLERS)}, got {value!r}")
            elif isinstance(value, bool):
                continue
            elif isinstance(value, tuple):
                _check(len(value) == 2 and all(isinstance(v, int) and v >= 1 for v in value), f.name,
                       f"expected two integers >= 1, got {value!r}")
            elif isinstance(value, (int, float)):
                _check(value >= 0, f.name, f"expected a number >= 0, got {value!r}")
        for name in ("ir_n_particles", "n_particles", "n_search_patches", "hue_bins", "sat_bins", "val_bins",
                     "hog_bins", "hog_block_cells", "max_iterations"):
            _check(getattr(self, name) >= 1, name, f"expected an integer >= 1, got {getattr(self, name)!r}")
        for name in ("ir_sigma_m", "sigma_color", "sigma_hog", "sigma_ir_px", "default_dt_s"):
            _check(getattr(self, name) > 0, name, f"expected a number > 0, got {getattr(self, name)!r}")
        _check(self.ir_min_speed_mps <= self.ir_max_speed_mps, "ir_max_speed_mps", "must be >= ir_min_speed_mps")
        _check(self.ir_gate_m <= self.ir_gate_max_m, "ir_gate_max_m", "must be >= ir_gate_m")
        _check(min(self.hog_cells) >= self.hog_block_cells, "hog_block_cells", "must not exceed hog_cells")
        _check(self.hue_bins * self.sat_bins + self.val_bins <= 255, "hue_bins", "at most 255 colour bins")
        for name in ("ir_ess_threshold", "camera_ess_threshold", "sat_min", "val_min", "thresh_match_ref",
                     "thresh_patch_matches", "thresh_ir_camera_overlap", "thresh_restart"):
            _check(getattr(self, name) <= 1, name, f"expected a number in [0, 1], got {getattr(self, name)!r}")

    @property
    def n_color_bins(self) -> int:
        """Bins of one colour histogram (one sub-box)."""
        return self.hue_bins * self.sat_bins + self.val_bins


def _check(ok: bool, name: str, message: str) -> None:
    if not ok:
        raise InputError("IRCameraParams", name, message)
