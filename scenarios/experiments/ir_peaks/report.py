"""``ir-peaks``' console summary, its Fig. 10 plot and its section of ``results/REPORT.md``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from algorithms.metrics.intervals import fmt_interval
from scenarios.experiments.ir_peaks.config import TARGETS


def summary(result: dict) -> str:
    """The console text: rates and confusion beside the paper's."""
    c = result["confusion"]
    return (f"ir-peaks ({result['source']}, {result['n_runs']} runs, {result['n_peaks']} peaks, "
            f"{result['n_test_peaks']} tested): TPR {result['tpr']:.3f}, FPR {result['fpr']:.3f} "
            f"[paper 0.92 / 0.15]; confusion [[TN, FP], [FN, TP]] = {c}")


def plot_fig10(result: dict, path: Path) -> bool:
    """Fig. 10 analogue: the two sensors' readings with their peaks circled by label and prediction."""
    fig10 = result["fig10"]
    if not fig10["series"]:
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


def _selection_text(sel: dict) -> str:
    """What grouped CV chose on the training half, and by which rule."""
    fpr_max = TARGETS["fpr_max"]
    if sel["criterion"].startswith("max CV TPR s.t."):
        rule = (f"the lowest threshold with CV FPR <= {100 * sel['max_cv_fpr']:.0f} % "
                f"({100 * (fpr_max - sel['max_cv_fpr']):.0f}-point margin under the {100 * fpr_max:.0f} % target "
                "for the CV estimate's sampling error)")
    else:
        rule = ("the SVM's own boundary, the setting with the highest CV TPR - FPR (too few noise peaks in the "
                "training half to resolve an FPR bound)")
    return (f"Chosen by grouped {sel['n_splits']}-fold CV on the training half only (walks kept together; test half "
            f"never used): neighbour window {sel['time_window_s']} s, sensor reach {sel['sensor_reach']}, "
            f"C = {sel['C']:g}, gamma = {sel['gamma']}, class weighting '{sel['class_weight']}', and the operating "
            f"point `decision_function > {sel['threshold']:.3f}` -- {rule}; CV TPR / FPR at it "
            f"{100 * sel['cv_tpr']:.1f} % / {100 * sel['cv_fpr']:.1f} %.")


def _point_only_text(result: dict) -> str:
    """`` on the point estimate only (...)`` when a met target is not confirmed by the walk-bootstrap interval."""
    from algorithms.metrics.intervals import point_only

    iv = result["intervals"]
    weak = [name for name, key, target, hib in (("TPR", "tpr", TARGETS["tpr_min"], True),
                                                 ("FPR", "fpr", TARGETS["fpr_max"], False))
            if point_only(result[key], iv[f"{key}_walk_bootstrap"], target, hib)]
    if not result["targets"]["met"] or not weak:
        return ""
    return f" on the point estimate only (the {' and '.join(weak)} interval reaches past the target)"


def _seeds_text(result: dict) -> str:
    """Over all seeds run: the rates' spread and how many seeds meet the target."""
    o = result["over_seeds"]
    if o["tpr"]["n"] < 2:
        return ""
    seeds = [p["seed"] for p in o["per_seed"]]
    return (f"Over seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} independent sets of walks, each with its own "
            f"training): TPR mean {100 * o['tpr']['mean']:.1f} % (min {100 * o['tpr']['min']:.1f}, max "
            f"{100 * o['tpr']['max']:.1f}), FPR mean {100 * o['fpr']['mean']:.1f} % (min "
            f"{100 * o['fpr']['min']:.1f}, max {100 * o['fpr']['max']:.1f}); the target is met at "
            f"{o['met']} of {len(seeds)} seeds.")


def report(result: dict, outdir) -> str:
    """Write the Fig. 10 plot into ``outdir``; return the Markdown section."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    png = outdir / "ir_peaks_fig10.png"
    have = plot_fig10(result, png)
    c = result["confusion"]
    met = result["targets"]["met"]
    sel = result["selection"]
    fp = result["feature_params"]
    iv = result["intervals"]
    lines = [
        "## ir-peaks",
        "",
        "Section 2.4: sliding-window peak extraction and the 4-feature SVM (true-motion vs noise peaks).",
        "",
        "| | dissertation (Table 4) | testbed |",
        "| --- | --- | --- |",
        f"| true-positive rate [95 % interval, bootstrap over test walks] | 92 % | "
        f"{fmt_interval(result['tpr'], iv['tpr_walk_bootstrap'] or (None, None))} |",
        f"| false-positive rate [95 % interval, bootstrap over test walks] | 15 % | "
        f"{fmt_interval(result['fpr'], iv['fpr_walk_bootstrap'] or (None, None))} |",
        f"| peaks (all runs / tested) | not stated | {result['n_peaks']} / {result['n_test_peaks']} |",
        "",
        f"Test-half confusion matrix `[[TN, FP], [FN, TP]]` = `{c}`; {result['n_runs']} simulated walks "
        f"({result['source']}, seed {result['seed']}), SVM trained on the first {result['n_train_runs']}. "
        + _selection_text(sel) + " "
        f"Target TPR >= {100 * TARGETS['tpr_min']:.0f} % with FPR <= {100 * TARGETS['fpr_max']:.0f} % "
        f"at seed {result['seed']}, by the section 2.4 SVM as trained here: "
        + ("**met**" if met else "**not met**") + _point_only_text(result) + ". " + _seeds_text(result),
        "",
        "Where truth enters: the peaks' labels come from the simulator's ground truth -- for training the SVM "
        "and for scoring it; the classifier itself sees only the range readings at test time. Intervals: "
        "Wilson over peaks would be "
        f"{fmt_interval(result['tpr'], iv['tpr_wilson'] or (None, None))} (TPR) and "
        f"{fmt_interval(result['fpr'], iv['fpr_wilson'] or (None, None))} (FPR), narrower than the table's, but "
        "the peaks of one walk are correlated, so the table resamples whole walks.",
        "",
        "Features: the text's four (count, range standard deviation, mean spacing, line-fit squared error) over "
        "the neighbouring sensors' peaks, with the neighbourhood refined as documented in "
        "`algorithms/detection/ir_peaks/features.py`: a neighbour must corroborate the peak -- range within "
        f"{fp['range_gate_m']} m, the same gradient sign (entering vs leaving) on another sensor, and a time "
        f"offset a walker (<= {fp['max_speed_mps']} m/s) could produce between the two beams.",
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
        f"walks). Of the {c[0][1]} false positives, {result['fp_near_body']} lie within 0.3 m of the "
        "person's range with the person within 0.3 m of the beam: peaks the body plausibly caused that the label "
        "(a beam entry/exit within the tolerance) counts as noise; the labels were not changed.",
        "",
    ]
    return "\n".join(lines)
