"""The report's confidence intervals: known values, coverage, edge cases."""

import math

import numpy as np
import pytest

from algorithms.metrics.intervals import (as_list, bootstrap_mean, cluster_bootstrap_ratio, fmt_interval, point_only, spread,
                                         wilson)


def test_wilson_matches_the_textbook_value():
    # Newcombe (1998), Table I: 81 of 263 -> 0.2553 to 0.3662 at 95 %.
    lo, hi = wilson(81, 263)
    assert lo == pytest.approx(0.2553, abs=5e-4)
    assert hi == pytest.approx(0.3662, abs=5e-4)


def test_wilson_edges_stay_in_the_unit_interval():
    assert wilson(0, 10)[0] == 0.0 and 0.0 < wilson(0, 10)[1] < 0.35
    assert wilson(10, 10)[1] == 1.0 and 0.65 < wilson(10, 10)[0] < 1.0
    assert all(math.isnan(x) for x in wilson(0, 0))
    with pytest.raises(ValueError):
        wilson(5, 3)


def test_wilson_covers_the_true_rate_near_the_nominal_level():
    rng = np.random.default_rng(1)
    p, n = 0.9, 60
    ks = rng.binomial(n, p, size=4000)
    covered = np.mean([lo <= p <= hi for lo, hi in (wilson(k, n) for k in ks)])
    assert 0.93 <= covered <= 0.975


def test_bootstrap_interval_brackets_the_mean_and_narrows_with_n():
    rng = np.random.default_rng(2)
    small, large = rng.normal(1.0, 1.0, 20), rng.normal(1.0, 1.0, 2000)
    lo_s, hi_s = bootstrap_mean(small)
    lo_l, hi_l = bootstrap_mean(large)
    assert lo_s < small.mean() < hi_s and lo_l < large.mean() < hi_l
    assert (hi_l - lo_l) < (hi_s - lo_s) / 5
    assert bootstrap_mean(small) == bootstrap_mean(small)  # seeded
    assert bootstrap_mean([np.nan, 3.0]) == (3.0, 3.0)


def test_spread_and_format():
    s = spread([0.2, 0.4, np.nan, 0.6, 1.0])
    assert s["n"] == 4 and s["min"] == 0.2 and s["max"] == 1.0 and s["median"] == pytest.approx(0.5)
    assert spread([])["n"] == 0
    assert fmt_interval(0.964, (0.919, 0.985)) == "96.4 % [91.9, 98.5]"
    assert fmt_interval(0.141, (0.12, 0.166), percent=False, digits=3) == "0.141 [0.120, 0.166]"
    assert fmt_interval(float("nan"), (0, 1)) == "n/a"


def test_cluster_bootstrap_is_wider_than_wilson_when_clusters_are_correlated():
    # 20 clusters of 50 trials each, every cluster all-success or all-failure: 20 effective trials, not 1000.
    k = np.array([50] * 14 + [0] * 6)
    n = np.full(20, 50)
    lo_c, hi_c = cluster_bootstrap_ratio(k, n)
    lo_w, hi_w = wilson(int(k.sum()), int(n.sum()))
    assert lo_c < 0.7 < hi_c
    assert (hi_c - lo_c) > 3 * (hi_w - lo_w)
    assert all(math.isnan(x) for x in cluster_bootstrap_ratio([0, 0], [0, 0]))
    with pytest.raises(ValueError):
        cluster_bootstrap_ratio([1], [1, 2])


def test_point_only_flags_a_verdict_its_interval_cannot_confirm():
    assert point_only(0.96, (0.93, 0.98), 0.95)              # met, but the interval reaches below
    assert not point_only(0.97, (0.955, 0.99), 0.95)         # confirmed
    assert not point_only(0.90, (0.85, 0.96), 0.95)          # not met at all
    assert point_only(0.55, (0.4, 0.7), 0.6, higher_is_better=False)
    assert not point_only(0.55, None, 0.6) and not point_only(0.55, (float("nan"), 1.0), 0.6)


def test_as_list_rounds_and_drops_undefined_intervals():
    assert as_list((0.123456, 0.98765), 4) == [0.1235, 0.9877]
    assert as_list(wilson(0, 0)) is None and as_list(None) is None and as_list((0.1, None)) is None
