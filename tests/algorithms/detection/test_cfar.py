"""CA-CFAR and OS-CFAR (algorithms/cfar.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.detection.cfar import CFARDetector, ca_cfar, os_alpha, os_cfar
from sensors import InputError


@pytest.fixture(scope="module")
def noise():
    """Square-law output of complex Gaussian noise: exponential power, unit mean, independent cells."""
    return np.random.default_rng(0).exponential(1.0, (200, 2000))


@pytest.mark.parametrize("fn", [ca_cfar, os_cfar])
@pytest.mark.parametrize("pfa", [1e-3, 1e-4])
def test_false_alarm_rate_matches_design_on_noise(noise, fn, pfa):
    _, hit = fn(noise, guard=4, train=16, pfa=pfa)
    rate = hit.mean()
    assert pfa / 2 < rate < pfa * 2, rate
    if pfa == 1e-3:  # 400 expected false alarms: tighter
        assert 0.75 * pfa < rate < 1.3 * pfa, rate


def test_false_alarm_rate_on_the_radars_correlated_noise():
    from sim.physics.radar import RadarModel

    model = RadarModel()
    rng = np.random.default_rng(1)
    power = np.stack([model.profile([], [], rng) ** 2 for _ in range(300)])
    cp = model.cfar_params()
    for fn in (ca_cfar, os_cfar):
        _, hit = fn(power, guard=cp["guard"], train=cp["train"], stride=cp["stride"], pfa=1e-3)
        assert 0.5e-3 < hit.mean() < 2e-3, (fn.__name__, hit.mean())


def _training(p, i, guard, train, stride):
    off = guard + 1 + stride * np.arange(train)
    idx = np.concatenate([i - off, i + off])
    return idx


def test_ca_threshold_equals_direct_computation_including_edges():
    rng = np.random.default_rng(2)
    p = rng.exponential(1.0, 120)
    guard, train, stride, pfa = 2, 6, 2, 1e-2
    thr, hit = ca_cfar(p, guard=guard, train=train, stride=stride, pfa=pfa)
    for i in range(p.size):
        idx = _training(p, i, guard, train, stride)
        cells = p[idx[(idx >= 0) & (idx < p.size)]]
        n = cells.size
        expected = n * (pfa ** (-1 / n) - 1) * cells.mean()
        assert thr[i] == pytest.approx(expected, rel=1e-9)
    assert np.array_equal(hit, p > thr)


def test_os_threshold_equals_kth_training_cell():
    rng = np.random.default_rng(3)
    p = rng.exponential(1.0, 300)
    guard, train, stride, k, pfa = 3, 8, 2, 12, 1e-3
    thr, _ = os_cfar(p, guard=guard, train=train, stride=stride, k=k, pfa=pfa)
    alpha = os_alpha(2 * train, k, pfa)
    for i in range(60, 240):  # away from the mirrored ends
        cells = np.sort(p[_training(p, i, guard, train, stride)])
        assert thr[i] == pytest.approx(alpha * cells[k - 1], rel=1e-9)
    # the multiplier solves Rohling's false-alarm equation
    n = 2 * train
    assert np.prod([(n - j) / (n - j + alpha) for j in range(k)]) == pytest.approx(pfa, rel=1e-6)


def test_batch_and_single_profile_agree(noise):
    for fn in (ca_cfar, os_cfar):
        thr_batch, _ = fn(noise[:3], guard=4, train=16)
        thr_one, _ = fn(noise[1], guard=4, train=16)
        assert np.allclose(thr_batch[1], thr_one)


def test_os_cfar_resists_masking_where_ca_cfar_fails():
    from sim.physics.radar import RadarModel

    model = RadarModel()
    cp = model.cfar_params()
    rng = np.random.default_rng(4)
    truth = [30.0, 31.5]  # a truck (51 dB) and, 1.5 m behind, a car (40 dB) inside the truck's training cells
    found = {"ca": 0, "os": 0}
    for _ in range(10):
        prof = model.profile(truth, [100.0, 10.0], rng)
        for method in found:
            det = CFARDetector(method=method, **cp)
            ranges, _ = det.detect_arrays(model.range_bins_m, prof)
            found[method] += int(np.any(np.abs(ranges - 31.5) < 0.15))
    assert found["os"] == 10
    assert found["ca"] == 0


def test_detector_splits_one_run_into_local_maxima_with_sub_bin_ranges():
    bins = np.arange(400) * 0.075
    centres = [10.0125, 10.3312]  # fractional positions, 0.32 m apart
    prof = np.sqrt(sum(1e4 * np.exp(-((bins - c) / 0.09) ** 2) for c in centres) + 1.0)
    det = CFARDetector(guard=6, train=16, stride=3)
    ranges, amps = det.detect_arrays(bins, prof)
    assert ranges.size == 2
    assert np.allclose(ranges, centres, atol=0.01)
    assert np.allclose(amps, 100.0, rtol=0.05)
    out = det.detect(bins, prof)
    assert [round(d.range_m, 2) for d in out] == [round(r, 2) for r in ranges]


def test_detector_options_min_range_max_detections_and_sidelobe_blanking():
    bins = np.arange(1000) * 0.075
    peaks = [(2.0, 1e5), (20.0, 1e6), (20.9, 1e2), (50.0, 1e3)]
    prof = np.sqrt(sum(a * np.exp(-((bins - c) / 0.09) ** 2) for c, a in peaks) + 1.0)
    base = dict(method="os", guard=6, train=16, stride=3)
    all_r, _ = CFARDetector(**base).detect_arrays(bins, prof)
    assert np.allclose(all_r, [2.0, 20.0, 20.9, 50.0], atol=0.01)
    r, _ = CFARDetector(**base, min_range_m=5.0).detect_arrays(bins, prof)
    assert np.allclose(r, [20.0, 20.9, 50.0], atol=0.01)
    r, _ = CFARDetector(**base, max_detections=2).detect_arrays(bins, prof)
    assert np.allclose(r, [2.0, 20.0], atol=0.01)  # the two strongest, in range order
    r, _ = CFARDetector(**base, sidelobe_db=37.0, sidelobe_extent_m=1.5).detect_arrays(bins, prof)
    assert np.allclose(r, [2.0, 20.0, 50.0], atol=0.01)  # 40 dB below its neighbour 0.9 m away: a sidelobe


def test_noise_alone_gives_few_detections():
    rng = np.random.default_rng(5)
    bins = np.arange(2000) * 0.075
    det = CFARDetector(pfa=1e-4)
    n = sum(len(det.detect(bins, np.sqrt(rng.exponential(1.0, 2000)))) for _ in range(100))
    assert n < 2 * 100 * 2000 * 1e-4


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(guard=-1), "guard"),
        (dict(train=0), "train"),
        (dict(stride=0), "stride"),
        (dict(pfa=0.0), "pfa"),
        (dict(pfa=1.5), "pfa"),
        (dict(guard=2.5), "guard"),
    ],
)
def test_bad_parameters_raise_input_error(kwargs, field):
    p = np.ones(100)
    with pytest.raises(InputError, match=field):
        ca_cfar(p, **kwargs)
    with pytest.raises(InputError, match=field):
        CFARDetector(**kwargs)


def test_bad_arrays_raise_input_error():
    with pytest.raises(InputError, match="power"):
        ca_cfar(np.array([1.0, -1.0, 2.0]))
    with pytest.raises(InputError, match="power"):
        os_cfar(np.array([1.0, np.nan, 2.0]))
    with pytest.raises(InputError, match="power"):
        ca_cfar(np.zeros(0))
    with pytest.raises(InputError, match="k"):
        os_cfar(np.ones(100), train=4, k=9)
    with pytest.raises(InputError, match="method"):
        CFARDetector(method="go")
    det = CFARDetector()
    with pytest.raises(InputError, match="profile"):
        det.detect(np.arange(10.0), np.ones(9))
    with pytest.raises(InputError, match="range_bins_m"):
        det.detect(np.arange(10.0)[::-1], np.ones(10))
    with pytest.raises(InputError, match="profile"):
        det.detect(np.arange(10.0), np.full(10, np.nan))


def test_os_threshold_at_cells_equals_the_full_os_cfar_including_ends():
    from algorithms.detection.cfar import os_threshold_at

    rng = np.random.default_rng(6)
    p = rng.exponential(1.0, 500)
    full, _ = os_cfar(p, guard=6, train=16, stride=3, pfa=1e-3)
    cells = np.arange(p.size)
    assert np.allclose(os_threshold_at(p, cells, guard=6, train=16, stride=3, pfa=1e-3), full, rtol=1e-12)


def test_os_detector_agrees_with_os_cfar_mask():
    from sim.physics.radar import RadarModel

    model = RadarModel()
    cp = model.cfar_params()
    cp.pop("sidelobe_db")
    det = CFARDetector(method="os", **(cp | {"min_range_m": 0.0}))
    rng = np.random.default_rng(7)
    prof = model.profile([8.0, 8.6, 40.0, 120.0], [10, 100, 10, 10], rng)
    ranges, _ = det.detect_arrays(model.range_bins_m, prof)
    _, hit = os_cfar(prof ** 2, guard=cp["guard"], train=cp["train"], stride=cp["stride"])
    peak = np.zeros_like(hit)
    peak[1:-1] = (prof[1:-1] >= prof[:-2]) & (prof[1:-1] > prof[2:])
    expected = model.range_bins_m[hit & peak]
    assert ranges.size == expected.size
    assert np.all(np.abs(ranges - expected) <= model.params.bin_spacing_m / 2 + 1e-12)
    assert np.any(np.abs(ranges - 120.0) < 0.15)
