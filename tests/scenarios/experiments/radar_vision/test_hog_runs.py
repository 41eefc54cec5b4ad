"""The HOG run (scenarios/experiments/radar_vision/hog_runs.py, hog_training.py): a small run with box regression,
its report, the shipped detector."""

from __future__ import annotations

from algorithms.detection.hog import HOGVehicleDetector
from scenarios.experiments import radar_vision as rv
from scenarios.experiments.radar_vision.config import EXTENSION, HOG_MODEL
from scenarios.experiments.radar_vision.dataset import associate_dataset
from scenarios.experiments.radar_vision.hog_runs import run_hog
from scenarios.experiments.radar_vision.runs import RunResult
from tests.conftest import REPO
from tests.scenarios.experiments.radar_vision.conftest import small_config


def test_small_hog_run_refines_boxes_and_reports_both(tmp_path):
    art: dict = {}
    r = run_hog(8, 0, train_episodes=4, keep_examples=True, artefacts=art)
    v = r["vision"]
    assert v["box_regression"] and v["matched_detections"] > 0
    err = v["median_bottom_error_px"]
    assert err["refined"] < err["window"]
    uw = r["unrefined_windows"]
    assert set(uw["accuracy"]) == set(rv.METHODS)
    assert uw["size_constant_px2_m2"] != r["calibration"]["size_constant_px2_m2"]
    truth = rv.run(small_config(scenes=8, detector="truth", gp_calibration_scenes=8, fluctuation_check_scenes=0),
                   progress=False)
    md = rv.report(RunResult({**truth, "hog": r}, {**truth.artefacts, **art}), tmp_path)
    assert "without box regression" in md and "bounding-box regression" in md
    # this small run's detector is not the shipped one (trained on 30 episodes), and the report says so
    assert f"differs from the one shipped as `scenarios/models/{HOG_MODEL.name}`" in md
    assert (tmp_path / "radar_vision_hog_scenes.png").is_file() and not list(tmp_path.glob("*.npz"))
    # the trained detector runs on a dataset's images via `associate`
    from scenarios.datasets.generate import generate

    ds = generate(REPO / "scenarios/highway/same_size_cars.toml", tmp_path / "hw", seed=1, timestamp=False)
    res = associate_dataset(ds, EXTENSION, detector=art["hog"]["detector"])
    labels = {d["label"] for fr in res["frames"] for d in fr["detections"]}
    assert res["summary"]["frames"] >= 2 and labels <= {"vehicle"}


def test_the_shipped_detector_loads():
    det = HOGVehicleDetector.load(HOG_MODEL)
    assert det.box_coef_ is not None and det.threshold > 0
