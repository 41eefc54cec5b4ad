"""The ir-camera-fusion report section (the dissertation's claims beside the measured figures) and console text."""

from __future__ import annotations

from pathlib import Path

from algorithms.metrics.intervals import fmt_interval, point_only
from scenarios.experiments.ir_camera_fusion.config import (
    OCCLUSION_RECOVERY_S,
    PAPER,
    TARGET_RATIO_CAMERA,
    TARGET_SHARE_BETTER,
)
from scenarios.experiments.ir_camera_fusion.plots import error_curves, strip
from scenarios.experiments.ir_camera_fusion.scoring import OFF_TARGET_MIN_S


def _f(v, nd: int = 1, unit: str = "") -> str:
    return "-" if v is None else f"{v:.{nd}f}{unit}"


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def _iv(v, iv, pct: bool = True, nd: int = 1) -> str:
    """``v [low, high]`` (percent or plain with ``nd`` decimals); ``-`` when ``v`` is missing."""
    if v is None:
        return "-"
    return fmt_interval(v, iv or (None, None), percent=pct, digits=nd)


def _headline(result: dict) -> list[str]:
    """Per tracker over the sequences: mean error and success with bootstrap intervals over sequences."""
    s = result["summary"]
    ei, si = s.get("mean_track_error_px_interval", {}), s.get("success_interval", {})
    lines = ["| tracker | mean track error (px) [95 % interval] | success [95 % interval] |",
             "| --- | --- | --- |"]
    for t in result["trackers"]:
        lines.append(f"| `{t}` | {_iv(s['mean_track_error_px'].get(t), ei.get(t), pct=False)} | "
                     f"{_iv(s['success'].get(t), si.get(t))} |")
    lines += ["", "Intervals: percentile bootstrap over the sequences (the sequences are the independent units)."]
    u = result.get("summary_not_tuned_on")
    if u:
        lines += ["", f"The {s['sequences'] - u['sequences']} tuning scenarios are also among the reported ones "
                  f"(rendered at another seed for tuning); on the {u['sequences']} sequences never tuned on: " + "; ".join(
                      f"`{t}` {_iv(u['mean_track_error_px'].get(t), u['mean_track_error_px_interval'].get(t), pct=False)}"
                      f" px, success {_iv(u['success'].get(t), u['success_interval'].get(t))}"
                      for t in result["trackers"]) + "."]
    o = result.get("over_tracker_seeds")
    if o:
        sp = o["spread"]
        parts = []
        for key, label, pct in (("fused_mean_track_error_px", "fused error (px)", False),
                                ("camera_only_mean_track_error_px", "camera-only error (px)", False),
                                ("fused_success", "fused success", True),
                                ("camera_only_success", "camera-only success", True),
                                ("fused_better_than_camera_only_share", "sequences where fused beats camera-only",
                                 True)):
            if key in sp and sp[key]["n"]:
                m, lo, hi = sp[key]["mean"], sp[key]["min"], sp[key]["max"]
                parts.append(f"{label} {_pct(m) if pct else _f(m)} (min {_pct(lo) if pct else _f(lo)}, "
                             f"max {_pct(hi) if pct else _f(hi)})")
        lines += ["", f"Over {len(o['seeds'])} tracker seeds ({o['seeds'][0]}-{o['seeds'][-1]}; the particle "
                  "filters' random draws, same datasets), mean over sequences per seed, then across seeds: "
                  + "; ".join(parts) + ". The scenes are rendered at one scene seed only: rendering the "
                  "sequences takes most of this experiment's time, so scene-seed spread is left to "
                  "`depthfusion experiment ir-camera-fusion --seed N` (one run per scene seed)."]
    return lines + [""]


def summary(result: dict) -> str:
    s = result["summary"]
    lines = [f"ir-camera-fusion: {s['sequences']} sequences, seed {result['seed']}",
             "mean track error (Eq. 20, px, 3 Hz) / success:"]
    for t in result["trackers"]:
        lines.append(f"  {t:12s} {_f(s['mean_track_error_px'].get(t)):>8s} px   {_pct(s['success'].get(t))}")
    if "fused_better_than_both_share" in s:
        lines.append(f"fused better than both single-sensor trackers on {_pct(s['fused_better_than_both_share'])} of "
                     f"the sequences; fused / camera-only error {_f(s['fused_over_camera_only_ratio'], 2)}")
    for k, v in s.get("targets", {}).items():
        lines.append(f"  target {k}: {'met' if v else 'MISSED'}")
    return "\n".join(lines)


def _table(result: dict) -> list[str]:
    trackers = result["trackers"]
    head = "| sequence | " + " | ".join(f"{t} error (px) / success" for t in trackers) + \
        " | fused failures / restarts | fused lost while visible | fused recovery (s) |"
    lines = [head, "| --- |" + " --- |" * (len(trackers) + 3)]
    for name, r in result["sequences"].items():
        cells = [f"{_f(r[t]['mean_track_error_px'])} / {_pct(r[t]['success'])}" for t in trackers]
        fu = r.get("fused")
        extra = ["-", "-", "-"] if fu is None else [
            f"{len(fu['failures'])} / {len(fu['restarts'])}", str(fu["lost_while_visible"]),
            ", ".join("never" if s is None else f"{s:g}" for s in fu["recovery_s"]) or "no occlusion"]
        lines.append(f"| {name} | " + " | ".join(cells + extra) + " |")
    return lines


def _verdicts(result: dict) -> list[str]:
    s = result["summary"]
    t = s.get("targets", {})
    seqs = result["sequences"]
    out = []
    if "fused_better_than_both_share" in s:
        k, n = s.get("fused_better_than_both_count", (None, None))
        out.append(f"- Fused (the dissertation's IR-guided camera tracker, Eqs. 8-19 with failure detection and "
                   f"restart) better than both IR-only and camera-only on >= {100 * TARGET_SHARE_BETTER:.0f} % of "
                   f"the sequences: **{'met' if t['fused_better_than_both_on_90pct'] else 'missed'}**"
                   + (" on the point estimate only" if point_only(s['fused_better_than_both_share'],
                                                                 s.get('fused_better_than_both_interval'),
                                                                 TARGET_SHARE_BETTER) else "") + " "
                   f"({k} of {n}, {_iv(s['fused_better_than_both_share'], s.get('fused_better_than_both_interval'))}"
                   ", Wilson 95 % interval).")
        weak = point_only(s["fused_over_camera_only_ratio"], s.get("fused_over_camera_only_ratio_interval"),
                          TARGET_RATIO_CAMERA, higher_is_better=False)
        out.append(f"- Fused error on average <= {TARGET_RATIO_CAMERA} x camera-only's (same method): "
                   f"**{'met' if t['fused_at_most_0.6_of_camera_only'] else 'missed'}**"
                   + (" on the point estimate only" if weak else "") + " (mean ratio "
                   f"{_iv(s['fused_over_camera_only_ratio'], s.get('fused_over_camera_only_ratio_interval'), pct=False, nd=2)}"
                   ", bootstrap over sequences).")
    if "fused_back_within_1s_after_every_occlusion" in t:
        rec = s.get("fused_recoveries", [])
        worst = [r["seconds"] for r in rec]
        out.append(f"- Fused back on the target within {OCCLUSION_RECOVERY_S:g} s of every reappearance "
                   f"({len(rec)} occlusions): **{'met' if t['fused_back_within_1s_after_every_occlusion'] else 'missed'}**"
                   + (f" (slowest: {max((w for w in worst if w is not None), default=float('nan')):.2f} s; "
                      f"{sum(w is None for w in worst)} never)" if rec else "") + ".")
    if "camera_only_failures_detected" in t:
        failed, found = s["camera_only_failed"], s["camera_only_failures_detected_by_fused"]
        out.append(f"- Where camera-only (Eq. 19, no restart) fails -- its box centre off the visible target for "
                   f"at least {OFF_TARGET_MIN_S:g} s, or not back on it within {OCCLUSION_RECOVERY_S:g} s of a "
                   f"reappearance ({len(failed)} sequences" + (f": {', '.join(failed)}" if failed else "")
                   + "), the fused tracker declares a failure in the same sequence: "
                   f"**{'met' if t['camera_only_failures_detected'] else 'missed'}** ({len(found)} of {len(failed)})"
                   + ("; with no camera-only failure the target holds vacuously" if not failed else "") + ".")
    dim = [n for n in seqs if "dim" in n or "lighting" in n]
    for n in dim:
        r = seqs[n]
        if "fused" in r and "camera_only" in r:
            out.append(f"- Illumination ({n}, cf. {PAPER['illumination'].split(':')[0]}): fused "
                       f"{_f(r['fused']['mean_track_error_px'])} px vs camera-only "
                       f"{_f(r['camera_only']['mean_track_error_px'])} px.")
    return out


def report(result: dict, outdir) -> str:
    """Write the figures into ``outdir``; the Markdown section ``## ir-camera-fusion``."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    curves = error_curves(result, outdir)
    strips = [(n, strip(result, n, outdir)) for n in result["per_frame"]]
    tun = result.get("tuning")
    lines = [
        "## ir-camera-fusion",
        "",
        "Section 2.5: a colour camera (640x480, 30 fps) guided by five Sharp IR sensors on a robot platform "
        f"(the section 2.5 rig), {len(result['sequences'])} simulated sequences of `scenarios/ir_camera/` like "
        "the dissertation's 15 and Fig. 16 (a)-(f): hallway and cluttered lab, sudden turns, zig-zag, random "
        "walk, stop-and-go, occlusions by look-alike and different people, a lighting change, and the platform "
        "driving. Where truth enters: every tracker starts on the target's box and rig-frame point in its first "
        "fully visible frame (the dissertation's user input, taken from the ground truth) and sees only the "
        "camera frames and the IR readings afterwards; truth is otherwise used only for scoring. Trackers: `fused` (the algorithm box: Eq. 18 when the IR point lies in the "
        "particles' patches and they match the reference, Eq. 19 when the sensors disagree, the lost state with "
        "the search around the IR estimate and the restart), `camera_only` (Eq. 19 always, no restart), "
        "`ir_only` (the IR estimate projected by Eqs. 8-11 as the box centre) and OpenCV's MIL.",
        "",
        "Mean track error (Eq. 20) is the mean distance (px) between the target's and the tracker's box centres "
        "over the frames where the target is visible, at 3 Hz as in the text (a frame without a box keeps the "
        "tracker's last centre); success is the Princeton/OTB rate (IoU > 0.5; no box is right while the target "
        "is hidden).",
        "",
    ]
    if tun:
        stages = "; ".join(
            f"`{st['tracker']}` chose " + ", ".join(f"{k} = {v}" for k, v in st["selected"].items())
            + f" from {len(st['grid'])} combinations" for st in tun["stages"])
        lines += [f"Settings (`IRCameraParams`), tuned stage by stage on {tun['selected_on']}, each component "
                  "on the tracker made of it alone and inherited by the fused tracker (every tracker gets its "
                  f"own settings searched by the same procedure on the same runs): {stages}. Every other "
                  "setting is the trackers' default; OpenCV's MIL keeps OpenCV's.", ""]
    lines += _headline(result)
    lines += _table(result) + ["", "**Targets and the dissertation's claims** (each verdict names the method "
                                   "it judges).", ""]
    lines += _verdicts(result)
    lines += ["", f"Dissertation: {PAPER['fused_beats_both']}; {PAPER['occlusion_recovery']}.", "",
              f"![track error at 3 Hz per sequence (cf. Fig. 17)]({curves})", ""]
    for n, f in strips:
        if f:
            lines.append(f"![{n} (cf. Fig. 16)]({f})")
    lines += ["", "Comment: Eqs. 16-19 are images missing from the text; we read Eq. 16 (`ir_camera_overlap`) as "
              "the share of particles whose patch contains the projected IR point and Eq. 17 (`patch_matches`) as "
              "the share whose colour + HOG distance to the reference is below `thresh_match_ref`, and Eqs. 18/19 "
              "as products of Gaussians of the Bhattacharyya distances (and of the IR point's distance for "
              "Eq. 18). The box keeps the user's size throughout, as the text says, so a person walking away "
              "fills less of it and matches the reference worse. The IR array sees the target only when it is "
              "within the five narrow beams; the sequences are simulated, where the dissertation's were recorded.",
              ""]
    return "\n".join(lines)
