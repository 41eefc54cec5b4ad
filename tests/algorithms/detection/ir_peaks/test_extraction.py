"""Sliding-window peak extraction: one peak per depth step, windows kept or discarded, the readings API."""

import numpy as np
import pytest

from algorithms.detection.ir_peaks import PeakExtractor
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
