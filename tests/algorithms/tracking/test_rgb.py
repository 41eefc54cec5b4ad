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


def _hsv_bins_formula(rgb, h_bins, s_bins, v_bins, s_min, v_min):
    """The Pérez bins written out in numpy, pixel by pixel the definition :func:`hsv_bins` must keep."""
    import cv2

    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV).astype(np.int64)
    h = np.minimum(hsv[..., 0] * h_bins // 180, h_bins - 1)
    s = np.minimum(hsv[..., 1] * s_bins // 256, s_bins - 1)
    v = np.minimum(hsv[..., 2] * v_bins // 256, v_bins - 1)
    chromatic = (hsv[..., 1] >= s_min * 255) & (hsv[..., 2] >= v_min * 255)
    return np.where(chromatic, h * s_bins + s, h_bins * s_bins + v)


@pytest.mark.parametrize("bins", [(10, 10, 10, 0.1, 0.2), (4, 4, 4, 0.15, 0.25), (8, 4, 4, 0.0, 0.0),
                                  (16, 16, 16, 0.1, 0.2)])
def test_hsv_bins_equal_the_formula_on_every_24_bit_colour(bins):
    """Every RGB colour (a 4096 x 4096 image of all 2^24), through the table path (bins fitting a byte) and the
    plain path (16 x 16 + 16 = 272 bins)."""
    rgb = np.arange(1 << 24, dtype=np.uint32).view(np.uint8).reshape(4096, 4096, 4)[:, :, :3]
    got = hsv_bins(rgb, *bins)
    assert got.dtype == (np.uint8 if bins[0] * bins[1] + bins[2] <= 256 else np.int32)
    assert np.array_equal(got, _hsv_bins_formula(rgb, *bins))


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
