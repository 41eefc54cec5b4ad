"""The HOG + linear SVM vehicle detector (algorithms/detection/hog.py): window convention, training on
rendered frames, box regression, model files."""

from __future__ import annotations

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
