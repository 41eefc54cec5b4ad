"""Step 6: the kNN classifier, its fast streaming path and its model files (JSON / npz, never pickle)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from algorithms.classification.ir_direction import MODEL_FORMAT, MotionDirectionClassifier, PipelineParams
from sensors.errors import InputError

from tests.algorithms.classification.ir_direction.helpers import toy_training


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_model_round_trip_gives_identical_predictions(tmp_path, suffix):
    rng = np.random.default_rng(0)
    X, y = toy_training(rng)
    clf = MotionDirectionClassifier(k=5, meta={"pipeline": PipelineParams().to_dict()}).fit(X, y)
    path = clf.save(tmp_path / f"model{suffix}")
    back = MotionDirectionClassifier.load(path)
    Q = rng.uniform(-1.5, 1.5, size=(500, 2))
    assert back.k == 5 and back.meta == clf.meta
    assert np.array_equal(back.predict(Q), clf.predict(Q))
    assert clf.score(X, y) > 0.9
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:     # plain arrays only, never pickle
            assert set(z.files) >= {"X", "y", "k"}


@pytest.mark.parametrize("scale", [True, False])
@pytest.mark.parametrize("k", [1, 3, 5])
def test_fast_predict_matches_sklearn(k, scale):
    rng = np.random.default_rng(k)
    X, y = toy_training(rng)
    clf = MotionDirectionClassifier(k=k, scale=scale).fit(X, y)
    Q = rng.uniform(-1.5, 1.5, size=(400, 2))
    assert np.array_equal(clf.predict_fast(Q), clf._knn.predict(Q))
    assert np.array_equal(clf.predict(Q[:3]), clf._knn.predict(Q[:3]))


def test_bad_model_files_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="not found"):
        MotionDirectionClassifier.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="bad.json"):
        MotionDirectionClassifier.load(bad)
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(InputError, match="format"):
        MotionDirectionClassifier.load(bad)
    bad.write_text(json.dumps({"format": MODEL_FORMAT, "k": 5, "X": [[0, 0]], "y": ["away"]}))
    with pytest.raises(InputError):
        MotionDirectionClassifier.load(bad)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(InputError, match="junk.npz"):
        MotionDirectionClassifier.load(junk)


def test_unknown_label_rejected():
    with pytest.raises(ValueError, match="unknown label"):
        MotionDirectionClassifier(k=1).fit([[0, 0], [1, 1]], ["away", "sideways"])


def test_unfitted_classifier_refuses():
    clf = MotionDirectionClassifier()
    with pytest.raises(RuntimeError, match="not fitted"):
        clf.predict([[0.0, 0.0]])
    with pytest.raises(RuntimeError, match="not fitted"):
        clf.to_dict()
    fitted = MotionDirectionClassifier(k=1).fit(*toy_training(np.random.default_rng(0), n=1))
    assert fitted.predict(np.zeros((0, 2))).shape == (0,)
    with pytest.raises(ValueError, match="at least k=5"):
        MotionDirectionClassifier(k=5).fit([[0, 0]], ["away"])
