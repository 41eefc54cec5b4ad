"""The radar-vision intervals (tally.py): cluster bootstrap over scenes / episodes, paired differences, episode
labels, and the intervals every run block carries."""

from __future__ import annotations

import types

import numpy as np

from algorithms.metrics.intervals import wilson
from scenarios.experiments import radar_vision as rv
from scenarios.experiments.radar_vision.labels import interval_of
from scenarios.experiments.radar_vision.scoring import EpisodeLabels
from scenarios.experiments.radar_vision.tally import cluster_bootstrap, paired_difference


def test_cluster_bootstrap_widens_for_correlated_decisions():
    # 40 clusters of 10 detections, each cluster all right or all wrong (perfectly correlated inside): the
    # pooled rate is 0.7 either way, but 40 independent units carry far less information than 400
    n = np.full(40, 10.0)
    c = np.where(np.arange(40) < 28, 10.0, 0.0)
    lo, hi = cluster_bootstrap(c, n)
    wl, wh = wilson(280, 400)
    assert lo < 0.7 < hi and lo <= wl and hi >= wh
    assert (hi - lo) > 2.0 * (wh - wl)
    # the same rate spread evenly over the clusters (7 of 10 in each): no cluster-to-cluster variation
    lo2, hi2 = cluster_bootstrap(np.full(40, 7.0), n)
    assert lo2 == hi2 == 0.7 or abs(hi2 - lo2) < 1e-9
    assert cluster_bootstrap([], []) is None


def test_paired_difference():
    n = np.array([4.0, 5.0, 3.0, 6.0])
    a = np.array([4.0, 5.0, 3.0, 5.0])
    d = paired_difference(a, a, n)
    assert d["value"] == 0.0 and d["cluster_bootstrap"][0] <= 0.0 <= d["cluster_bootstrap"][1]
    b = np.array([1.0, 2.0, 1.0, 2.0])
    d = paired_difference(a, b, n)
    assert d["value"] == (17 - 6) / 18
    lo, hi = d["cluster_bootstrap"]
    assert 0.0 < lo <= d["value"] <= hi <= 1.0


def test_episode_labels_group_the_frames_of_one_episode():
    lab = EpisodeLabels()

    def scene(st, t):
        return types.SimpleNamespace(scene_type=st, t=t)

    seq = [("a", 0.2), ("b", 0.2), ("a", 0.5), ("b", 0.5), ("a", 0.2), ("a", 0.5), ("b", 0.2)]
    assert [lab.label(scene(*x)) for x in seq] == [("a", 0), ("b", 0), ("a", 0), ("b", 0), ("a", 1), ("a", 1),
                                                  ("b", 1)]


def _brackets(block, methods):
    for m in methods:
        x = block["accuracy"][m]
        iv = block["accuracy_interval"][m]
        for kind in ("wilson", "cluster_bootstrap"):
            lo, hi = iv[kind]
            assert 0.0 <= lo <= x + 1e-12 and x - 1e-12 <= hi <= 1.0, (m, kind)
        env = interval_of(block, m)
        assert env[0] == min(iv["wilson"][0], iv["cluster_bootstrap"][0])


def test_every_run_block_carries_intervals(small_run):
    _brackets(small_run, rv.METHODS)
    # clusters are traffic episodes: the shipped scene files take 2 frames per episode
    assert small_run["accuracy_interval"]["rank_constrained"]["clusters"] == small_run["scenes"] // 2
    for st, blk in small_run["by_scene_type"].items():
        _brackets(blk, rv.METHODS)
    d = small_run["accuracy_difference_vs_eq29"][rv.EXTENSION]
    assert d["cluster_bootstrap"][0] <= d["value"] <= d["cluster_bootstrap"][1]
    fc = small_run["fluctuation_check"]
    assert set(fc["by_scene_type_interval"]) == set(rv.SCENE_TYPES)


def test_the_report_gives_intervals_and_names_every_verdict(small_report):
    md, _ = small_report
    targets = md[md.index("**Targets**"):md.index("| | dissertation")]
    assert "**met**" not in targets and "**not met**" not in targets  # never a bare verdict
    for line in targets.splitlines():
        if "**met" in line or "**not met" in line:
            assert "Eq. 29 as written" in line or "our extension (rank_constrained_ground_plane)" in line
    row = next(line for line in md.splitlines() if line.startswith("| mixed_cars_trucks"))
    assert row.count("[") == 3  # an interval per method
    assert "**Where truth enters.**" in md and rv.config.REFERENCE_COMMAND in md


def test_calibration_and_reported_scenes_are_disjoint(small_run, small_report):
    sp = small_run["splits"]
    assert sp["shared_scenes"] == 0 and sp["calibration"]["stream"] != sp["reported"]["stream"]
    # the fingerprint tells scenes apart: every reported scene has its own
    prints = small_run.artefacts["fingerprints"]
    assert len(prints[("reported", 0, 1)]) == small_run["scenes"]
    assert len(prints[("calibration", 0, 1)]) == small_run["extension"]["calibration_scenes"]
    md, _ = small_report
    assert "**Tuning and reported scenes are disjoint.**" in md


def test_reported_scenes_come_in_five_scene_seeds(small_run, small_report):
    ps = small_run["per_seed"]
    assert ps["seeds"] == 5
    consts = small_run["calibration"]["per_seed_size_constant_px2_m2"]
    assert len(consts) == 5 and len(set(consts)) == 5  # each seed calibrates on its own
    for m in rv.METHODS:
        accs = [a for a in ps["accuracy"][m] if a is not None]
        assert len(accs) == 5
        assert min(accs) <= small_run["accuracy"][m] <= max(accs)
        assert ps["spread"][m]["n"] == 5
        assert len(ps["by_scene_type"]["mixed_cars_trucks"]["accuracy"][m]) == 5
    # the seeds really differ: Eq. 29's accuracy is not the same in all of them
    assert len(set(ps["accuracy"]["rank_constrained"])) > 1
    md, _ = small_report
    assert "**Per scene seed** (5 scene seeds of 8 scenes" in md
