"""The four features over the corroborating neighbours, and each neighbourhood refinement."""

import numpy as np
import pytest

from algorithms.detection.ir_peaks import FEATURE_NAMES, REFINEMENTS, peak_features
from tests.algorithms.detection.ir_peaks import make_peaks as _peaks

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


def test_refinements_are_the_default_neighbourhood():
    pk = _peaks([0.0, 0.3, 0.6, 0.3, 1.0], [3, 4, 5, 4, 2], [2.0, 2.05, 2.1, 3.5, 2.0], grad=[-1, -1, -1, 1, -1])
    explicit = peak_features(pk, time_window_s=1.0, sensor_reach=2, **REFINEMENTS)
    np.testing.assert_array_equal(peak_features(pk), explicit)
