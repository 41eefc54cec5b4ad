"""Steps 2-3: the range histogram's regional peaks and Eq. 2, iterative range clustering."""

from __future__ import annotations

import numpy as np

from algorithms.classification.ir_direction import cluster_ranges, histogram_peaks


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


def test_histogram_of_nothing_and_a_flat_run():
    counts, edges, peaks = histogram_peaks([])
    assert len(counts) == 0 and len(peaks) == 0 and len(edges) == 1
    _, _, peaks = histogram_peaks([1.05, 1.15, 1.25], bin_width_m=0.1)   # three equal bins: one peak, the middle one
    np.testing.assert_allclose(peaks, [1.15])


def test_eq2_clusters_a_made_up_range_set():
    labels = cluster_ranges([1.0, 1.05, 1.1, 2.0, 2.05, 2.1, 2.12, 3.0])
    assert labels.tolist() == [0, 0, 0, 1, 1, 1, 1, 2]
    assert cluster_ranges([]).tolist() == []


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
