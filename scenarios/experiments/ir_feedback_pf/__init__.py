"""Experiment ``ir-feedback-pf``: the feedback-corrected particle filter vs the fixed linear model (Figs. 11-14).

(a) The dissertation's synthetic set-up
(:func:`sim.synthetic.line_run.synthetic_line_run`): ``runs`` (30) test runs of
100 observations of a point walking a straight line across a 100-sensor line,
white noise (5 cm lateral, 10 cm range) and 10 % noise peaks (uniform range),
and ``tuning_runs`` (30) more drawn with the tuning seed. (b) ``walks``
simulated walks across the 10-sensor array: the section 2.4 SVM peak
classifier is trained on the first half, the trackers run on the SVM-accepted
peaks of the other half (:mod:`.scoring`).

Both trackers are :func:`algorithms.tracking.ir_array.make_tracker` with the
same particles, likelihood and position diffusion (:data:`.config.FILTER`),
started by :func:`algorithms.tracking.ir_array.initial_pair` from the
observations alone. Each model's own hyper-parameter (the feedback coefficient,
the fixed model's velocity noise) is selected on the tuning runs by the same
rule (:mod:`.selection`; ``--select`` runs that stage alone), then both are
reported on the test runs over ``filter_seeds`` filter seeds (:mod:`.headline`),
the array walks with the values selected on the synthetic tuning runs.
:mod:`.report` writes the plots and the section.

JSON: the synthetic test figures at the top level (``fixed_model_error_m`` is
the *tuned* fixed model, ``untuned_fixed_model_error_m`` the a-priori one,
``feedback_error_m`` the tuned feedback filter; intervals, medians, lost-track
rates, seed spreads), ``selection`` (grids, tuning errors, selected values,
tuning seed and runs, the command), ``error_vs_coefficient`` and
``baseline_sensitivity`` (the tuning curves), the array walks under
``pybullet`` (with ``source``), ``truth_use``, ``config``, ``paper`` and
``targets``. With ``--select``: ``selection`` and ``truth_use`` only.
"""

from __future__ import annotations

import dataclasses

from algorithms.tracking.ir_array import INIT_MAX_SPEED_MPS
from scenarios.experiments.ir_feedback_pf.config import (DEFAULT_COEFFICIENT, DEFAULT_COEFFICIENTS,
                                                         DEFAULT_VELOCITY_STDS, PAPER, Config)
from scenarios.experiments.ir_feedback_pf.headline import evaluate, over_seeds, seed_row
from scenarios.experiments.ir_feedback_pf.report import report, summary
from scenarios.experiments.ir_feedback_pf.scoring import _bar, array_tracks, synthetic_tracks
from scenarios.experiments.ir_feedback_pf.selection import select
from scenarios.parallel import parallel_map
from sim.synthetic.line_run import LineRunConfig

NAME = "ir-feedback-pf"
HELP = ("section 2.4: feedback-corrected particle filter vs fixed linear model, both tuned on separate runs "
        "(synthetic 100-sensor line + PyBullet array)")
ORDER = 30

__all__ = ["NAME", "HELP", "ORDER", "Config", "run", "report", "summary"]

TRUTH_USE = {
    "not_used": ("no method reads truth: both filters start from initial_pair on the observations alone (every "
                 "synthetic observation; the SVM-accepted peaks of a tracked walk) -- the synthetic noise flags and "
                 "the tracked walks' peak labels are never read"),
    "used": ("the SVM is trained on the training walks' peak labels; the true positions score the estimates; the "
             "tuning runs' true positions select each model's hyper-parameter (tuning runs are never reported)"),
}


def _select_command(config: Config, tuning_seed: int) -> str:
    """The exact command that re-derives this run's selection."""
    parts = ["depthfusion experiment ir-feedback-pf --select", f"--seed {config.seed}",
             f"--tuning-seed {tuning_seed}", f"--tuning-runs {config.tuning_runs}"]
    if tuple(config.coefficients) != DEFAULT_COEFFICIENTS:
        parts.append("--coefficients " + ",".join(f"{c:g}" for c in config.coefficients))
    if tuple(config.velocity_stds) != DEFAULT_VELOCITY_STDS:
        parts.append("--velocity-stds " + ",".join(f"{v:g}" for v in config.velocity_stds))
    if config.particles != Config().particles:
        parts.append(f"--particles {config.particles}")
    return " ".join(parts + ["--json"])


def _tune(config: Config, params, cfg, progress, offset: int = 0) -> dict:
    """The tuning stage of data seed ``config.seed + offset`` (tuning seed likewise offset)."""
    tuning_seed = config.tuning_seed_value() + offset
    config = config.model_copy(update={"seed": config.seed + offset, "tuning_seed": tuning_seed})
    tuning = synthetic_tracks(config.tuning_runs, tuning_seed, cfg)
    with _bar(len(tuning) * (len(config.coefficients) + len(config.velocity_stds)), progress, "tuning") as bar:
        sel = select(tuning, config.coefficients, config.velocity_stds, params, tuning_seed, bar)
    sel["command"] = _select_command(config, tuning_seed)
    return sel


def _data_seed(config: Config, k: int, progress: bool = False):
    """Tuning + synthetic test of data seed ``config.seed + k``: ``(selection, test figures)``. The first
    data seed is the headline (``filter_seeds`` filter seeds, the secondary rows); the others use one
    filter seed, for the verdict's spread over data sets."""
    params, cfg = config.filter_params(), LineRunConfig()
    sel = _tune(config, params, cfg, progress, k)
    tracks = synthetic_tracks(config.runs, config.seed + k, cfg)
    res = evaluate(tracks, sel["coefficient"]["selected"], sel["velocity_std_mps"]["selected"], params,
                   config.seed + k, 1, config.filter_seeds if k == 0 else 1, progress,
                   f"test runs, seed {config.seed + k}", secondary=k == 0)
    return sel, res


def run(config: Config, progress: bool = True) -> dict:
    """Tune both filters, then report them on the synthetic test runs and the array walks; see above."""
    params = config.filter_params()
    cfg = LineRunConfig()
    if config.select:
        return {"selection": _tune(config, params, cfg, progress), "truth_use": TRUTH_USE}
    workers = min(config.workers, config.data_seeds)
    per_seed = parallel_map(_data_seed, [(config, k, progress and workers == 1) for k in range(config.data_seeds)],
                            workers=workers, progress=progress and workers > 1, desc="data seeds", unit="seed")
    sel, result = per_seed[0]
    coeff, vstd = sel["coefficient"]["selected"], sel["velocity_std_mps"]["selected"]
    curve, vgrid = sel["coefficient"], sel["velocity_std_mps"]
    result.update(
        selection=sel,
        error_vs_coefficient=[{"coefficient": c, "error_m": e} for c, e in zip(curve["grid"], curve["mean_error_m"])],
        best_coefficient=coeff, best_error_m=curve["selected_mean_error_m"],
        interior_optimum=bool(len(curve["grid"]) >= 3 and coeff not in (min(curve["grid"]), max(curve["grid"]))),
        baseline_sensitivity=[{"velocity_std_mps": v, "fixed_model_error_m": e, "fixed_model_median_error_m": m}
                              for v, e, m in zip(vgrid["grid"], vgrid["mean_error_m"], vgrid["median_error_m"])],
        truth_use=TRUTH_USE,
        init={"rule": "initial_pair: the first two consecutive observations on different sensors whose implied speed "
                      f"is at most {INIT_MAX_SPEED_MPS} m/s (fixed a priori), the same for both filters",
              "max_speed_mps": INIT_MAX_SPEED_MPS})
    result["config"] = {"synthetic": dataclasses.asdict(cfg), "filter": dataclasses.asdict(params),
                        "default_coefficient": DEFAULT_COEFFICIENT}
    if config.walks:
        wt, skipped, source = array_tracks(config.walks, config.seed, config.source, progress)
        pb = evaluate(wt, coeff, vstd, params, config.seed, 2, config.filter_seeds, progress, "array walks")
        pb.update(source=source, walks_simulated=config.walks, walks_skipped=skipped)
        result["pybullet"] = pb
    if config.data_seeds > 1:
        result["data_seeds"] = over_seeds([seed_row(res, config.seed + k, sl["tuning_seed"], sl["command"])
                                           for k, (sl, res) in enumerate(per_seed)])
    result["paper"] = PAPER
    result["targets"] = {
        "feedback_le_half_fixed": bool(result["feedback_error_m"] <= 0.5 * result["fixed_model_error_m"]),
        "feedback_le_half_untuned_fixed": bool(result["feedback_error_m"] <= 0.5 *
                                               result["untuned_fixed_model_error_m"]),
        "interior_optimum": result["interior_optimum"],
    }
    return result
