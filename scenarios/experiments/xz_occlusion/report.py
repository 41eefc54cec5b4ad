"""The experiment's console summary and its section of ``results/REPORT.md``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.xz_occlusion.config import NAME
from scenarios.experiments.xz_occlusion.plots import error_plot, strip
from scenarios.experiments.xz_occlusion.run import TARGET_SUCCESS

CLAIMS = {
    "fig19_linear_walk": "Fig. 19: a simple linear walk is tracked throughout",
    "fig20_crossing_partial": "Fig. 20: two people cross at similar depth; the target is kept, no drift to the other",
    "fig21_short_full": "Fig. 21: short full occlusion; picked up again on reappearance without drifting to the occluder",
    "fig22_long_partial": "Fig. 22: long partial occlusion ending heavily occluded; tracked to the end",
    "fig23_person_passes": "Fig. 23: partial -> full -> reappearance (a person passes in front)",
    "fig24_static_occluder": "Fig. 24: partial -> full -> reappearance (the target walks behind a static occluder)",
    "fig25_nested": "Fig. 25: the target's occluder is itself occluded; a suitable target location is output",
    "lighting_change": "§3.1/§3.5: depth-based tracking is not affected by illumination changes",
    "similar_clothes": "§3.1: an occluder similar in appearance does not capture the tracker",
}
"""What the dissertation shows in each scenario."""

COMMENT = (
    "The RGB baselines have no notion of occlusion, so every fully hidden frame counts against "
    "them, and their box slides onto an occluder that passes in front; the x-z tracker extracts "
    "the target in its own depth slice, so an occluder at another depth never becomes a candidate. "
    "The dissertation reports these sequences qualitatively (image strips, no table); the numbers "
    "here are the testbed's, on simulated PyBullet scenes, not on its Kinect recordings. Caveats: "
    "the x-z tracker's other thresholds were tuned by hand on these shipped scenarios (seeds 0 and 1; a seed "
    "changes the sensor noise, not the trajectories), so the table above is not a held-out figure -- the "
    "generated held-out scenarios above are; a tracker box counts against the better of the target's full "
    "and visible boxes; only two key parameters per tracker were selected on the tune split.")
METHODS = {"xz": "section 3 x-z tracker (dissertation; parameters selected on the tune split)",
           "xy_color_pf": "x-y colour-histogram PF (baseline, parameters selected on the tune split)",
           "opencv_mil": "OpenCV MIL (baseline, parameters selected on the tune split)"}
"""How the report names each tracker in its verdicts."""
TRUTH = ("Where truth enters: every tracker is started on the target's ground-truth box in the first frame where "
         "at least 95 % of it is visible (the box a user would draw); after that no tracker sees any truth, which "
         "is used only for scoring.")


def _cell(r: dict) -> str:
    """Success (mean over the tracker seeds, their min-max) / precision / RMSE (first seed) / switches (max over
    the seeds)."""
    bs = r.get("by_seed")
    if not bs or len(bs["success"]) < 2:
        return f"{r['success']:.2f} / {r['precision']:.2f} / {r['rmse_m']:.2f} / {r['switches']:d}"
    s = bs["success"]
    return (f"{np.mean(s):.2f} ({min(s):.2f}-{max(s):.2f}) / {r['precision']:.2f} / {r['rmse_m']:.2f} / "
            f"{max(bs['switches']):d}")


def summary(result: dict) -> str:
    if "select" in result:
        from scenarios.experiments.xz_occlusion.select import summary as select_summary

        return select_summary(result["select"])
    lines = [f"{NAME} (seed {result['seed']}): success / precision@20px / x-z RMSE (m) / switches to an occluder"]
    trs = result["trackers"]
    lines.append(f"{'scenario':26s} " + " ".join(f"{t:>26s}" for t in trs))
    for sc, res in result["scenarios"].items():
        lines.append(f"{sc:26s} " + " ".join(_cell(res[t]).rjust(26) for t in trs))
    lines.append(f"targets: {result['targets_met']}")
    for t, o in result.get("over_seeds", {}).items():
        m = o["mean_success"]
        lines.append(f"{t}: mean success over {m['n']} tracker seeds {m['mean']:.3f} (sd {_num(m['std'])}, "
                     f"min {m['min']:.3f}, max {m['max']:.3f})")
    h = result.get("heldout")
    if h:
        lines.append(f"held-out ({h['n']} generated scenarios): success mean [95 % CI] / p10 / worst / switches")
        for t in result["trackers"]:
            d = h[t]
            lines.append(f"  {t:12s} {_dist(d)}")
    return "\n".join(lines)


def _num(v, fmt=".3f") -> str:
    return "n/a" if v is None or not np.isfinite(v) else format(v, fmt)


def _dist(d: dict) -> str:
    lo, hi = d["mean_ci95"]
    return (f"{d['mean']:.3f} [{_num(lo)}, {_num(hi)}] / {d['p10']:.3f} / {d['worst']:.3f} ({d['worst_scenario']}) / "
            f"{d['switches']} in {d['scenarios_with_switch']} scenarios")


def report(result: dict, outdir) -> str:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    if "select" in result:
        return "## xz-occlusion: parameter selection\n\n```\n" + summary(result) + "\n```\n"
    trs = result["trackers"]
    seeds = ", ".join(map(str, result.get("tracker_seeds", [result["seed"]])))
    lines = ["## xz-occlusion", "",
             "§3 (Figs. 19-25): the x-z particle-filter tracker with occlusion handling on RGB-D frames, beside an "
             "x-y colour-histogram particle filter and OpenCV's MIL tracker on the same frames "
             f"(scene seed {result['seed']}, tracker seeds {seeds}). Success = the share of frames with Princeton "
             f"overlap > 0.5 (a fully occluded target, < {int(100 * result['full_occlusion_fraction'])} % visible, "
             "must get *no* box), precision = centre error <= 20 px (same rule), RMSE in the camera x-z plane (m), "
             "switches = times the tracker's box moved onto an occluder.", ""]
    if result["scenarios"]:
        lines += _shipped_lines(result)
    lines += _seed_lines(result) + _heldout_lines(result) + [TRUTH, "", _params_line(trs), ""]
    if "xz" in trs and len(trs) > 1 and result["scenarios"]:
        lines += [_comment(result), ""]
    lines += _figures(result, outdir)
    return "\n".join(lines) + "\n"


def _shipped_lines(result: dict) -> list[str]:
    """The shipped scenarios' table (success: mean over the tracker seeds and their min-max) and the targets."""
    trs = result["trackers"]
    lines = ["Shipped scenarios: success is the mean over the tracker seeds (their min-max), switches the most at "
             "any seed, precision and RMSE at the first tracker seed.", "",
             "| scenario | dissertation | " + " | ".join(f"{t} success / prec. / RMSE m / switches" for t in trs) + " |",
             "|---|---|" + "---|" * len(trs)]
    for sc, res in result["scenarios"].items():
        lines.append(f"| {sc} | {CLAIMS.get(sc, '')} | " + " | ".join(_cell(res[t]) for t in trs) + " |")
    lines.append("")
    tm = result["targets_met"]
    bad = [sc for sc, r in result["scenarios"].items()
           if "xz" in r and (min(r["xz"]["by_seed"]["success"]) < TARGET_SUCCESS or max(r["xz"]["by_seed"]["switches"]))]
    lines.append(f"Targets ({METHODS['xz']}: success >= {TARGET_SUCCESS} and no switch in every shipped scenario at "
                 "every tracker seed; these scenarios were used to choose its earlier hand-set values): "
                 f"{'met' if all(tm.values()) else 'NOT met in ' + ', '.join(bad)}. "
                 "Speed: see the `xz_tracker_frame` benchmark (`depthfusion bench xz_tracker_frame`).")
    return lines + [""]


def _params_line(trs) -> str:
    """Which parameters ran and the command that re-derives them."""
    from scenarios.experiments.xz_occlusion.config import SELECT_COMMAND, SELECTED

    used = "; ".join(f"{t}: " + ", ".join(f"{k} = {v}" for k, v in SELECTED[t].items()) for t in trs)
    return (f"Parameters used ({used}): chosen for every tracker by one rule (highest mean success, then fewest "
            f"switches, then the previous value) on the first 6 generated `tune` scenarios by `{SELECT_COMMAND}`; "
            "before it, the x-z tracker ran with values chosen by hand on the shipped scenarios and the baselines "
            "with their textbook / OpenCV defaults. The x-z tracker's other thresholds keep their hand-chosen values; "
            "no parameter was chosen on the held-out scenarios.")


def _seed_lines(result: dict) -> list[str]:
    """The tracker-seed spread: per tracker the mean success over the scenarios at each seed, and the scenarios
    whose success moves most between seeds."""
    os_ = result.get("over_seeds") or {}
    if not os_:
        return []
    seeds = result.get("tracker_seeds", [])
    lines = [f"Over {len(seeds)} tracker seeds ({', '.join(map(str, seeds))}; same rendered frames): mean success "
             "over the scenarios, mean / sd / min / max over the seeds, and the scenario whose success varies most.",
             "", "| tracker | mean | sd | min | max | most seed-sensitive scenario (min-max) |", "|---|---|---|---|---|---|"]
    for t, o in os_.items():
        m = o["mean_success"]
        sc, w = max(o["per_scenario"].items(), key=lambda kv: kv[1]["success"]["max"] - kv[1]["success"]["min"])
        lines.append(f"| {METHODS.get(t, t)} | {m['mean']:.3f} | {_num(m['std'])} | {m['min']:.3f} | "
                     f"{m['max']:.3f} | {sc} ({w['success']['min']:.2f}-{w['success']['max']:.2f}) |")
    return lines + [""]


def _heldout_lines(result: dict) -> list[str]:
    """The held-out table (success distribution over the generated scenarios) and its verdicts."""
    h = result.get("heldout")
    if not h:
        return []
    trs = result["trackers"]
    seeds = h["generator_seeds"]
    lines = [f"### Held-out generated scenarios ({h['n']})", "",
             f"Generated by `scenarios.authoring.generate_xz` (split `heldout`, generator seeds {seeds[0]}-"
             f"{seeds[-1]}; 4 s at 30 fps, random occluder layouts, paths, clothes incl. same-shirt distractors, "
             "heights, camera height and lighting) and never used to choose any parameter. Each scenario runs at "
             f"one tracker seed (scenario i: the i-th of the tracker seeds, cyclically: "
             f"{', '.join(str(r['tracker_seed']) for r in list(h['per_scenario'].values())[:5])}, ...). Success over scenarios: mean with its 95 % "
             "bootstrap interval over scenarios, median, 10th percentile, worst. Regenerate with "
             f"`depthfusion experiment xz-occlusion --no-shipped --heldout {h['n']} --json`.", "",
             "| method | mean [95 % CI] | median | p10 | worst (scenario) | switches (scenarios) | hidden frames with no box |",
             "|---|---|---|---|---|---|---|"]
    for t in trs:
        d = h[t]
        lo, hi = d["mean_ci95"]
        lines.append(f"| {METHODS.get(t, t)} | {d['mean']:.3f} [{_num(lo)}, {_num(hi)}] | {d['median']:.3f} | "
                     f"{d['p10']:.3f} | {d['worst']:.3f} ({d['worst_scenario']}) | {d['switches']} "
                     f"({d['scenarios_with_switch']}) | {d['hidden_frames_correct']}/{d['hidden_frames']} |")
    failed = {t: h[t].get("start_failures") for t in trs if h[t].get("start_failures")}
    if failed:
        lines += ["", "Could not start (counted as success 0): " + "; ".join(
            f"{METHODS.get(t, t)} on {', '.join(v)}" for t, v in failed.items()) + "."]
    lay = h.get("by_layout", {})
    if lay:
        names = sorted({k for v in lay.values() for k in v})
        lines += ["", "Mean success by layout: " + "; ".join(
            f"{n} ({next(iter(lay.values())).get(n, {}).get('n', 0)}): " +
            ", ".join(f"{t} {lay[t][n]['mean']:.2f}" for t in trs if n in lay.get(t, {})) for n in names) + "."]
    lines += ["", _heldout_verdict(h, trs), ""]
    return lines


def _heldout_verdict(h: dict, trs) -> str:
    """Verdicts on the held-out figures, each naming the method it judges."""
    out = []
    if "xz" in trs:
        d = h["xz"]
        ok = d["mean"] >= TARGET_SUCCESS
        out.append(f"Verdict, {METHODS['xz']}: held-out mean success {d['mean']:.3f} "
                   f"{'>=' if ok else '<'} {TARGET_SUCCESS} ({'met' if ok else 'NOT met'}); worst scenario "
                   f"{d['worst']:.2f}, {d['scenarios_with_switch']} of {d['n']} scenarios with a switch to an occluder.")
        for t in trs:
            if t == "xz":
                continue
            b = h[t]
            sep = b["mean_ci95"][1] < d["mean_ci95"][0]
            out.append(f"Against {METHODS.get(t, t)}: {d['mean']:.3f} vs {b['mean']:.3f}, "
                       + ("intervals disjoint: the x-z tracker is better on held-out scenes." if sep else
                          "intervals overlap: no clear difference on these held-out scenes."))
    return " ".join(out)


def _comment(result: dict) -> str:
    trs, scs = result["trackers"], result["scenarios"].values()
    mean = {t: float(np.mean([np.mean(r[t].get("by_seed", r[t])["success"]) for r in scs])) for t in trs}
    hidden = {t: (sum(r[t]["hidden_frames_correct"] for r in scs), sum(r[t]["hidden_frames"] for r in scs))
              for t in trs}
    return ("Comment (shipped scenarios): mean success over scenarios and tracker seeds " +
            ", ".join(f"{t} {v:.2f}" for t, v in mean.items()) +
            ". Fully occluded frames answered with no box (first tracker seed): " +
            ", ".join(f"{t} {a}/{b}" for t, (a, b) in hidden.items()) + ". " + COMMENT)


def _figures(result: dict, outdir: Path) -> list[str]:
    lines = []
    for sc in result["scenarios"]:
        per = result.get("per_frame", {}).get(sc)
        if not per:
            continue
        try:
            s = strip(per["truth"]["dataset"], per, sc, outdir)
        except Exception as e:  # the cached dataset may have gone; the table still stands
            s = None
            lines.append(f"(strip for {sc} not drawn: {e})")
        e = error_plot(per, sc, outdir, result["trackers"])
        if s:
            lines.append(f"![{sc} strip]({s})")
        lines.append(f"![{sc} errors]({e})")
        lines.append("")
    return lines
