"""Benchmark of the section 2.3 classifier: seconds to classify one 1 s window."""

from __future__ import annotations

import numpy as np

TARGET_S = 0.001
"""The budget (s) for classifying one window: a tenth of the sensors' 100 ms period."""

REPEATS = 500
"""Calls per timing run (the best of three runs is reported)."""


def bench_ir_window_classify() -> dict:
    """Benchmark ``ir_window_classify``: seconds to classify one window (the
    shipped model's, 1 s) of the 3-sensor rig (Eq. 2 + Eq. 3 + features + kNN
    with the shipped model), centred on a simulated left-to-right crossing.
    Target <= :data:`TARGET_S`. ``depthfusion bench``."""
    import timeit

    from algorithms.classification.ir_direction import DirectionPipeline
    from scenarios.experiments.ir_direction.data import load_rig, make_instance, simulate
    from scenarios.models import load_ir_direction_model

    rig = load_rig()
    clf = load_ir_direction_model()
    spec = make_instance("left_to_right", np.random.default_rng(0))
    log = simulate(spec, rig)
    pipe = DirectionPipeline.from_classifier(rig, clf)
    t, x, y, r, s = pipe.window_arrays(log)
    half = pipe.params.window_s / 2.0
    m = (t >= spec.motion_mid_s - half) & (t < spec.motion_mid_s + half)
    args = (t[m], x[m], y[m], r[m], s[m])
    pipe.classify_window(*args)
    per = min(timeit.repeat(lambda: pipe.classify_window(*args), number=REPEATS, repeat=3)) / REPEATS
    return {"value": per, "unit": "s", "target": f"<= {TARGET_S:g}", "meets_target": per <= TARGET_S,
            "note": f"{int(m.sum())} readings in the window, 10 Hz x 3 sensors"}


BENCHMARKS = {"ir_window_classify": bench_ir_window_classify}
