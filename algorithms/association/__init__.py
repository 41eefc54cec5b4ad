"""Radar-vision data association (section 4.3): which radar range belongs to which camera box.

A single-element radar gives ranges without directions; a camera gives directions without ranges.
The modules of this room, by what they are:

* :mod:`~algorithms.association.size_law` -- Eq. 28: box area, the size constant and its calibration
  fit, relative depth ``v = sqrt(const / size)``, the rank order by box bottom;
* :mod:`~algorithms.association.rank_constrained` -- Eq. 29 solved exactly: the order-preserving DP
  (:func:`associate_rank_constrained`, :class:`Association`, :func:`cost_matrix`), and a brute-force
  reference solver for tests;
* :mod:`~algorithms.association.hungarian` -- the baseline without the rank order;
* :mod:`~algorithms.association.ground_plane` -- our extension's depth cues from where the box bottom
  meets a flat road, and their expected st. dev.;
* :mod:`~algorithms.association.rcs_prior` -- our extension's radar-amplitude cue: apparent RCS, the
  learned height-to-RCS prior, integration of return powers over scans;
* :mod:`~algorithms.association.positions` -- 3-D positions of associated detections;
* :mod:`~algorithms.association.validation` -- the input checks they share (one-line ``InputError``).

Boxes are ``(x0, y0, x1, y1)`` in pixels (image y down); ranges and depths in metres. Import from the
modules themselves; the names below are re-exported for interactive use.
"""

from algorithms.association.ground_plane import ground_plane_depth, ground_plane_range, ground_plane_sigma
from algorithms.association.hungarian import associate_hungarian
from algorithms.association.positions import positions_3d
from algorithms.association.rank_constrained import (
    Association,
    associate_rank_constrained,
    brute_force_rank_constrained,
    cost_matrix,
    order_preserving_dp,
)
from algorithms.association.rcs_prior import RcsPrior, apparent_rcs_db, integrate_amplitudes
from algorithms.association.size_law import (
    box_area_px2,
    fit_size_law,
    rank_by_bottom,
    relative_depth,
    size_constant_from_calibration,
)

__all__ = ["Association", "RcsPrior", "apparent_rcs_db", "associate_hungarian", "associate_rank_constrained",
           "box_area_px2", "brute_force_rank_constrained", "cost_matrix", "fit_size_law", "ground_plane_depth",
           "ground_plane_range", "ground_plane_sigma", "integrate_amplitudes", "order_preserving_dp",
           "positions_3d", "rank_by_bottom", "relative_depth", "size_constant_from_calibration"]
