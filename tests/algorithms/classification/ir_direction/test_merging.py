"""Step 4: Eq. 3, time-domain merging of range clusters, and cutting clusters at time gaps."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import merge_clusters, should_merge, split_in_time

from tests.algorithms.classification.ir_direction.helpers import cluster


def test_eq3_merges_the_range_bands_of_one_walker():
    a = cluster([0.0, 0.1, 0.2, 0.3], [1.5, 1.6, 1.7, 1.8])
    b = cluster([0.4, 0.5, 0.6], [1.95, 2.05, 2.15])
    assert should_merge(a, b)
    merged = merge_clusters([b, a])
    assert len(merged) == 1 and len(merged[0]) == 7
    assert np.all(np.diff(merged[0].t) >= 0)


@pytest.mark.parametrize("rule", ["junction", "nearest"])
def test_eq3_keeps_apart_what_no_walker_could_join(rule):
    a = cluster([0.0, 0.1, 0.2], [1.5, 1.5, 1.5])
    # 0.6 s later: time gap too long
    assert not should_merge(a, cluster([0.8, 0.9], [1.6, 1.6]), rule=rule)
    # 0.1 s later but 1.5 m further: faster than 2.44 m/s
    assert not should_merge(a, cluster([0.3, 0.4], [3.0, 3.0]), rule=rule)
    # at the same time 1.5 m further: a second object
    assert len(merge_clusters([a, cluster([0.0, 0.1, 0.2], [3.0, 3.0, 3.0])], rule=rule)) == 2
    # 0.3 s later and 0.5 m further: a brisk walker -> merge
    assert should_merge(a, cluster([0.5, 0.6], [2.0, 2.1]), rule=rule)


def test_eq3_rules_differ_on_a_stray_reading():
    # band a ends with a stray reading at t = 0.5; band b starts at 0.3 right where a's walker went
    a = cluster([0.0, 0.1, 0.2, 0.5], [1.5, 1.6, 1.7, 1.55])
    b = cluster([0.3, 0.4], [1.95, 2.05])
    assert not should_merge(a, b, rule="junction")
    assert should_merge(a, b, rule="nearest")
    with pytest.raises(ValueError, match="rule"):
        should_merge(a, b, rule="closest")


def test_merging_is_transitive_over_a_chain_of_bands():
    bands = [cluster([0.1 * i, 0.1 * i + 0.1], [1.0 + 0.2 * i, 1.05 + 0.2 * i]) for i in range(0, 8, 2)]
    (merged,) = merge_clusters(bands[::-1])
    assert len(merged) == 8 and np.all(np.diff(merged.t) >= 0)


def test_split_in_time_cuts_at_gaps():
    c = cluster([0.0, 0.1, 0.2, 0.9, 1.0], [2.0, 2.0, 2.0, 2.0, 2.0])
    parts = split_in_time(c, 0.5)
    assert [len(p) for p in parts] == [3, 2]
    assert len(split_in_time(c, 1.0)) == 1


def test_an_empty_cluster_is_dropped_not_a_crash():
    # a tight pruning tolerance can empty a small range piece (its Theil-Sen line passes between two
    # range bands); Eq. 3 then has nothing to order it by. Seen with outlier_tol_m=0.25 on seed 7's walks.
    a = cluster([0.0, 0.1, 0.2, 0.3], [1.5, 1.6, 1.7, 1.8])
    empty = a.take(np.zeros(len(a), dtype=bool))
    merged = merge_clusters([empty, a, empty])
    assert len(merged) == 1 and len(merged[0]) == 4
    assert merge_clusters([empty]) == []
