"""The SVM: its operating point, its pickle-free model file (both formats), bad parameters."""

import json

import numpy as np
import pytest

from algorithms.detection.ir_peaks import FEATURE_NAMES, PeakClassifier, peak_features
from sensors.errors import InputError
from tests.algorithms.detection.ir_peaks import make_peaks as _peaks
from tests.algorithms.detection.ir_peaks import toy_training as _toy_training


def test_threshold_moves_the_operating_point_and_survives_save_load(tmp_path):
    X, y = _toy_training()
    base = PeakClassifier(class_weight="balanced").fit(X, y)
    d = base.decision_function(X)
    np.testing.assert_array_equal(base.predict(X), (d > 0).astype(int))
    thr = float(np.quantile(d, 0.7))
    fp = dict(time_window_s=0.75, sensor_reach=1, range_gate_m=0.5, same_sign=True, max_speed_mps=1.2)
    strict = PeakClassifier(class_weight="balanced", threshold=thr, feature_params=fp).fit(X, y)
    assert strict.predict(X).sum() < base.predict(X).sum()
    np.testing.assert_array_equal(strict.predict(X), (d > thr).astype(int))
    path = tmp_path / "m.npz"
    strict.save(path)
    again = PeakClassifier.load(path)
    assert again.threshold == thr and again.feature_params == fp
    np.testing.assert_array_equal(again.predict(X), strict.predict(X))
    pk = _peaks([0.0, 0.3, 0.6, 0.3], [3, 4, 5, 4], [2.0, 2.05, 2.1, 3.5])
    np.testing.assert_array_equal(again.features(pk), peak_features(pk, **fp))
    np.testing.assert_array_equal(again.predict_peaks(pk), strict.predict(peak_features(pk, **fp)))


def test_format_1_model_files_still_load(tmp_path):
    X, y = _toy_training()
    params = {"kernel": "rbf", "C": 1.0, "gamma": "scale", "class_weight": None,
              "features": list(FEATURE_NAMES), "format": "depthfusion.peak_svm/1"}
    path = tmp_path / "old.npz"
    np.savez(path, X=X, y=y, params=np.array(json.dumps(params)))
    old = PeakClassifier.load(path)
    assert old.threshold == 0.0 and old.feature_params["range_gate_m"] is None
    np.testing.assert_array_equal(old.predict(X), PeakClassifier().fit(X, y).predict(X))


def test_bad_classifier_parameters_raise_input_error():
    with pytest.raises(InputError):
        PeakClassifier(feature_params={"window": 3})
    with pytest.raises(InputError):
        PeakClassifier(class_weight="auto")
    with pytest.raises(InputError):
        PeakClassifier(threshold=float("nan"))


@pytest.mark.parametrize("kernel", ["rbf", "linear"])
def test_svm_save_load_round_trip(tmp_path, kernel):
    X, y = _toy_training()
    clf = PeakClassifier(kernel=kernel, class_weight="balanced").fit(X, y)
    assert (clf.predict(X) == y).mean() > 0.8
    path = tmp_path / "peaks_svm.npz"
    clf.save(path)
    again = PeakClassifier.load(path)
    Xq = np.random.default_rng(5).uniform(0, 6, (200, 4)) * [1, 0.3, 0.3, 0.5]
    np.testing.assert_array_equal(clf.predict(Xq), again.predict(Xq))
    np.testing.assert_array_equal(clf.pipeline_.decision_function(Xq), again.pipeline_.decision_function(Xq))
    # the file is plain arrays: it loads without pickle
    with np.load(path, allow_pickle=False) as z:
        assert set(z.files) == {"X", "y", "params"}


def test_svm_load_rejects_garbage(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not a model")
    with pytest.raises(InputError):
        PeakClassifier.load(bad)
