"""The 76.5 GHz range-profile model (sim/radar.py) with its CFAR detector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from algorithms.detection.cfar import CFARDetector
from sensors import InputError, RadarScan
from sim.physics.radar import C_MPS, RCS_M2, RadarModel, RadarParams


@pytest.fixture(scope="module")
def model():
    return RadarModel()


@pytest.fixture(scope="module")
def detector(model):
    return CFARDetector(**model.cfar_params())


def test_parameters_follow_section_4_4(model):
    p = model.params
    assert p.carrier_hz == 76.5e9 and p.bandwidth_hz == 1e9 and p.pulse_s == 0.2e-6 and p.reference_snr_db == 13.2
    assert p.range_resolution_m == pytest.approx(0.149896, rel=1e-4)  # c / 2B
    assert p.eclipse_range_m == pytest.approx(C_MPS * 0.2e-6 / 2)  # ~30 m
    assert p.time_bandwidth == pytest.approx(200.0)
    bins = model.range_bins_m
    assert bins[0] == 0.0 and bins[-1] <= p.max_range_m and bins[-1] > p.max_range_m - 0.15
    assert np.allclose(np.diff(bins), p.range_resolution_m / p.oversample)
    assert np.diff(bins)[0] <= 0.15
    # the reference target (10 m^2 car at the reference range) has the reference SNR
    assert 10 * math.log10(model.snr(p.reference_range_m, p.reference_rcs_m2)) == pytest.approx(13.2)
    assert RCS_M2["car"] == 10.0 and RCS_M2["truck"] == 100.0


def test_noise_is_normalised_to_unit_power(model):
    rng = np.random.default_rng(0)
    power = np.stack([model.profile([], [], rng) ** 2 for _ in range(50)])
    assert power.mean() == pytest.approx(1.0, rel=0.05)


def test_single_target_detected_within_a_resolution_cell(model, detector):
    rng = np.random.default_rng(1)
    errors = []
    for r in rng.uniform(3.0, 140.0, 60):
        scan = model.scan([r], [RCS_M2["car"]], rng, detector=detector)
        assert isinstance(scan, RadarScan) and scan.profile.shape == model.range_bins_m.shape
        found = np.array([d.range_m for d in scan.detections])
        assert found.size >= 1
        errors.append(np.min(np.abs(found - r)))
    assert max(errors) < 0.15
    assert np.median(errors) < 0.03  # sub-bin interpolation, well below the 0.075 m bin


def test_two_targets_0p3_m_apart_are_resolved(model, detector):
    rng = np.random.default_rng(2)
    for trial in range(40):  # a new random relative phase every scan
        r0 = 40.0 + rng.uniform(0, 0.15)
        truth = np.array([r0, r0 + 0.3])
        scan = model.scan(truth, [10.0, 10.0], rng, detector=detector)
        found = np.array([d.range_m for d in scan.detections])
        near = found[(found > r0 - 1) & (found < r0 + 1.3)]
        assert near.size == 2, (trial, near)
        assert np.all(np.abs(np.sort(near) - truth) < 0.1)


def test_received_power_falls_as_r_to_the_fourth(model):
    rng = np.random.default_rng(3)
    step = model.params.bin_spacing_m
    r1, r2 = 267 * step, 534 * step  # ~20 m and ~40 m, both on bin centres
    peaks = {r1: [], r2: []}
    for _ in range(30):
        for r in (r1, r2):
            prof = model.profile([r], [10.0], rng)
            k = int(round(r / step))
            peaks[r].append(np.max(prof[k - 2:k + 3] ** 2) - 1.0)  # minus the unit noise power
    ratio = np.mean(peaks[r1]) / np.mean(peaks[r2])
    assert ratio == pytest.approx(16.0, rel=0.05)
    # and the absolute level is the radar equation's SNR
    assert np.mean(peaks[r1]) == pytest.approx(float(model.snr(r1, 10.0)), rel=0.1)


def test_truck_returns_ten_times_the_power_of_a_car(model):
    rng = np.random.default_rng(4)
    step = model.params.bin_spacing_m
    r = 800 * step  # 60 m
    k = 800
    car = np.mean([np.max(model.profile([r], [RCS_M2["car"]], rng)[k - 2:k + 3] ** 2) for _ in range(20)])
    truck = np.mean([np.max(model.profile([r], [RCS_M2["truck"]], rng)[k - 2:k + 3] ** 2) for _ in range(20)])
    assert 10 * math.log10(truck / car) == pytest.approx(10.0, abs=0.3)


def test_eclipsing_blanks_targets_nearer_than_c_tau_over_2(detector):
    rng = np.random.default_rng(5)
    truth = [20.0, 45.0]
    plain = RadarModel(RadarParams())
    eclipsed = RadarModel(RadarParams(eclipsing=True))
    got_plain = np.array([d.range_m for d in plain.scan(truth, [10, 10], rng, detector=detector).detections])
    got_ecl = np.array([d.range_m for d in eclipsed.scan(truth, [10, 10], rng, detector=detector).detections])
    assert np.any(np.abs(got_plain - 20.0) < 0.15) and np.any(np.abs(got_plain - 45.0) < 0.15)
    assert not np.any(np.abs(got_ecl - 20.0) < 1.0)
    assert np.any(np.abs(got_ecl - 45.0) < 0.15)


def test_targets_out_of_range_or_beam_give_no_return(model, detector):
    rng = np.random.default_rng(6)
    ranges = [30.0, 60.0, 170.0]
    az = [0.0, math.radians(50), 0.0]  # 50 deg is outside the +-30 deg beam
    found = np.array([d.range_m for d in model.scan(ranges, [10, 100, 100], rng, detector=detector,
                                                    azimuth_rad=az).detections])
    assert np.any(np.abs(found - 30.0) < 0.15)
    assert not np.any(np.abs(found - 60.0) < 1.0)
    assert found.max(initial=0) <= model.params.max_range_m


def test_scene_of_ten_vehicles_every_vehicle_found(model, detector):
    rng = np.random.default_rng(7)
    ranges = np.array([6, 12, 18, 25, 33, 47, 60, 80, 105, 125.0])
    rcs = np.array([10, 100, 10, 20, 10, 100, 10, 10, 100, 10.0])
    hits = 0
    false = 0
    for _ in range(20):
        found = np.array([d.range_m for d in model.scan(ranges, rcs, rng, detector=detector).detections])
        hits += sum(np.any(np.abs(found - r) < 0.15) for r in ranges)
        false += int(np.sum([np.min(np.abs(ranges - f)) > 0.3 for f in found]))
    assert hits >= 0.98 * 200
    assert false <= 10  # no sidelobe clutter around the 67-72 dB near targets


def test_same_seed_same_profile(model):
    a = model.profile([20.0, 50.0], [10, 100], np.random.default_rng(11))
    b = model.profile([20.0, 50.0], [10, 100], np.random.default_rng(11))
    assert np.array_equal(a, b)


def test_swerling_1_fluctuates_with_the_same_mean():
    rng = np.random.default_rng(8)
    m0, m1 = RadarModel(RadarParams(swerling=0)), RadarModel(RadarParams(swerling=1))
    k = 400
    r = k * m0.params.bin_spacing_m
    p0 = np.array([np.max(m0.profile([r], [10.0], rng)[k - 2:k + 3] ** 2) for _ in range(300)])
    p1 = np.array([np.max(m1.profile([r], [10.0], rng)[k - 2:k + 3] ** 2) for _ in range(300)])
    assert p1.mean() == pytest.approx(p0.mean(), rel=0.2)
    assert p1.std() > 5 * p0.std()


@pytest.mark.parametrize("window", ["hann", "hamming", "blackman", "rect"])
def test_other_windows_detect_a_single_target(window):
    m = RadarModel(RadarParams(window=window))
    det = CFARDetector(**m.cfar_params())
    rng = np.random.default_rng(9)
    found = np.array([d.range_m for d in m.scan([33.3], [10.0], rng, detector=det).detections])
    assert np.any(np.abs(found - 33.3) < 0.15)


def test_scan_without_detector_has_profile_only(model):
    scan = model.scan([20.0], [10.0], np.random.default_rng(0), t=1.5, sensor="front_radar")
    assert scan.detections == () and scan.t == 1.5 and scan.sensor == "front_radar"


@pytest.mark.parametrize(
    "ranges, rcs, field",
    [
        ([-5.0], [10.0], "ranges_m"),
        ([0.0], [10.0], "ranges_m"),
        ([float("nan")], [10.0], "ranges_m"),
        ([10.0], [-1.0], "rcs_m2"),
        ([10.0, 20.0], [10.0], "rcs_m2"),
        ([[10.0, 20.0]], [[1.0, 1.0]], "ranges_m"),
    ],
)
def test_bad_targets_raise_input_error(model, ranges, rcs, field):
    with pytest.raises(InputError) as err:
        model.profile(ranges, rcs, np.random.default_rng(0))
    assert field in str(err.value) and "\n" not in str(err.value)


def test_bad_rng_and_params_raise_input_error(model):
    with pytest.raises(InputError, match="rng"):
        model.profile([10.0], [10.0], 42)
    with pytest.raises(InputError, match="bandwidth_hz"):
        RadarParams.from_dict({"bandwidth_hz": -1.0}, "rig.toml: radar[0].params")
    with pytest.raises(InputError, match="unknown key"):
        RadarParams.from_dict({"bandwith_hz": 1e9})
    with pytest.raises(InputError, match="window"):
        RadarParams.from_dict({"window": "kaiser"})
    assert RadarParams.from_dict({"eclipsing": True}).eclipsing is True
