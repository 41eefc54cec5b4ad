import numpy as np
import pytest

import json

from algorithms.detection.ir_peaks import (FEATURE_NAMES, PeakClassifier, PeakExtractor, Peaks, grouped_cv_decision,
                                 peak_features, select_threshold)
from sensors.errors import InputError
from sensors.records import IRReading


def _step_stream(n=60, step_at=30, before=4.5, after=2.0, noise=0.005, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    r = np.where(np.arange(n) >= step_at, after, before) + noise * rng.standard_normal(n)
    return t, r


def test_step_change_gives_one_peak_at_the_step():
    t, r = _step_stream()
    ext = PeakExtractor(window=5, std_threshold_m=0.05, peak_threshold_mps=1.0)
    tp, rp, gp = ext.extract_sensor(t, r)
    assert len(tp) == 1
    # the step happens between readings 29 (2.9 s) and 30 (3.0 s)
    assert abs(tp[0] - 2.95) < 0.11
    assert gp[0] < -1.0                       # range dropped: something appeared
    assert abs(rp[0] - 2.0) < 0.03            # near side of the step


def test_enter_and_leave_give_opposite_peaks():
    t = np.arange(80) * 0.1
    r = np.where((t >= 2.0) & (t < 5.0), 2.5, 5.5 + 3.0)   # background beyond range
    ext = PeakExtractor(window=3, std_threshold_m=0.05, peak_threshold_mps=2.0)
    tp, rp, gp = ext.extract_sensor(t, r)
    assert len(tp) == 2
    assert gp[0] < 0 < gp[1]
    np.testing.assert_allclose(rp, 2.5, atol=1e-9)
    assert abs(tp[0] - 1.95) < 0.11 and abs(tp[1] - 4.95) < 0.11


def test_noisy_windows_are_discarded():
    rng = np.random.default_rng(3)
    t = np.arange(40) * 0.1
    r = 3.0 + 0.5 * rng.standard_normal(40)                 # far noisier than the threshold
    ext = PeakExtractor(window=5, std_threshold_m=0.05)
    w = ext.window_values(t, r)
    assert len(w.kept) == 36
    assert not w.kept.any()
    assert np.isnan(w.value_m).all()
    assert len(ext.extract_sensor(t, r)[0]) == 0


def test_histogram_mode_value_beats_the_mean():
    t = np.arange(5) * 0.1
    r = np.array([2.001, 2.002, 2.004, 2.08, 2.1])            # std 0.043 < 0.05
    ext = PeakExtractor(window=5, std_threshold_m=0.05, bin_width_m=0.03)
    w = ext.window_values(t, r)
    assert w.kept.tolist() == [True]
    assert abs(w.value_m[0] - np.mean(r[:3])) < 1e-12          # the fullest bin's readings
    assert abs(w.value_m[0] - r.mean()) > 0.02
    assert abs(w.t[0] - 0.2) < 1e-12                         # window centre time


def test_out_of_range_readings_are_filtered():
    t = np.arange(5) * 0.1
    ext = PeakExtractor(window=5, std_threshold_m=0.05, min_range_m=1.0, max_range_m=5.5)
    w = ext.window_values(t, [2.0, 0.4, 2.01, 2.0, 2.0])    # one below the minimum range
    assert w.kept[0] and abs(w.value_m[0] - 2.0) < 0.01
    w = ext.window_values(t, [9.0, 12.0, 7.0, np.nan, 11.0])  # empty beam
    assert w.kept[0] and w.value_m[0] == 5.5
    w = PeakExtractor(window=5, no_return_as_max=False).window_values(t, [9.0, 12.0, 7.0, np.nan, 11.0])
    assert not w.kept[0]


def test_bad_parameters_raise_input_error():
    with pytest.raises(InputError):
        PeakExtractor(window=1)
    with pytest.raises(InputError):
        PeakExtractor(min_range_m=6.0, max_range_m=5.5)


def test_extract_readings_matches_column_api():
    t, r = _step_stream()
    t2, r2 = _step_stream(step_at=40, seed=1)
    readings = [IRReading(float(a), "ir0", float(b)) for a, b in zip(t, r)]
    readings += [IRReading(float(a) + 0.001, "ir1", float(b)) for a, b in zip(t2, r2)]
    ext = PeakExtractor()
    p1 = ext.extract_readings(readings, ["ir0", "ir1"], [-0.1, 0.1])
    p2 = ext.extract(np.r_[t, t2 + 0.001], np.r_[np.zeros(60, int), np.ones(60, int)], np.r_[r, r2], [-0.1, 0.1])
    assert len(p1) == 2
    np.testing.assert_allclose(p1.t, p2.t)
    assert p1.sensor.tolist() == [0, 1]
    np.testing.assert_allclose(p1.lateral_m, [-0.1, 0.1])


def _peaks(t, sensor, rng_m, spacing=0.2, grad=None):
    sensor = np.asarray(sensor)
    g = -np.ones(len(sensor)) if grad is None else np.asarray(grad, float)
    return Peaks(np.asarray(t, float), sensor, sensor * spacing, np.asarray(rng_m, float), g)


PLAIN = dict(sensor_reach=1, range_gate_m=None, same_sign=False, max_speed_mps=None)   # the text's neighbourhood


def test_features_on_hand_made_peaks():
    pk = _peaks([0.0, 0.5, 1.0, 0.5], [0, 1, 2, 7], [2.0, 2.3, 2.0, 3.0])
    f = peak_features(pk, time_window_s=0.6, **PLAIN)
    assert f.shape == (4, len(FEATURE_NAMES))
    # the middle peak sees both neighbours
    assert f[1, 0] == 2
    assert f[1, 1] == pytest.approx(np.std([2.0, 2.3, 2.0]))
    assert f[1, 2] == pytest.approx(np.hypot(0.2, 0.3))
    assert f[1, 3] == pytest.approx(0.06)       # residuals -0.1, 0.2, -0.1 about the flat fit
    # an end peak sees one neighbour; two points fit a line exactly
    assert f[0, 0] == 1 and f[0, 3] == pytest.approx(0.0, abs=1e-12)
    assert f[0, 1] == pytest.approx(0.15)
    # the isolated peak (sensor 7) has no neighbour
    assert f[3].tolist() == [0, 0, 0, 0]
    # sensors 0 and 2 are not neighbours of each other
    f_wide = peak_features(pk, time_window_s=5.0, **PLAIN)
    assert f_wide[0, 0] == 1


def test_collinear_peaks_fit_with_zero_error():
    pk = _peaks([0.0, 0.3, 0.6], [3, 4, 5], [2.0, 2.1, 2.2])
    f = peak_features(pk, time_window_s=1.0)
    assert f[1, 3] == pytest.approx(0.0, abs=1e-12)
    assert f[1, 1] > 0


def test_range_gate_drops_neighbours_at_another_range():
    # a person at 2 m crossing sensors 3, 4, 5; a burst at 3.5 m on sensor 4 meanwhile
    pk = _peaks([0.0, 0.3, 0.6, 0.3], [3, 4, 5, 4], [2.0, 2.05, 2.1, 3.5])
    plain = peak_features(pk, time_window_s=1.0, **PLAIN)
    refined = peak_features(pk, time_window_s=1.0)
    assert plain[3, 0] == 3 and plain[3, 1] > 0.5           # the burst inherits the person's peaks
    assert refined[3].tolist() == [0, 0, 0, 0]               # ... but nothing corroborates it
    assert refined[1, 0] == 2                                # the person's peaks still see each other
    assert refined[1, 1] == pytest.approx(np.std([2.0, 2.05, 2.1]))


def test_gradient_sign_counts_on_other_sensors_only():
    # sensor 4 enters (-) at 0 s and leaves (+) at 0.5 s; sensor 5 leaves (+) at 0.3 s
    pk = _peaks([0.0, 0.5, 0.3], [4, 4, 5], [2.0, 2.0, 2.0], grad=[-5.0, 5.0, 5.0])
    f = peak_features(pk, time_window_s=1.0, max_speed_mps=None)
    assert f[0, 0] == 1                  # its own leave peak only (the other sensor's peak has the other sign)
    assert f[1, 0] == 2                  # own enter peak + the other sensor's leave peak
    assert peak_features(pk, time_window_s=1.0, same_sign=False, max_speed_mps=None)[0, 0] == 2


def test_xt_gate_rejects_simultaneous_peaks_beams_apart():
    # sensors 0.4 m apart: at <= 1.5 m/s a walker needs >= 0.4 / 1.5 - 0.05 = 0.217 s between them
    fast = _peaks([1.0, 1.05], [2, 4], [4.8, 4.8])
    slow = _peaks([1.0, 1.5], [2, 4], [4.8, 4.8])
    assert peak_features(fast, time_window_s=1.0)[:, 0].tolist() == [0, 0]
    assert peak_features(slow, time_window_s=1.0)[:, 0].tolist() == [1, 1]
    assert peak_features(fast, time_window_s=1.0, max_speed_mps=None)[:, 0].tolist() == [1, 1]
    # reach: sensors 2 apart are neighbours with reach 2, not with reach 1
    assert peak_features(slow, time_window_s=1.0, sensor_reach=1)[:, 0].tolist() == [0, 0]


def test_select_threshold_meets_the_fpr_bound_and_maximises_tpr():
    rng = np.random.default_rng(1)
    y = np.r_[np.ones(300, int), np.zeros(137, int)]
    dec = np.r_[rng.normal(1.0, 1.0, 300), rng.normal(-1.0, 1.0, 137)]
    for max_fpr in (0.0, 0.05, 0.10, 0.3):
        thr = select_threshold(dec, y, max_fpr)
        fpr = np.mean(dec[y == 0] > thr)
        assert fpr <= max_fpr + 1e-12
        # any lower threshold (the next negative below) breaks the bound: the TPR is the best allowed
        lower = dec[y == 0][dec[y == 0] < thr]
        if len(lower):
            assert np.mean(dec[y == 0] >= thr) > max_fpr
    assert select_threshold(dec, y, 0.10) <= select_threshold(dec, y, 0.05)
    # no negatives: everything is accepted
    assert np.all(dec[y == 1] > select_threshold(dec[y == 1], y[y == 1], 0.1))
    with pytest.raises(InputError):
        select_threshold(dec, y, 1.5)


class _Memo:
    """A fake classifier: remembers the groups (column 0) it was trained on."""

    def fit(self, X, y):
        self.seen = set(np.asarray(X)[:, 0].tolist())
        return self

    def decision_function(self, X):
        return np.array([1.0 if g in self.seen else -1.0 for g in np.asarray(X)[:, 0]])


def test_grouped_cv_keeps_walks_together():
    groups = np.repeat(np.arange(12), 7)
    X = np.column_stack([groups, np.zeros((len(groups), 3))]).astype(float)
    y = np.tile([0, 1], len(groups) // 2 + 1)[: len(groups)]
    dec = grouped_cv_decision(_Memo, X, y, groups, n_splits=5)
    assert np.all(dec == -1.0)            # no peak was scored by a model that had seen its walk
    with pytest.raises(InputError):
        grouped_cv_decision(_Memo, X[:7], y[:7], groups[:7])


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


def _toy_training(seed=0):
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.integers(3, 7, 60), rng.uniform(0, 0.1, 60), rng.uniform(0.2, 0.4, 60), rng.uniform(0, 0.05, 60)])
    neg = np.column_stack([rng.integers(0, 3, 60), rng.uniform(0, 1.0, 60), rng.uniform(0, 1.0, 60), rng.uniform(0, 2.0, 60)])
    return np.vstack([pos, neg]), np.r_[np.ones(60, int), np.zeros(60, int)]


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


def test_experiment_selection_uses_cv_on_the_training_half_only():
    from scenarios.experiments import ir_peaks as E
    rig, runs = E.simulate_runs(12, seed=5, source="auto")
    pl = E.peaks_and_labels(runs, rig, PeakExtractor(**E.EXTRACTOR))
    train = pl[:6]
    clf, fp, info = E.select_and_fit(train, max_cv_fpr=0.10)
    # the chosen operating point satisfies the CV-FPR constraint and is the best CV TPR in the grid
    assert info["cv_fpr"] <= 0.10 + 1e-12
    assert info["cv_tpr"] == max(r["cv_tpr"] for r in info["cv"])
    assert clf.threshold == info["threshold"] and clf.feature_params == fp
    # recomputing the out-of-fold decisions of the chosen setting gives the same threshold
    X = np.concatenate([peak_features(pk, **fp) for pk, _ in train])
    y = np.concatenate([lab for _, lab in train])
    g = np.concatenate([np.full(len(lab), i) for i, (_, lab) in enumerate(train)])
    dec = grouped_cv_decision(lambda: PeakClassifier(C=info["C"], gamma=info["gamma"],
                                                     class_weight=None if info["class_weight"] == "none" else "balanced"),
                              X, y, g, 5)
    assert select_threshold(dec, y, 0.10) == pytest.approx(info["threshold"])
    assert np.mean(dec[y == 0] > info["threshold"]) == pytest.approx(info["cv_fpr"])
    n_neg = int((y == 0).sum())
    assert n_neg * 0.10 >= 1 and info["criterion"].startswith("max CV TPR s.t.")   # the bound was in force
    # a stricter bound holds too; a bound finer than one noise peak falls back to the SVM boundary
    for bound in (0.05, 0.5 / n_neg):
        _, _, strict = E.select_and_fit(train, max_cv_fpr=bound)
        if n_neg * bound >= 1:
            assert strict["cv_fpr"] <= bound + 1e-12 and strict["cv_tpr"] <= info["cv_tpr"]
        else:
            assert strict["threshold"] == 0.0 and "boundary" in strict["criterion"]
