"""Experiment ``ir-peaks``: the section 2.4 SVM telling true-motion peaks from noise peaks (Table 4, Fig. 10).

Simulated walks across the 10-sensor rig ``scenarios/rigs/sec2_4.toml``
(PyBullet indoor simulator; see :mod:`sim.indoor.walks`): one person
per run on a straight line with slight deviations at 1-3 ft/s, 1.3-3.5 m in
front of the array, either direction, varied body size; every other run has
a back wall inside the sensor's range (4.2-5.3 m, where Eq. 1 noise is
~10-15 cm) and the others an empty background beyond range; the simulator's
noise (voltage noise, ADC, single spurious readings, mixed edge returns) plus
bursts of consistent wrong readings (:func:`sim.indoor.walks.inject_bursts`).

Pipeline: :class:`algorithms.detection.ir_peaks.PeakExtractor` -> labels from the
ground truth (a peak is a true-motion peak if the body entered/left that
sensor's beam within 0.5 s) -> the four features (with the documented
neighbourhood refinements of :func:`algorithms.detection.ir_peaks.peak_features`) -> the
SVM trained on the peaks of the first half of the runs, tested on the other
half. Everything that is chosen -- the features' neighbour time window and
sensor reach, the SVM's ``C``, ``gamma`` and class weighting, and the
operating point (the threshold on ``decision_function``) -- is chosen by
5-fold cross-validation *grouped by run* on the training half only: for every
setting, the out-of-fold decisions give the lowest threshold whose CV false
positive rate is at most ``--max-cv-fpr``; the setting with the highest CV
true-positive rate at its threshold wins (ties: lower CV FPR, then the first
in the grid). The test half is used once, for the reported figures.

JSON: ``tpr``, ``fpr``, ``confusion`` (``[[TN, FP], [FN, TP]]`` on the test
half), ``n_peaks`` (all runs), and details.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import pydantic

import numpy as np

from algorithms.detection.ir_peaks import (FEATURE_NAMES, PeakClassifier, PeakExtractor, grouped_cv_decision, peak_features,
                                 select_threshold)
from scenarios import load_rig
from sim.indoor import walks as data
from scenarios.experiments.base import ExperimentConfig

NAME = "ir-peaks"
HELP = "section 2.4: SVM classification of true-motion vs noise peaks on simulated 10-sensor array walks"
ORDER = 20

PAPER = {"tpr": 0.92, "fpr": 0.15}
EXTRACTOR = dict(window=3, std_threshold_m=0.1, peak_threshold_mps=3.0, min_range_m=1.0, max_range_m=5.5)
"""Extractor settings, from the sensor physics (not fitted to the results): a 0.3 s window (the text:
0.1-0.5 s); ``s`` = 10 cm, about twice the Eq. 1 noise at 3.5 m (so a still person passes, the
noisy far background mostly does not); a person stepping into a beam changes the range by >= 1 m
within ~0.3 s, hence 3 m/s."""
TIME_WINDOWS_S = (0.75, 1.0, 1.5)
SENSOR_REACH = (1, 2)
C_VALUES = (1.0, 10.0)
GAMMAS = ("scale", 1.0)
CLASS_WEIGHTS = (None, "balanced")
FEATURE_FIXED = dict(range_gate_m=0.3, same_sign=True, max_speed_mps=1.5, crossing_slack_s=0.05)
"""Neighbourhood refinements, fixed from the physics (not searched): 0.3 m range gate (a few times the
Eq. 1 noise at the body's 1.3-3.5 m, less than the step to the wall or the spread of burst values); a
walking person crosses beams at <= 3 ft/s, 1.5 m/s leaves room for beam width and wobble; 50 ms is half
a sample period."""
MAX_CV_FPR = 0.08
"""Default CV false-positive-rate bound of the operating point: the target's 10 % minus a margin for the
sampling error of a CV rate estimated on ~150 noise peaks (about 2.5 points)."""
LABEL_TOLERANCE_S = 0.5
DEFAULT_RUNS = 120


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-peaks``."""

    runs: int = pydantic.Field(DEFAULT_RUNS, ge=2, description="simulated walks (half train, half test)")
    max_cv_fpr: float = pydantic.Field(MAX_CV_FPR, ge=0.0, le=1.0, description=(
        "operating point: the highest cross-validated false-positive rate allowed on the training half"))
    source: Literal["auto", "pybullet", "geometric"] = pydantic.Field(
        "auto", description="simulator: PyBullet (auto = when available) or the 2-D geometric walks")


def _bar(total, progress, desc):
    from tqdm import tqdm

    return tqdm(total=total, disable=not progress, desc=desc, leave=False)


def simulate_runs(n_runs: int, seed: int, source: str = "auto", progress: bool = False, desc: str = "walks"):
    """``n_runs`` walks with bursts injected; every other run has a wall in range."""
    rig = load_rig("sec2_4")
    rng = np.random.default_rng(seed)
    runs = []
    with _bar(n_runs, progress, desc) as bar:
        for i in range(n_runs):
            wall = float(rng.uniform(4.2, 5.3)) if i % 2 else None
            params = data.random_walk_params(rng, wall_m=wall)
            run = data.simulate_walk(params, rig, seed=int(rng.integers(2**31)), source=source)
            runs.append(data.inject_bursts(run, rng))
            bar.update()
    return rig, runs


def lateral_positions(rig) -> np.ndarray:
    return np.array([s.position_m[0] for s in rig.ir_sensor])


def peaks_and_labels(runs, rig, extractor: PeakExtractor):
    lat = lateral_positions(rig)
    out = []
    for run in runs:
        pk = extractor.extract(run.t, run.sensor, run.range_m, lat)
        out.append((pk, data.label_peaks(pk, run, lat, tolerance_s=LABEL_TOLERANCE_S)))
    return out


def rates(y_true, y_pred) -> dict:
    y_true = np.asarray(y_true, dtype=int)
    y_pred = np.asarray(y_pred, dtype=int)
    tp = int(((y_pred == 1) & (y_true == 1)).sum())
    fn = int(((y_pred == 0) & (y_true == 1)).sum())
    fp = int(((y_pred == 1) & (y_true == 0)).sum())
    tn = int(((y_pred == 0) & (y_true == 0)).sum())
    return {"tpr": tp / (tp + fn) if tp + fn else math.nan, "fpr": fp / (fp + tn) if fp + tn else math.nan,
            "confusion": [[tn, fp], [fn, tp]]}


def _cv_grid():
    for tw in TIME_WINDOWS_S:
        for reach in SENSOR_REACH:
            yield dict(time_window_s=tw, sensor_reach=reach, **FEATURE_FIXED)


def select_and_fit(train, max_cv_fpr: float = MAX_CV_FPR, progress=False, n_splits: int = 5):
    """Choose the feature neighbourhood, the SVM hyper-parameters and the decision threshold by
    grouped ``n_splits``-fold CV on ``train`` (a list of ``(peaks, labels)``, one per run; see the
    module docstring), then fit on all of it. Returns ``(classifier, feature_params, info)``."""
    y = np.concatenate([lab for _, lab in train]) if train else np.zeros(0, int)
    g = np.concatenate([np.full(len(lab), i) for i, (_, lab) in enumerate(train)]) if train else np.zeros(0, int)
    # An FPR bound needs enough noise peaks to be resolved: with fewer than 1 / max_cv_fpr of them the
    # bound would demand zero CV false positives. Then (tiny training sets only) the operating point is the
    # SVM's own boundary (threshold 0) and the setting is the one with the highest CV TPR - FPR there.
    resolvable = int((y == 0).sum()) * max_cv_fpr >= 1.0
    table = []
    best = None
    for fp in _cv_grid():
        X = np.concatenate([peak_features(pk, **fp) for pk, _ in train]) if train else np.zeros((0, 4))
        for C in C_VALUES:
            for gamma in GAMMAS:
                for cw in CLASS_WEIGHTS:
                    def make(C=C, gamma=gamma, cw=cw):
                        return PeakClassifier(C=C, gamma=gamma, class_weight=cw)
                    if len(np.unique(g)) >= 2 and len(np.unique(y)) == 2:
                        dec = grouped_cv_decision(make, X, y, g, n_splits)
                        thr = select_threshold(dec, y, max_cv_fpr) if resolvable else 0.0
                        r = rates(y, (dec > thr).astype(int))
                    else:                      # too little data to cross-validate: the SVM's own boundary
                        thr, r = 0.0, {"tpr": math.nan, "fpr": math.nan}
                    row = {"time_window_s": fp["time_window_s"], "sensor_reach": fp["sensor_reach"], "C": C,
                           "gamma": gamma, "class_weight": cw or "none", "threshold": thr,
                           "cv_tpr": r["tpr"], "cv_fpr": r["fpr"]}
                    table.append(row)
                    tpr = -1.0 if math.isnan(r["tpr"]) else r["tpr"]
                    fpr = 1.0 if math.isnan(r["fpr"]) else r["fpr"]
                    key = (tpr, -fpr) if resolvable else (tpr - fpr, -fpr)
                    if best is None or key > best[0]:
                        best = (key, fp, C, gamma, cw, thr, X, row)
    _, fp, C, gamma, cw, thr, X, row = best
    clf = PeakClassifier(C=C, gamma=gamma, class_weight=cw, threshold=thr, feature_params=fp).fit(X, y)
    info = {"cv": table, "time_window_s": fp["time_window_s"], "sensor_reach": fp["sensor_reach"], "C": C,
            "gamma": gamma, "class_weight": cw or "none", "threshold": thr, "max_cv_fpr": max_cv_fpr,
            "criterion": "max CV TPR s.t. CV FPR <= max_cv_fpr" if resolvable else "SVM boundary, max CV TPR - FPR (too few noise peaks)",
            "cv_tpr": row["cv_tpr"], "cv_fpr": row["cv_fpr"], "feature_params": fp, "n_splits": n_splits}
    return clf, fp, info


def train_test(n_runs: int, seed: int, source: str = "auto", progress: bool = False, max_cv_fpr: float = MAX_CV_FPR):
    """Simulate, extract, label, split by run (first half train), select + fit, predict the test half.

    Returns a dict with everything the two section 2.4 experiments need."""
    rig, runs = simulate_runs(n_runs, seed, source, progress)
    extractor = PeakExtractor(**EXTRACTOR)
    pl = peaks_and_labels(runs, rig, extractor)
    n_train = max(1, n_runs // 2)
    clf, fp, info = select_and_fit(pl[:n_train], max_cv_fpr, progress)
    preds = [clf.predict_peaks(pk) for pk, _ in pl[n_train:]]
    return {"rig": rig, "runs": runs, "peaks": pl, "n_train": n_train, "classifier": clf,
            "time_window_s": fp["time_window_s"], "feature_params": fp, "selection": info, "test_pred": preds}


def _fig10_data(run, pk, labels, pred, sensors) -> dict:
    d = {"sensors": [int(s) for s in sensors], "series": []}
    for s in sensors:
        m = run.sensor == s
        sel = pk.sensor == s
        d["series"].append({
            "t": np.round(run.t[m], 4).tolist(), "range_m": np.round(run.range_m[m], 4).tolist(),
            "peak_t": np.round(pk.t[sel], 4).tolist(), "peak_range_m": np.round(pk.range_m[sel], 4).tolist(),
            "peak_label": labels[sel].astype(int).tolist(), "peak_pred": pred[sel].astype(int).tolist()})
    return d


def _fig10_walk(out, seed: int, source: str) -> dict:
    """Simulate a to-and-fro walk (as in Fig. 10), classify its peaks with the trained SVM."""
    rig = out["rig"]
    rng = np.random.default_rng([seed, 10])
    params = data.WalkParams(x_start_m=-1.8, x_end_m=1.8, y_start_m=2.2, y_end_m=2.3, speed_mps=0.6,
                             wobble_m=0.04, to_and_fro=True)
    walk = data.inject_bursts(data.simulate_walk(params, rig, seed=int(rng.integers(2**31)), source=source), rng)
    (pk, lab), = peaks_and_labels([walk], rig, PeakExtractor(**EXTRACTOR))
    pred = out["classifier"].predict_peaks(pk)
    d = _fig10_data(walk, pk, lab, pred, (4, 5))
    d["walk"] = "across the array at 0.6 m/s, 2.2-2.3 m away, and back 0.3 m further away"
    return d


def false_positives_near_body(peaks, labels, pred, run, lateral_m, range_tol_m: float = 0.3,
                              lateral_tol_m: float = 0.3) -> int:
    """Diagnostic: false positives whose range is within ``range_tol_m`` (m) of the body's nearest y
    while the body's lateral extent is within ``lateral_tol_m`` (m) of the sensor -- peaks the person
    plausibly caused but the label's beam-entry/exit window (``LABEL_TOLERANCE_S``) calls noise."""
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


def run(config: Config, progress: bool = True) -> dict:
    n_runs, max_cv_fpr = config.runs, config.max_cv_fpr
    out = train_test(n_runs, config.seed, config.source, progress, max_cv_fpr)
    pl, n_train = out["peaks"], out["n_train"]
    y_test = np.concatenate([lab for _, lab in pl[n_train:]]) if len(pl) > n_train else np.zeros(0, int)
    y_pred = np.concatenate(out["test_pred"]) if out["test_pred"] else np.zeros(0, int)
    r = rates(y_test, y_pred)
    n_peaks = int(sum(len(pk) for pk, _ in pl))
    n_true = int(sum(int(lab.sum()) for _, lab in pl))
    lat = lateral_positions(out["rig"])
    fp_near = sum(false_positives_near_body(pk, lab, pred, run, lat)
                  for (pk, lab), pred, run in zip(pl[n_train:], out["test_pred"], out["runs"][n_train:]))
    # Fig. 10: one extra walk across and back, two neighbouring middle sensors
    fig = _fig10_walk(out, config.seed, config.source)
    return {
        "tpr": r["tpr"], "fpr": r["fpr"], "confusion": r["confusion"], "n_peaks": n_peaks, "seed": config.seed,
        "fp_near_body": int(fp_near), "feature_params": out["feature_params"], "n_true_peaks": n_true, "n_test_peaks": int(len(y_test)), "n_runs": n_runs, "n_train_runs": n_train,
        "source": out["runs"][0].source if out["runs"] else "none",
        "extractor": EXTRACTOR, "features": list(FEATURE_NAMES), "label_tolerance_s": LABEL_TOLERANCE_S,
        "selection": out["selection"], "paper": PAPER,
        "targets": {"tpr_min": 0.95, "fpr_max": 0.10,
                    "met": bool(r["tpr"] >= 0.95 and r["fpr"] <= 0.10) if not (math.isnan(r["tpr"]) or math.isnan(r["fpr"])) else False},
        "fig10": fig,
    }


def summary(result: dict) -> str:
    c = result["confusion"]
    return (f"ir-peaks ({result['source']}, {result['n_runs']} runs, {result['n_peaks']} peaks, "
            f"{result['n_test_peaks']} tested): TPR {result['tpr']:.3f}, FPR {result['fpr']:.3f} "
            f"[paper 0.92 / 0.15]; confusion [[TN, FP], [FN, TP]] = {c}")


def plot_fig10(result: dict, path: Path) -> bool:
    fig10 = result.get("fig10")
    if not fig10:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f, axes = plt.subplots(len(fig10["series"]), 1, figsize=(8, 5.5), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, s, ser in zip(axes, fig10["sensors"], fig10["series"]):
        r = np.minimum(np.asarray(ser["range_m"]), 6.0)
        ax.plot(ser["t"], r, ".-", color="0.5", lw=0.8, ms=3, label="reading (clipped at 6 m)")
        pt, pr = np.asarray(ser["peak_t"]), np.asarray(ser["peak_range_m"])
        lab, pred = np.asarray(ser["peak_label"]), np.asarray(ser["peak_pred"])
        for cond, kw in (((lab == 1) & (pred == 1), dict(edgecolor="tab:green", label="true peak, kept (TP)")),
                         ((lab == 0) & (pred == 0), dict(edgecolor="tab:red", label="noise peak, rejected (TN)")),
                         ((lab == 1) & (pred == 0), dict(edgecolor="tab:orange", label="true peak, missed (FN)")),
                         ((lab == 0) & (pred == 1), dict(edgecolor="tab:purple", label="noise peak, kept (FP)"))):
            if cond.any():
                ax.scatter(pt[cond], pr[cond], s=140, facecolor="none", lw=1.8, **kw)
        ax.set_ylabel(f"ir{s} range (m)")
        ax.set_ylim(0.8, 6.2)
        ax.legend(fontsize=7, loc="lower right")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("A walk across and back: peaks of two neighbouring sensors, classified by the SVM (cf. Fig. 10)",
                      fontsize=9)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)
    return True


def report(result: dict, outdir) -> str:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    png = outdir / "ir_peaks_fig10.png"
    have = plot_fig10(result, png)
    c = result["confusion"]
    met = result["targets"]["met"]
    sel = result["selection"]
    fp = result.get("feature_params", {})
    lines = [
        "## ir-peaks",
        "",
        "Section 2.4: sliding-window peak extraction and the 4-feature SVM (true-motion vs noise peaks).",
        "",
        "| | dissertation (Table 4) | testbed |",
        "| --- | --- | --- |",
        f"| true-positive rate | 92 % | {100 * result['tpr']:.1f} % |",
        f"| false-positive rate | 15 % | {100 * result['fpr']:.1f} % |",
        f"| peaks (all runs / tested) | not stated | {result['n_peaks']} / {result['n_test_peaks']} |",
        "",
        f"Test-half confusion matrix `[[TN, FP], [FN, TP]]` = `{c}`; {result['n_runs']} simulated walks "
        f"({result['source']}, seed {result.get('seed', '?')}), SVM trained on the first {result['n_train_runs']}. "
        f"Chosen by grouped 5-fold CV on the training half only (walks kept together; test half never used): "
        f"neighbour window {sel['time_window_s']} s, sensor reach {sel['sensor_reach']}, C = {sel['C']:g}, "
        f"gamma = {sel['gamma']}, class weighting '{sel['class_weight']}', and the operating point "
        f"`decision_function > {sel['threshold']:.3f}` -- "
        + (f"the lowest threshold with CV FPR <= {100 * sel['max_cv_fpr']:.0f} % "
           f"({100 * (0.10 - sel['max_cv_fpr']):.0f}-point margin under the 10 % target for the CV estimate's "
           "sampling error)" if sel.get("criterion", "").startswith("max CV TPR s.t.")
           else "the SVM's own boundary, the setting with the highest CV TPR - FPR (too few noise peaks in the "
           "training half to resolve an FPR bound)")
        + f"; CV TPR / FPR at it {100 * sel['cv_tpr']:.1f} % / {100 * sel['cv_fpr']:.1f} %. "
        f"Target TPR >= 95 % with FPR <= 10 % at seed {result.get('seed', '?')}: "
        + ("**met**." if met else "**not met**."),
        "",
        "Features: the text's four (count, range standard deviation, mean spacing, line-fit squared error) over "
        "the neighbouring sensors' peaks, with the neighbourhood refined as documented in "
        "`algorithms/ir_peaks.py`: a neighbour must corroborate the peak -- range within "
        f"{fp.get('range_gate_m')} m, the same gradient sign (entering vs leaving) on another sensor, and a time "
        f"offset a walker (<= {fp.get('max_speed_mps')} m/s) could produce between the two beams.",
        "",
    ]
    if have:
        lines += ["| dissertation Fig. 10 | testbed |", "| --- | --- |",
                  "| ranges of two neighbouring sensors over time, peaks of the walk circled in colour, "
                  "noise peaks discarded by the SVM (image not reproduced here) | "
                  f"![Fig. 10 analogue]({png.name}) |", ""]
    neg = c[0][0] + c[0][1]
    lines += [
        "Comment: the labels come from the simulator's ground truth (body entering/leaving a beam within "
        f"{result['label_tolerance_s']} s), not from hand annotation as in the dissertation. Noise peaks here come "
        "from the noisy far wall (Eq. 1 noise is 10-15 cm at 4-5.5 m) and from injected bursts of consistent wrong "
        "readings; the simulator's single spurious readings never survive the sliding window by themselves. "
        f"The test half holds only {neg} noise peaks, so the FPR has a coarse resolution "
        f"(one noise peak = {100 / max(neg, 1):.1f} %) and varies from seed to seed (noise peaks cluster in a few "
        f"walks). Of the {c[0][1]} false positives, {result.get('fp_near_body', 0)} lie within 0.3 m of the "
        "person's range with the person within 0.3 m of the beam: peaks the body plausibly caused that the label "
        "(a beam entry/exit within the tolerance) counts as noise; the labels were not changed.",
        "",
    ]
    return "\n".join(lines)
