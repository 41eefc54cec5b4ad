"""Shipped models: the motion-direction kNN is loaded, saved into a directory, and matches the code's defaults."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import MotionDirectionClassifier, PipelineParams
from scenarios.models import (
    IR_DIRECTION_MODEL,
    IR_DIRECTION_PER_CLASS,
    IR_DIRECTION_SEED,
    load_ir_direction_model,
    save_ir_direction_model,
)
from sensors.errors import InputError

from tests.algorithms.classification.ir_direction.helpers import toy_training


def test_the_shipped_model_was_trained_with_the_defaults():
    clf = load_ir_direction_model()
    assert clf.meta["seed"] == IR_DIRECTION_SEED and clf.meta["per_class"] == IR_DIRECTION_PER_CLASS
    assert PipelineParams.from_dict(clf.meta["pipeline"]) == PipelineParams()
    assert len(clf.y_) == 7 * IR_DIRECTION_PER_CLASS - clf.meta["n_missed"]


@pytest.mark.parametrize("fmt", ["json", "npz"])
def test_save_into_a_directory_and_load_it_back(tmp_path, fmt):
    clf = MotionDirectionClassifier(k=3).fit(*toy_training(np.random.default_rng(0)))
    path = save_ir_direction_model(clf, tmp_path / "a" / "b", fmt)
    assert path == tmp_path / "a" / "b" / f"{IR_DIRECTION_MODEL.stem}.{fmt}" and path.is_file()
    back = load_ir_direction_model(path)
    assert np.array_equal(back.X_, clf.X_) and back.k == 3


def test_bad_destinations_and_files(tmp_path):
    clf = MotionDirectionClassifier(k=1).fit(*toy_training(np.random.default_rng(0), n=1))
    with pytest.raises(InputError, match="format"):
        save_ir_direction_model(clf, tmp_path, "pickle")
    afile = tmp_path / "f"
    afile.write_text("")
    with pytest.raises(InputError, match="directory"):
        save_ir_direction_model(clf, afile)
    with pytest.raises(InputError, match="not found"):
        load_ir_direction_model(tmp_path / "missing.json")
