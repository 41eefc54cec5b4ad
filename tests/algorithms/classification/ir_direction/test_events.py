"""Step 8: per-window clusters joined into one answer per motion (``group_events``), on hand-made
clusters, noise-free logs and the shipped scenarios simulated."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import (
    LABELS,
    Cluster,
    DirectionPipeline,
    Event,
    MotionDirectionClassifier,
    PipelineParams,
    group_events,
    should_merge,
    within_reach,
)
from scenarios import DATA_DIR
from sensors.formats.irlog import IRLog, read_ir_csv

from tests.algorithms.classification.ir_direction.helpers import SENSOR_X, rig, toy_training, walk

SCENARIOS = DATA_DIR / "ir"


@pytest.fixture(scope="module")
def toy_classifier():
    """kNN on well separated toy slope clusters (m/s), one per class."""
    centres = [(0, 1), (0, -1), (0.6, 0), (-0.6, 0), (0.5, -0.6), (-0.5, 0.6), (0, 0)]
    return MotionDirectionClassifier(k=3).fit(*toy_training(np.random.default_rng(0), centres, n=10, sd=0.1))


# --- grouping on hand-made clusters ------------------------------------------------------------

def test_two_windows_of_one_walk_make_one_event(toy_classifier):
    def towards(t):
        return 3.0 - 1.0 * t

    a = walk(0.0, 0.9, towards, window=0.0)           # window [0, 1)
    b = walk(0.5, 1.4, towards, window=0.5)           # window [0.5, 1.5): shares 0.5 ... 0.9
    events = group_events([b, a], toy_classifier)
    assert len(events) == 1
    e = events[0]
    assert isinstance(e, Event) and len(e.clusters) == 2
    assert e.clusters[0] is a                          # in time order
    assert e.n_readings == 15                          # 10 + 10 readings, 5 seen by both windows
    assert (e.t_start, e.t_end) == (0.0, 1.4)
    np.testing.assert_allclose(e.features, [0.0, -1.0], atol=1e-9)
    assert e.range_m == pytest.approx(3.0 - 0.7)
    assert e.lateral_m == pytest.approx(SENSOR_X[1])
    assert e.label == "towards"
    d = e.to_dict()
    assert {"t_start", "t_end", "range_m", "lateral_m", "label", "n_readings"} <= set(d)


def test_adjacent_windows_join_but_a_gap_beyond_the_hop_splits(toy_classifier):
    def stand(t):
        return 2.0 + 0 * t

    a = walk(0.0, 0.9, stand)
    b = walk(1.3, 1.9, stand)                          # 0.4 s after a: within the 0.5 s hop
    c = walk(2.6, 3.0, stand)                          # 0.7 s after b: a new event
    events = group_events([a, b, c], toy_classifier)
    assert [len(e.clusters) for e in events] == [2, 1]
    assert all(e.label == "stationary" for e in events)
    assert len(group_events([a, b, c], toy_classifier, max_gap_s=1.0)) == 1


def test_two_people_at_different_ranges_are_two_events(toy_classifier):
    near = [walk(w, w + 0.9, lambda t: 1.5 + 0 * t, window=w) for w in (0.0, 0.5, 1.0)]
    far = [walk(w, w + 0.9, lambda t: 3.0 + 0 * t, sensor=2, x=SENSOR_X[2], window=w) for w in (0.0, 0.5, 1.0)]
    events = group_events(near + far, toy_classifier)
    assert len(events) == 2
    assert sorted(round(e.range_m, 6) for e in events) == [1.5, 3.0]
    assert all(e.n_readings == 20 and e.label == "stationary" for e in events)
    # a walker's reach in 0.1 s is 0.24 m: 1.5 m apart at the same instants is never one person
    assert not within_reach(near[0], far[0])


def test_lateral_continuity(toy_classifier):
    left = walk(0.0, 0.9, lambda t: 2.0 + 0 * t, x=-1.0)
    right = walk(0.5, 1.4, lambda t: 2.0 + 0 * t, x=1.0, sensor=2)
    assert not within_reach(left, right)
    assert within_reach(left, right, lateral=False)
    assert len(group_events([left, right], toy_classifier)) == 2
    assert len(group_events([left, right], toy_classifier, lateral=False)) == 1


def test_within_reach_without_lateral_is_eq3_nearest():
    rng = np.random.default_rng(5)
    agree = 0
    for _ in range(300):
        ta = np.sort(rng.uniform(0, 1, 4))
        tb = np.sort(rng.uniform(0, 2, 3))
        a = Cluster(ta, np.zeros(4), rng.uniform(1, 3, 4), np.zeros(4), np.zeros(4, int))
        b = Cluster(tb, np.ones(3), rng.uniform(1, 3, 3), np.zeros(3), np.zeros(3, int))
        got = within_reach(a, b, max_gap_s=0.5, lateral=False)
        assert got == should_merge(a, b, rule="nearest")
        agree += got
    assert 0 < agree < 300                              # both outcomes exercised


def test_mislabelled_edge_windows_join_the_crossing(toy_classifier):
    # a right-to-left crossing: the first and last windows catch a few readings and get other labels
    start = walk(3.6, 3.9, lambda t: 2.0 + 0 * t, x=SENSOR_X[2], sensor=2, label="diagonal_left_to_right")
    middle = Cluster.concat([walk(3.7, 3.9, lambda t: 2.0 + 0 * t, x=SENSOR_X[2], sensor=2),
                             walk(3.9, 4.1, lambda t: 2.0 + 0 * t, x=SENSOR_X[1], sensor=1),
                             walk(4.1, 4.2, lambda t: 2.0 + 0 * t, x=SENSOR_X[0], sensor=0)])
    middle.label = "right_to_left"
    end = walk(4.0, 4.4, lambda t: 2.0 + 0 * t, x=SENSOR_X[0], sensor=0, label="diagonal_right_to_left")
    for method in ("refit", "vote"):
        events = group_events([start, middle, end], toy_classifier, label_method=method)
        assert len(events) == 1
        assert events[0].label == "right_to_left"
        assert len(events[0].clusters) == 3
    e = group_events([start, middle, end], toy_classifier)[0]
    assert e.features[0] < -0.3 and abs(e.features[1]) < 1e-9
    assert e.votes == {"diagonal_left_to_right": 4, "right_to_left": len(middle), "diagonal_right_to_left": 5}


def test_vote_weighs_by_readings_and_refit_needs_a_classifier():
    a = walk(0.0, 0.6, lambda t: 2.0 + 0 * t, label="away")            # 7 readings
    b = walk(0.4, 0.9, lambda t: 2.0 + 0 * t, label="towards")         # 6 readings
    c = walk(0.8, 1.0, lambda t: 2.0 + 0 * t, label="away")            # 3 readings
    # all runs are shorter than 1 s: one event
    (e,) = group_events([a, b, c], label_method="vote")
    assert e.label == "away" and e.votes == {"away": 10, "towards": 6}
    (e,) = group_events([a, b, c], label_method="refit")
    assert e.label is None and np.all(np.isfinite(e.features))
    with pytest.raises(ValueError, match="label_method"):
        group_events([a], label_method="mean")
    assert group_events([]) == []


def test_unlabelled_clusters_without_a_classifier_give_one_event_per_track():
    a = walk(0.0, 0.9, lambda t: 2.0 + 0 * t)
    b = walk(0.5, 1.4, lambda t: 2.0 + 0.5 * (t - 0.5))
    (e,) = group_events([a, b])
    assert e.label is None and len(e.clusters) == 2 and e.votes == {}


def test_stand_walk_away_stand_is_three_events(toy_classifier):
    """Long phases of one object split where its motion changes (noise-free box person)."""
    t, s, r = [], [], []
    for k in range(100):
        tk = k / 10.0
        y = 1.5 + 1.0 * min(max(tk - 3.0, 0.0), 2.0)              # stands at 1.5 m, walks away at 1 m/s, stands at 3.5 m
        for name in ("ir_left", "ir_middle", "ir_right"):
            t.append(tk)
            s.append(name)
            r.append(y)
    log = IRLog(np.array(t), np.array(s, dtype=object), np.array(r), np.full(len(t), np.nan))
    events = DirectionPipeline(rig(), classifier=toy_classifier).events(log)
    assert [e.label for e in events] == ["stationary", "away", "stationary"]
    away = events[1]
    assert away.t_start <= 3.0 and away.t_end >= 5.0
    assert 0.6 < away.features[1] < 1.1
    # without phases (min_phase_s huge) the whole log is one event
    assert len(DirectionPipeline(rig(), classifier=toy_classifier).events(log, min_phase_s=1e9)) == 1


# --- simulated crossings of the shipped scenarios ----------------------------------------------------

SCENARIO_NAMES = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
CROSSINGS = {"left_to_right", "right_to_left", "diagonal_left_to_right", "diagonal_right_to_left"}


def _motion_interval(scenario) -> tuple[float, float]:
    tr = scenario.person[0].trajectory
    if tr.kind == "stationary":
        return 0.0, scenario.scenario.duration_s
    return tr.start_time_s, tr.start_time_s + tr.distance_m / tr.speed_mps


def _covering(events, interval):
    """The event overlapping the motion interval the longest (None if none does)."""
    best, overlap = None, 0.0
    for e in events:
        o = min(e.t_end, interval[1]) - max(e.t_start, interval[0])
        if o > overlap:
            best, overlap = e, o
    return best


@pytest.fixture(scope="module")
def model_and_params():
    from scenarios.models import load_ir_direction_model

    clf = load_ir_direction_model()
    return clf, PipelineParams.from_dict(clf.meta["pipeline"])


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """Each shipped scenario simulated at its own seed by ``depthfusion generate``'s code."""
    from scenarios.datasets.generate import generate

    root = tmp_path_factory.mktemp("ir_events")
    return {name: generate(SCENARIOS / f"{name}.toml", root / name, progress=False) for name in SCENARIO_NAMES}


def test_seven_shipped_scenarios():
    assert len(SCENARIO_NAMES) == 7 and set(SCENARIO_NAMES) == set(LABELS)


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_the_event_of_the_motion_carries_the_scenario_label(name, generated, model_and_params):
    # measured at the scenarios' own seed (0): all 7 right with refit (and with vote)
    from scenarios.datasets.loader import load_scenario

    clf, params = model_and_params
    loaded = load_scenario(SCENARIOS / f"{name}.toml")
    log = read_ir_csv(generated[name] / "ir.csv", loaded.rig)
    events = DirectionPipeline(loaded.rig, params, classifier=clf).events(log)
    iv = _motion_interval(loaded.scenario)
    e = _covering(events, iv)
    assert e is not None, "no event during the motion"
    assert e.label == loaded.scenario.scenario.label == name
    if name in CROSSINGS:
        assert len(events) == 1                         # one answer for the crossing, edge windows included
        assert len(e.clusters) >= 2 and e.n_readings < sum(len(c) for c in e.clusters)
        assert 1.7 < e.range_m < 2.6
    elif name == "stationary":
        assert len(events) == 1 and e.t_end - e.t_start > 9.0
    else:                                               # stands, walks, stands: the walk is its own event
        assert [x.label for x in events] == ["stationary", name, "stationary"]
        assert e.t_start <= iv[0] + 0.1 and e.t_end >= iv[1] - 0.1


def test_refit_on_other_noise_seeds(model_and_params):
    """Seeds 1-4 of each scenario (28 runs): refit labels >= 26 right and at least as many as the vote
    (measured: refit 27/28 -- left_to_right seed 3 -> away -- vote 26/28)."""
    from scenarios.datasets.loader import load_scenario
    from sim.indoor.simulation import run_scenario

    clf, params = model_and_params
    right = {"refit": 0, "vote": 0}
    for name in SCENARIO_NAMES:
        loaded = load_scenario(SCENARIOS / f"{name}.toml")
        iv = _motion_interval(loaded.scenario)
        for seed in (1, 2, 3, 4):
            log = IRLog.from_readings(run_scenario(loaded.scenario, loaded.rig, seed, progress=False)[0])
            pipe = DirectionPipeline(loaded.rig, params, classifier=clf)
            clusters = pipe.classify(log)
            for method in right:
                events = group_events(clusters, clf, params=params, sample_period_s=pipe.sample_period_s,
                                      label_method=method)
                e = _covering(events, iv)
                right[method] += e is not None and e.label == name
    assert right["refit"] >= 26
    assert right["refit"] >= right["vote"]


def test_a_long_stationary_track_is_one_event(toy_classifier):
    """Ten minutes of one standing person (1199 windows, 18 000 distinct readings): one event, and the
    robust refit stays within memory (fitted on an evenly spaced subsample above 600 readings)."""
    rng = np.random.default_rng(2)
    clusters = []
    for k in range(1199):
        w = 0.5 * k
        parts = [walk(w, w + 0.9, lambda t: 2.0 + 0 * t, x=x, sensor=i, window=w) for i, x in enumerate(SENSOR_X)]
        c = Cluster.concat(parts)
        c.y = c.y + rng.normal(0, 0.01, len(c))       # range noise (m)
        c.range_m = c.y.copy()
        c.label = "stationary"
        clusters.append(c)
    (e,) = group_events(clusters, toy_classifier)
    assert e.n_readings == len(np.unique(np.concatenate([c.t for c in clusters]))) * 3
    assert e.label == "stationary" and abs(e.features[1]) < 1e-3
    assert e.t_end - e.t_start > 599


def _event(label, n, t0=0.0):
    from algorithms.classification.ir_direction import Event

    return Event(t_start=t0, t_end=t0 + 1.0, range_m=2.0, lateral_m=0.3, label=label, n_readings=n,
                 features=np.zeros(2), clusters=[])


def test_motion_event_prefers_the_biggest_moving_event():
    from algorithms.classification.ir_direction import motion_event

    # standing (90 readings), walking away (40), standing (60): the walk is the motion
    evs = [_event("stationary", 90, 0.0), _event("away", 40, 3.0), _event("stationary", 60, 5.0)]
    assert motion_event(evs) is evs[1]
    # two moving events: the bigger; ties: the earlier
    assert motion_event([_event("towards", 10), _event("left_to_right", 12, 4.0)]).label == "left_to_right"
    tie = [_event("towards", 12), _event("left_to_right", 12, 4.0)]
    assert motion_event(tie) is tie[0]
    # nobody moves: the biggest event; nothing at all: None
    only = [_event("stationary", 30), _event("stationary", 80, 5.0)]
    assert motion_event(only) is only[1]
    assert motion_event([]) is None
