"""``ir-feedback-pf``'s console summary, its plots (Figs. 11-14 analogues) and its section of ``results/REPORT.md``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from algorithms.metrics.intervals import fmt_interval
from scenarios.experiments.ir_feedback_pf.config import LOST_M


def summary(result: dict) -> str:
    """The console text: the selection, then both tuned filters' test errors beside the paper's."""
    sel = result["selection"]
    lines = [f"ir-feedback-pf, selected on {sel['tuning_runs']} tuning runs (seed {sel['tuning_seed']}): "
             f"coefficient {sel['coefficient']['selected']:g} 1/s, fixed-model velocity noise "
             f"{sel['velocity_std_mps']['selected']:g} m/s  [{sel['command']}]"]
    if "runs" not in result:                                   # --select: the tuning stage only
        for label, key in (("feedback", "coefficient"), ("fixed", "velocity_std_mps")):
            g = sel[key]
            lines.append(f"tuning errors (m): {label} " + ", ".join(
                f"{v:g}: {e:.3f}" for v, e in zip(g["grid"], g["mean_error_m"])))
        return "\n".join(lines)
    for label, res in (("synthetic", result), ("array walks", result.get("pybullet"))):
        if not res or not res.get("runs"):
            continue
        lines.append(f"ir-feedback-pf, {label} ({res['runs']} test runs x {res['filter_seeds']} filter seeds): "
                     f"fixed (tuned) {_m(res, 'fixed_model')} vs feedback (tuned) {_m(res, 'feedback')}; "
                     f"ratio {res['ratio_feedback_to_fixed']:.2f}; untuned fixed "
                     f"{res['untuned_fixed_model_error_m']:.3f} m")
    lines.append("[paper: fixed 0.90 ft -> feedback 0.35-0.40 ft synthetic; 0.64 -> 0.34 ft real]")
    return "\n".join(lines)


def _m(res: dict, name: str) -> str:
    """``0.141 m [0.120, 0.166] (median 0.111)``."""
    return (fmt_interval(res[f"{name}_error_m"], res[f"{name}_error_ci_m"], percent=False, digits=3) + " m "
            f"(median {res[f'{name}_median_error_m']:.3f})")


# --- plots and report ------------------------------------------------------------

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_tracks(example: dict | None, path: Path, title: str, coeff: float, vstd: float) -> bool:
    """Figs. 11-13 analogue: one test run's track and error over time, both tuned filters (filter seed 0)."""
    if not example:
        return False
    plt = _plt()
    t, obs, truth, fixed, fb = (np.asarray(example[k], dtype=float)          # a JSON round trip made NaN None
                                for k in ("t", "obs", "truth", "fixed", "feedback"))
    f, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    ax.plot(obs[:, 0], obs[:, 1], "k.", ms=4, label="observations (peaks)")
    ax.plot(truth[:, 0], truth[:, 1], "g-", lw=2, label="true position")
    ax.plot(fixed[:, 0], fixed[:, 1], "r-", lw=1.2, label=f"fixed linear model, tuned ({vstd:g} m/s)")
    ax.plot(fb[:, 0], fb[:, 1], "b-", lw=1.2, label=f"feedback, tuned (coeff {coeff:g})")
    ax.set_xlabel("lateral position x (m)")
    ax.set_ylabel("range y (m)")
    ax.legend(fontsize=7)
    ax.set_title(title + ": track")
    ax = axes[1]
    s = example["start"] + 1
    ax.plot(t[s:], np.hypot(*(fixed[s:] - truth[s:]).T), "r-", label="fixed linear model, tuned")
    ax.plot(t[s:], np.hypot(*(fb[s:] - truth[s:]).T), "b-", label="feedback, tuned")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position error (m)")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    ax.set_title(title + ": error")
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)
    return True


def plot_curve(result: dict, path: Path) -> None:
    """Fig. 14 analogue on the tuning runs: mean error vs the feedback coefficient, and vs the fixed model's
    velocity noise (its tuning curve), the selected values marked."""
    plt = _plt()
    sel = result["selection"]
    f, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, style, xlabel in ((axes[0], "coefficient", "bo-", "controller coefficient (1/s)"),
                                   (axes[1], "velocity_std_mps", "rs-", "fixed model's velocity noise (m/s)")):
        g = sel[key]
        ax.plot(g["grid"], g["mean_error_m"], style, label="mean over tuning runs")
        ax.plot(g["grid"], g["median_error_m"], style[0] + ":", label="median over tuning runs")
        ax.axvline(g["selected"], color="k", ls="--", lw=1, label=f"selected {g['selected']:g}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("position error (m)")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    axes[0].set_title("feedback filter (cf. Fig. 14), tuning runs")
    axes[1].set_title("fixed linear model, tuning runs")
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def _row(label: str, paper: str, res: dict, name: str) -> str:
    lost = res[f"{name}_lost_runs"]
    sp = res[f"{name}_seed_spread_m"]
    return (f"| {label} | {paper} | {_m(res, name)} | {lost} / {res['runs']} = "
            f"{fmt_interval(res[f'{name}_lost_rate'], res[f'{name}_lost_rate_ci'])} | "
            f"{_spread(sp)} |")


def _spread(sp: dict) -> str:
    """``0.159 (sd 0.004, 0.152-0.162)`` over the filter seeds; ``0.159 (one seed)``."""
    if sp["n"] < 2 or sp["std"] is None:
        return f"{sp['mean']:.3f} (one seed)"
    return f"{sp['mean']:.3f} (sd {sp['std']:.3f}, {sp['min']:.3f}-{sp['max']:.3f})"


def _verdict(res: dict, where: str) -> str:
    """The verdict on one data set, naming both methods."""
    r, sp = res["ratio_feedback_to_fixed"], res["ratio_seed_spread"]
    met = r <= 0.5
    d = fmt_interval(res["difference_feedback_minus_fixed_m"], res["difference_ci_m"], percent=False, digits=3)
    text = (f"{where}: the dissertation's feedback PF (Eqs. 5-7, coefficient {res['coefficient']:g} 1/s selected on "
            f"the tuning runs) vs the fixed linear model, tuned (velocity noise {res['velocity_std_mps']:g} m/s "
            f"selected the same way): ratio of mean errors {r:.2f}"
            + (f" (over {sp['n']} filter seeds {sp['min']:.2f}-{sp['max']:.2f})" if sp["n"] > 1 else "") +
            f"; paired difference feedback - fixed {d} m, feedback better on "
            f"{res['feedback_wins_runs']} of {res['runs']} runs. ")
    fm, xm = res["feedback_median_error_m"], res["fixed_model_median_error_m"]
    text += (f"On the median run feedback {fm:.3f} m vs fixed {xm:.3f} m "
             f"({'feedback' if fm < xm else 'the fixed model'} better). ")
    if met:
        return text + "The target \"feedback <= 50 % of the fixed model\" is **met** against the tuned baseline."
    lo, hi = res["difference_ci_m"]
    better = ("better than" if hi < 0 else "worse than" if lo > 0 else
              "not distinguishable (the paired interval contains 0) from")
    return (text + "The target \"feedback <= 50 % of the fixed model\" is **not met** against the tuned baseline: "
            f"the dissertation's advantage is not reproduced (feedback is {better} the tuned fixed model on "
            f"these runs); against the untuned fixed model ({res['untuned_velocity_std_mps']:g} m/s: "
            f"{res['untuned_fixed_model_error_m']:.3f} m) the ratio would be "
            f"{res['feedback_error_m'] / res['untuned_fixed_model_error_m']:.2f}.")


def _data_seed_text(block: dict | None) -> list[str]:
    """The verdict's spread over independent data seeds (``--data-seeds``), if it was run."""
    if not block:
        return ["", "This verdict is on one data set (one set of tuning runs, one of test runs). Its spread over "
                    "independent data sets (each with its own tuning): `depthfusion experiment ir-feedback-pf "
                    "--data-seeds 5` (four more tuning and test stages)."]
    n, r = len(block["per_seed"]), block["ratio_feedback_to_fixed_spread"]
    rows = "; ".join(
        f"seed {d['seed']} (tuning {d['tuning_seed']}): coeff {d['coefficient']:g}, {d['velocity_std_mps']:g} m/s, "
        f"fixed {d['fixed_model_error_m']:.3f} m ({d['fixed_model_lost_runs']} lost) vs feedback "
        f"{d['feedback_error_m']:.3f} m ({d['feedback_lost_runs']} lost), ratio {d['ratio_feedback_to_fixed']:.2f}"
        for d in block["per_seed"])
    return ["", f"**Over {n} data seeds** (each its own tuning and test runs; one filter seed beyond the first): "
                f"ratio of mean errors {r['mean']:.2f} (median {r['median']:.2f}, {r['min']:.2f}-{r['max']:.2f}); "
                f"the 50 % target met on {block['target_met_seeds']} of {n} "
                f"({fmt_interval(block['target_met_seeds'] / n, block['target_met_rate_ci'])}); feedback better on "
                f"the median run on {block['median_feedback_better_seeds']} of {n}. Per seed: {rows}."
                + (" **The mean-error verdict differs between data seeds**: it turns on whether the fixed model's "
                   "selected velocity noise loses a test run (a lost run costs metres)."
                   if 0 < block["target_met_seeds"] < n else "")]


def _method_text(result: dict, sel: dict, coeff: float, vstd: float) -> list[str]:
    """The section's opening: the method, where truth is used, how both models were tuned."""
    grid = lambda g: ", ".join(f"{v:g}" for v in g)  # noqa: E731
    return [
        "## ir-feedback-pf",
        "",
        f"Section 2.4: particle filter ({result['config']['filter']['n_particles']} particles) whose velocity is "
        "corrected by the proportional controller of Eqs. 5-7 (the dissertation's feedback PF), against the same "
        "filter with a fixed linear model (velocity noise drawn afresh each step, never corrected).",
        "",
        "**Where truth is and is not used.** No method reads truth at test time: both filters start from the "
        "first two consecutive observations (on different sensors) whose implied speed is at most "
        f"{result['init']['max_speed_mps']:g} m/s (`initial_pair`, fixed a priori), taken from every synthetic "
        "observation and, on the array, from the SVM-accepted peaks (the section 2.4 pipeline) -- the synthetic "
        "noise flags and the tracked walks' peak labels are never read. Truth enters only to train the SVM (the "
        "training walks' labels), to select the hyper-parameters (tuning runs, never reported) and to score.",
        "",
        f"**Hyper-parameters, one procedure for both models.** On {sel['tuning_runs']} synthetic tuning runs "
        f"(seed {sel['tuning_seed']}, not the reported seed), {sel['criterion']}: the feedback coefficient "
        f"**{coeff:g} 1/s** from {{{grid(sel['coefficient']['grid'])}}}, the fixed model's velocity noise "
        f"**{vstd:g} m/s** from {{{grid(sel['velocity_std_mps']['grid'])}}}. Re-derive both: "
        f"`{sel['command']}`. The array walks use the same selected values (no array tuning). How stable the "
        "selection is over five independent tuning sets: `depthfusion sweep scenarios/sweeps/feedback_pf_select.toml`.",
        "",
        f"Test figures: mean over runs [95 % bootstrap interval over runs] (median), each run's error "
        f"averaged over {result['filter_seeds']} filter seeds; lost runs (mean error > {LOST_M:g} m) at filter seed "
        "0 with a Wilson interval; seed spread = the mean error at each filter seed.",
        "",
    ]


def report(result: dict, outdir) -> str:
    """Write the plots into ``outdir``; return the Markdown section."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    syn_png, pb_png, curve_png = (outdir / "ir_feedback_pf_synthetic.png", outdir / "ir_feedback_pf_array.png",
                                  outdir / "ir_feedback_pf_coefficient.png")
    sel = result["selection"]
    coeff, vstd = sel["coefficient"]["selected"], sel["velocity_std_mps"]["selected"]
    plot_tracks(result["example"], syn_png, "synthetic 100-sensor line", coeff, vstd)
    pb = result.get("pybullet") or {}
    have_pb = plot_tracks(pb.get("example"), pb_png, "simulated 10-sensor array", coeff, vstd) if pb.get("runs") \
        else False
    plot_curve(result, curve_png)
    lines = _method_text(result, sel, coeff, vstd) + [
        "| mean position error (test runs) | dissertation | testbed, m | lost runs | per filter seed, m |",
        "| --- | --- | --- | --- | --- |",
        _row(f"synthetic ({result['runs']} runs), fixed linear model, tuned ({vstd:g} m/s)", "0.90 ft = 0.27 m",
             result, "fixed_model"),
        _row(f"synthetic, dissertation's feedback PF, tuned (coeff {coeff:g})", "0.35-0.40 ft = 0.11-0.12 m",
             result, "feedback"),
    ]
    if pb.get("runs"):
        lines += [
            _row(f"array ({pb['source']}, {pb['runs']} walks), fixed linear model, tuned", "0.64 ft (real data)",
                 pb, "fixed_model"),
            _row("array, dissertation's feedback PF, tuned", "0.34 ft (real data)", pb, "feedback"),
        ]
    lines += [
        "",
        f"Secondary rows (synthetic test runs, filter seed 0): the fixed model with the a-priori "
        f"{result['untuned_velocity_std_mps']:g} m/s (untuned, the earlier baseline) "
        + fmt_interval(result['untuned_fixed_model_error_m'], result['untuned_fixed_model_error_ci_m'],
                       percent=False, digits=3) +
        f" m (median {result['untuned_fixed_model_median_error_m']:.3f}, {result['untuned_fixed_model_lost_runs']} "
        f"lost); the feedback PF at the dissertation's coefficient {result['dissertation_coefficient']:g} "
        f"{result['feedback_at_dissertation_coefficient_error_m']:.3f} m (median "
        f"{result['feedback_at_dissertation_coefficient_median_error_m']:.3f}).",
        "",
        "**Verdict.** " + _verdict(result, "Synthetic set-up"),
    ]
    if pb.get("runs"):
        lines += ["", _verdict(pb, f"Simulated array ({pb['source']})")]
    lines += _data_seed_text(result.get("data_seeds"))
    lines += [
        "",
        f"Interior optimum of the coefficient on the tuning runs (Fig. 14's U shape): "
        f"{'yes' if result['interior_optimum'] else 'no'} (dissertation ~0.6, here {coeff:g}).",
        "",
        "| dissertation | testbed |",
        "| --- | --- |",
        f"| Figs. 11-12: estimate vs truth, fixed model vs feedback (synthetic) | ![synthetic]({syn_png.name}) |",
    ]
    if have_pb:
        lines.append(f"| Fig. 13: the same on the real 10-sensor array | ![array]({pb_png.name}) |")
    lines += [f"| Fig. 14: error vs coefficient, U-shaped, best ~0.6 (here with the fixed model's tuning curve) | "
              f"![coefficient]({curve_png.name}) |", ""]
    lines += ["Tuning curves (mean error over the tuning runs, m): feedback " +
              ", ".join(f"{c:g} -> {e:.3f}" for c, e in zip(sel["coefficient"]["grid"],
                                                             sel["coefficient"]["mean_error_m"])) +
              "; fixed model " + ", ".join(f"{v:g} m/s -> {e:.3f}" for v, e in zip(
                  sel["velocity_std_mps"]["grid"], sel["velocity_std_mps"]["mean_error_m"])) + ".", ""]
    lines += [_comment(result), ""]
    return "\n".join(lines)


def _comment(result: dict) -> str:
    """The closing comment: how the set-up is read, what the tuning changed."""
    return (
        "Comment: the synthetic set-up is our reading of the text (100 sensors 0.15 m apart, 1-3 ft/s, 5 cm / 10 cm "
        "white noise, 10 % uniform noise peaks; the shared filter settings fixed in advance, see "
        "`scenarios/experiments/ir_feedback_pf/config.py`); our array runs are simulated, where the dissertation's "
        "Fig. 13 used real recordings. The fixed model's error depends strongly on its velocity noise (its tuning "
        "curve): with too little it cannot follow a velocity started from two noisy detections and loses the "
        f"track ({result['untuned_fixed_model_lost_runs']} of {result['runs']} test runs lost at "
        f"{result['untuned_velocity_std_mps']:g} m/s), with enough it behaves like a random walk that follows the "
        "observations. The dissertation does not say how its baseline's noise was set; a baseline tuned by the same "
        "procedure as the feedback coefficient is the fair comparison, and the verdict above is against it. "
        "Eqs. 6-7 compare a position error (m) with half the initial speed (m/s); we read the bound as the distance "
        "covered at the initial speed in 0.5 s.")
