import numpy as np
import pytest

from algorithms.metrics import tracking as tm
from algorithms.tracking.xz.appearance import PartModel, SizeByDepth, bhattacharyya_distance, chroma_bins, depth_hist
from sim.synthetic.xz_scene import KINECT, SynthPerson, occlusion_sequence, render_scene
from algorithms.tracking.xz.tracker import XZMotion, XZTracker
from sensors.errors import InputError


# --- size by depth ------------------------------------------------------------------------
def test_size_by_depth_interpolates_and_extrapolates():
    z = np.array([1.0, 1.0, 2.0, 2.0, 3.0])
    h = 400.0 / z                                     # a pinhole law: size ~ 1/z
    w = 120.0 / z
    m = SizeByDepth(bin_m=0.25).fit(z, h, w)
    assert m.depths_m_.tolist() == [1.0, 2.0, 3.0]   # averaged per depth bin
    hp, wp = m.predict([1.5, 2.0, 4.0, 0.5])
    assert hp[0] == pytest.approx(0.5 * (400 + 200))  # linear interpolation inside the table
    assert hp[1] == pytest.approx(200.0) and wp[1] == pytest.approx(60.0)
    assert hp[2] == pytest.approx(100.0, rel=1e-6)    # 1/z extrapolation beyond it
    assert hp[3] == pytest.approx(800.0, rel=1e-6)
    m2 = SizeByDepth.from_dict(m.to_dict())
    assert np.allclose(m2.predict(3.7)[0], m.predict(3.7)[0])
    with pytest.raises(InputError):
        SizeByDepth.from_dict({"bin_m": 0.25})


def test_size_by_depth_from_pinhole():
    m = SizeByDepth.from_pinhole(KINECT, 1.7, 0.5)
    h, w = m.predict(2.0)
    assert h == pytest.approx(KINECT.fy * 1.7 / 2.0, rel=1e-3) and w == pytest.approx(KINECT.fx * 0.5 / 2.0, rel=1e-3)


def test_histograms_and_parts():
    img = np.zeros((10, 10, 3), np.uint8)
    img[:, :5] = (200, 30, 30)
    img[:, 5:] = (30, 30, 200)
    b = chroma_bins(img, 8)
    dim = chroma_bins((img * 0.4).astype(np.uint8), 8)
    assert (b == dim).all()                           # rg chromaticity ignores a global dimming
    parts = PartModel(rows=1, cols=2, n_bins=64).fit(b, np.ones((10, 10), bool))
    rho, nvis = parts.match(b[:, :5], np.ones((10, 5), bool))
    assert nvis >= 1
    left_only = np.zeros((10, 10), bool)
    left_only[:, :5] = True
    rho, nvis = parts.match(b, left_only)
    assert nvis == 1 and rho == pytest.approx(1.0)
    h1 = depth_hist(np.full(100, 2.0), 2.0)
    assert h1.size == 50 and h1.sum() == pytest.approx(1.0)
    assert bhattacharyya_distance(h1, h1) == pytest.approx(0.0, abs=1e-6)


def test_motion_model_keeps_speed_sign():
    rng = np.random.default_rng(0)
    p = np.tile([0.0, 1.0, 2.0, -0.5], (1000, 1))
    XZMotion(0.01, 0.01, 0.0).propagate(p, 0.1, rng)
    assert p[:, 0].mean() == pytest.approx(0.1, abs=1e-3) and p[:, 2].mean() == pytest.approx(1.95, abs=1e-3)
    assert (p[:, 1] > 0).all() and (p[:, 3] < 0).all()


# --- the tracker on a synthetic occlusion sequence ---------------------------------------------------
def _run(frames, truth, **kw):
    tr = XZTracker(seed=0, **kw).init(frames[0], truth[0][0].image.box_xyxy)
    return [tr.update(f) for f in frames[1:]]


@pytest.fixture(scope="module")
def sequence():
    return occlusion_sequence(60, rng=np.random.default_rng(1))


def test_tracker_keeps_target_through_full_occlusion(sequence):
    frames, truth = sequence
    out = _run(frames, truth)
    vis = np.array([t[0].image.visible_fraction for t in truth[1:]])
    assert (vis == 0).any() and (vis[-10:] > 0.99).all()         # the sequence has a full occlusion
    boxes = [o.box_xyxy for o in out]
    gt = [t[0].image.box_xyxy for t in truth[1:]]
    for i in np.nonzero(vis >= 0.3)[0]:                        # visible frames: on the target
        best = max(tm.iou(np.array([boxes[i]]), np.array([gt[i]]))[0],
                   tm.iou(np.array([boxes[i]]), np.array([truth[i + 1][0].image.visible_box_xyxy]))[0])
        assert best > 0.5, (i, boxes[i], gt[i])
    for i in np.nonzero(vis == 0)[0]:                          # fully hidden: says so, no box
        assert boxes[i] is None and out[i].status in ("occluded", "lost")
    assert any(o.occluder_boxes for o in out)                  # an occluder track was started
    occ = [[t[1].image.box_xyxy] for t in truth[1:]]
    tboxes = [None if v == 0 else g for v, g in zip(vis, gt)]
    assert tm.occluder_switches(boxes, tboxes, occ)[0] == 0
    assert out[-1].status == "tracking"
    xz = np.array(out[-1].xz_m)
    assert np.hypot(*(xz - np.array(truth[-1][0].image.xz_m) - [0, 0.1])) < 0.15


def test_tracker_no_switch_to_occluder_dressed_alike():
    frames, truth = occlusion_sequence(60, rng=np.random.default_rng(2), same_colour=True)
    out = _run(frames, truth)
    vis = [t[0].image.visible_fraction for t in truth[1:]]
    tboxes = [None if v < 0.1 else t[0].image.box_xyxy for v, t in zip(vis, truth[1:])]
    occ = [[t[1].image.box_xyxy] for t in truth[1:]]
    ev = tm.evaluate([o.box_xyxy for o in out], [o.xz_m for o in out], [t[0].image for t in truth[1:]], occ)
    assert ev["switches"] == 0 and ev["success"] >= 0.9
    assert tm.occluder_switches([o.box_xyxy for o in out], tboxes, occ)[0] == 0


def test_tracker_reports_lost_when_target_leaves():
    # the target stops being rendered after frame 10 (it "vanishes"); nothing occludes it
    p = SynthPerson("target", x0=0.0, z0=2.5, vx=0.3, t_stop=1e9)
    frames, truth = render_scene([p], 20, rng=np.random.default_rng(0))
    empty, _ = render_scene([], 20, rng=np.random.default_rng(0))
    seq = frames[:10] + empty[10:]
    tr = XZTracker(seed=0, max_missed=3).init(seq[0], truth[0][0].image.box_xyxy)
    out = [tr.update(f) for f in seq[1:]]
    assert all(o.status == "tracking" and o.box_xyxy is not None for o in out[:8])
    assert out[-1].status == "lost" and out[-1].box_xyxy is None and out[-1].xz_m is None


def test_thresholds_are_named_parameters():
    tr = XZTracker(thresh_occ=0.2, frame_thresh=7, slice_step_m=0.25)
    assert tr.params["thresh_occ"] == 0.2 and tr.frame_thresh == 7
    for name in ("slice_min_m", "slice_max_m", "gate_xz_m", "color_gate", "depth_gate", "part_match_thresh",
                 "sigma_color", "sigma_depth", "sigma_xz_m", "occ_margin_m", "model_update_rate"):
        assert name in tr.params
    with pytest.raises(RuntimeError):
        XZTracker().update(None)
