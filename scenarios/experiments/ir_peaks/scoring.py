"""``ir-peaks``' run: the walks, their peaks and labels, the classifier chosen on the training half, the test figures.

The walks are :func:`sim.indoor.walks.simulate_walk_set` on the section 2.4 rig;
peaks come from the pipeline's extractor
(:class:`algorithms.detection.ir_peaks.PeakExtractor`), labels from the ground
truth (:func:`sim.indoor.walks.label_peaks`); the first half of the walks is
the training set of :func:`algorithms.detection.ir_peaks.select_and_fit`, the
second half is predicted once for the reported rates.

Units: seconds, metres; rates are fractions.
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.detection.ir_peaks import FEATURE_NAMES, PeakExtractor, rates, select_and_fit
from algorithms.metrics.intervals import as_list, cluster_bootstrap_ratio, spread, wilson
from scenarios import load_rig
from scenarios.experiments.ir_peaks.config import FIG10_SENSORS, FIG10_WALK, PAPER, TARGETS, Config
from sim.indoor import walks


def peaks_and_labels(runs, lateral_m, extractor: PeakExtractor) -> list:
    """``[(peaks, labels), ...]``, one per walk: the extractor's peaks and their ground-truth labels."""
    out = []
    for run in runs:
        pk = extractor.extract(run.t, run.sensor, run.range_m, lateral_m)
        out.append((pk, walks.label_peaks(pk, run, lateral_m)))
    return out


def false_positives_near_body(peaks, labels, pred, run, lateral_m, range_tol_m: float = 0.3,
                              lateral_tol_m: float = 0.3) -> int:
    """Diagnostic: false positives whose range is within ``range_tol_m`` (m) of the body's nearest y
    while the body's lateral extent is within ``lateral_tol_m`` (m) of the sensor -- peaks the person
    plausibly caused but the label's beam-entry/exit window calls noise."""
    sel = np.flatnonzero((np.asarray(labels) == 0) & (np.asarray(pred) == 1))
    if len(sel) == 0:
        return 0
    t = peaks.t[sel]
    near_y = np.interp(t, run.truth_t, run.truth_near_y)
    lo = np.interp(t, run.truth_t, run.truth_x_extent[:, 0])
    hi = np.interp(t, run.truth_t, run.truth_x_extent[:, 1])
    x = np.asarray(lateral_m, dtype=float)[peaks.sensor[sel]]
    gap = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    return int(np.sum((np.abs(peaks.range_m[sel] - near_y) < range_tol_m) & (gap < lateral_tol_m)))


def _fig10(classifier, rig, extractor, seed: int, source: str) -> dict:
    """Fig. 10: one to-and-fro walk, its peaks classified by the trained SVM, for two neighbouring sensors."""
    rng = np.random.default_rng([seed, 10])
    walk = walks.inject_bursts(walks.simulate_walk(FIG10_WALK, rig, seed=int(rng.integers(2**31)), source=source),
                               rng)
    (pk, lab), = peaks_and_labels([walk], walks.lateral_positions(rig), extractor)
    pred = classifier.predict_peaks(pk)
    d = {"sensors": [int(s) for s in FIG10_SENSORS], "series": []}
    for s in FIG10_SENSORS:
        m = walk.sensor == s
        sel = pk.sensor == s
        d["series"].append({
            "t": np.round(walk.t[m], 4).tolist(), "range_m": np.round(walk.range_m[m], 4).tolist(),
            "peak_t": np.round(pk.t[sel], 4).tolist(), "peak_range_m": np.round(pk.range_m[sel], 4).tolist(),
            "peak_label": lab[sel].astype(int).tolist(), "peak_pred": pred[sel].astype(int).tolist()})
    d["walk"] = "across the array at 0.6 m/s, 2.2-2.3 m away, and back 0.3 m further away"
    return d


def _walk_counts(labels, pred) -> list[int]:
    """``[tp, fn, fp, tn]`` of one walk's peaks."""
    lab, pr = np.asarray(labels, dtype=int), np.asarray(pred, dtype=int)
    return [int(((pr == 1) & (lab == 1)).sum()), int(((pr == 0) & (lab == 1)).sum()),
            int(((pr == 1) & (lab == 0)).sum()), int(((pr == 0) & (lab == 0)).sum())]


def rate_intervals(walk_counts) -> dict:
    """95 % intervals of the pooled TPR and FPR of per-walk ``[tp, fn, fp, tn]`` counts: Wilson over peaks
    (``tpr_wilson``, ``fpr_wilson``) and a bootstrap over walks (``tpr_walk_bootstrap``, ``fpr_walk_bootstrap``),
    the honest one because the peaks of one walk are not independent."""
    c = np.asarray(walk_counts, dtype=int).reshape(-1, 4)
    tp, fn, fp, tn = c.sum(axis=0)
    return {"tpr_wilson": as_list(wilson(tp, tp + fn)), "fpr_wilson": as_list(wilson(fp, fp + tn)),
            "tpr_walk_bootstrap": as_list(cluster_bootstrap_ratio(c[:, 0], c[:, 0] + c[:, 1])),
            "fpr_walk_bootstrap": as_list(cluster_bootstrap_ratio(c[:, 2], c[:, 2] + c[:, 3]))}


def _evaluate_seed(config: Config, seed: int, progress: bool):
    """One seed's walks: chosen and fitted on the first half, scored on the second."""
    pipeline = config.pipeline()
    rig = load_rig("sec2_4")
    lat = walks.lateral_positions(rig)
    runs = walks.simulate_walk_set(config.runs, rig, seed, config.source, progress)
    extractor = pipeline.make_extractor()
    pl = peaks_and_labels(runs, lat, extractor)
    n_train = max(1, config.runs // 2)
    clf, fp, selection = select_and_fit(pl[:n_train], pipeline)
    test_pred = [clf.predict_peaks(pk) for pk, _ in pl[n_train:]]
    y_test = np.concatenate([lab for _, lab in pl[n_train:]]) if len(pl) > n_train else np.zeros(0, int)
    y_pred = np.concatenate(test_pred) if test_pred else np.zeros(0, int)
    r = rates(y_test, y_pred)
    counts = [_walk_counts(lab, pred) for (_, lab), pred in zip(pl[n_train:], test_pred)]
    defined = not (math.isnan(r["tpr"]) or math.isnan(r["fpr"]))
    met = bool(r["tpr"] >= TARGETS["tpr_min"] and r["fpr"] <= TARGETS["fpr_max"]) if defined else False
    core = {"tpr": r["tpr"], "fpr": r["fpr"], "confusion": r["confusion"],
            "met": met, "walk_counts": counts, **rate_intervals(counts)}
    return core, (rig, lat, runs, extractor, pl, n_train, clf, fp, selection, test_pred, y_test, pipeline)


def _seed_rates(config: Config, seed: int) -> dict:
    """One further seed's ``{"seed", "tpr", "fpr", "met"}`` (a worker's task)."""
    core, _ = _evaluate_seed(config, seed, False)
    return {"seed": seed, "tpr": core["tpr"], "fpr": core["fpr"], "met": core["met"]}


def evaluate(config: Config, progress: bool = False) -> dict:
    """Simulate, extract, label, choose and fit on the first half of the walks, score the second; the same
    for ``config.seeds - 1`` further seeds (``seed + 1`` ...) for the spread over seeds, in ``config.workers``
    processes (each seed depends on its own number alone)."""
    from scenarios.parallel import parallel_map

    extra = parallel_map(_seed_rates, [(config, config.seed + k) for k in range(1, config.seeds)],
                         workers=config.workers, progress=progress, desc="ir-peaks further seeds", unit="seed")
    core, (rig, lat, runs, extractor, pl, n_train, clf, fp, selection, test_pred, y_test, pipeline) = \
        _evaluate_seed(config, config.seed, progress)
    fp_near = sum(false_positives_near_body(pk, lab, pred, run, lat)
                  for (pk, lab), pred, run in zip(pl[n_train:], test_pred, runs[n_train:]))
    per_seed = [{"seed": config.seed, "tpr": core["tpr"], "fpr": core["fpr"], "met": core["met"]}, *extra]
    over_seeds = {"per_seed": per_seed, "tpr": spread([p["tpr"] for p in per_seed]),
                  "fpr": spread([p["fpr"] for p in per_seed]),
                  "met": int(sum(p["met"] for p in per_seed))}
    return {
        "tpr": core["tpr"], "fpr": core["fpr"], "confusion": core["confusion"],
        "intervals": {k: core[k] for k in ("tpr_wilson", "fpr_wilson", "tpr_walk_bootstrap", "fpr_walk_bootstrap")},
        "walk_counts": core["walk_counts"], "over_seeds": over_seeds,
        "n_peaks": int(sum(len(pk) for pk, _ in pl)),
        "seed": config.seed, "fp_near_body": int(fp_near), "feature_params": fp,
        "n_true_peaks": int(sum(int(lab.sum()) for _, lab in pl)), "n_test_peaks": int(len(y_test)),
        "n_runs": config.runs, "n_train_runs": n_train, "source": runs[0].source if runs else "none",
        "extractor": dict(pipeline.extractor), "features": list(FEATURE_NAMES),
        "label_tolerance_s": walks.LABEL_TOLERANCE_S, "selection": selection, "paper": PAPER,
        "targets": {**TARGETS, "met": core["met"]},
        "fig10": _fig10(clf, rig, extractor, config.seed, config.source),
    }
