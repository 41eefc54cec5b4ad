""":class:`IRCameraState`: what the section 2.5 trackers return each frame, a :class:`TrackState` plus the fusion.

``mode`` names what produced the frame's box:

* ``"eq18"`` -- the camera tracker weighted by colour x HOG x IR proximity (the sensors agree);
* ``"eq19"`` -- colour x HOG only (the IR point is outside most patches: the sensors disagree; also every
  frame of the camera-only baseline);
* ``"lost"`` -- the camera's patches do not match the reference: the box is placed at the IR estimate and
  patches around it are searched;
* ``"restarted"`` -- a searched patch matched: the camera tracker restarts there;
* ``"ir"`` -- the IR-only baseline; ``"opencv"`` -- the OpenCV baseline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from algorithms.tracking.base import TrackState

Mode = Literal["eq18", "eq19", "lost", "restarted", "ir", "opencv"]
MODES: tuple[str, ...] = ("eq18", "eq19", "lost", "restarted", "ir", "opencv")


@dataclass(frozen=True)
class IRCameraState(TrackState):
    """One frame of a section 2.5 tracker.

    Inherited: ``box_xyxy`` (px; ``None`` once the object is reported lost), ``xz_m`` (the IR estimate in the
    camera's optical frame, (x right, z forward) m, or ``None``), ``status`` (``"tracking"``; ``"occluded"``
    while the lost-state search runs and the box is the IR estimate's; ``"lost"`` after ``max_iterations``
    frames without a match). Added: ``t`` (s) the frame time; ``mode`` (:data:`Mode`); ``ir_point_rig_m`` the
    IR tracker's estimate ``(x_right, y_forward)`` (m, rig frame) or ``None``; ``ir_point_px`` its Eqs. 8-11
    projection at the IR-plane height (px); ``ir_centre_px`` the point the fusion uses, the estimate carried to
    the box centre by the initial offset (px; equal to ``ir_point_px`` without the offset); ``ir_fresh``
    whether a point passed the IR gate within ``ir_stale_s`` (a stale estimate is not used by the fusion;
    ``None`` for trackers without IR);
    ``ir_camera_overlap`` (Eq. 16) and ``patch_matches`` (Eq. 17), fractions in [0, 1] (NaN where not
    computed; in the lost state ``patch_matches`` is over the searched patches); ``search_distance`` the best
    searched patch's ``d_ref`` (NaN outside the search); ``search_frames`` the algorithm box's ``t`` (frames
    searched so far, 0 outside the search); ``failures`` and ``restarts`` the counts since ``init``.
    """

    t: float = math.nan
    mode: Mode = "eq19"
    ir_point_rig_m: tuple[float, float] | None = None
    ir_point_px: tuple[float, float] | None = None
    ir_centre_px: tuple[float, float] | None = None
    ir_fresh: bool | None = None
    ir_camera_overlap: float = math.nan
    patch_matches: float = math.nan
    search_distance: float = math.nan
    search_frames: int = 0
    failures: int = 0
    restarts: int = 0
