"""Choosing the classifier: the threshold rule, grouped CV, and the whole selection on simulated walks."""

import numpy as np
import pytest

from algorithms.detection.ir_peaks import (PeakClassifier, PeakPipeline, grouped_cv_decision, peak_features, rates,
                                           select_and_fit, select_threshold)
from sensors.errors import InputError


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
        grouped_cv_decision(_Memo, X[:7], y[:7], groups[:7], 5)


@pytest.fixture(scope="module")
def training_walks():
    """``(peaks, labels)`` of 6 simulated walks (the training half of 12) on the section 2.4 rig."""
    from scenarios import load_rig
    from sim.indoor import walks

    rig = load_rig("sec2_4")
    lat = walks.lateral_positions(rig)
    runs = walks.simulate_walk_set(12, rig, seed=5)
    extractor = PeakPipeline().make_extractor()
    out = []
    for run in runs[:6]:
        pk = extractor.extract(run.t, run.sensor, run.range_m, lat)
        out.append((pk, walks.label_peaks(pk, run, lat)))
    return out


def test_selection_uses_grouped_cv_on_the_training_walks_only(training_walks):
    train = training_walks
    clf, fp, info = select_and_fit(train, PeakPipeline(max_cv_fpr=0.10))
    # the chosen operating point satisfies the CV-FPR constraint and is the best CV TPR in the grid
    assert info["cv_fpr"] <= 0.10 + 1e-12
    assert info["cv_tpr"] == max(r["cv_tpr"] for r in info["cv"])
    assert clf.threshold == info["threshold"] and clf.feature_params == fp
    assert len(info["cv"]) == len(list(PeakPipeline().feature_grid())) * len(list(PeakPipeline().svm_grid()))
    # recomputing the out-of-fold decisions of the chosen setting gives the same threshold
    X = np.concatenate([peak_features(pk, **fp) for pk, _ in train])
    y = np.concatenate([lab for _, lab in train])
    g = np.concatenate([np.full(len(lab), i) for i, (_, lab) in enumerate(train)])
    cw = None if info["class_weight"] == "none" else "balanced"
    dec = grouped_cv_decision(lambda: PeakClassifier(C=info["C"], gamma=info["gamma"], class_weight=cw), X, y, g, 5)
    assert select_threshold(dec, y, 0.10) == pytest.approx(info["threshold"])
    assert np.mean(dec[y == 0] > info["threshold"]) == pytest.approx(info["cv_fpr"])
    n_neg = int((y == 0).sum())
    assert n_neg * 0.10 >= 1 and info["criterion"].startswith("max CV TPR s.t.")   # the bound was in force
    # a stricter bound holds too; a bound finer than one noise peak falls back to the SVM boundary
    for bound in (0.05, 0.5 / n_neg):
        _, _, strict = select_and_fit(train, PeakPipeline(max_cv_fpr=bound))
        if n_neg * bound >= 1:
            assert strict["cv_fpr"] <= bound + 1e-12 and strict["cv_tpr"] <= info["cv_tpr"]
        else:
            assert strict["threshold"] == 0.0 and "boundary" in strict["criterion"]


def test_selection_on_too_little_data_falls_back_to_the_svm_boundary(training_walks):
    clf, fp, info = select_and_fit(training_walks[:1], PeakPipeline())      # one walk: no CV possible
    assert info["threshold"] == 0.0 and all(np.isnan(r["cv_tpr"]) for r in info["cv"])
    assert fp == next(PeakPipeline().feature_grid())                      # the first setting of the grid
    clf, fp, info = select_and_fit([], PeakPipeline())
    assert clf.predict(np.zeros((3, 4))).tolist() == [0, 0, 0]


def test_rates_and_confusion():
    r = rates([1, 1, 1, 0, 0], [1, 0, 1, 1, 0])
    assert r["tpr"] == pytest.approx(2 / 3) and r["fpr"] == pytest.approx(0.5)
    assert r["confusion"] == [[1, 1], [1, 2]]
    assert np.isnan(rates([0, 0], [0, 1])["tpr"]) and np.isnan(rates([1], [1])["fpr"])


def test_pipeline_grid_order_and_extractor():
    pipe = PeakPipeline(time_windows_s=(0.5, 1.0), sensor_reach=(1,), c_values=(1.0,), gammas=("scale",),
                        class_weights=(None, "balanced"))
    assert [fp["time_window_s"] for fp in pipe.feature_grid()] == [0.5, 1.0]
    assert all(fp["range_gate_m"] == 0.3 and fp["same_sign"] for fp in pipe.feature_grid())
    assert list(pipe.svm_grid()) == [(1.0, "scale", None), (1.0, "scale", "balanced")]
    ext = pipe.make_extractor()
    assert ext.window == 3 and ext.peak_threshold_mps == 3.0
