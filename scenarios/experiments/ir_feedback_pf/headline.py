"""``ir-feedback-pf``'s reported figures: both tuned filters on the test runs, over several filter seeds.

Per filter, a ``(filter_seeds, runs)`` array of per-run mean errors (m). The
headline error is the mean over runs of each run's seed-averaged error, with
the 95 % percentile-bootstrap interval over runs
(:func:`algorithms.metrics.intervals.bootstrap_mean`); the median is over the
same seed-averaged per-run errors; the seed spread
(:func:`~algorithms.metrics.intervals.spread`) is of the per-seed means. A run
is lost when its mean error exceeds :data:`~.config.LOST_M`; the lost-track
rate and its Wilson interval are over the runs of filter seed 0 (the runs are
the independent units), the counts at every seed beside it. The paired
difference feedback - fixed (m) gets a bootstrap interval over runs too.
The untuned fixed model (the a-priori velocity noise) and the feedback filter
at the dissertation's coefficient are secondary rows at filter seed 0.
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.metrics.intervals import bootstrap_mean, spread, wilson
from algorithms.tracking.ir_array import IRArrayParams
from scenarios.experiments.ir_feedback_pf.config import DEFAULT_COEFFICIENT, LOST_M
from scenarios.experiments.ir_feedback_pf.scoring import _bar, batch_errors, run_errors, run_filter
from sensors.units import FT


def _per_seed(tracks, kind, value, params, seed, tag, filter_seeds, bar) -> np.ndarray:
    return batch_errors(tracks, kind, [(value, fs) for fs in range(filter_seeds)], params, seed, tag, bar)


def _block(name: str, e: np.ndarray) -> dict:
    """The figures of one filter from its ``(S, R)`` per-run errors (m)."""
    per_run = e.mean(axis=0)
    lost0 = int(np.sum(e[0] > LOST_M))
    mean = float(per_run.mean()) if per_run.size else math.nan
    return {
        f"{name}_error_m": mean,
        f"{name}_error_ft": mean / FT,
        f"{name}_error_ci_m": list(bootstrap_mean(per_run)),
        f"{name}_median_error_m": float(np.median(per_run)) if per_run.size else math.nan,
        f"{name}_seed_spread_m": spread(e.mean(axis=1)),
        f"{name}_lost_runs": lost0,
        f"{name}_lost_rate": lost0 / e.shape[1] if e.shape[1] else math.nan,
        f"{name}_lost_rate_ci": list(wilson(lost0, e.shape[1])),
        f"{name}_lost_runs_per_seed": [int(v) for v in np.sum(e > LOST_M, axis=1)],
        f"per_run_{name}_error_m": [round(float(v), 4) for v in per_run],
    }


def _paired(fixed: np.ndarray, fb: np.ndarray) -> dict:
    """Feedback vs fixed on the same runs: the ratio of mean errors, the paired difference (m) and its interval."""
    fx, fe = float(fixed.mean()) if fixed.size else math.nan, float(fb.mean()) if fb.size else math.nan
    diff = fb.mean(axis=0) - fixed.mean(axis=0)
    return {
        "ratio_feedback_to_fixed": fe / fx if fx > 0 else math.nan,
        "ratio_seed_spread": spread(fb.mean(axis=1) / np.maximum(fixed.mean(axis=1), 1e-12)),
        "difference_feedback_minus_fixed_m": float(diff.mean()) if diff.size else math.nan,
        "difference_ci_m": list(bootstrap_mean(diff)),
        "feedback_wins_runs": int(np.sum(diff < 0)),
    }


def seed_row(res: dict, seed: int, tuning_seed: int, command: str | None = None) -> dict:
    """One data seed's line of the ``data_seeds`` block."""
    row = {"seed": int(seed), "tuning_seed": int(tuning_seed), "coefficient": res["coefficient"],
           "velocity_std_mps": res["velocity_std_mps"]}
    for k in ("fixed_model_error_m", "feedback_error_m", "fixed_model_median_error_m", "feedback_median_error_m",
              "fixed_model_lost_runs", "feedback_lost_runs", "ratio_feedback_to_fixed", "difference_ci_m"):
        row[k] = res[k]
    row["feedback_le_half_fixed"] = bool(res["feedback_error_m"] <= 0.5 * res["fixed_model_error_m"])
    row["median_feedback_better"] = bool(res["feedback_median_error_m"] < res["fixed_model_median_error_m"])
    if command:
        row["select_command"] = command
    return row


def over_seeds(rows: list[dict]) -> dict:
    """The ``data_seeds`` block: the rows, the spread of each figure over them, how often the target is met."""
    n, met = len(rows), sum(r["feedback_le_half_fixed"] for r in rows)
    return {"seeds": [r["seed"] for r in rows], "per_seed": rows,
            **{f"{k}_spread": spread([r[k] for r in rows]) for k in
               ("fixed_model_error_m", "feedback_error_m", "fixed_model_median_error_m", "feedback_median_error_m",
                "ratio_feedback_to_fixed")},
            "target_met_seeds": int(met), "target_met_rate_ci": list(wilson(met, n)),
            "median_feedback_better_seeds": int(sum(r["median_feedback_better"] for r in rows))}


def _example(tracks, coeff, vstd, params, seed, tag) -> dict | None:
    """Run 0's track under both tuned filters (filter seed 0), for the plot."""
    if not tracks:
        return None
    t, obs, truth, init = tracks[0]
    fixed = run_filter(tracks[0], 0, "fixed", vstd, params, seed, tag)
    fb = run_filter(tracks[0], 0, "feedback", coeff, params, seed, tag)
    return {"t": np.round(t, 4).tolist(), "obs": np.round(obs, 4).tolist(), "truth": np.round(truth, 4).tolist(),
            "start": int(init[1]), "fixed": np.round(fixed[:, [0, 2]], 4).tolist(),
            "feedback": np.round(fb[:, [0, 2]], 4).tolist()}


def evaluate(tracks, coeff: float, vstd: float, params: IRArrayParams, seed: int, tag: int, filter_seeds: int,
             progress=False, desc="test runs", secondary=True) -> dict:
    """The tuned filters (``coeff`` 1/s, ``vstd`` m/s) and (``secondary``) the secondary rows on the test
    ``tracks``."""
    untuned_v = float(params.velocity_std_mps)
    with _bar(len(tracks) * (2 * filter_seeds + 2 * secondary), progress, desc) as bar:
        fixed = _per_seed(tracks, "fixed", vstd, params, seed, tag, filter_seeds, bar)
        fb = _per_seed(tracks, "feedback", coeff, params, seed, tag, filter_seeds, bar)
        out = {"runs": len(tracks), "filter_seeds": int(filter_seeds), "coefficient": float(coeff),
               "velocity_std_mps": float(vstd), "lost_threshold_m": LOST_M,
               **_block("fixed_model", fixed), **_block("feedback", fb), **_paired(fixed, fb)}
        if not secondary:
            return out
        untuned = fixed[0] if untuned_v == vstd else run_errors(tracks, "fixed", untuned_v, params, seed, tag, 0, bar)
        at06 = fb[0] if coeff == DEFAULT_COEFFICIENT else run_errors(tracks, "feedback", DEFAULT_COEFFICIENT, params,
                                                                    seed, tag, 0, bar)
    out.update({
        "untuned_velocity_std_mps": untuned_v,
        "untuned_fixed_model_error_m": float(untuned.mean()) if untuned.size else math.nan,
        "untuned_fixed_model_error_ci_m": list(bootstrap_mean(untuned)),
        "untuned_fixed_model_median_error_m": float(np.median(untuned)) if untuned.size else math.nan,
        "untuned_fixed_model_lost_runs": int(np.sum(untuned > LOST_M)),
        "dissertation_coefficient": DEFAULT_COEFFICIENT,
        "feedback_at_dissertation_coefficient_error_m": float(at06.mean()) if at06.size else math.nan,
        "feedback_at_dissertation_coefficient_median_error_m": float(np.median(at06)) if at06.size else math.nan,
        "example": _example(tracks, coeff, vstd, params, seed, tag),
    })
    return out
