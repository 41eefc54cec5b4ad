"""The experiment's association and scoring on a dataset (scenarios/experiments/radar_vision/dataset.py): the
same methods, parameters and truth scoring as the experiment."""

from __future__ import annotations

import json

import numpy as np
import pytest

from algorithms.metrics.association import MATCH_MIN_IOU, RETURN_TOL_M
from scenarios.experiments.radar_vision.config import EXTENSION, GP_REFERENCE, METHODS
from scenarios.experiments.radar_vision.dataset import associate_dataset, load_rcs_prior, truth_targets
from sensors.errors import InputError
from tests.conftest import REPO


@pytest.fixture(scope="module")
def highway_dataset(tmp_path_factory):
    from scenarios.datasets.generate import generate

    return generate(REPO / "scenarios/highway/mixed_cars_trucks.toml", tmp_path_factory.mktemp("hw") / "a", seed=3,
                    timestamp=False)


def test_the_methods_on_a_generated_dataset_score_against_truth(highway_dataset):
    res = {m: associate_dataset(highway_dataset, m) for m in METHODS}
    s = res[EXTENSION]["summary"]
    assert s["method"] == EXTENSION and s["frames"] >= 2 and s["scored_vehicles"] >= 5
    assert s["accuracy"] >= res["hungarian"]["summary"]["accuracy"]
    assert s["accuracy"] >= 0.8
    for fr in res[EXTENSION]["frames"]:
        for d in fr["detections"]:
            if d["range_m"] is not None:
                # the 3-D position lies on the road and at the assigned range (ahead of the rig)
                x, y, z = d["position_rig_m"]
                assert abs(z) < 0.05 and y > 0


def test_reference_parameters_are_what_the_reference_run_selected():
    """``GP_REFERENCE`` (the associate command's extension) is the committed reference run's selection."""
    ref = json.loads((REPO / "results" / "radar-vision.json").read_text())
    assert {k: ref["extension"][k] for k in GP_REFERENCE} == GP_REFERENCE
    # the reference JSON's learned prior is accepted as the amplitude cue
    assert load_rcs_prior(REPO / "results" / "radar-vision.json").n_samples_ > 0


def test_truth_targets_use_the_experiments_thresholds():
    from sensors.records import GroundTruth, ImageTruth, RadarTruth

    def g(oid, box, r, returns=True):
        return GroundTruth(t=0.0, object_id=oid, cls="car", position_m=(0.0, 0.0, 0.0), heading_rad=0.0,
                           velocity_mps=(0.0, 0.0, 0.0), size_m=(4.5, 1.8, 1.5),
                           image=ImageTruth(box_xyxy=box, visible_fraction=1.0),
                           radar=RadarTruth(range_m=r, azimuth_rad=0.0, returns=returns))

    truths = [g("a", (0.0, 0.0, 10.0, 10.0), 20.0), g("b", (50.0, 0.0, 60.0, 10.0), 30.0, returns=False)]
    w = 10 * MATCH_MIN_IOU / 0.98  # just above the experiment's IoU threshold (below the 0.5 of a stricter rule)
    boxes = np.array([[0, 0, w, 10], [50, 0, 60, 10], [200, 200, 210, 210]], dtype=float)
    ids, want = truth_targets(boxes, truths, np.array([20.0 + 0.9 * RETURN_TOL_M, 45.0]))
    assert ids == ["a", "b", None] and want == [0, -1, -2]


def test_bad_options_are_one_line_errors(highway_dataset):
    with pytest.raises(InputError, match="--method"):
        associate_dataset(highway_dataset, "eq29")
    with pytest.raises(InputError, match="--rcs-prior"):
        associate_dataset(highway_dataset, "hungarian", rcs_prior=load_rcs_prior(REPO / "results/radar-vision.json"))
