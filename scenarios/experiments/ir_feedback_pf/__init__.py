"""Experiment ``ir-feedback-pf``: the feedback-corrected particle filter vs the fixed linear model (Figs. 11-14).

(a) The dissertation's synthetic set-up (:func:`sim.indoor.walks.synthetic_line_run`):
30 runs of 100 observations of a point walking a straight line across a
100-sensor line, white noise (5 cm lateral, 10 cm range) and 10 % noise
peaks (uniform range). (b) Walks on the simulated 10-sensor PyBullet array
(:mod:`scenarios.experiments.ir_peaks`): the SVM is trained on the first half
of the walks, the trackers run on the SVM-accepted peaks of the other half.

Both trackers are :func:`algorithms.tracking.ir_array.make_tracker` with 500
particles, initialised at the first true-motion detection with the velocity
from the first two (noise peaks are never used to initialise), and the same
likelihood (Gaussian, sigma 0.1 m, with a 10 % uniform outlier floor) and
position diffusion. Filter settings, fixed before looking at the results:

* position diffusion 0.1 m/sqrt(s) -- the "slight deviations" of a walker;
* the fixed model's velocity noise 0.3 m/s -- ~1 ft/s, half the 1-3 ft/s
  spread of walking speeds the text gives (a sensitivity table over
  0.1-1.0 m/s is reported beside it, because the baseline depends on it
  strongly).

Error: the mean Euclidean distance between the posterior mean and the true
position at every observation after initialisation, averaged over runs (m;
ft beside the paper's figures). For (b) the true position is the body's
centre; an observation is (the peak's sensor's lateral position, the peak's
range + :data:`BODY_RADIUS_M`), the near surface mapped to the centre.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import pydantic

import numpy as np

from algorithms.tracking.ir_array import make_tracker
from sim.indoor import walks as data
from scenarios.experiments.base import ExperimentConfig

NAME = "ir-feedback-pf"
HELP = "section 2.4: feedback-corrected particle filter vs fixed linear model (synthetic 100-sensor line + PyBullet array)"
ORDER = 30

FT = 0.3048
DEFAULT_COEFFICIENT = 0.6
DEFAULT_COEFFICIENTS = tuple(round(0.1 * k, 1) for k in range(1, 11))
FILTER = dict(n_particles=500, position_std_m=0.1, velocity_std_mps=0.3, obs_std_m=(0.1, 0.1),
              outlier_prob=0.1, init_std_m=0.1)
SENSITIVITY_VELOCITY_STD = (0.1, 0.3, 0.5, 1.0)
LOST_M = 1.0
"""A run whose mean error exceeds this (m) counts as a lost track."""
BODY_RADIUS_M = 0.15
"""Added to a peak's range to map the body surface the beams see onto the body centre: about the
half-width of a person at the 0.75 m beam height (the simulated walkers read 0.15-0.17 m in front of
their centre)."""
PAPER = {"fixed_model_error_ft": 0.9008, "feedback_error_ft": [0.35, 0.40], "best_coefficient": 0.6,
         "real_fixed_ft": 0.64, "real_feedback_ft": 0.34}


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment ir-feedback-pf``."""

    coefficients: tuple[pydantic.NonNegativeFloat, ...] = pydantic.Field(
        DEFAULT_COEFFICIENTS, min_length=1, description="controller coefficients (1/s) to sweep")
    runs: int = pydantic.Field(30, ge=1, description="synthetic runs (30, as in the dissertation)")
    walks: int = pydantic.Field(20, ge=0, description="simulated array walks: half train the SVM, half are "
                                                      "tracked (0 = skip, else at least 2)")
    source: Literal["auto", "pybullet", "geometric"] = pydantic.Field(
        "auto", description="simulator of the array walks (auto: PyBullet when it imports)")
    particles: int = pydantic.Field(FILTER["n_particles"], ge=1,
                                    description="particles per filter (500, as in the dissertation)")
    velocity_std: pydantic.NonNegativeFloat = pydantic.Field(
        FILTER["velocity_std_mps"], description="the fixed model's random velocity noise (m/s)")

    @pydantic.field_validator("walks")
    @classmethod
    def _walks(cls, v):
        if v == 1:
            raise ValueError("expected 0 or at least 2 walks")
        return v


def _bar(total, progress, desc):
    from tqdm import tqdm

    return tqdm(total=total, disable=not progress, desc=desc, leave=False)


def _track(kind, coeff, t, obs, init, rng, filter_params=None, **over):
    params = {**(filter_params or FILTER), **over}
    return make_tracker(kind, coeff=coeff, rng=rng, **params).run(t, obs, init=init)


def _errors(est, truth, start):
    e = np.hypot(est[start:, 0] - truth[start:, 0], est[start:, 2] - truth[start:, 1])
    return e


def _coefficient_stream(c: float) -> int:
    """A filter's random stream is keyed by its coefficient's value (not its place in the list),
    so the 0.6 filter gives the same answer whichever other coefficients are swept beside it."""
    return int(round(c * 1_000_000))


def evaluate(tracks, coefficients, seed: int, tag: int, progress=False, desc="tracking", sensitivity=False,
             filter_params=None) -> dict:
    """``tracks``: list of ``(t, obs, truth, (i, j))``. Returns the metrics of both filters."""
    fp = filter_params or FILTER
    coeffs = list(dict.fromkeys([*coefficients, DEFAULT_COEFFICIENT]))
    per_fixed, per_fb = [], {c: [] for c in coeffs}
    sens = {s: [] for s in SENSITIVITY_VELOCITY_STD} if sensitivity else {}
    n_jobs = len(tracks) * (1 + len(coeffs) + len(sens))
    examples = None
    with _bar(n_jobs, progress, desc) as bar:
        for k, (t, obs, truth, init) in enumerate(tracks):
            start = init[1] + 1
            fixed = _track("fixed", 0.0, t, obs, init, np.random.default_rng([seed, tag, k, 0]), fp)
            per_fixed.append(float(_errors(fixed, truth, start).mean()))
            bar.update()
            fb_default = None
            for c in coeffs:
                est = _track("feedback", c, t, obs, init,
                             np.random.default_rng([seed, tag, k, 1, _coefficient_stream(c)]), fp)
                per_fb[c].append(float(_errors(est, truth, start).mean()))
                if c == DEFAULT_COEFFICIENT:
                    fb_default = est
                bar.update()
            for si, s in enumerate(sens):
                est = _track("fixed", 0.0, t, obs, init, np.random.default_rng([seed, tag, k, 2, si]), fp,
                             velocity_std_mps=s)
                sens[s].append(float(_errors(est, truth, start).mean()))
                bar.update()
            if k == 0:
                examples = {"t": np.round(t, 4).tolist(), "obs": np.round(obs, 4).tolist(),
                            "truth": np.round(truth, 4).tolist(), "start": int(init[1]),
                            "fixed": np.round(fixed[:, [0, 2]], 4).tolist(),
                            "feedback": np.round(fb_default[:, [0, 2]], 4).tolist()}
    fixed_err = float(np.mean(per_fixed)) if per_fixed else math.nan
    curve = [{"coefficient": float(c), "error_m": float(np.mean(per_fb[c]))} for c in coefficients]
    fb_err = float(np.mean(per_fb[DEFAULT_COEFFICIENT])) if tracks else math.nan
    best = min(curve, key=lambda d: d["error_m"]) if curve else None
    interior = bool(best is not None and len(curve) >= 3 and best["coefficient"] not in
                    (min(coefficients), max(coefficients)))
    out = {
        "runs": len(tracks),
        "fixed_model_error_m": fixed_err, "feedback_error_m": fb_err,
        "fixed_model_error_ft": fixed_err / FT, "feedback_error_ft": fb_err / FT,
        "fixed_model_median_error_m": float(np.median(per_fixed)) if per_fixed else math.nan,
        "feedback_median_error_m": float(np.median(per_fb[DEFAULT_COEFFICIENT])) if tracks else math.nan,
        "ratio_feedback_to_fixed": fb_err / fixed_err if fixed_err > 0 else math.nan,
        "error_vs_coefficient": curve,
        "best_coefficient": best["coefficient"] if best else None,
        "best_error_m": best["error_m"] if best else None,
        "interior_optimum": interior,
        "lost_threshold_m": LOST_M,
        "fixed_model_lost_runs": int(np.sum(np.asarray(per_fixed) > LOST_M)),
        "feedback_lost_runs": int(np.sum(np.asarray(per_fb[DEFAULT_COEFFICIENT]) > LOST_M)) if tracks else 0,
        "per_run_fixed_error_m": [round(v, 4) for v in per_fixed],
        "per_run_feedback_error_m": [round(v, 4) for v in per_fb[DEFAULT_COEFFICIENT]],
        "example": examples,
    }
    if sens:
        out["baseline_sensitivity"] = [{"velocity_std_mps": s, "fixed_model_error_m": float(np.mean(v)),
                                        "fixed_model_median_error_m": float(np.median(v))} for s, v in sens.items()]
    return out


def synthetic_tracks(n_runs: int, seed: int):
    rng = np.random.default_rng([seed, 24])
    cfg = data.LineRunConfig()
    tracks = []
    for _ in range(n_runs):
        r = data.synthetic_line_run(rng, cfg)
        tracks.append((r.t, r.obs, r.truth, r.init_indices()))
    return tracks, cfg


def array_tracks(n_walks: int, seed: int, source: str, progress=False):
    """Tracks from the PyBullet walks: SVM-accepted peaks of the test half, in time order."""
    from scenarios.experiments import ir_peaks
    out = ir_peaks.train_test(n_walks, seed, source, progress)
    tracks, skipped = [], 0
    for k in range(out["n_train"], len(out["runs"])):
        pk, lab = out["peaks"][k]
        pred = out["test_pred"][k - out["n_train"]]
        keep = np.flatnonzero(pred == 1)
        pk, lab = pk.select(keep), lab[keep]
        order = np.argsort(pk.t, kind="stable")
        pk, lab = pk.select(order), lab[order]
        true_idx = np.flatnonzero(lab == 1)
        init = None
        if len(true_idx):
            i = int(true_idx[0])
            later = [int(j) for j in true_idx[1:] if pk.t[j] > pk.t[i] and pk.sensor[j] != pk.sensor[i]]
            if later:
                init = (i, later[0])
        if init is None or init[1] >= len(pk) - 2:
            skipped += 1
            continue
        obs = pk.points() + np.array([0.0, BODY_RADIUS_M])
        tracks.append((pk.t, obs, data.centre_at(out["runs"][k], pk.t), init))
    return tracks, skipped, out["runs"][0].source if out["runs"] else "none"


def run(config: Config, progress: bool = True) -> dict:
    coefficients = tuple(config.coefficients)
    n_runs, n_walks, seed = config.runs, config.walks, config.seed
    fp = {**FILTER, "n_particles": config.particles, "velocity_std_mps": float(config.velocity_std)}
    tracks, cfg = synthetic_tracks(n_runs, seed)
    result = evaluate(tracks, coefficients, seed, 1, progress, "synthetic", sensitivity=True, filter_params=fp)
    result["config"] = {"synthetic": {k: getattr(cfg, k) for k in cfg.__dataclass_fields__}, "filter": fp,
                        "default_coefficient": DEFAULT_COEFFICIENT}
    if n_walks:
        wt, skipped, source = array_tracks(n_walks, seed, config.source, progress)
        pb = evaluate(wt, coefficients, seed, 2, progress, "array walks", filter_params=fp)
        pb["source"] = source
        pb["walks_simulated"] = n_walks
        pb["walks_skipped"] = skipped
        result["pybullet"] = pb
    result["paper"] = PAPER
    result["targets"] = {
        "feedback_le_half_fixed": bool(result["feedback_error_m"] <= 0.5 * result["fixed_model_error_m"]),
        "interior_optimum": result["interior_optimum"],
    }
    return result


def summary(result: dict) -> str:
    lines = [f"ir-feedback-pf, synthetic ({result['runs']} runs): fixed {result['fixed_model_error_m']:.3f} m "
             f"({result['fixed_model_error_ft']:.2f} ft) vs feedback@{DEFAULT_COEFFICIENT} {result['feedback_error_m']:.3f} m "
             f"({result['feedback_error_ft']:.2f} ft) [paper 0.90 ft -> 0.35-0.40 ft]; best coefficient "
             f"{result['best_coefficient']} ({result['best_error_m']:.3f} m)"]
    pb = result.get("pybullet")
    if pb and pb["runs"]:
        lines.append(f"ir-feedback-pf, array walks ({pb['source']}, {pb['runs']} tracked): fixed "
                     f"{pb['fixed_model_error_m']:.3f} m ({pb['fixed_model_error_ft']:.2f} ft) vs feedback "
                     f"{pb['feedback_error_m']:.3f} m ({pb['feedback_error_ft']:.2f} ft) [paper real data 0.64 -> 0.34 ft]")
    lines.append("error vs coefficient: " + ", ".join(f"{d['coefficient']:g}: {d['error_m']:.3f}"
                                                      for d in result["error_vs_coefficient"]))
    return "\n".join(lines)


# --- plots and report ------------------------------------------------------------

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_tracks(example: dict, path: Path, title: str) -> bool:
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
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    syn_png, pb_png, curve_png = (outdir / "ir_feedback_pf_synthetic.png", outdir / "ir_feedback_pf_array.png",
                                  outdir / "ir_feedback_pf_coefficient.png")
    plot_tracks(result.get("example"), syn_png, "synthetic 100-sensor line")
    pb = result.get("pybullet") or {}
    have_pb = plot_tracks(pb.get("example"), pb_png, "simulated 10-sensor array") if pb.get("runs") else False
    plot_curve(result, curve_png)
    met = result["targets"]
    lines = [
        "## ir-feedback-pf",
        "",
        "Section 2.4: particle filter (500 particles) whose velocity is corrected by the proportional controller "
        "of Eqs. 5-7, against the same filter with a fixed linear model.",
        "",
        "| mean position error | dissertation | testbed |",
        "| --- | --- | --- |",
        f"| synthetic, fixed model | 0.90 ft | {result['fixed_model_error_m']:.3f} m = {result['fixed_model_error_ft']:.2f} ft "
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
    sens = result.get("baseline_sensitivity") or []
    if sens:
        lines += ["Fixed-model sensitivity to its velocity noise (synthetic): " +
                  ", ".join(f"{d['velocity_std_mps']} m/s -> {d['fixed_model_error_m']:.3f} m (median "
                            f"{d['fixed_model_median_error_m']:.3f})" for d in sens) + ".", ""]
    fixed_better = result["fixed_model_median_error_m"] < result["feedback_median_error_m"]
    lines += [
        "Comment: the synthetic set-up is our reading of the text (100 sensors 0.15 m apart, 1-3 ft/s, 5 cm / 10 cm "
        "white noise, 10 % uniform noise peaks; filter settings fixed in advance, see the module docstring); our "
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
        + _array_comment(result.get("pybullet")),
        "",
    ]
    return "\n".join(lines)


def _array_comment(pb) -> str:
    """What the simulated-array runs say, measured: in particular whether feedback helped there at all."""
    if not pb or not pb.get("runs"):
        return ""
    fb, fx = pb["feedback_error_m"], pb["fixed_model_error_m"]
    if fb < fx:
        return (f" On the simulated 10-sensor array the feedback filter is better too ({fb:.3f} m vs {fx:.3f} m "
                f"over {pb['runs']} tracked walks; the dissertation: 0.34 ft vs 0.64 ft on real data).")
    return (f" On the simulated 10-sensor array the feedback filter is **worse** than the fixed model ({fb:.3f} m vs "
            f"{fx:.3f} m over {pb['runs']} tracked walks, best coefficient {pb.get('best_coefficient')}), unlike the "
            "dissertation's real-data result (0.34 ft vs 0.64 ft). A likely reason (not isolated here): these walks are near-straight at constant speed "
            "with few lost detections, so the fixed model never drifts far, and the controller's per-step velocity "
            "corrections only add jitter. The target (feedback <= 50 % of fixed) is judged on the synthetic set-up "
            "the dissertation states it for; on the array it is not met.")
