"""``ir-feedback-pf``'s tuning stage: both motion models' hyper-parameters, one procedure, the same tuning runs.

The feedback filter's controller coefficient (1/s) over ``coefficients`` and the
fixed linear model's velocity noise (m/s) over ``velocity_stds`` are each run
on every tuning run (synthetic runs drawn with the tuning seed, never
reported; filter seed 0) and the value with the lowest mean error over the
runs is selected (ties: the first in grid order). Re-derived on its own by
``depthfusion experiment ir-feedback-pf --select`` (the exact command is in the JSON's ``selection.command``).
"""

from __future__ import annotations

import numpy as np

from algorithms.tracking.ir_array import IRArrayParams
from scenarios.experiments.ir_feedback_pf.scoring import batch_errors

CRITERION = "lowest mean position error over the tuning runs (filter seed 0)"
TUNING_TAG = 3
"""The tuning runs' filter streams (the test runs use 1 synthetic, 2 array)."""


def _grid(tracks, kind: str, grid, params: IRArrayParams, tuning_seed: int, bar) -> dict:
    """One model over its grid: mean and median error (m) per value and the selected value."""
    per = batch_errors(tracks, kind, [(v, 0) for v in grid], params, tuning_seed, TUNING_TAG, bar)
    means = [float(e.mean()) for e in per]
    best = int(np.argmin(means))
    return {"grid": [float(v) for v in grid], "mean_error_m": means,
            "median_error_m": [float(np.median(e)) for e in per], "selected": float(grid[best]),
            "selected_mean_error_m": means[best]}


def select(tracks, coefficients, velocity_stds, params: IRArrayParams, tuning_seed: int, bar=None) -> dict:
    """Both models tuned on the tuning ``tracks``; the block ``selection`` of the JSON."""
    return {
        "criterion": CRITERION,
        "tuning_seed": int(tuning_seed),
        "tuning_runs": len(tracks),
        "coefficient": _grid(tracks, "feedback", coefficients, params, tuning_seed, bar),
        "velocity_std_mps": _grid(tracks, "fixed", velocity_stds, params, tuning_seed, bar),
    }
