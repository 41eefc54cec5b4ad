"""Experiment ir-direction at reduced size, fixed seed: accuracy well above chance, no opposite confusions."""

from __future__ import annotations

import json

import numpy as np
import pytest

from algorithms.classification.ir_direction import LABELS
from scenarios.experiments import experiments


@pytest.fixture(scope="module")
def small_result():
    mod = experiments()["ir-direction"]
    return mod, mod.run(mod.Config(per_class=8, seed=1), progress=False)


def test_small_experiment_accuracy_and_keys(small_result):
    _, res = small_result
    assert set(res["accuracy"]) == {"1", "3", "5"} and set(res["cv_accuracy"]) == {"1", "3", "5"}
    assert res["n_train"] == 28 and res["n_test"] == 28
    assert res["confusion"]["labels"] == list(LABELS)
    cm = res["confusion"]["k5"]
    assert len(cm) == 7 and all(len(row) == 7 for row in cm)
    assert sum(map(sum, cm)) == res["n_test"] - res["n_missed"]
    # chance is 1/7 = 14 %
    assert res["accuracy"]["5"] >= 0.6
    assert all(v == 0 for v in res["opposite_confusions"].values())
    json.dumps(res)                       # JSON-able


def test_report_writes_plots_and_section(small_result, tmp_path):
    mod, res = small_result
    md = mod.report(res, tmp_path)
    assert md.startswith("## ir-direction")
    assert "93.6" in md and f"{100 * res['accuracy']['5']:.1f} %" in md
    assert (tmp_path / "ir_direction_features.png").stat().st_size > 1000
    assert (tmp_path / "ir_direction_confusion.png").stat().st_size > 1000


def test_the_data_set_does_not_depend_on_the_workers():
    from scenarios.experiments.ir_direction.data import make_dataset

    X1, y1, _ = make_dataset(1, seed=5, workers=1)
    X2, y2, _ = make_dataset(1, seed=5, workers=2)
    assert np.array_equal(X1, X2, equal_nan=True) and np.array_equal(y1, y2)
