import numpy as np
import pytest

from algorithms.metrics import tracking as tm
from algorithms.tracking.rgb import ColorHistogramPF, OpenCVTracker, box_to_xz, hsv_bins, opencv_tracker_available
from sim.synthetic.xz_scene import SynthPerson, render_scene
from algorithms.tracking.base import TrackState


@pytest.fixture(scope="module")
def walk():
    return render_scene([SynthPerson("target", x0=-0.6, z0=2.5, vx=0.8)], 16, rng=np.random.default_rng(0))


def test_hsv_bins_range(walk):
    frames, _ = walk
    b = hsv_bins(frames[0].color)
    assert b.shape == frames[0].color.shape[:2] and b.min() >= 0 and b.max() < 110


def test_color_pf_tracks_unoccluded_walk(walk):
    frames, truth = walk
    tr = ColorHistogramPF(seed=0).init(frames[0], truth[0][0].image.box_xyxy)
    out = [tr.update(f) for f in frames[1:]]
    assert all(isinstance(o, TrackState) and o.status == "tracking" for o in out)
    io = tm.iou(tm.as_boxes([o.box_xyxy for o in out]), tm.as_boxes([t[0].image.box_xyxy for t in truth[1:]]))
    assert np.mean(io > 0.5) >= 0.8
    assert out[-1].xz_m is not None and abs(out[-1].xz_m[1] - 2.5) < 0.1


@pytest.mark.skipif(not opencv_tracker_available("MIL"), reason="no cv2.TrackerMIL in this OpenCV build")
def test_opencv_mil_api(walk):
    frames, truth = walk
    tr = OpenCVTracker("MIL").init(frames[0], truth[0][0].image.box_xyxy)
    out = [tr.update(f) for f in frames[1:5]]
    assert all(isinstance(o, TrackState) for o in out)
    assert all(o.box_xyxy is None or len(o.box_xyxy) == 4 for o in out)


@pytest.mark.skipif(not opencv_tracker_available("MIL"), reason="no cv2.TrackerMIL in this OpenCV build")
def test_opencv_mil_follows_a_moving_box_and_takes_its_parameters(walk):
    """MIL keeps an unoccluded walker (IoU > 0.5 on most frames); its search window is a real parameter: one too
    small for the walker's ~4 px per frame loses it."""
    frames, truth = walk
    gt = tm.as_boxes([t[0].image.box_xyxy for t in truth[1:]])

    def hits(**kw):
        tr = OpenCVTracker("MIL", seed=0, **kw).init(frames[0], truth[0][0].image.box_xyxy)
        out = [tr.update(f) for f in frames[1:]]
        return np.mean(tm.iou(tm.as_boxes([o.box_xyxy for o in out]), gt) > 0.5)

    assert hits() >= 0.8
    assert hits(search_window_px=25, track_in_radius_px=4.0) == hits()     # OpenCV's defaults, given explicitly
    assert hits(search_window_px=3) < hits()
    with pytest.raises(ValueError):
        OpenCVTracker("KCF", search_window_px=10)


def test_opencv_unknown_tracker():
    with pytest.raises(RuntimeError):
        OpenCVTracker("NoSuchTracker")


def test_box_to_xz(walk):
    frames, truth = walk
    x, z = box_to_xz(frames[0].depth_m, frames[0].intrinsics, truth[0][0].image.box_xyxy)
    assert abs(z - 2.5) < 0.05 and abs(x + 0.6) < 0.05
    assert box_to_xz(frames[0].depth_m, frames[0].intrinsics, None) is None
