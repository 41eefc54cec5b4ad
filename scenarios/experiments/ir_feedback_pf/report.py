"""``ir-feedback-pf``'s console summary, its plots (Figs. 11-14 analogues) and its section of ``results/REPORT.md``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.ir_feedback_pf.config import DEFAULT_COEFFICIENT, LOST_M


def summary(result: dict) -> str:
    """The console text: both filters' errors beside the paper's, and the error-vs-coefficient curve."""
    lines = [f"ir-feedback-pf, synthetic ({result['runs']} runs): fixed {result['fixed_model_error_m']:.3f} m "
             f"({result['fixed_model_error_ft']:.2f} ft) vs feedback@{DEFAULT_COEFFICIENT} "
             f"{result['feedback_error_m']:.3f} m "
             f"({result['feedback_error_ft']:.2f} ft) [paper 0.90 ft -> 0.35-0.40 ft]; best coefficient "
             f"{result['best_coefficient']} ({result['best_error_m']:.3f} m)"]
    pb = result.get("pybullet")
    if pb and pb["runs"]:
        lines.append(f"ir-feedback-pf, array walks ({pb['source']}, {pb['runs']} tracked): fixed "
                     f"{pb['fixed_model_error_m']:.3f} m ({pb['fixed_model_error_ft']:.2f} ft) vs feedback "
                     f"{pb['feedback_error_m']:.3f} m ({pb['feedback_error_ft']:.2f} ft) "
                     "[paper real data 0.64 -> 0.34 ft]")
    lines.append("error vs coefficient: " + ", ".join(f"{d['coefficient']:g}: {d['error_m']:.3f}"
                                                      for d in result["error_vs_coefficient"]))
    return "\n".join(lines)


# --- plots and report ------------------------------------------------------------

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_tracks(example: dict | None, path: Path, title: str) -> bool:
    """Figs. 11-13 analogue: one run's track and error over time, fixed model vs feedback."""
    if not example:
        return False
    plt = _plt()
    t = np.asarray(example["t"])
    obs, truth = np.asarray(example["obs"]), np.asarray(example["truth"])
    fixed, fb = np.asarray(example["fixed"]), np.asarray(example["feedback"])
    f, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    ax.plot(obs[:, 0], obs[:, 1], "k.", ms=4, label="observations (peaks)")
    ax.plot(truth[:, 0], truth[:, 1], "g-", lw=2, label="true position")
    ax.plot(fixed[:, 0], fixed[:, 1], "r-", lw=1.2, label="fixed linear model")
    ax.plot(fb[:, 0], fb[:, 1], "b-", lw=1.2, label=f"feedback, coeff {DEFAULT_COEFFICIENT}")
    ax.set_xlabel("lateral position x (m)")
    ax.set_ylabel("range y (m)")
    ax.legend(fontsize=7)
    ax.set_title(title + ": track")
    ax = axes[1]
    s = example["start"] + 1
    ax.plot(t[s:], np.hypot(*(fixed[s:] - truth[s:]).T), "r-", label="fixed linear model")
    ax.plot(t[s:], np.hypot(*(fb[s:] - truth[s:]).T), "b-", label="feedback")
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
    """Fig. 14 analogue: mean error vs controller coefficient, the fixed model as a flat line."""
    plt = _plt()
    f, ax = plt.subplots(figsize=(6, 4))
    for res, style, label in ((result, "bo-", "synthetic 100-sensor line"),
                              (result.get("pybullet"), "ms--", "simulated 10-sensor array")):
        if not res or not res.get("runs"):
            continue
        c = [d["coefficient"] for d in res["error_vs_coefficient"]]
        e = [d["error_m"] for d in res["error_vs_coefficient"]]
        ax.plot(c, e, style, label=f"feedback, {label}")
        ax.axhline(res["fixed_model_error_m"], color=style[0], ls=":", lw=1, label=f"fixed model, {label}")
    ax.set_xlabel("controller coefficient (1/s)")
    ax.set_ylabel("mean position error (m)")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    ax.set_title("Error vs coefficient (cf. Fig. 14)")
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def report(result: dict, outdir) -> str:
    """Write the plots into ``outdir``; return the Markdown section."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    syn_png, pb_png, curve_png = (outdir / "ir_feedback_pf_synthetic.png", outdir / "ir_feedback_pf_array.png",
                                  outdir / "ir_feedback_pf_coefficient.png")
    plot_tracks(result["example"], syn_png, "synthetic 100-sensor line")
    pb = result.get("pybullet") or {}
    have_pb = plot_tracks(pb.get("example"), pb_png, "simulated 10-sensor array") if pb.get("runs") else False
    plot_curve(result, curve_png)
    met = result["targets"]
    lines = [
        "## ir-feedback-pf",
        "",
        f"Section 2.4: particle filter ({result['config']['filter']['n_particles']} particles) whose velocity is "
        "corrected by the proportional controller of Eqs. 5-7, against the same filter with a fixed linear model.",
        "",
        "| mean position error | dissertation | testbed |",
        "| --- | --- | --- |",
        f"| synthetic, fixed model | 0.90 ft | {result['fixed_model_error_m']:.3f} m = "
        f"{result['fixed_model_error_ft']:.2f} ft "
        f"(median over runs {result['fixed_model_median_error_m']:.3f} m) |",
        f"| synthetic, feedback (coeff {DEFAULT_COEFFICIENT}) | 0.35-0.40 ft | {result['feedback_error_m']:.3f} m = "
        f"{result['feedback_error_ft']:.2f} ft (median {result['feedback_median_error_m']:.3f} m) |",
        f"| synthetic, best coefficient | ~0.6 | {result['best_coefficient']} ({result['best_error_m']:.3f} m) |",
    ]
    if pb.get("runs"):
        lines += [
            f"| array ({pb['source']}), fixed model | 0.64 ft (real data) | {pb['fixed_model_error_m']:.3f} m = "
            f"{pb['fixed_model_error_ft']:.2f} ft |",
            f"| array ({pb['source']}), feedback | 0.34 ft (real data) | {pb['feedback_error_m']:.3f} m = "
            f"{pb['feedback_error_ft']:.2f} ft |",
            f"| array, best coefficient | - | {pb['best_coefficient']} ({pb['best_error_m']:.3f} m) |",
        ]
    lines += [
        "",
        f"Runs: {result['runs']} synthetic" + (f", {pb['runs']} tracked array walks" if pb.get("runs") else "") + ". "
        f"Targets: feedback <= 50 % of fixed -- {'met' if met['feedback_le_half_fixed'] else 'not met'} "
        f"(ratio {result['ratio_feedback_to_fixed']:.2f}); interior optimum coefficient -- "
        f"{'yes' if met['interior_optimum'] else 'no'}.",
        "",
        "| dissertation | testbed |",
        "| --- | --- |",
        f"| Figs. 11-12: estimate vs truth, fixed model vs feedback (synthetic) | ![synthetic]({syn_png.name}) |",
    ]
    if have_pb:
        lines.append(f"| Fig. 13: the same on the real 10-sensor array | ![array]({pb_png.name}) |")
    lines += [f"| Fig. 14: error vs coefficient, U-shaped, best ~0.6 | ![coefficient]({curve_png.name}) |", ""]
    sens = result["baseline_sensitivity"]
    if sens:
        lines += ["Fixed-model sensitivity to its velocity noise (synthetic): " +
                  ", ".join(f"{d['velocity_std_mps']} m/s -> {d['fixed_model_error_m']:.3f} m (median "
                            f"{d['fixed_model_median_error_m']:.3f})" for d in sens) + ".", ""]
    lines += [_comment(result), ""]
    return "\n".join(lines)


def _comment(result: dict) -> str:
    """The closing comment: how the set-up is read, why the fixed model's mean error is what it is."""
    fixed_better = result["fixed_model_median_error_m"] < result["feedback_median_error_m"]
    return (
        "Comment: the synthetic set-up is our reading of the text (100 sensors 0.15 m apart, 1-3 ft/s, 5 cm / 10 cm "
        "white noise, 10 % uniform noise peaks; filter settings fixed in advance, see "
        "`scenarios/experiments/ir_feedback_pf/config.py`); our "
        "array runs are simulated, where the dissertation's Fig. 13 used real recordings. "
        f"The fixed model's mean error is dominated by the runs it loses ({result['fixed_model_lost_runs']} of "
        f"{result['runs']} synthetic runs with a mean error above {LOST_M:g} m, against "
        f"{result['feedback_lost_runs']} for the feedback filter): initialised with a velocity from two noisy "
        "detections and never corrected, it drifts away from the observations. "
        + ("On the runs it keeps, the fixed model is the more accurate one (compare the medians): the controller "
           "changes the velocity by coeff x the full 2-D difference at every step, noise peaks included, which "
           "adds jitter -- the feedback filter wins on the mean by not losing tracks, not by tracking closer. "
           if fixed_better else "The feedback filter is also better on the median run. ")
        + f"The best coefficient here is {result['best_coefficient']} (dissertation ~0.6). How bad the baseline is "
        "depends strongly on its velocity noise (table above): with noise large enough to make it a random walk it "
        "tracks about as well as the best feedback filter. Eqs. 6-7 compare a position error (m) with half the "
        "initial speed (m/s); we read the bound as the distance covered at the initial speed in 0.5 s."
        + _array_comment(result.get("pybullet")))


def _array_comment(pb) -> str:
    """What the simulated-array runs say, measured: in particular whether feedback helped there at all."""
    if not pb or not pb.get("runs"):
        return ""
    fb, fx = pb["feedback_error_m"], pb["fixed_model_error_m"]
    if fb < fx:
        return (f" On the simulated 10-sensor array the feedback filter is better too ({fb:.3f} m vs {fx:.3f} m "
                f"over {pb['runs']} tracked walks; the dissertation: 0.34 ft vs 0.64 ft on real data).")
    return (f" On the simulated 10-sensor array the feedback filter is **worse** than the fixed model ({fb:.3f} m vs "
            f"{fx:.3f} m over {pb['runs']} tracked walks, best coefficient {pb['best_coefficient']}), unlike the "
            "dissertation's real-data result (0.34 ft vs 0.64 ft). A likely reason (not isolated here): these walks "
            "are near-straight at constant speed "
            "with few lost detections, so the fixed model never drifts far, and the controller's per-step velocity "
            "corrections only add jitter. The target (feedback <= 50 % of fixed) is judged on the synthetic set-up "
            "the dissertation states it for; on the array it is not met.")
