"""``depthfusion experiment ir-direction --select``: re-derive the tuning choices on data sets of other seeds.

The two choices the experiment adds to the dissertation's method are made
here, on the data sets of ``--tuning-seeds`` (default 7 and 11), never on the
reported ``--seed`` (refused if it is among them):

1. **Pruning tolerance** (:attr:`PipelineParams.outlier_tol_m`) among
   :data:`~.config.TOLERANCES_M`: the best :data:`~.config.SELECT_FOLDS`-fold
   cross-validated accuracy of kNN (k = :data:`~.config.SELECT_K`,
   standardised slopes) on the motion-window features of the *first* tuning
   seed, missed instances counting as errors. Ties go to the earlier
   candidate (no pruning first).
2. **Standardisation** of the slopes, on or off: the mean of the same CV
   accuracy over *all* tuning seeds at the chosen tolerance (ties: off, the
   dissertation's raw slopes).
3. **Event label** (``ir classify --event-label``: refit or vote) -- an
   end-to-end choice only: the mean end-to-end test-half accuracy over all
   tuning seeds at the chosen tolerance and scaling (ties: refit, listed first).

These are the procedures the report describes (they score the truth-centred
motion windows). Because the headline is now the end-to-end pipeline, every
candidate also gets its end-to-end test-half accuracy (:mod:`.end_to_end`,
each tuning seed split 50/50 with its own seed) and ``chosen_end_to_end`` is
the candidate that criterion would pick -- also on tuning seeds only. Truth
enters only as labels and as the training half's motion windows.
"""

from __future__ import annotations

import numpy as np

from scenarios.experiments.ir_direction.config import SELECT_COMMAND, SELECT_FOLDS, SELECT_K, TOLERANCES_M
from sensors.errors import InputError


def _cv_with_misses(X: np.ndarray, y: np.ndarray, seed: int, scale: bool) -> float:
    """CV accuracy (fraction) with the missed rows of ``X`` counted as errors."""
    from scenarios.experiments.ir_direction.scoring import cv_accuracy

    ok = np.all(np.isfinite(X), axis=1)
    return cv_accuracy(X, y, SELECT_K, SELECT_FOLDS, seed, scale) * float(ok.mean())


def _best(cands: list[dict], key) -> dict:
    """The first candidate with the highest ``key`` (ties: the earlier)."""
    best = max(key(c) for c in cands)
    return next(c for c in cands if key(c) == best)


def _e2e(X, logs, specs, y, seed, rig, params, scale: bool, label_method: str = "refit") -> float:
    from scenarios.experiments.ir_direction.end_to_end import evaluate_end_to_end
    from scenarios.experiments.ir_direction.scoring import split

    tr, te = split(y, seed)
    res = evaluate_end_to_end(X, logs, specs, y, tr, te, rig, params, scale=scale, label_method=label_method)
    return float(res["accuracy"][str(SELECT_K)])


def select(config, progress: bool = False) -> dict:
    """Simulate the tuning seeds' data sets (``config.per_class`` per class) and make both choices;
    the JSON block described in the module docstring."""
    import dataclasses

    from algorithms.classification.ir_direction import DEFAULT_EVENT_LABEL, EVENT_LABEL_METHODS, PipelineParams
    from scenarios.experiments.ir_direction.data import load_rig, make_dataset, oracle_features

    seeds = list(dict.fromkeys(int(s) for s in config.tuning_seeds))
    if config.seed in seeds:
        raise InputError("--tuning-seeds", None, f"seed {config.seed} is the reported (test) seed; the choices "
                         "must be made on other seeds")
    rig = load_rig()
    data = {s: make_dataset(config.per_class, seed=s, rig=rig, progress=progress, workers=config.workers,
                            keep_logs=True) for s in seeds}

    def feats(seed, tol):
        _, y, specs, logs = data[seed]
        params = dataclasses.replace(PipelineParams(), outlier_tol_m=tol)
        return oracle_features(logs, specs, rig, params), y, specs, logs, params

    first = seeds[0]
    tol_rows = []
    for tol in TOLERANCES_M:
        X, y, specs, logs, params = feats(first, tol)
        tol_rows.append({"outlier_tol_m": tol, "cv_accuracy": _cv_with_misses(X, y, first, True),
                         "end_to_end_accuracy": _e2e(X, logs, specs, y, first, rig, params, True)})
    tol = _best(tol_rows, lambda c: c["cv_accuracy"])["outlier_tol_m"]
    tol_e2e = _best(tol_rows, lambda c: c["end_to_end_accuracy"])["outlier_tol_m"]

    scale_rows = []
    for scale in (False, True):
        cv, e2e = {}, {}
        for s in seeds:
            X, y, specs, logs, params = feats(s, tol)
            cv[str(s)] = _cv_with_misses(X, y, s, scale)
            e2e[str(s)] = _e2e(X, logs, specs, y, s, rig, params, scale)
        scale_rows.append({"scale": scale, "cv_accuracy": cv, "cv_accuracy_mean": float(np.mean(list(cv.values()))),
                           "end_to_end_accuracy": e2e,
                           "end_to_end_accuracy_mean": float(np.mean(list(e2e.values())))})
    scale = _best(scale_rows, lambda c: c["cv_accuracy_mean"])["scale"]
    scale_e2e = _best(scale_rows, lambda c: c["end_to_end_accuracy_mean"])["scale"]
    label_rows = []
    for method in EVENT_LABEL_METHODS:
        e2e = {}
        for s in seeds:
            X, y, specs, logs, params = feats(s, tol)
            e2e[str(s)] = _e2e(X, logs, specs, y, s, rig, params, scale, method)
        label_rows.append({"event_label": method, "end_to_end_accuracy": e2e,
                           "end_to_end_accuracy_mean": float(np.mean(list(e2e.values())))})
    label = _best(label_rows, lambda c: c["end_to_end_accuracy_mean"])["event_label"]
    shipped = {"outlier_tol_m": PipelineParams().outlier_tol_m, "scale": True, "event_label": DEFAULT_EVENT_LABEL}
    return {
        "command": SELECT_COMMAND,
        "tuning_seeds": seeds,
        "per_class": config.per_class,
        "k": SELECT_K,
        "folds": SELECT_FOLDS,
        "tolerance": {"seed": first, "candidates": tol_rows, "chosen": tol, "chosen_end_to_end": tol_e2e},
        "standardise": {"seeds": seeds, "outlier_tol_m": tol, "candidates": scale_rows, "chosen": scale,
                        "chosen_end_to_end": scale_e2e},
        "event_label": {"seeds": seeds, "candidates": label_rows, "chosen": label},
        "defaults": shipped,
        "defaults_reproduced": bool(tol == shipped["outlier_tol_m"] and scale == shipped["scale"]
                                    and label == shipped["event_label"]),
    }


def select_summary(sel: dict) -> str:
    """The console text of a ``--select`` run."""
    def pct(v):
        return f"{100 * v:.1f} %"

    t, s = sel["tolerance"], sel["standardise"]
    lines = [f"ir-direction --select: tuning seeds {', '.join(map(str, sel['tuning_seeds']))} "
             f"({sel['per_class']} per class), kNN k={sel['k']}",
             f"pruning tolerance ({sel['folds']}-fold CV on seed {t['seed']}, misses = errors; "
             "end-to-end test-half accuracy beside):"]
    for c in t["candidates"]:
        name = "none" if c["outlier_tol_m"] is None else f"{c['outlier_tol_m']:g} m"
        lines.append(f"  {name:>7s}: CV {pct(c['cv_accuracy'])}   end-to-end {pct(c['end_to_end_accuracy'])}")
    lines.append(f"  chosen: {t['chosen']} (by end-to-end it would be {t['chosen_end_to_end']})")
    lines.append(f"standardisation (tolerance {s['outlier_tol_m']}, mean over seeds {', '.join(map(str, s['seeds']))}):")
    for c in s["candidates"]:
        lines.append(f"  {'standardised' if c['scale'] else 'raw slopes':>12s}: CV {pct(c['cv_accuracy_mean'])}   "
                     f"end-to-end {pct(c['end_to_end_accuracy_mean'])}")
    lines.append(f"  chosen: {'standardised' if s['chosen'] else 'raw'} "
                 f"(by end-to-end: {'standardised' if s['chosen_end_to_end'] else 'raw'})")
    lines.append("event label (end-to-end, mean over the tuning seeds): " + ", ".join(
        f"{c['event_label']} {pct(c['end_to_end_accuracy_mean'])}" for c in sel["event_label"]["candidates"])
        + f"; chosen: {sel['event_label']['chosen']}")
    lines.append(f"the experiment's defaults ({sel['defaults']}) "
                 + ("are reproduced" if sel["defaults_reproduced"] else "are NOT what this procedure chooses"))
    return "\n".join(lines)
