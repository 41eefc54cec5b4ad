"""The HOG + linear SVM vehicle detector (algorithms/detection/hog.py): window convention, training on
rendered frames, box regression, model files."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from algorithms.detection.hog import HOGVehicleDetector, square_box
from algorithms.metrics.boxes import box_iou
from sensors.errors import InputError


def test_square_box():
    assert square_box((0, 0, 10, 4)) == (0.0, -3.0, 10.0, 7.0)


@pytest.fixture(scope="module")
def rendered():
    """A few rendered frames of cars and trucks ahead (small, for speed)."""
    from sim.highway.camera import ForwardCamera
    from sim.highway.config import scenario_from_dict
    from sim.highway.traffic import HighwayTraffic

    sc = scenario_from_dict({"scenario": {"name": "hog"}, "road": {"lanes": 3},
                             "traffic": {"density_per_km_lane": 30.0, "ahead_m": [8.0, 45.0], "frames": 1,
                                         "class_mix": {"car": 0.7, "truck": 0.3}}})
    tr = HighwayTraffic(sc)
    cam = ForwardCamera(tr.rig.camera[0])
    frames = []
    for seed in range(9):
        tr.reset(seed=seed)
        obs = cam.observe(tr.step(), tr.ego_pose)
        frames.append((cam.render(obs, tr.ego_pose, tr.t, 3).image, obs))
    cam.close()
    return frames


def _good(obs):
    return [g for g in obs if g.image.box_xyxy is not None and g.image.visible_fraction > 0.8
            and g.image.in_image_fraction > 0.95 and max(g.image.box_xyxy[2] - g.image.box_xyxy[0],
                                                             g.image.box_xyxy[3] - g.image.box_xyxy[1]) >= 24]


def test_hog_detector_finds_a_vehicle_in_a_rendered_frame(rendered, tmp_path):
    det = HOGVehicleDetector(threshold=0.5)
    rng = np.random.default_rng(0)
    pos, neg = [], []
    for img, obs in rendered[:-1]:
        allb = np.array([square_box(g.image.box_xyxy) for g in obs if g.image.box_xyxy is not None]).reshape(-1, 4)
        for g in _good(obs):
            c = det.crop_for_training(img, g.image.box_xyxy)
            pos += [c, c[:, ::-1]]
        side = np.exp(rng.uniform(np.log(16), np.log(200), 40))
        xy = rng.uniform(0, 1, (40, 2)) * (np.array([640, 480]) - side[:, None] / 2)
        cand = np.c_[xy, xy + side[:, None]]
        cand = cand[box_iou(cand, allb).max(axis=1) < 0.2] if allb.size else cand
        neg += [det.crop_for_training(img, b) for b in cand]
    assert len(pos) >= 10
    det.fit(pos, neg)
    assert np.mean(det.decision_function(pos) > 0) > 0.9
    img, obs = rendered[-1]
    targets = _good(obs)
    assert targets, "the test frame needs a clearly visible vehicle"
    dets = det.detect(img)
    assert dets
    iou = box_iou(np.array([d.box_xyxy for d in dets]), np.array([square_box(g.image.box_xyxy) for g in targets]))
    assert iou.max() >= 0.4
    # model files are npz (no pickle) and round-trip exactly
    path = tmp_path / "hog.npz"
    det.save(path)
    again = HOGVehicleDetector.load(path)
    assert again.get_params() == det.get_params()
    np.testing.assert_array_equal(again.decision_function(pos[:4]), det.decision_function(pos[:4]))
    with np.load(path, allow_pickle=False) as z:
        assert set(z.files) == {"coef", "intercept", "params"}


def test_hog_model_file_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    with pytest.raises(InputError, match="bad.npz"):
        HOGVehicleDetector.load(bad)
    with pytest.raises(RuntimeError, match="not fitted"):
        HOGVehicleDetector().detect(np.zeros((64, 64, 3), np.uint8))


def test_box_regression_moves_jittered_windows_towards_the_true_box(rendered, tmp_path):
    """Trained on jittered square windows of some frames, the regressor brings held-out jittered windows'
    bottom edges (and boxes) closer to the true, non-square vehicle boxes."""
    det = HOGVehicleDetector()
    rng = np.random.default_rng(4)

    def jitter(frames):
        crops, wins, boxes, imgs = [], [], [], []
        for img, obs in frames:
            for g in _good(obs):
                x0, y0, x1, y1 = square_box(g.image.box_xyxy)
                side = x1 - x0
                for _ in range(8):
                    s2 = side * np.exp(rng.uniform(np.log(0.85), np.log(1.18)))
                    cx, cy = (x0 + x1) / 2 + rng.uniform(-0.15, 0.15) * side, (y0 + y1) / 2 + rng.uniform(-0.15, 0.15) * side
                    w = (cx - s2 / 2, cy - s2 / 2, cx + s2 / 2, cy + s2 / 2)
                    crops.append(det.crop_for_training(img, w))
                    wins.append(w)
                    boxes.append(g.image.box_xyxy)
                    imgs.append(img)
        return crops, np.array(wins), np.array(boxes), imgs

    crops, wins, boxes, _ = jitter(rendered[:-3])
    det.fit_box_regressor(crops, wins, boxes)
    _, twins, tboxes, timgs = jitter(rendered[-3:])
    assert len(twins) >= 16
    refined = np.vstack([det.refine(img, w) for img, w in zip(timgs, twins)])
    before = np.median(np.abs(twins[:, 3] - tboxes[:, 3]))
    after = np.median(np.abs(refined[:, 3] - tboxes[:, 3]))
    assert after < 0.7 * before
    assert np.mean(np.diag(box_iou(refined, tboxes))) > np.mean(np.diag(box_iou(twins, tboxes)))
    # the regressor travels with the model file
    det.coef_ = np.zeros_like(det.box_coef_[0])
    path = tmp_path / "hog.npz"
    det.save(path)
    again = HOGVehicleDetector.load(path)
    np.testing.assert_allclose(again.refine(timgs[0], twins[:1]), det.refine(timgs[0], twins[:1]))
    with pytest.raises(InputError, match="at least 2"):
        det.fit_box_regressor(crops[:1], wins[:1], boxes[:1])


def _scenes():
    """Grey test images: flat with a few rectangles and a blurred blob (a gradient at few pixels, the sparse
    path), uniform noise (a gradient everywhere, the dense path), and odd sizes (partial cells at the border)."""
    rng = np.random.default_rng(7)
    img = np.full((150, 203), 90, np.uint8)
    img[30:70, 40:110] = 160
    img[90:140, 150:190] = 20
    img[5:9, 0:3] = 250  # touches the image border
    blob = np.zeros_like(img)
    blob[60:120, 60:140] = 255
    soft = cv2.addWeighted(img, 1.0, cv2.GaussianBlur(blob, (0, 0), 3), 0.3, 0)
    return [img, soft, rng.integers(0, 256, (61, 77), dtype=np.uint8), img[:45, :33]]


@pytest.mark.parametrize("layout", [{}, {"window_px": 27, "cell_px": 3, "block_px": 9, "block_stride_px": 3},
                                    {"cell_px": 8, "block_px": 16, "block_stride_px": 8}, {"nbins": 12}],
                         ids=["detector", "3x3-cells-of-3", "cells-of-8", "12-bins"])
def test_sparse_hog_blocks_equal_opencvs_block_map(monkeypatch, layout):
    """hog_sparse's gradients are computeGradient's bit for bit, its blocks HOGDescriptor.compute's to float32
    rounding, and every block it leaves out is all zero."""
    from algorithms.detection import hog_sparse

    det = HOGVehicleDetector(**layout)
    c, bp, nbins = det.cell_px, det.block_px, det.nbins
    monkeypatch.setattr(hog_sparse, "DENSE_FRACTION", 1.0)  # the sparse path even on the noise image
    monkeypatch.setattr(hog_sparse, "DENSE_CELL_FRACTION", 1.0)
    hog = cv2.HOGDescriptor((bp, bp), (bp, bp), (c, c), (c, c), nbins)
    for img in _scenes():
        for level in (img, cv2.resize(img, None, fx=1.7, fy=1.7)):
            ref = det._block_map(level)
            shape, ids, feats = hog_sparse.level_blocks(level, c, bp // c, nbins)
            assert shape == ref.shape[:2]
            dense = np.zeros((shape[0] * shape[1], det._block_dim), np.float32)
            dense[ids] = feats
            np.testing.assert_allclose(dense.reshape(ref.shape), ref, rtol=0, atol=1e-6)
            assert np.count_nonzero(ref.reshape(-1, det._block_dim).any(axis=1)) == len(ids)
            h, w = (np.array(level.shape) - bp) // c * c + bp
            win = np.ascontiguousarray(level[:h, :w])
            grad, qangle = hog.computeGradient(win, None, None)
            y, x, q0, q1, g0, g1 = hog_sparse._gradients(win, nbins)
            assert np.array_equal(np.flatnonzero(grad.sum(axis=2)), y * w + x)
            assert np.array_equal(qangle[y, x, 0], q0) and np.array_equal(qangle[y, x, 1], q1)
            assert np.array_equal(grad[y, x, 0], g0) and np.array_equal(grad[y, x, 1], g1)


def test_sparse_hog_leaves_levels_with_gradients_everywhere_to_the_dense_path():
    from algorithms.detection import hog_sparse

    flat, _, noise, _ = _scenes()
    assert hog_sparse.level_blocks(flat, 4, 2, 9) is not None
    assert hog_sparse.level_blocks(noise, 4, 2, 9) is None  # most pixels have a gradient
    salt = np.full((96, 128), 100, np.uint8)
    salt.reshape(-1)[np.random.default_rng(0).choice(salt.size, salt.size // 50, replace=False)] = 200
    assert (cv2.absdiff(salt[:, 2:], salt[:, :-2]) > 0).mean() < hog_sparse.DENSE_FRACTION  # few pixels ...
    assert hog_sparse.level_blocks(salt, 4, 2, 9) is None  # ... but in most cells


@pytest.mark.parametrize("layout", [{}, {"block_stride_px": 8}], ids=["sparse", "unsupported-layout"])
def test_score_windows_and_detect_equal_the_per_level_reference(layout):
    """The fast scores are the reference's (OpenCV's block map of every whole level) to float32 rounding on
    sparse and dense images and on a layout hog_sparse does not handle, and detect thresholds them before NMS
    as detections_from_scores does. (Detections themselves can differ where two windows' scores tie to within
    rounding -- common on these flat synthetic images, rare on rendered frames; the experiment's frames are
    checked in tests/scenarios/experiments/radar_vision/test_hog_fast.py.)"""
    det = HOGVehicleDetector(min_side_px=20, max_side_px=120, threshold=0.2, **layout)
    rng = np.random.default_rng(3)
    det.coef_ = rng.normal(0, 0.1, det._blocks_per_window ** 2 * det._block_dim).astype(np.float32)
    det.intercept_ = -0.1
    n_dets = 0
    for img in _scenes():
        boxes, scores = det.score_windows(img)
        ref_boxes, ref_scores = det.score_windows_reference(img)
        assert len(scores) and np.array_equal(boxes, ref_boxes)
        np.testing.assert_allclose(scores, ref_scores, rtol=0, atol=1e-5)
        fast = [(d.box_xyxy, d.score) for d in det.detect(img)]
        assert fast == [(d.box_xyxy, d.score) for d in det.detections_from_scores(boxes, scores, img.shape)]
        n_dets += len(fast)
    assert n_dets > 0
    assert det.score_windows(np.zeros((16, 16), np.uint8))[0].shape == (0, 4)  # smaller than the window
