"""The radar-amplitude cue: apparent RCS, the learned prior, integration over scans (algorithms/association/rcs_prior.py)."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.association.rank_constrained import associate_rank_constrained
from algorithms.association.rcs_prior import apparent_rcs_db, integrate_amplitudes, RcsPrior
from sensors import InputError


def test_apparent_rcs_db_follows_the_radar_equation():
    # the same target at twice the range: amplitude^2 falls 16-fold (R^-4), apparent RCS unchanged
    a = np.array([4.0, 1.0])
    r = np.array([10.0, 20.0])
    d = apparent_rcs_db(a, r)
    assert d[0] == pytest.approx(d[1])
    # ten times the RCS at the same range: +10 dB
    assert apparent_rcs_db([np.sqrt(10.0)], [10.0])[0] - apparent_rcs_db([1.0], [10.0])[0] == pytest.approx(10.0)
    with pytest.raises(InputError, match="amplitudes"):
        apparent_rcs_db([0.0], [10.0])
    with pytest.raises(InputError, match="one amplitude per range"):
        apparent_rcs_db([1.0, 2.0], [10.0])


def _prior_samples(rng, n=400, spread_db=1.5):
    """Cars 1.5 m tall at 10 dB, trucks 3.5 m at 20 dB (arbitrary dB offset 37), heights 3 % noisy."""
    truck = rng.random(n) < 0.3
    h = np.where(truck, 3.5, 1.5) * (1.0 + 0.03 * rng.standard_normal(n))
    d = 37.0 + np.where(truck, 20.0, 10.0) + spread_db * rng.standard_normal(n)
    return h, d


def test_rcs_prior_learns_a_monotone_height_to_rcs_relation():
    rng = np.random.default_rng(0)
    h, d = _prior_samples(rng)
    prior = RcsPrior().fit(h, d)
    car, truck = prior.predict([1.5, 3.5])
    assert truck - car == pytest.approx(10.0, abs=0.5)
    assert car == pytest.approx(47.0, abs=0.5)
    assert np.all(np.diff(prior.predict(np.linspace(1.0, 4.0, 50))) >= 0)  # taller is never weaker
    assert prior.sigma_db_ == pytest.approx(1.5, rel=0.2)
    # a round trip through the JSON form predicts the same
    again = RcsPrior.from_dict(prior.to_dict())
    assert np.allclose(again.predict([1.2, 2.5, 4.0]), prior.predict([1.2, 2.5, 4.0]))


def test_rcs_prior_pair_cost_tells_a_car_from_a_truck_at_the_same_range():
    rng = np.random.default_rng(1)
    prior = RcsPrior(cap=9.0).fit(*_prior_samples(rng))
    fy, r = 900.0, np.array([30.0, 31.0])
    # a car's return (47 dB) and a truck's (57 dB) as amplitudes: 10 log10(a^2 R^4) = dB
    amp = np.sqrt(10 ** (np.array([47.0, 57.0]) / 10.0) / r**4)
    car_box = [0.0, 100.0, 60.0, 100.0 + 1.5 * fy / 30.0]
    truck_box = [100.0, 50.0, 180.0, 50.0 + 3.5 * fy / 31.0]
    pc = prior.pair_cost([car_box, truck_box], r, amp, fy)
    assert pc.shape == (2, 2)
    assert pc[0, 0] < 1.0 and pc[1, 1] < 1.0
    assert pc[0, 1] == pytest.approx(9.0) and pc[1, 0] == pytest.approx(9.0)  # capped
    # one truck box, two returns: a hidden car's at 30 m and the truck's own at 33 m; the box-bottom depth
    # (30.5 m) alone takes the car's, the amplitude cue the truck's
    r2 = np.array([30.0, 33.0])
    amp2 = np.sqrt(10 ** (np.array([47.0, 57.0]) / 10.0) / r2**4)
    kw = dict(depth_m=[30.5], cost="normalized", sigma_m=[2.0], skip_cost=25.0)
    assert associate_rank_constrained(r2, [truck_box], None, **kw).detection_to_return.tolist() == [0]
    pc2 = prior.pair_cost([truck_box], r2, amp2, fy)
    assert associate_rank_constrained(r2, [truck_box], None, pair_cost=pc2, **kw).detection_to_return.tolist() == [1]


def test_rcs_prior_bad_inputs():
    with pytest.raises(InputError, match="not fitted"):
        RcsPrior().predict([1.5])
    with pytest.raises(InputError, match="at least 2"):
        RcsPrior().fit([1.5], [10.0])
    with pytest.raises(InputError, match="one value per height"):
        RcsPrior().fit([1.5, 2.0], [10.0])
    with pytest.raises(InputError, match="heights > 0"):
        RcsPrior().fit([1.5, float("nan")], [10.0, 11.0])
    with pytest.raises(InputError, match="NaN"):
        RcsPrior().fit([1.5, 2.0], [10.0, float("nan")])
    with pytest.raises(InputError, match="keys of RcsPrior.to_dict"):
        RcsPrior.from_dict({"heights_m": [1.0]})


def _scan(ranges, amps):
    from sensors.records import RadarDetection, RadarScan

    return RadarScan(t=0.0, sensor="radar", range_bins_m=np.zeros(1), profile=np.zeros(1),
                     detections=tuple(RadarDetection(float(r), float(a)) for r, a in zip(ranges, amps)))


def test_integrate_amplitudes_follows_drifting_returns_and_averages_power():
    # two targets drifting 0.2 m per scan; the far one is missed in the oldest scan; a noise return at 40 m
    scans = [_scan([20.0], [1.0]),
             _scan([20.2, 30.2, 40.0], [2.0, 3.0, 9.0]),
             _scan([20.4, 30.4], [3.0, 1.0])]
    r, a, n = integrate_amplitudes(scans, gate_m=0.5)
    assert r.tolist() == [20.4, 30.4]
    assert n.tolist() == [3, 2]
    assert a[0] == pytest.approx(np.sqrt((1 + 4 + 9) / 3))
    assert a[1] == pytest.approx(np.sqrt((9 + 1) / 2))
    # a single scan is returned unchanged
    r1, a1, n1 = integrate_amplitudes(scans[-1:])
    assert a1.tolist() == [3.0, 1.0] and n1.tolist() == [1, 1]


def test_integration_narrows_a_fluctuating_returns_apparent_rcs():
    """Swerling 1: exponential power per scan; the mean of 4 scans has half the spread in dB (roughly)."""
    rng = np.random.default_rng(3)
    one, four = [], []
    for _ in range(400):
        p = rng.exponential(1.0, 4)
        scans = [_scan([50.0], [np.sqrt(x)]) for x in p]
        one.append(apparent_rcs_db(np.sqrt(p[-1:]), [50.0])[0])
        four.append(apparent_rcs_db(integrate_amplitudes(scans)[1], [50.0])[0])
    assert np.std(four) < 0.55 * np.std(one)


def test_integrate_amplitudes_bad_inputs():
    with pytest.raises(InputError, match="at least one radar scan"):
        integrate_amplitudes([])
    with pytest.raises(InputError, match="scans\\[0\\]"):
        integrate_amplitudes([object()])
    with pytest.raises(InputError, match="gate"):
        integrate_amplitudes([_scan([1.0], [1.0])], gate_m=0.0)
    with pytest.raises(InputError, match="NaN"):
        integrate_amplitudes([_scan([float("nan")], [1.0])])
