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
    "the x-z tracker's thresholds were tuned by hand on these scenarios (seeds 0 and 1; a seed "
    "changes the sensor noise, not the trajectories), so these are not held-out figures; a tracker "
    "box counts against the better of the target's full and visible boxes; the baselines run with "
    "their textbook settings and no tuning.")


def _cell(r: dict) -> str:
    return f"{r['success']:.2f} / {r['precision']:.2f} / {r['rmse_m']:.2f} / {r['switches']:d}"


def summary(result: dict) -> str:
    lines = [f"{NAME} (seed {result['seed']}): success / precision@20px / x-z RMSE (m) / switches to an occluder"]
    trs = result["trackers"]
    lines.append(f"{'scenario':26s} " + " ".join(f"{t:>26s}" for t in trs))
    for sc, res in result["scenarios"].items():
        lines.append(f"{sc:26s} " + " ".join(_cell(res[t]).rjust(26) for t in trs))
    lines.append(f"targets: {result['targets_met']}")
    return "\n".join(lines)


def report(result: dict, outdir) -> str:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    trs = result["trackers"]
    lines = ["## xz-occlusion", "",
             "§3 (Figs. 19-25): the x-z particle-filter tracker with occlusion handling on RGB-D frames, beside an "
             "x-y colour-histogram particle filter and OpenCV's MIL tracker on the same frames "
             f"(seed {result['seed']}). Success = share of frames with Princeton overlap > 0.5 (a fully occluded "
             f"target, < {int(100 * result['full_occlusion_fraction'])} % visible, must get *no* box), precision = "
             "centre error <= 20 px (same rule), RMSE in the camera x-z plane (m), switches = times the tracker's "
             "box moved onto an occluder.", "",
             "| scenario | dissertation | " + " | ".join(f"{t} success / prec. / RMSE m / switches" for t in trs) + " |",
             "|---|---|" + "---|" * len(trs)]
    for sc, res in result["scenarios"].items():
        lines.append(f"| {sc} | {CLAIMS.get(sc, '')} | " + " | ".join(_cell(res[t]) for t in trs) + " |")
    lines.append("")
    tm = result["targets_met"]
    bad = [sc for sc, r in result["scenarios"].items()
           if "xz" in r and (r["xz"]["success"] < TARGET_SUCCESS or r["xz"]["switches"])]
    lines.append(f"Targets (x-z tracker success >= {TARGET_SUCCESS} and no switch in every scenario): "
                 f"{'met' if all(tm.values()) else 'NOT met in ' + ', '.join(bad)}. "
                 "Speed: see the `xz_tracker_frame` benchmark (`depthfusion bench xz_tracker_frame`).")
    lines.append("")
    if "xz" in trs and len(trs) > 1:
        lines += [_comment(result), ""]
    lines += _figures(result, outdir)
    return "\n".join(lines) + "\n"


def _comment(result: dict) -> str:
    trs, scs = result["trackers"], result["scenarios"].values()
    mean = {t: float(np.mean([r[t]["success"] for r in scs])) for t in trs}
    hidden = {t: (sum(r[t]["hidden_frames_correct"] for r in scs), sum(r[t]["hidden_frames"] for r in scs))
              for t in trs}
    return ("Comment: mean success " + ", ".join(f"{t} {v:.2f}" for t, v in mean.items()) +
            ". Fully occluded frames answered with no box: " +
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
