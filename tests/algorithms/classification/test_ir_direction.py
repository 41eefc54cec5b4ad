"""Section 2.3 library: filtering, Eq. 2 clustering, Eq. 3 merging, features, kNN model files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from algorithms.classification.ir_direction import (
    LABELS,
    BackgroundFilter,
    Cluster,
    DirectionPipeline,
    MotionDirectionClassifier,
    PipelineParams,
    cluster_features,
    cluster_ranges,
    consensus_line,
    histogram_peaks,
    line_slope,
    merge_clusters,
    should_merge,
    split_in_time,
    theil_sen,
)
from sensors.errors import InputError
from sensors.formats.irlog import IRLog
from sensors.rig import IRSensorSpec, Rig

SENSOR_X = (0.1524, 0.3048, 0.4572)
NAMES = ("ir_left", "ir_middle", "ir_right")
WALL = 3.81


def rig() -> Rig:
    return Rig(name="t", ir_sensor=tuple(IRSensorSpec(name=n, position_m=(x, 0.0, 0.7376)) for n, x in zip(NAMES, SENSOR_X)))


def ideal_log(label: str, speed: float = 1.0, width: float = 0.3, duration: float = 10.0, t_mid: float = 5.0) -> IRLog:
    """Noise-free readings of a box person (lateral width ``width``) in front of a wall."""
    xc = SENSOR_X[1]
    heading = {"away": 90, "towards": -90, "left_to_right": 0, "right_to_left": 180,
               "diagonal_left_to_right": -45, "diagonal_right_to_left": 135}
    t, s, r = [], [], []
    for k in range(int(duration * 10)):
        tk = k / 10.0
        if label == "stationary":
            cx, cy = xc, 2.0
        else:
            h = math.radians(heading[label])
            # straight walks only during [t_mid - 1, t_mid + 1]; standing (out of the beams for crossings) otherwise
            tau = min(max(tk - t_mid, -1.0), 1.0)
            cx = xc + speed * tau * math.cos(h)
            cy = 2.2 + speed * tau * math.sin(h)
            if label in ("left_to_right", "right_to_left", "diagonal_left_to_right", "diagonal_right_to_left") and abs(tk - t_mid) > 1:
                cx = xc + 5.0
        for name, x in zip(NAMES, SENSOR_X):
            t.append(tk)
            s.append(name)
            r.append(cy if abs(x - cx) <= width / 2 else WALL)
    return IRLog(np.array(t), np.array(s, dtype=object), np.array(r), np.full(len(t), np.nan))


# --- histogram and Eq. 2 ---------------------------------------------------------------

def test_histogram_regional_peaks_of_a_made_up_range_set():
    counts, edges, peaks = histogram_peaks([1.0, 1.05, 1.1, 2.0, 2.05, 2.1, 2.12, 3.0], bin_width_m=0.5)
    assert counts.sum() == 8
    assert len(edges) == len(counts) + 1
    np.testing.assert_allclose(peaks, [1.25, 2.25, 3.25])


def test_histogram_peaks_are_suppressed_within_the_separation():
    r = [2.0, 2.0, 2.0, 2.3, 2.3, 3.5]
    _, _, plain = histogram_peaks(r, 0.1)
    _, _, nms = histogram_peaks(r, 0.1, min_separation_m=0.6)
    assert len(plain) == 3
    np.testing.assert_allclose(nms, [2.05, 3.55])


def test_eq2_clusters_a_made_up_range_set():
    labels = cluster_ranges([1.0, 1.05, 1.1, 2.0, 2.05, 2.1, 2.12, 3.0])
    assert labels.tolist() == [0, 0, 0, 1, 1, 1, 1, 2]


def test_eq2_forms_a_new_cluster_beyond_the_separation():
    # one seed at 1.0: 1.5 is within 2 ft of the running mean, 2.5 is not
    labels = cluster_ranges([1.0, 1.2, 1.5, 2.5, 2.6], seeds_m=[1.0], cluster_separation_m=0.6096)
    assert labels.tolist() == [0, 0, 0, 1, 1]
    # a tighter separation splits earlier
    labels = cluster_ranges([1.0, 1.2, 1.5, 2.5, 2.6], seeds_m=[1.0], cluster_separation_m=0.3)
    assert labels.tolist() == [0, 0, 1, 2, 2]


def test_eq2_clusters_are_tight():
    rng = np.random.default_rng(3)
    r = np.concatenate([rng.normal(1.5, 0.05, 20), rng.normal(2.6, 0.05, 20), rng.uniform(1.0, 3.6, 10)])
    labels = cluster_ranges(r)
    for k in np.unique(labels):
        members = r[labels == k]
        assert np.all(np.abs(members - members.mean()) < 0.6096)


# --- Eq. 3 -----------------------------------------------------------------------------------

def _cluster(t, y, x=0.3):
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    return Cluster(t, np.full(len(t), x), y, y, np.zeros(len(t), int))


def test_eq3_merges_the_range_bands_of_one_walker():
    a = _cluster([0.0, 0.1, 0.2, 0.3], [1.5, 1.6, 1.7, 1.8])
    b = _cluster([0.4, 0.5, 0.6], [1.95, 2.05, 2.15])
    assert should_merge(a, b)
    merged = merge_clusters([b, a])
    assert len(merged) == 1 and len(merged[0]) == 7
    assert np.all(np.diff(merged[0].t) >= 0)


@pytest.mark.parametrize("rule", ["junction", "nearest"])
def test_eq3_keeps_apart_what_no_walker_could_join(rule):
    a = _cluster([0.0, 0.1, 0.2], [1.5, 1.5, 1.5])
    # 0.6 s later: time gap too long
    assert not should_merge(a, _cluster([0.8, 0.9], [1.6, 1.6]), rule=rule)
    # 0.1 s later but 1.5 m further: faster than 2.44 m/s
    assert not should_merge(a, _cluster([0.3, 0.4], [3.0, 3.0]), rule=rule)
    # at the same time 1.5 m further: a second object
    assert len(merge_clusters([a, _cluster([0.0, 0.1, 0.2], [3.0, 3.0, 3.0])], rule=rule)) == 2
    # 0.3 s later and 0.5 m further: a brisk walker -> merge
    assert should_merge(a, _cluster([0.5, 0.6], [2.0, 2.1]), rule=rule)


def test_eq3_rules_differ_on_a_stray_reading():
    # band a ends with a stray reading at t = 0.5; band b starts at 0.3 right where a's walker went
    a = _cluster([0.0, 0.1, 0.2, 0.5], [1.5, 1.6, 1.7, 1.55])
    b = _cluster([0.3, 0.4], [1.95, 2.05])
    assert not should_merge(a, b, rule="junction")
    assert should_merge(a, b, rule="nearest")


# --- features ---------------------------------------------------------------------------

def test_slopes_of_a_known_line():
    t = np.linspace(0, 1, 11)
    assert line_slope(t, 2.0 - 1.25 * t) == pytest.approx(-1.25)
    assert line_slope([1.0, 1.0], [0.0, 5.0]) == 0.0
    y = 1.0 + 0.5 * t
    y[3] += 2.0                               # one outlier
    a, b = theil_sen(t, y)
    assert b == pytest.approx(0.5) and a == pytest.approx(1.0)
    c = _cluster(t, 3.0 - 0.8 * t, x=0.2)
    np.testing.assert_allclose(cluster_features(c), [0.0, -0.8], atol=1e-12)


def test_robust_lines_ignore_edge_readings():
    t = np.array([0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.3, 0.4])
    y = 2.0 - 0.5 * t
    y[:2] += [1.2, 0.9]                            # two mixed (person/wall) readings where the body enters
    a, b = consensus_line(t, y, tol=0.3)
    assert b == pytest.approx(-0.5) and a == pytest.approx(2.0)
    a_w, b_w = theil_sen(t, y, weighted=True)
    assert np.isfinite(a_w) and np.isfinite(b_w)
    assert consensus_line([1.0, 1.0], [2.0, 3.0], 0.1) == (2.5, 0.0)


def test_split_in_time_cuts_at_gaps():
    c = _cluster([0.0, 0.1, 0.2, 0.9, 1.0], [2.0, 2.0, 2.0, 2.0, 2.0])
    parts = split_in_time(c, 0.5)
    assert [len(p) for p in parts] == [3, 2]
    assert len(split_in_time(c, 1.0)) == 1


EXPECTED_SIGNS = {
    "away": (0, 1), "towards": (0, -1), "left_to_right": (1, 0), "right_to_left": (-1, 0),
    "diagonal_left_to_right": (1, -1), "diagonal_right_to_left": (-1, 1), "stationary": (0, 0),
}


@pytest.mark.parametrize("label", LABELS)
def test_feature_signs_per_direction_on_ideal_data(label):
    pipe = DirectionPipeline(rig())
    cs = pipe.clusters_between(ideal_log(label), 4.5, 5.5)
    assert cs, "no cluster found"
    c = max(cs, key=len)
    fx, fy = c.features
    sx, sy = EXPECTED_SIGNS[label]
    for value, sign in ((fx, sx), (fy, sy)):
        if sign == 0:
            assert abs(value) < 0.05
        else:
            assert value * sign > 0.2
    assert 1.0 < c.mean_range_m < 3.5


def test_pipeline_windows_cover_the_log_and_drop_the_wall():
    log = ideal_log("left_to_right")
    pipe = DirectionPipeline(rig(), PipelineParams(window_s=1.0, hop_s=0.5))
    starts = pipe.window_starts(log)
    assert starts[0] == 0.0 and starts[-1] + 1.0 >= log.t.max()
    cs = pipe.clusters(log)
    assert cs and all(c.mean_range_m < 3.6576 for c in cs)
    assert all(4.0 <= c.t_start and c.t_end <= 6.0 for c in cs)


# --- background filter -----------------------------------------------------------------------

def test_background_filter_fixed_and_learned():
    log = IRLog(np.array([0.0, 0.0, 0.1, 0.1, 0.2]), np.array(["a", "b", "a", "b", "a"], dtype=object),
                np.array([3.8, 2.9, 2.0, 0.5, 6.0]), np.full(5, np.nan))
    fixed = BackgroundFilter("fixed").transform(log)
    assert fixed.range_m.tolist() == [2.9, 2.0]          # wall above 12 ft, 0.5 and 6.0 out of the valid interval
    empty = IRLog(np.array([0.0, 0.0, 0.1, 0.1]), np.array(["a", "b", "a", "b"], dtype=object),
                  np.array([3.8, 3.0, 3.82, 3.02]), np.full(4, np.nan))
    learned = BackgroundFilter("learned", margin_m=0.3).fit(empty)
    assert learned.background_m_["a"] == pytest.approx(3.81)
    assert learned.transform(log).range_m.tolist() == [2.0]   # b's 2.9 is within 0.3 m of its 3.01 m background
    with pytest.raises(RuntimeError):
        BackgroundFilter("learned").transform(log)
    with pytest.raises(ValueError):
        BackgroundFilter("bogus")


# --- the classifier and its files -----------------------------------------------------------

def _toy_training(rng):
    centres = {lab: c for lab, c in zip(LABELS, [(0, 1), (0, -1), (1, 0), (-1, 0), (0.7, -0.7), (-0.7, 0.7), (0, 0)])}
    X, y = [], []
    for lab, c in centres.items():
        X.append(rng.normal(c, 0.2, size=(15, 2)))
        y += [lab] * 15
    return np.vstack(X), np.array(y)


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_model_round_trip_gives_identical_predictions(tmp_path, suffix):
    rng = np.random.default_rng(0)
    X, y = _toy_training(rng)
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
    X, y = _toy_training(rng)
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
    bad.write_text(json.dumps({"format": "depthfusion.ir_direction.knn", "k": 5, "X": [[0, 0]], "y": ["away"]}))
    with pytest.raises(InputError):
        MotionDirectionClassifier.load(bad)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(InputError, match="junk.npz"):
        MotionDirectionClassifier.load(junk)


def test_unknown_label_rejected():
    with pytest.raises(ValueError, match="unknown label"):
        MotionDirectionClassifier(k=1).fit([[0, 0], [1, 1]], ["away", "sideways"])
