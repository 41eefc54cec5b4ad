"""Experiment ``ir-direction``: section 2.3, kNN motion-direction classification (Tables 2-3, Fig. 6).

Simulates ``per_class`` instances of each of the seven motion classes
on the section 2.3 rig with the wall behind at 12.5 ft (:mod:`.data`: the
instances, and how one instance becomes one feature vector), splits them
50/50 into training and test halves (stratified, seeded), runs 5-fold
cross-validation on the training half and measures the accuracy on the test
half for k = 1, 3, 5, with the confusion matrix at k = 5 (rows = actual
class) (:mod:`.scoring`); :mod:`.report` writes the plots and the section.

JSON: ``accuracy`` and ``cv_accuracy`` (objects keyed ``"1"``, ``"3"``,
``"5"``, fractions; kNN on standardised slopes), ``accuracy_unscaled``
(the same on the raw slopes, as in the dissertation), ``confusion`` (``labels``, ``k5`` rows = actual,
columns = predicted), ``n_train``, ``n_test``, ``n_missed`` (test instances
without any cluster, counted as errors), ``opposite_confusions`` (test
instances of a class predicted as its opposite), ``samples`` (every feature
vector with its label and split), ``per_class``, ``seed``, ``elapsed_s``;
``accuracy_interval`` / ``accuracy_unscaled_interval`` (Wilson 95 %,
``[low, high]`` per k). All of these are the *oracle-window* figures.

``end_to_end`` -- the headline, no truth at test time
(:mod:`.end_to_end`): every test instance's whole 10 s recording is
segmented into events (``ir classify --events``), the motion event is
picked and classified; ``accuracy``, ``interval``, ``correct`` keyed like
``accuracy``, ``n``, ``missed`` (no event found), ``localised`` (the event
overlaps the true motion window; scoring only), ``confusion``,
``oracle_trained`` (the same test features, kNN fitted on motion windows),
``unscaled`` (the whole end-to-end pipeline on raw slopes).

``--select`` runs :mod:`.select` instead (the tuning choices re-derived on
``tuning_seeds``); its JSON is ``{"select": ...}``.
"""

from __future__ import annotations

import time

from scenarios.experiments.ir_direction.config import Config
from scenarios.experiments.ir_direction.report import report, summary
from scenarios.experiments.ir_direction.scoring import evaluate

NAME = "ir-direction"
HELP = "section 2.3: kNN motion-direction classification from 3 IR sensors (Tables 2-3, Fig. 6)"
ORDER = 10

__all__ = ["NAME", "HELP", "ORDER", "Config", "run", "report", "summary"]


def run(config: Config, progress: bool = True) -> dict:
    """Simulate the instances, featurise them and score kNN; the metrics (see the module docstring)."""
    from algorithms.classification.ir_direction import PipelineParams
    from scenarios.experiments.ir_direction.data import load_rig, make_dataset
    from scenarios.experiments.ir_direction.end_to_end import evaluate_end_to_end
    from scenarios.experiments.ir_direction.scoring import split

    t0 = time.perf_counter()
    if config.select:
        from scenarios.experiments.ir_direction.select import select

        out = {"select": select(config, progress=progress)}
        out.update(per_class=config.per_class, seed=config.seed, elapsed_s=round(time.perf_counter() - t0, 2))
        return out
    rig, params = load_rig(), PipelineParams()
    X, y, specs, logs = make_dataset(config.per_class, seed=config.seed, rig=rig, params=params, progress=progress,
                                     workers=config.workers, keep_logs=True)
    out = evaluate(X, y, config.seed)
    tr, te = split(y, config.seed)
    e2e = evaluate_end_to_end(X, logs, specs, y, tr, te, rig, params, workers=config.workers)
    raw = evaluate_end_to_end(X, logs, specs, y, tr, te, rig, params, scale=False, workers=config.workers)
    e2e["unscaled"] = {f: raw[f] for f in ("accuracy", "interval", "correct", "missed")}
    out["end_to_end"] = e2e
    out.update(per_class=config.per_class, seed=config.seed, elapsed_s=round(time.perf_counter() - t0, 2))
    return out
