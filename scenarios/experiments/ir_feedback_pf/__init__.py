"""Experiment ``ir-feedback-pf``: the feedback-corrected particle filter vs the fixed linear model (Figs. 11-14).

(a) The dissertation's synthetic set-up
(:func:`sim.synthetic.line_run.synthetic_line_run`): ``runs`` (30) runs of 100
observations of a point walking a straight line across a 100-sensor line,
white noise (5 cm lateral, 10 cm range) and 10 % noise peaks (uniform range).
(b) ``walks`` simulated walks across the 10-sensor array: the section 2.4 SVM
peak classifier is trained on the first half, the trackers run on the
SVM-accepted peaks of the other half (:mod:`.scoring`).

Both trackers are :func:`algorithms.tracking.ir_array.make_tracker` with the
same particles, likelihood and position diffusion (:data:`.config.FILTER`,
fixed before looking at the results), the feedback one at every coefficient
of ``coefficients`` and at :data:`.config.DEFAULT_COEFFICIENT`. :mod:`.report`
writes the plots and the section.

JSON: the synthetic metrics at the top level (``fixed_model_error_m``,
``feedback_error_m`` and in ft, medians, ``error_vs_coefficient``,
``best_coefficient``, lost runs, ``baseline_sensitivity``, an ``example``
track), the same for the array walks under ``pybullet`` (with ``source``),
``config``, ``paper`` and ``targets``.
"""

from __future__ import annotations

import dataclasses

from scenarios.experiments.ir_feedback_pf.config import DEFAULT_COEFFICIENT, PAPER, Config
from scenarios.experiments.ir_feedback_pf.report import report, summary
from scenarios.experiments.ir_feedback_pf.scoring import array_tracks, evaluate, synthetic_tracks
from sim.synthetic.line_run import LineRunConfig

NAME = "ir-feedback-pf"
HELP = ("section 2.4: feedback-corrected particle filter vs fixed linear model "
        "(synthetic 100-sensor line + PyBullet array)")
ORDER = 30

__all__ = ["NAME", "HELP", "ORDER", "Config", "run", "report", "summary"]


def run(config: Config, progress: bool = True) -> dict:
    """Both filters on the synthetic runs, then on the array walks (unless ``walks`` is 0); see above."""
    params = config.filter_params()
    cfg = LineRunConfig()
    tracks = synthetic_tracks(config.runs, config.seed, cfg)
    result = evaluate(tracks, config.coefficients, config.seed, 1, params, progress, "synthetic", sensitivity=True)
    result["config"] = {"synthetic": dataclasses.asdict(cfg), "filter": dataclasses.asdict(params),
                        "default_coefficient": DEFAULT_COEFFICIENT}
    if config.walks:
        wt, skipped, source = array_tracks(config.walks, config.seed, config.source, progress)
        pb = evaluate(wt, config.coefficients, config.seed, 2, params, progress, "array walks")
        pb.update(source=source, walks_simulated=config.walks, walks_skipped=skipped)
        result["pybullet"] = pb
    result["paper"] = PAPER
    result["targets"] = {
        "feedback_le_half_fixed": bool(result["feedback_error_m"] <= 0.5 * result["fixed_model_error_m"]),
        "interior_optimum": result["interior_optimum"],
    }
    return result
