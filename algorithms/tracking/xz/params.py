"""Every parameter of the section 3 x-z tracker, with its unit and default, in one frozen record.

:class:`XZTrackerParams` is what :class:`algorithms.tracking.xz.XZTracker`
takes; change a value with ``dataclasses.replace(XZTrackerParams(), thresh_occ=0.2)``
or ``XZTrackerParams(thresh_occ=0.2)``. Units: metres (``_m``), metres per
second (``_mps``), pixels (``_px``; of the full-resolution image unless said
otherwise), frames; ratios and fractions are dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass(frozen=True)
class XZTrackerParams:
    """Parameters of the x-z tracker (numbers refer to the dissertation's section 3).

    Particle filter (Eqs. 22-26)
        ``n_particles``; ``sigma_vx``, ``sigma_vz`` (m/s) speed noise per step;
        ``sigma_pos_m`` (m) position jitter per step; ``max_speed_mps`` (m/s);
        ``init_speed_std_mps`` (m/s) spread of the initial velocities;
        ``init_x_std_m``, ``init_z_std_m`` (m) spread of the initial positions;
        ``search_pos_std_m`` (m) spread of the positions when a lost target is found again;
        ``sigma_xz_m`` (m) sigma_3 of Eq. 26; ``reseed_fraction`` share of the particles
        re-drawn around an observation farther than ``reseed_gate_sigmas`` x sigma_3 from
        every particle, with spread ``reseed_spread_sigmas`` x sigma_3 (sensor resetting).

    Frames
        ``downsample`` (the tracker works on every ``downsample``-th pixel; "half-resolution"
        below); ``min_depth_m``, ``max_depth_m`` (m) the depth range kept;
        ``ground_threshold_m`` (m), ``ground_iterations`` of the RANSAC floor fit (section 3.3.2);
        ``gray_world`` divide each colour channel by its frame mean before the histograms.

    Candidates (depth slices)
        slices centred from ``slice_min_m`` to ``slice_max_m`` (m) around the predicted depth
        ``z_p``, every ``slice_step_m``, each ``slice_width_m`` deep (m); ``close_px`` (kx, ky)
        half-resolution px the slice masks are dilated by before labelling;
        ``min_blob_fraction`` smallest blob (share of a person's expected pixels); ``band_m``
        (m) depth band of a blob's own pixels;
        ``split_ratio`` blobs wider than this many person widths are split into person-wide
        hypotheses, each keeping at least ``split_min_fill`` of its share of the pixels;
        blobs within ``dedup_depth_m`` (m) in depth and above ``dedup_iou`` overlap are one;
        ``min_height_ratio`` smallest blob height (share of a person's);
        ``roi_margin_m`` (m) lateral margin of the searched image columns beyond the gate.

    Gating and scoring (two steps)
        ``gate_xz_m`` (m) x-z gate, growing by ``gate_growth_mps`` (m/s) while the target is
        unseen; ``gate_size_min``, ``gate_size_max`` a candidate's area (and height) relative
        to a person's; ``color_gate``, ``depth_gate`` largest Bhattacharyya distances of the
        colour / depth histograms; ``sigma_color``, ``sigma_depth`` their likelihood widths;
        ``color_bins`` rg-chromaticity bins per axis; ``depth_bins`` bins of the depth histogram
        (Fig. 18c), over ``depth_hist_half_range_m`` (m) either side of the target's depth.

    Occlusion (Eq. 21) and parts (section 3.3.3)
        ``occ_margin_m`` (m) how much nearer than the prediction a pixel must be to occlude;
        ``thresh_occ`` share of such pixels in the predicted box above which the target is
        occluded; ``full_visible_fraction`` visible share below which it is fully occluded;
        ``part_rows`` x ``part_cols`` part grid; ``part_match_thresh`` smallest mean
        Bhattacharyya coefficient of the visible parts; ``part_min_visible`` share of a part's
        reference pixels that makes it visible; a blob narrower than ``part_width_ratio`` of a
        person or smaller than ``part_area_ratio`` of one, with evidence of occlusion, is
        matched by parts; ``side_strip_px`` (half-resolution px) width of the strips beside a
        blob that show which side is hidden, by a share difference of ``hidden_side_margin``.

    Output while partly hidden
        the visible part: pixels within ``visible_band_m`` (m) of the target's depth inside
        its amodal box widened by ``visible_search_ratio`` of its width on each side; at least
        ``visible_min_px`` (half-resolution) such pixels; rows / columns holding at least
        ``visible_line_fraction`` of the fullest one's pixels.

    Full occlusion and loss
        ``frame_thresh`` frames hidden after which the target is lost and searched for in the
        whole depth range; ``max_missed`` frames without a candidate (unoccluded) before it
        is lost; ``velocity_window`` unoccluded frames the coasting velocity is fitted over
        (at least ``coast_min_frames``), particle speeds then spread by
        ``coast_speed_std_mps`` (m/s); ``occluded_noise_scale`` factor on the speed noise
        while hidden.

    Occluder tracks (small particle filters on the nearer blobs)
        at most ``max_occluders``, each ``occluder_particles`` particles; motion noise
        ``occluder_sigma_v_mps`` (m/s per step), ``occluder_sigma_pos_m`` (m),
        ``occluder_max_speed_mps`` (m/s); likelihood sigma ``occluder_sigma_xz_m`` (m); initial
        spread ``occluder_init_pos_std_m`` (m), ``occluder_init_speed_std_mps`` (m/s); a new
        track needs ``occluder_min_px`` (half-resolution) nearer pixels and a depth at least
        ``occluder_merge_depth_m`` (m) from every existing track; each frame a track looks for
        its blob in slices up to ``occluder_slice_half_m`` (m) either side of its depth, every
        ``occluder_slice_step_m`` (m), in the image columns seeing ``occluder_roi_half_width_m``
        plus ``roi_margin_m`` (m) either side of it within ``occluder_roi_depth_m`` (m) of its
        depth, preferring blobs at least ``occluder_body_height_ratio`` of a person tall, nearer
        than ``occluder_gate_m`` (m); it is dropped after ``occluder_max_missed`` frames without a blob or
        ``occluder_keep_frames`` frames away from the target. A candidate within
        ``band_m`` plus ``occluder_owned_depth_m`` (m) of a track and overlapping its box by more
        than ``occluder_owned_iou`` is the occluder's. While the target is fully hidden the
        particles outside every occluder's image span (widened by
        ``occluder_prior_margin_ratio`` person widths, and at least ``occluder_prior_behind_m``
        (m) behind it) get the log-prior ``occluder_prior_outside``.

    Size and model updates
        ``model_update_rate`` blending of the reference histograms and parts per unoccluded
        frame; ``size_update_rate`` blending of the target's size relative to the
        size-by-depth table; ``person_height_m``, ``person_width_m`` (m) the average person of
        the pinhole size table; ``depth_offset_m`` (m) added to the visible surface's depth
        to report the body's vertical axis.
    """

    # particle filter
    n_particles: int = 300
    sigma_vx: float = 0.05
    sigma_vz: float = 0.05
    sigma_pos_m: float = 0.01
    max_speed_mps: float = 2.5
    init_speed_std_mps: float = 0.5
    init_x_std_m: float = 0.03
    init_z_std_m: float = 0.05
    search_pos_std_m: float = 0.05
    sigma_xz_m: float = 0.12
    reseed_fraction: float = 0.3
    reseed_gate_sigmas: float = 2.0
    reseed_spread_sigmas: float = 0.5
    # frames
    downsample: int = 2
    min_depth_m: float = 0.4
    max_depth_m: float = 4.6
    ground_threshold_m: float = 0.05
    ground_iterations: int = 200
    gray_world: bool = True
    # candidates
    slice_min_m: float = -1.0
    slice_max_m: float = 2.0
    slice_step_m: float = 0.25
    slice_width_m: float = 0.5
    close_px: tuple[int, int] = (1, 3)
    min_blob_fraction: float = 0.06
    band_m: float = 0.3
    split_ratio: float = 1.4
    split_min_fill: float = 0.3
    dedup_depth_m: float = 0.2
    dedup_iou: float = 0.6
    min_height_ratio: float = 0.25
    roi_margin_m: float = 0.8
    # gating and scoring
    gate_xz_m: float = 0.6
    gate_growth_mps: float = 1.0
    gate_size_min: float = 0.25
    gate_size_max: float = 2.5
    color_gate: float = 0.6
    depth_gate: float = 0.8
    sigma_color: float = 0.2
    sigma_depth: float = 0.35
    color_bins: int = 8
    depth_bins: int = 50
    depth_hist_half_range_m: float = 0.5
    # occlusion and parts
    occ_margin_m: float = 0.3
    thresh_occ: float = 0.1
    full_visible_fraction: float = 0.15
    part_rows: int = 3
    part_cols: int = 2
    part_match_thresh: float = 0.75
    part_min_visible: float = 0.3
    part_width_ratio: float = 0.6
    part_area_ratio: float = 0.5
    side_strip_px: int = 8
    hidden_side_margin: float = 0.2
    # output while partly hidden
    visible_search_ratio: float = 0.25
    visible_min_px: int = 30
    visible_band_m: float = 0.2
    visible_line_fraction: float = 0.0
    # full occlusion and loss
    frame_thresh: int = 45
    max_missed: int = 3
    velocity_window: int = 15
    coast_min_frames: int = 5
    coast_speed_std_mps: float = 0.05
    occluded_noise_scale: float = 0.3
    # occluder tracks
    max_occluders: int = 3
    occluder_particles: int = 100
    occluder_sigma_v_mps: float = 0.2
    occluder_sigma_pos_m: float = 0.02
    occluder_max_speed_mps: float = 2.5
    occluder_sigma_xz_m: float = 0.15
    occluder_init_pos_std_m: float = 0.05
    occluder_init_speed_std_mps: float = 0.3
    occluder_min_px: int = 10
    occluder_merge_depth_m: float = 0.4
    occluder_slice_half_m: float = 0.25
    occluder_slice_step_m: float = 0.25
    occluder_roi_half_width_m: float = 0.5
    occluder_roi_depth_m: float = 0.5
    occluder_body_height_ratio: float = 0.4
    occluder_gate_m: float = 0.5
    occluder_max_missed: int = 10
    occluder_keep_frames: int = 20
    occluder_owned_depth_m: float = 0.1
    occluder_owned_iou: float = 0.3
    occluder_prior_outside: float = -4.0
    occluder_prior_margin_ratio: float = 0.35
    occluder_prior_behind_m: float = 0.1
    # size and model updates
    model_update_rate: float = 0.05
    size_update_rate: float = 0.1
    person_height_m: float = 1.70
    person_width_m: float = 0.50
    depth_offset_m: float = 0.1

    def __post_init__(self):
        for name in ("n_particles", "occluder_particles", "downsample", "color_bins", "depth_bins", "part_rows",
                     "part_cols"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("slice_step_m", "slice_width_m", "occluder_slice_step_m", "sigma_xz_m", "sigma_color",
                     "sigma_depth", "occluder_sigma_xz_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.min_depth_m < self.max_depth_m:
            raise ValueError(f"need 0 < min_depth_m < max_depth_m, got {self.min_depth_m}, {self.max_depth_m}")
        for name in ("model_update_rate", "size_update_rate", "reseed_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)}")

    @classmethod
    def names(cls) -> list[str]:
        """The parameter names, in declaration order."""
        return [f.name for f in fields(cls)]
