"""Benchmark of the section 2.3 classifier: seconds to classify one 1 s window."""

from __future__ import annotations

import numpy as np


def bench_ir_window_classify() -> dict:
    """Benchmark ``ir_window_classify``: seconds to classify one 1 s window of
    the 3-sensor rig (Eq. 2 + Eq. 3 + features + kNN with the shipped model),
    on a simulated left-to-right crossing. Target <= 0.001 s. ``depthfusion bench``."""
    import timeit

    from algorithms.classification.ir_direction import DirectionPipeline, PipelineParams
    from scenarios.models import load_ir_direction_model
    from scenarios.experiments.ir_direction.data import load_rig, make_instance, simulate

    rig = load_rig()
    clf = load_ir_direction_model()
    spec = make_instance("left_to_right", np.random.default_rng(0))
    log = simulate(spec, rig)
    pipe = DirectionPipeline(rig, PipelineParams(**clf.meta.get("pipeline", {})), classifier=clf)
    t, x, y, r, s = pipe.window_arrays(log)
    m = (t >= spec.motion_mid_s - 0.5) & (t < spec.motion_mid_s + 0.5)
    args = (t[m], x[m], y[m], r[m], s[m])
    pipe.classify_window(*args)
    n = 500
    per = min(timeit.repeat(lambda: pipe.classify_window(*args), number=n, repeat=3)) / n
    return {"value": per, "unit": "s", "target": "<= 0.001", "meets_target": per <= 0.001,
            "note": f"{int(m.sum())} readings in the window, 10 Hz x 3 sensors"}


BENCHMARKS = {"ir_window_classify": bench_ir_window_classify}
