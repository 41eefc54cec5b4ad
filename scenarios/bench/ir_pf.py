"""Benchmark of the section 2.4 tracker: steps per second of the 500-particle feedback filter."""

from __future__ import annotations

import time

import numpy as np

from algorithms.tracking.ir_array import make_tracker

TARGET_STEPS_PER_S = 15_000.0
"""Issue 13's target for a full tracker step (steps per second)."""
SENSOR_RATE_HZ = 10.0


def ir_feedback_pf_step(n_steps: int = 3000, repeats: int = 3) -> dict:
    """Full tracker steps (predict -> weight -> controller feedback -> ESS-triggered resample ->
    estimate) on a straight walk with 10 cm noise, the best of ``repeats`` timed passes."""
    rng = np.random.default_rng(0)
    t = np.arange(n_steps + 1) * 0.1
    truth = np.column_stack([-2.0 + 0.6 * t, 2.5 + 0.02 * t])
    obs = truth + 0.1 * rng.standard_normal(truth.shape)
    best = np.inf
    for r in range(repeats):
        tracker = make_tracker("feedback", coeff=0.6, rng=np.random.default_rng(r))
        tracker.start(t[0], obs[0], (0.6, 0.0))
        start = time.perf_counter()
        for k in range(1, n_steps + 1):
            tracker.step(t[k], obs[k])
        best = min(best, time.perf_counter() - start)
    rate = n_steps / best
    return {"value": rate, "unit": "steps/s", "target": f">= {TARGET_STEPS_PER_S:.0f}",
            "meets_target": bool(rate >= TARGET_STEPS_PER_S), "ratio": rate / SENSOR_RATE_HZ,
            "note": f"500 particles; ratio = steps/s over a {SENSOR_RATE_HZ:g} Hz sensor's real time"}


BENCHMARKS = {"ir_feedback_pf_step": ir_feedback_pf_step}
