import numpy as np
import pytest

from algorithms.filters.likelihoods import (HistogramBoxLikelihood, XZPositionLikelihood, bhattacharyya_distance,
                                            bhattacharyya_to, box_histograms)


def test_bhattacharyya_distance():
    p = np.array([0.5, 0.5, 0.0])
    assert bhattacharyya_distance(p, p) == pytest.approx(0.0, abs=1e-7)
    assert bhattacharyya_distance(p, np.array([0.0, 0.0, 1.0])) == pytest.approx(1.0)
    assert bhattacharyya_distance(np.stack([p, p]), p).shape == (2,)        # broadcasts


def test_bhattacharyya_to_one_reference_is_the_same_distance():
    rng = np.random.default_rng(0)
    rows = rng.random((50, 36))
    rows /= rows.sum(axis=1, keepdims=True)
    q = rows[0].copy()
    expected = bhattacharyya_distance(rows, q[None, :])
    np.testing.assert_allclose(bhattacharyya_to(rows.copy(), q), expected, atol=1e-7)


def test_xz_position_likelihood_is_eq26s_gaussian():
    lik = XZPositionLikelihood(0.1)
    particles = np.array([[1.0, 9.0, 2.0, 9.0], [1.1, 0.0, 2.0, 0.0], [1.0, 0.0, 2.2, 0.0]])
    ll = lik.log_likelihood(particles, (1.0, 2.0))
    np.testing.assert_allclose(ll, [0.0, -0.5, -2.0])                       # velocities do not matter


def test_box_histograms_count_the_sampled_bins():
    img = np.zeros((20, 40), np.int64)
    img[:, 20:] = 1
    h = box_histograms(img, np.array([10.0, 30.0, 20.0]), np.array([10.0] * 3), np.array([8.0] * 3),
                       np.array([8.0] * 3), grid=4, n_bins=2)
    np.testing.assert_allclose(h, [[1, 0], [0, 1], [0.5, 0.5]])


def test_histogram_likelihood_prefers_the_reference_box_and_blends():
    img = np.zeros((20, 40), np.int64)
    img[:, 20:] = 1
    lik = HistogramBoxLikelihood(np.array([1.0, 0.0]), (8.0, 8.0), sigma=0.2, grid=4)
    particles = np.array([[10.0, 0, 10.0, 0, 0.0], [30.0, 0, 10.0, 0, 0.0]])
    ll = lik.log_likelihood(particles, img)
    assert ll[0] == pytest.approx(0.0, abs=1e-9) and ll[1] == pytest.approx(-1 / (2 * 0.04))
    lik.blend(np.array([0.0, 1.0]), 0.25)
    np.testing.assert_allclose(lik.reference, [0.75, 0.25])
