"""What every single-target image tracker is: :class:`TrackState` (one output) and :class:`Tracker`.

A tracker is started on a box in one frame (``init``) and then fed one frame
at a time (``update``), each call returning a :class:`TrackState`. The x-z
tracker of section 3 (:class:`algorithms.tracking.xz.XZTracker`) and the RGB
baselines (:mod:`algorithms.tracking.rgb`) implement it, so one scoring loop
runs them all.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

from sensors.records import RGBDFrame

Status = Literal["tracking", "occluded", "lost"]
"""``"tracking"``: the target is seen; ``"occluded"``: it is (partly or fully) hidden and its position is
predicted; ``"lost"``: the tracker no longer knows where it is."""


@dataclass(frozen=True)
class TrackState:
    """One tracker output.

    ``box_xyxy`` ``(x0, y0, x1, y1)`` (px, full-resolution image) or None when
    the tracker reports no box (the target is hidden or lost); ``xz_m`` the
    target's camera-frame ``(x, z)`` (m) or None; ``status`` a :data:`Status`;
    ``occluder_boxes`` the boxes (px) of the occluders the tracker follows.
    """

    box_xyxy: tuple[float, float, float, float] | None
    xz_m: tuple[float, float] | None
    status: Status
    occluder_boxes: tuple[tuple[float, float, float, float], ...] = ()


@runtime_checkable
class Tracker(Protocol):
    """A single-target tracker on RGB-D frames (a colour-only tracker ignores the depth)."""

    def init(self, frame: RGBDFrame, box_xyxy) -> "Tracker":
        """Start on the target's box ``box_xyxy`` (px) in ``frame``; returns the tracker itself."""
        ...

    def update(self, frame: RGBDFrame) -> TrackState:
        """Track the target into the next ``frame``."""
        ...
