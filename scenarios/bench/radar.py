"""Benchmarks of section 4's radar: range-profile simulation + CFAR, and radar-vision association.

Each runs for a fixed wall-clock budget with ``time.perf_counter`` and reports
the best of several rounds (the machines are shared, so the best round is the
least disturbed one); ratios are measured in the same run.
"""

from __future__ import annotations

import time

import numpy as np

SCENE_RANGES_M = np.array([6.0, 12.0, 18.0, 25.0, 33.0, 47.0, 60.0, 80.0, 105.0, 140.0])
SCENE_CLASSES = ("car", "truck", "car", "van", "car", "truck", "car", "car", "bus", "car")


def _rate(fn, rounds: int = 5, min_round_s: float = 0.3) -> float:
    """Calls per second of ``fn()``, best of ``rounds`` rounds of at least ``min_round_s`` each."""
    fn()  # warm-up
    n = 1
    while True:  # calibrate the batch size
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= min_round_s / 4:
            break
        n *= 2
    n = max(1, int(n * min_round_s / max(dt, 1e-9)))
    best = 0.0
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = max(best, n / (time.perf_counter() - t0))
    return best


def radar_scan() -> dict:
    """Range-profile simulation + CA-CFAR detection of a 10-vehicle scene, scans per second."""
    from algorithms.detection.cfar import CFARDetector
    from sim.physics.radar import RCS_M2, RadarModel

    model = RadarModel()
    det = CFARDetector(method="ca", **model.cfar_params())
    det_os = CFARDetector(method="os", **model.cfar_params())
    rcs = np.array([RCS_M2[c] for c in SCENE_CLASSES])
    rng = np.random.default_rng(0)
    rate = _rate(lambda: model.scan(SCENE_RANGES_M, rcs, rng, detector=det))
    rate_os = _rate(lambda: model.scan(SCENE_RANGES_M, rcs, rng, detector=det_os), rounds=3)
    real_time = rate / model.params.scan_rate_hz
    return {
        "value": float(rate),
        "unit": "scans/s",
        "target": ">= 1000",
        "meets_target": bool(rate >= 1000.0),
        "ratio": float(real_time),
        "note": (f"x real time of a {model.params.scan_rate_hz:g} Hz radar (target 50x); "
                 f"{model.range_bins_m.size} bins; OS-CFAR instead: {rate_os:.0f} scans/s"),
    }


def radar_vision_association() -> dict:
    """Seconds to associate 20 detections with 25 radar returns (rank-constrained DP)."""
    from algorithms.association.hungarian import associate_hungarian
    from algorithms.association.rank_constrained import associate_rank_constrained
    from scenarios.experiments.radar_vision.config import AVERAGE_CAR_REAR_M2

    rng = np.random.default_rng(0)
    n, m = 20, 25
    fx = fy = 900.0
    z = np.sort(rng.uniform(8.0, 120.0, n))
    width = np.where(rng.random(n) < 0.3, 2.5, 1.8)
    height = np.where(width > 2.0, 3.8, 1.5)
    u = 640.0 + fx * rng.choice([-3.5, 0.0, 3.5], n) / z
    y1 = 360.0 + fy * 1.3 / z
    boxes = np.column_stack([u - fx * width / 2 / z, y1 - fy * height / z, u + fx * width / 2 / z, y1])
    radar = rng.permutation(np.concatenate([z + rng.normal(0, 0.05, n), rng.uniform(5.0, 150.0, m - n)]))
    const = fx * fy * AVERAGE_CAR_REAR_M2
    rate = _rate(lambda: associate_rank_constrained(radar, boxes, const))
    rate_h = _rate(lambda: associate_hungarian(radar, boxes, const))
    seconds = 1.0 / rate
    return {
        "value": float(seconds),
        "unit": "s per association",
        "target": "<= 0.001",
        "meets_target": bool(seconds <= 1e-3),
        "ratio": float(rate_h / rate),
        "note": (f"ratio = time / Hungarian baseline's time ({1e6 / rate_h:.0f} us, "
                 "linear_sum_assignment on the same cost incl. input checks), same run"),
    }


BENCHMARKS = {"radar_scan": radar_scan, "radar_vision_association": radar_vision_association}
