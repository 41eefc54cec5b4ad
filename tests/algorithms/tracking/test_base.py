import dataclasses

import pytest

from algorithms.tracking.base import Tracker, TrackState
from algorithms.tracking.rgb import ColorHistogramPF, OpenCVTracker, opencv_tracker_available
from algorithms.tracking.xz import XZTracker


def test_track_state_is_a_frozen_record():
    s = TrackState((1.0, 2.0, 3.0, 4.0), (0.1, 2.0), "tracking")
    assert s.occluder_boxes == ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.status = "lost"


def test_every_image_tracker_is_a_tracker():
    trackers = [XZTracker(), ColorHistogramPF()]
    if opencv_tracker_available("MIL"):
        trackers.append(OpenCVTracker("MIL"))
    assert all(isinstance(t, Tracker) for t in trackers)
    assert not isinstance(object(), Tracker)
