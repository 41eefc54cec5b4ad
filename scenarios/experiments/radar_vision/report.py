"""The report section of ``depthfusion experiment radar-vision`` (Markdown) and its console summary.

:func:`report` writes the figures (:mod:`.plots`) into the output folder and returns the section: the
methods, the targets with their verdicts, the results table against the dissertation's Fig. 30, the
extension's calibration table, the size-law calibration, the HOG pipeline, the discussion
(:mod:`.discussion`). It reads the run's metrics and, when the result comes straight from :func:`run`, its
artefacts (example scenes, the trained detector); a result read back from JSON gives the same text
without the scene figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.experiments.radar_vision.config import (
    DISSERTATION_FIG30,
    EXTENSION,
    GP_DEFAULTS,
    GP_FIXED,
    GP_KEYS,
    HOG_MODEL,
    METHODS,
    SCENE_TYPES,
    TARGET_ACCURACY,
)
from algorithms.metrics.association import MATCH_MIN_IOU
from scenarios.experiments.radar_vision.discussion import comment
from scenarios.experiments.radar_vision.heldout_report import (
    heldout_section,
    heldout_summary,
    reproduce_statement,
    seed_statement,
    select_only_summary,
    splits_statement,
    truth_statement,
)
from scenarios.experiments.radar_vision.labels import (
    cost_name,
    interval_of,
    pct_iv,
    cue_name,
    gate,
    metres,
    pct,
    rank_name,
    variant_bests,
)
from scenarios.experiments.radar_vision.plots import plots


def cells(d: dict, fmt=None) -> str:
    """One table cell per method (``METHODS``) of ``d``, formatted by ``fmt`` (default: a percentage)."""
    fmt = fmt or pct
    return " | ".join(fmt(d.get(m)) for m in METHODS)


def acc_cells(block: dict) -> str:
    """One accuracy cell per method with its 95 % interval (``pct_iv``: Wilson and cluster bootstrap's envelope)."""
    return " | ".join(pct_iv(block, m) for m in METHODS)


def report(result: dict, outdir) -> str:
    """The Markdown section; the figures are written into ``outdir`` (created)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    if result.get("mode") == "select_only":
        return "## radar-vision (--select-only)\n\n```\n" + select_only_summary(result) + "\n```\n"
    figs = plots(result, outdir, getattr(result, "artefacts", {}))
    r = result
    h = r.get("hog")
    ext = r.get("extension") or {}
    lines = ["## radar-vision", "", _methods(r, ext), "", *verdict_lines(r), *_results_table(r)]
    if r.get("per_seed"):
        lines += ["", seed_statement(r, NAMES)]
    if r.get("heldout"):
        lines += heldout_section(r["heldout"])
    if h:
        lines += _hog_rows(h)
    if ext.get("grid"):
        lines += _grid_table(ext)
    lines += _calibration(r["calibration"])
    if h:
        lines += [_hog_text(h, _model_note(result)), ""]
    lines += [*([splits_statement(r), ""] if r.get("splits") else []), truth_statement(r), "",
              reproduce_statement(r), ""]
    lines += ["**Discussion.**", ""] + [f"- {p}" for p in comment(r)] + [""]
    for title, name in figs:
        lines.append(f"![{title}]({name})")
        lines.append("")
    lines.append(f"Run time: truth-detector run {r['seconds']:.0f} s" + (f", HOG run {h['seconds']:.0f} s" if h else "")
                 + (f", extension calibration {ext['seconds']:.0f} s" if ext.get("seconds") is not None else "")
                 + (f", held-out randomised scenes {r['heldout']['seconds']:.0f} s (of which its tuning split "
                    f"{r['heldout']['tuning_seconds']:.0f} s)" if r.get("heldout") else "") + ".")
    return "\n".join(lines) + "\n"


def _methods(r: dict, ext: dict) -> str:
    """The opening paragraphs: the set-up and the three methods."""
    return "\n".join([
        "Section 4: associating single-element radar ranges with camera detections on highway traffic "
        "(highway-env vehicles -- cars, vans, trucks, buses -- a forward camera and a 76.5 GHz / 1 GHz "
        f"radar range profile with {r.get('cfar', 'os').upper()}-CFAR). Relative depth from box size (Eq. 28, v = sqrt(const/size)) "
        "and the rank order of box bottoms (Eq. 29); baseline: unconstrained Hungarian on the same costs.",
        "",
        "Three methods: **rank-constrained** is the dissertation's Eq. 29 as written (box-area size law, squared "
        "cost, exactly min(detections, returns) pairs), solved exactly by dynamic programming; **Hungarian** is "
        "the unconstrained baseline on the same costs; **ground-plane (our extension, not the dissertation's "
        "method)** keeps Eq. 29's exact order-preserving DP but takes each detection's depth from where its box "
        "bottom meets the flat road (the camera's known height and pitch) -- either the distance from the radar to "
        "the road point under the bottom centre, or a predicted radar range (horizontal distance from the radar to "
        "the nearest point of the road segment under the box's bottom edge, as the radar's nearest-point echo) -- "
        "with the rank order either from the box bottoms or from the predicted ranges, a log-ratio or metric cost "
        "and a gate that leaves a detection unassigned when no return is near it; all four are selected together "
        "on separate calibration scenes"
        + (f" (selected: {cue_name(ext)}, rank order {rank_name(ext)}, {cost_name(ext)} cost, gate {gate(ext)}; chosen "
           f"on {ext.get('selected_on', '?')})." if ext else "."),
    ])


def _results_table(r: dict) -> list[str]:
    """The table against the dissertation: every scene type, false-return rejection, position error, staged pairs."""
    by = r["by_scene_type"]
    lines = [
        "| | dissertation (Fig. 30, 4 test images) | testbed, rank-constrained (Eq. 29) | testbed, Hungarian "
        "| testbed, ground-plane (our extension) |",
        "| --- | --- | --- | --- | --- |",
        f"| all scenes ({r['scenes']}, {r['detected_vehicles']} detected vehicles, {r['detector']} detector) "
        f"| all correct | {acc_cells(r)} |",
    ]
    for st in SCENE_TYPES:
        if st in by:
            m = by[st]
            lines.append(f"| {st} ({m['scenes']} scenes) | {DISSERTATION_FIG30[st]} | {acc_cells(m)} |")
    lines += [
        f"| false-return rejection ({r['extra_returns']} returns of no detected vehicle) | the occluded car's "
        f"return discarded | {cells(r['false_return_rejection'])} |",
        f"| median 3-D position error | not reported | {cells(r['position_error_m'], metres)} |",
    ]
    mixed = by.get("mixed_cars_trucks")
    if mixed and mixed["staged_vehicles"]:
        lines.append(f"| staged pair: a car and a bigger vehicle just behind it ({mixed['staged_vehicles']} vehicles) "
                     f"| correct | {cells(mixed['staged_accuracy'])} |")
    return lines


def _hog_rows(h: dict) -> list[str]:
    """The HOG pipeline's rows of the results table."""
    lines = [
        f"| **HOG + linear SVM detector** ({h['scenes']} rendered scenes, {h['detected_vehicles']} matched "
        f"detections) | HOG used, not scored | {acc_cells(h)} |",
    ]
    for st in SCENE_TYPES:
        if st in h["by_scene_type"]:
            m = h["by_scene_type"][st]
            lines.append(f"| HOG, {st} | | {acc_cells(m)} |")
    lines += [f"| HOG, false-return rejection | | {cells(h['false_return_rejection'])} |",
              f"| HOG, median 3-D position error | | {cells(h['position_error_m'], metres)} |"]
    uw = h.get("unrefined_windows")
    if uw:
        lines += [f"| HOG without box regression (the same detections' square windows) | | "
                  f"{cells(uw['accuracy'])} |",
                  f"| HOG without box regression, mixed_cars_trucks | | "
                  f"{cells(uw['by_scene_type'].get('mixed_cars_trucks', {}))} |"]
    return lines


def _grid_table(ext: dict) -> list[str]:
    """The extension's candidates on the calibration scenes: the best of each family and the selected one."""
    lines = ["", f"Extension parameters, selected on {ext['calibration_scenes']} calibration scenes "
                  f"({ext['calibration_vehicles']} detected vehicles) of their own random stream, never the "
                  "scenes reported above; accuracy there per candidate (log gate ln(1 + x)^2 rejects a "
                  "relative depth error above x):", "",
              "| cue | rank order | cost | gate | calibration accuracy |", "| --- | --- | --- | --- | --- |"]
    dflt = {**GP_FIXED, **GP_DEFAULTS}
    sel = tuple(ext.get(k, dflt[k]) for k in GP_KEYS)
    fam: dict = {}  # the best candidate of each (cue, rank order, cost family), then the selected one
    for g in ext["grid"]:
        key = (g.get("cue"), g.get("rank_by"), g.get("cost"), bool(g.get("amp_weight")))
        if key not in fam or (g["accuracy"] or 0.0) > (fam[key]["accuracy"] or 0.0):
            fam[key] = g
    rows = list(fam.values())
    rows += [g for g in ext["grid"] if tuple(g.get(k, dflt[k]) for k in GP_KEYS) == sel and g not in rows]
    if len(rows) < len(ext["grid"]):
        lines[-4] = lines[-4].rstrip(":") + (
            f" (all {len(ext['grid'])} candidates are in the JSON; the table shows the best gate and sigma of "
            "each cue, rank order and cost -- log, metric, range-normalized with sigma = sigma_px z^2 / (f h) "
            "+ sigma_0 and the gate in sigmas, the same plus the amplitude cue -- and the selected one):")
    for g in rows:
        mark = " (selected)" if tuple(g.get(k, dflt[k]) for k in GP_KEYS) == sel else ""
        lines.append(f"| {cue_name(g)} | {rank_name(g)} | {cost_name(g)} | {gate(g)}{mark} | "
                     f"{pct(g['accuracy'])} |")
    return lines


def _calibration(cal: dict) -> list[str]:
    """The size-law calibration (Figs. 27-28) in a sentence."""
    return [
        "",
        f"Size-law calibration (Figs. 27-28): an average car's rear at {len(cal['ranges_m'])} ranges "
        f"{cal['ranges_m'][0]:.0f}-{cal['ranges_m'][-1]:.0f} m; size x range^2 = {cal['size_constant_px2_m2']:.3g} "
        f"px^2 m^2 with a coefficient of variation of {100 * cal['size_x_range2_cv']:.1f} % "
        "(the dissertation: 'almost a constant with a very small standard deviation').",
        "",
    ]


def _model_note(result: dict) -> str:
    """Where the shipped detector lives and whether this run trained the same one."""
    det = (getattr(result, "artefacts", {}).get("hog") or {}).get("detector")
    where = f"`scenarios/models/{HOG_MODEL.name}`"
    if det is None:
        return (f"The detector the HOG run trains with seed 0 is shipped as {where} (`depthfusion associate DATASET "
                "--hog` runs it on a dataset's images). ")
    from algorithms.detection.hog import HOGVehicleDetector

    same = HOG_MODEL.is_file() and np.array_equal(HOGVehicleDetector.load(HOG_MODEL).coef_, det.coef_)
    return (f"The detector trained in this run {'is' if same else 'differs from'} the one shipped as {where} "
            "(`depthfusion associate DATASET --hog` runs the shipped one on a dataset's images). ")


def _hog_text(h: dict, model_note: str) -> str:
    """The HOG detector's paragraph: training, precision and recall, box regression, the shipped model, its
    extension parameters."""
    v = h["vision"]
    text = (
        f"HOG detector (cv2.HOGDescriptor 32x32 window, 4-px cells, LinearSVC, pyramid + NMS), trained on "
        f"{v['training_crops']['positive']} positive / {v['training_crops']['negative']} negative crops from "
        f"separately seeded rendered scenes: precision {pct(v['precision'])}, recall {pct(v['recall'])} "
        f"of vehicles at least half visible, {v['detect_seconds_per_frame']:.2f} s per 640x480 frame. "
        + (f"Each detection's square window is refined by a learned bounding-box regression (ridge regression "
           f"from its HOG descriptor to the four edge offsets, trained on jittered windows of the training "
           f"frames): median |box bottom - true bottom| {v['median_bottom_error_px']['window']:.1f} px for the "
           f"windows, {v['median_bottom_error_px']['refined']:.1f} px refined (matched test detections); the "
           "table's 'without box regression' rows score the same detections' windows. "
           if v.get("box_regression") and v.get("median_bottom_error_px", {}).get("window") is not None else "")
        + model_note
        + f"Accuracy there counts only detections matched to a vehicle (IoU >= {MATCH_MIN_IOU:g}); false detections "
        f"({v['false_positives']}) are scored separately (assigned a range: "
        f"{pct(h['false_alarm_assigned']['rank_constrained'])} rank-constrained).")
    he = h.get("extension")
    if he:
        text += (f" The ground-plane extension's parameters for HOG ({cue_name(he)}, rank order "
                 f"{rank_name(he)}, {he['cost']} cost, gate {gate(he)}) were "
                 f"selected on {he.get('selected_on', 'separate scenes')}"
                 + (f", {he['calibration_vehicles']} matched detections (best per variant: "
                    f"{variant_bests(he)})" if he.get("grid") else "") + ".")
    return text


NAMES = {"rank_constrained": "the dissertation's Eq. 29 as written", "hungarian": "the Hungarian baseline",
         EXTENSION: f"our extension ({EXTENSION})"}
"""How a verdict names each method."""


def target_verdict(x, interval, name: str) -> str:
    """The 98 % target's verdict for the method ``name``: met with the whole 95 % interval above it, met on the
    point estimate only, or not met."""
    if x is None:
        return f"n/a for {name}"
    if x < TARGET_ACCURACY:
        return f"**not met by {name}**"
    if interval and interval[0] >= TARGET_ACCURACY:
        return f"**met by {name}** (its whole 95 % interval is above 98 %)"
    return f"**met by {name} on the point estimate only** (the 95 % interval reaches below 98 %)"


def difference_verdict(d: dict, better: str, worse: str) -> str:
    """Whether ``better`` beat ``worse``, judged by the paired difference's 95 % cluster-bootstrap interval."""
    v, iv = d.get("value"), d.get("cluster_bootstrap")
    if v is None:
        return "n/a"
    txt = f"{100 * v:+.1f} points" + (f" [{100 * iv[0]:+.1f}, {100 * iv[1]:+.1f}]" if iv else "")
    if iv and iv[0] > 0:
        return f"{txt}: **{better} is better than {worse}** (the interval excludes 0)"
    if iv and iv[1] < 0:
        return f"{txt}: **{better} is worse than {worse}** (the interval excludes 0)"
    return f"{txt}: **no difference shown between {better} and {worse}** (the interval includes 0)"


def verdict_lines(r: dict) -> list[str]:
    """The issue's targets, each with the measured figure, its 95 % interval and a verdict naming the method."""
    by = r["by_scene_type"]
    mb = by.get("mixed_cars_trucks") or {}
    m = mb.get("accuracy") or {}
    if m.get("rank_constrained") is None:
        return []
    iv = {k: interval_of(mb, k) for k in METHODS}
    out = ["**Targets** (truth detector, mixed_cars_trucks of the shipped scene types). Every interval in this "
           "section is 95 %: the wider, at each end, of the Wilson interval over detected vehicles and the cluster "
           "bootstrap over traffic episodes (held-out: over scenarios); both are in the JSON "
           "(`accuracy_interval`).", "",
           f"- >= 98 % correct: {NAMES['rank_constrained']} {pct_iv(mb, 'rank_constrained')} -- "
           f"{target_verdict(m['rank_constrained'], iv.get('rank_constrained'), NAMES['rank_constrained'])}; "
           f"{NAMES[EXTENSION]} (Eq. 29's rank constraint and exact DP kept, its parameters and RCS prior learned "
           f"on calibration scenes) {pct_iv(mb, EXTENSION)} -- "
           f"{target_verdict(m.get(EXTENSION), iv.get(EXTENSION), NAMES[EXTENSION])}, with the issue's radar "
           "model (class-mean RCS, no fluctuation)."]
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = r.get(key)
        if fc:
            blk = {"accuracy": fc["by_scene_type"].get("mixed_cars_trucks", {}),
                   "accuracy_interval": (fc.get("by_scene_type_interval") or {}).get("mixed_cars_trucks", {})}
            x = blk["accuracy"].get(EXTENSION)
            k = fc.get("radar_scans", 1)
            xi = interval_of(blk, EXTENSION)
            out.append("- Robustness (beyond the issue's radar model), Swerling-1 fluctuating returns, "
                       + ("one scan" if k <= 1 else f"{k} consecutive scans' powers integrated")
                       + f": {NAMES[EXTENSION]} {pct_iv(blk, EXTENSION)} -- {target_verdict(x, xi, NAMES[EXTENSION])}; "
                       f"{NAMES['rank_constrained']} {pct_iv(blk, 'rank_constrained')}.")
    d = (mb.get("accuracy_difference_vs_eq29") or {}).get("hungarian") or {}
    neg = {"value": None if d.get("value") is None else -d["value"],
           "cluster_bootstrap": None if not d.get("cluster_bootstrap") else [-d["cluster_bootstrap"][1],
                                                                               -d["cluster_bootstrap"][0]]}
    out.append(f"- Strictly better than the Hungarian baseline: {pct_iv(mb, 'rank_constrained')} vs "
               f"{pct_iv(mb, 'hungarian')}, paired difference "
               f"{difference_verdict(neg, NAMES['rank_constrained'], NAMES['hungarian'])}.")
    h = r.get("hog")
    if h and (h.get("by_scene_type") or {}).get("mixed_cars_trucks"):
        hb = h["by_scene_type"]["mixed_cars_trucks"]
        out.append(f"- HOG pipeline, reported as measured (no target): {NAMES['rank_constrained']} "
                   f"{pct_iv(hb, 'rank_constrained')}, {NAMES['hungarian']} {pct_iv(hb, 'hungarian')}, "
                   f"{NAMES[EXTENSION]} {pct_iv(hb, EXTENSION)} on mixed_cars_trucks "
                   f"({pct_iv(h, 'rank_constrained')} / {pct_iv(h, 'hungarian')} / {pct_iv(h, EXTENSION)} over all "
                   "scene types).")
    ho = r.get("heldout")
    if ho:
        out.append(f"- Held-out randomised scenes (below; {ho['scenarios']} generated scenarios never used for "
                   f"tuning): {NAMES['rank_constrained']} {pct_iv(ho, 'rank_constrained')}, {NAMES['hungarian']} "
                   f"{pct_iv(ho, 'hungarian')}, {NAMES[EXTENSION]} {pct_iv(ho, EXTENSION)}; our extension against "
                   f"Eq. 29 as written "
                   f"{difference_verdict(ho['difference_vs_eq29'][EXTENSION], NAMES[EXTENSION], NAMES['rank_constrained'])}.")
    return out + [""]


def summary(result: dict) -> str:
    """The console text: accuracy, false-return rejection and position error of the three methods, per scene type."""
    if result.get("mode") == "select_only":
        return select_only_summary(result)
    lines = [f"radar-vision ({result['detector']} detector, {result['scenes']} scenes, "
             f"{result['detected_vehicles']} detected vehicles)"]

    def block(r, indent=""):
        acc, rej, pe = r["accuracy"], r["false_return_rejection"], r["position_error_m"]

        def three(d, fmt=pct):
            return " / ".join(fmt(d.get(m)) for m in METHODS)

        out = [f"{indent}(rank-constrained Eq. 29 / Hungarian / ground-plane extension)",
               f"{indent}accuracy (95 % interval): " + " / ".join(pct_iv(r, m) for m in METHODS),
               f"{indent}false-return rejection: {three(rej)}; median 3-D position error {three(pe, metres)}"]
        for st, m in r["by_scene_type"].items():
            out.append(f"{indent}  {st:18s} {three(m['accuracy'])}"
                       f"  ({m['scenes']} scenes, {m['detected_vehicles']} vehicles)")
        e = r.get("extension")
        if e:
            out.append(f"{indent}extension variant: {cue_name(e)}, rank order {rank_name(e)}, {cost_name(e)} cost, "
                       f"gate {gate(e)}")
        return out

    lines += block(result, "  ")
    if result.get("heldout"):
        lines += heldout_summary(result["heldout"])
    if "hog" in result:
        h = result["hog"]
        v = h["vision"]
        lines.append(f"HOG detector ({h['scenes']} rendered scenes): precision {pct(v['precision'])}, "
                     f"recall {pct(v['recall'])}")
        lines += block(h, "  ")
    return "\n".join(lines)
