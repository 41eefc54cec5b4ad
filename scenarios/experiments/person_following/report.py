"""The person-following report section and console text."""

from __future__ import annotations

from pathlib import Path

from scenarios.experiments.person_following.config import OCCLUSION_KINDS, TARGET_SUCCESS
from scenarios.experiments.person_following.policy import FEED_FORWARD_S, GATE_M, K_V, V_MAX_MPS


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"


def _f(v, nd: int = 2) -> str:
    return "-" if v is None else f"{v:.{nd}f}"


def _fails(r: dict) -> str:
    parts = [f"{r[k]} {name}" for k, name in (("collisions", "coll."), ("contacts", "cont."), ("lost", "lost"))
             if r.get(k)]
    return f" ({', '.join(parts)})" if parts else ""


def summary(result: dict) -> str:
    s = result["summary"]
    lines = [f"person-following: {result['episodes']} episodes per kind, seed {result['seed']}, "
             f"{result['image_width']} px images", "success / mean distance error (m) / out of view (s):"]
    for kind, row in s["table"].items():
        cells = [f"{f} {_pct(r['success'])}{_fails(r)} / {_f(r['mean_distance_error_m'])} / "
                 f"{_f(r['out_of_view_s'], 1)}" for f, r in row.items()]
        lines.append(f"  {kind:12s} " + "   ".join(cells))
    for k, v in s.get("targets", {}).items():
        lines.append(f"  target {k}: {'met' if v else 'MISSED'}")
    return "\n".join(lines)


def _differences(diffs: dict, scale: float, unit: str) -> list[str]:
    """``kind vs other +d [lo, hi] (excludes 0)`` for every paired difference (``scale`` times its value)."""
    nd = 0 if scale == 100 else 3
    cells = []
    for kind, row in diffs.items():
        for other, d in row.items():
            iv = d.get("interval")
            if d.get("difference") is None or not iv:
                continue
            sure = "excludes 0" if iv[0] > 0 or iv[1] < 0 else "contains 0"
            cells.append(f"{kind} vs {other} {scale * d['difference']:+.{nd}f}{unit} [{scale * iv[0]:+.{nd}f}, "
                         f"{scale * iv[1]:+.{nd}f}] ({sure})")
    return cells


def _selection(result: dict) -> list[str]:
    """The paragraph on how this run chose each follower's setting (IR-point mode, feed-forward)."""
    from scenarios.experiments.person_following.run import setting_label

    sel = result.get("selection")
    modes, ffs = result.get("ir_points") or {}, result.get("feed_forward") or {}
    used = ", ".join(f"{f} `{setting_label(modes.get(f), ffs.get(f, 0.0))}`" for f in result["followers"])
    if not sel:
        given = result.get("ir_point") not in (None, "selected") or result["options"].get("feed_forward_s") is not None
        how = ("given on the command line, the rest the reference run's selection" if given
               else "the reference run's selection (no selection episodes in this run)")
        return [f"Settings used: {used} ({how}).", ""]
    scores = "; ".join(f"{f}: " + ", ".join(f"`{m}` {v['successes']} of {v['episodes']}" for m, v in row.items())
                       for f, row in sel["scores"].items())
    return [f"**Selection.** Each follower's setting -- its IR-point mode (IR-using followers) and whether its "
            f"speed command feeds forward the target's radial speed -- was chosen in this run by one rule, the "
            f"same for every follower -- most successes, then the smaller mean distance error, then the earlier in "
            f"the order listed -- on development episodes the reported ones never include (seed {sel['seed']}, "
            f"{sel['episodes']} episodes each of {', '.join(sel['kinds'])}): {scores}. Chosen: {used}. "
            f"`depthfusion experiment person-following --seed {result['seed']}` re-derives them (`--ir-point MODE` "
            f"and `--feed-forward-s S` fix a setting for every follower; `--select-episodes 0` skips the "
            f"selection).", ""]


def _fused_method(result: dict) -> str:
    """What the fused verdicts judge: the section 2.5 tracker and our follower with the setting it ran."""
    mode = (result.get("ir_points") or {}).get("fused")
    ff = (result.get("feed_forward") or {}).get("fused", 0.0)
    law = f"with the {ff:g} s feed-forward" if ff else "plainly proportional"
    return f"section 2.5 tracker + our follower, {law}" + (f", IR point `{mode}`" if mode else "")


def report(result: dict, outdir: Path) -> str:
    from scenarios.experiments.person_following.plots import success_bars

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figure = success_bars(result, outdir)
    s = result["summary"]
    followers = result["followers"]
    lines = ["## Person following (PersonFollowing-v0, section 2.5's use case)", "",
             f"A robot with the section 2.5 rig follows a person in `depthfusion/PersonFollowing-v0` at 1.5 m, "
             "driven by a proportional follower (with an optional feed-forward) on a section 2.5 tracker; "
             f"{result['episodes']} seeded episodes per scenario kind (every follower drives the same seeds), camera images {result['image_width']} px "
             "wide (the IR-only follower's episodes render none: a seed's IR noise is the same either way, and "
             "whether the target is in view is decided by line-of-sight rays, not by the image). Success = the "
             "episode ran to its time limit with no collision (the robot drove into something), "
             "no contact (a scripted person, who never gives way, walked into the robot) and the target never "
             "out of the camera's view for 1 s; the failures are counted in brackets. Distance error = mean "
             "|robot-target distance - 1.5 m| over the episode; out of view = mean time the target was not "
             "visible (s). Truth enters only at reset (the tracker is initialised on the target's box and rig-frame "
             "point, the user's input) and in the scoring.", "",
             "Range: `fused` takes its bearing from the camera box and its range from an *IR point*; "
             "`ir_only` takes both from its IR point while the IR tracker's estimate is fresh. The IR point is "
             "kept in one of three modes: `tracker` -- the IR tracker's estimate as it is; `carried` -- the "
             "tracker's estimate after a round with a reading through its gate, carried by the robot's "
             "odometry between such rounds (the tracker works in the rig frame and would ride along with the "
             "robot); `ray` (fused only, our extension) -- `carried`, plus every IR reading on the tracked box's "
             "camera ray (the beam meets what the camera sees there). In both latter modes a new point is "
             f"accepted only within a speed gate ({GATE_M:g} m + {V_MAX_MPS:g} m/s times the time since the point "
             "was last measured). The controller's gains are the same fixed values for every follower and were "
             f"not tuned. With the *feed-forward* the speed command adds the target's estimated radial speed (the "
             f"range's rate plus the robot's own speed along the bearing, smoothed with a {FEED_FORWARD_S:g} s time "
             "constant set a priori), so the robot keeps pace with a person walking away instead of trailing "
             f"by speed / {K_V:g} 1/s; without it the law is plainly proportional. A noisy range puts its noise "
             "into the feed-forward, so it is selected per follower, below.", "", *_selection(result),
             "| kind | " + " | ".join(f"{f}: success / dist. err. (m) / out of view (s)" for f in followers) + " |",
             "| --- |" + " --- |" * len(followers)]
    for kind, row in s["table"].items():
        tag = " (occlusion)" if kind in OCCLUSION_KINDS else ""
        lines.append(f"| {kind}{tag} | " + " | ".join(
            f"{_pct(row[f]['success'])}{_fails(row[f])} / {_f(row[f]['mean_distance_error_m'])} / "
            f"{_f(row[f]['out_of_view_s'], 1)}" for f in followers) + " |")
    lines += ["", f"![success and distance error per kind]({figure})", ""]
    t = s.get("targets", {})
    fused = _fused_method(result)
    if "fused_success_unoccluded_>=90pct" in t:
        k, n = s.get("fused_success_unoccluded_count", (None, None))
        iv = s.get("fused_success_unoccluded_interval")
        lines.append(f"- Fused follower ({fused}) succeeds in >= "
                     f"{100 * TARGET_SUCCESS:.0f} % of the unoccluded episodes: measured "
                     f"{_pct(s.get('fused_success_unoccluded'))} ({k} of {n}"
                     + (f"; Wilson 95 % interval {100 * iv[0]:.0f}-{100 * iv[1]:.0f} %" if iv else "") + ") -- "
                     f"**{'met' if t['fused_success_unoccluded_>=90pct'] else 'missed'}**"
                     + (" on the point estimate; the interval's lower end is below the target, so this run "
                        "cannot confirm it" if iv and iv[0] < TARGET_SUCCESS <= (s.get('fused_success_unoccluded') or 0)
                        else "") + ".")
    if "fused_beats_both_on_occlusion_kinds" in t:
        per = ", ".join(f"{k}: {'yes' if v else 'no'}" for k, v in s["fused_beats_single_sensor_on"].items())
        lines.append(f"- Fused follower ({fused}) beats both single-sensor followers (each with its own selected "
                     f"setting; success, then distance error) on the "
                     f"occlusion kinds ({per}) -- **{'met' if t['fused_beats_both_on_occlusion_kinds'] else 'missed'}**"
                     f" (on {result['episodes']} episodes per kind, by the point estimates).")
        for key, what, scale, unit in (("fused_minus_single_success", "success", 100, " points"),
                                       ("fused_minus_single_distance_error_m", "mean distance error", 1, " m")):
            cells = _differences(s.get(key, {}), scale, unit)
            if cells:
                lines.append(f"- Fused minus single-sensor {what}, paired by episode seed (95 % bootstrap over "
                             "episodes): " + "; ".join(cells) + ".")
    return "\n".join(lines) + "\n"
