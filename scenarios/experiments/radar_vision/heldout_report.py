"""The report's held-out block, where truth enters, the commands behind the selected parameters, and the
``--select-only`` text (Markdown and console; text only)."""

from __future__ import annotations

from algorithms.metrics.intervals import fmt_interval
from scenarios.experiments.radar_vision.config import GP_KEYS, REFERENCE_COMMAND
from scenarios.experiments.radar_vision.heldout import HELDOUT_METHODS, METHOD_NAMES
from scenarios.experiments.radar_vision.labels import cost_name, cue_name, gate, pct, pct_iv, rank_name

HELDOUT_COMMAND = "depthfusion experiment radar-vision --seed 0 --detector truth"
"""The command whose ``heldout`` block the report's held-out table is (it is part of the default run too)."""
GENERATE_COMMAND = "python -m scenarios.authoring.generate_highway --seed 0 --split heldout --block 0 -n 12 --out DIR"
HOG_COMMAND = "depthfusion experiment radar-vision --seed 0 --detector hog"


def _gate_m2(g) -> str:
    return "none (min(n, m) pairs)" if g is None else f"{g:g} m^2"


def _spread(s: dict) -> str:
    if not s or not s.get("n"):
        return "n/a"
    std = s.get("std")
    return (f"{pct(s['mean'])}" + (f" +- {100 * std:.1f}" if std is not None else "")
            + f" (min {pct(s['min'])}, max {pct(s['max'])})")


def heldout_section(ho: dict) -> list[str]:
    """The held-out table: per method pooled accuracy with both intervals, per-seed spread, per-scenario
    distribution and the paired difference from Eq. 29 as written; the splits and the selections."""
    e = ho["extension"]
    sp = ho["splits"]
    lines = [
        "", f"**Held-out randomised scenes** (`{HELDOUT_COMMAND}`, block `heldout` of the JSON). "
        f"{ho['scenarios']} highway scenarios drawn by `scenarios/authoring/generate_highway.py` -- 2-4 lanes, "
        "10-40 vehicles per km and lane, a random vehicle mix (a quarter cars only), a staged truck-behind-car or "
        "car-behind-truck pair in half of them, a silent vehicle in 30 %, camera height 1.0-2.0 m and pitch -5 to "
        f"+2 deg -- in {ho['seeds']} scene seeds (streams {sp['heldout']['streams']}), {ho['frames_per_scenario']} "
        f"frames each ({ho['detected_vehicles']} detected vehicles, truth detector). Everything selected was "
        f"selected on the tuning split only ({sp['tuning']['scenarios']} further generated scenarios, stream "
        f"{sp['tuning']['stream']}, {sp['tuning']['vehicles']} detected vehicles; no scenario seed is shared "
        f"with the held-out split, checked): our extension's {cue_name(e)}, rank order {rank_name(e)}, "
        f"{cost_name(e)} cost, gate {gate(e)} (tuning accuracy {pct(e.get('tuning_accuracy'))}) and its RCS "
        "prior; the gate of Eq. 29 + gate "
        f"({_gate_m2(ho['gates']['rank_constrained_gated']['skip_cost_m2'])}) and of the Hungarian baseline + gate "
        f"({_gate_m2(ho['gates']['hungarian_gated']['skip_cost_m2'])}), chosen from the same candidates by the "
        "same rule (first maximum of tuning accuracy). Eq. 29 as written and the Hungarian baseline have nothing "
        "to select. Files of a split: `" + GENERATE_COMMAND + "`.", "",
        "| method | accuracy [95 % cluster bootstrap over scenarios] | Wilson 95 % over detections | per scene seed (mean +- sd) "
        "| per scenario: mean / 10th pct / worst | minus Eq. 29 as written [95 %] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for m in HELDOUT_METHODS:
        ps = ho["per_scenario"][m]
        d = ho["difference_vs_eq29"].get(m)
        diff = ("--" if d is None or d.get("value") is None else
                fmt_interval(d["value"], d.get("cluster_bootstrap") or (None, None)).replace(" %", " pts"))
        seeds = ", ".join(pct(v) for v in ho["per_seed_accuracy"][m])
        lines.append(f"| {METHOD_NAMES[m]} | {pct_iv(ho, m, 'cluster_bootstrap')} | {pct_iv(ho, m, 'wilson')} | "
                     f"{_spread(ho['per_seed_spread'][m])}; seeds: {seeds} | {pct(ps.get('mean'))} / "
                     f"{pct(ps.get('p10'))} / {pct(ps.get('min'))} | {diff} |")
    lines += ["", "The cluster bootstrap resamples whole scenarios (detections of one scenario share its traffic, "
              "camera and calibration, so they are not independent); the Wilson interval treats every detection "
              "as independent and is therefore narrower. The per-seed column is the spread a single run of "
              f"{ho['scenarios'] // max(ho['seeds'], 1)} scenarios would show.", ""]
    return lines


def seed_statement(r: dict, names: dict) -> str:
    """The per-scene-seed spread of the shipped-type run: all scenes and mixed_cars_trucks, each method."""
    ps = r.get("per_seed")
    if not ps:
        return ""
    mix = ps["by_scene_type"].get("mixed_cars_trucks", {}).get("spread", {})
    parts = [f"{names[m]} {_spread(ps['spread'][m])} over all scene types, {_spread(mix.get(m))} on "
             "mixed_cars_trucks" for m in names]
    return (f"**Per scene seed** ({ps['seeds']} scene seeds of {r['scenes'] // max(ps['seeds'], 1)} scenes, each "
            "with its own calibration; mean +- sd, min and max of the seeds' accuracies): " + "; ".join(parts) + ".")


def splits_statement(r: dict) -> str:
    """Which scenes tuned what and which were reported: disjoint, and checked."""
    sp = r.get("splits")
    if not sp:
        return ""
    return (f"**Tuning and reported scenes are disjoint.** The extension above was selected on "
            f"{sp['calibration']['scenes']} scenes of stream {sp['calibration']['stream']}; the reported "
            f"{sp['reported']['scenes']} scenes are stream {sp['reported']['stream']} (each stream seeds its own "
            f"traffic episodes; scenes with identical traffic in both: {sp['shared_scenes']}, checked). The HOG "
            f"detector's training, validation (its threshold, its extension parameters) and reported episodes "
            f"follow one another in stream {sp['hog']['stream']}. The held-out split below has its own tuning "
            "split.")


def truth_statement(r: dict) -> str:
    """Where ground truth enters the experiment, and where it does not."""
    return ("**Where truth enters.** The truth detector's boxes are the true boxes with 1 px noise (its misses and "
            "false alarms as configured); the HOG detector is trained, its threshold and box regression fitted, on "
            "labelled rendered frames of its own training episodes. The size-law constant is calibrated on a car "
            "at known ranges (Figs. 27-28), the ground-plane cue reads the camera's known height and pitch (a rig "
            "calibration). The extension's parameters, its RCS prior and the held-out run's gates are selected "
            "with the labels (which return is whose) of calibration / validation / tuning scenes only. On the "
            "reported scenes no method sees truth: the labels only score it.")


def reproduce_statement(r: dict) -> str:
    """The committed commands behind the selected and trained parameters the report and the CLI rely on."""
    return ("**Commands behind the choices.** The extension's parameters that `depthfusion associate` uses "
            f"(`GP_REFERENCE`) are re-derived, and compared with the shipped ones, by `{REFERENCE_COMMAND}` (it "
            "also prints the held-out run's tuning-split selections); this run selects its own as described "
            f"above. The shipped HOG detector is the one `{HOG_COMMAND}` trains (the HOG paragraph says whether "
            f"this run's is identical). The held-out table is `{HELDOUT_COMMAND}` (part of the default run).")


def heldout_summary(ho: dict) -> list[str]:
    """Console lines of the held-out block."""
    out = [f"held-out randomised scenes ({ho['scenarios']} scenarios in {ho['seeds']} seeds, "
           f"{ho['detected_vehicles']} detected vehicles; 95 % interval):"]
    for m in HELDOUT_METHODS:
        out.append(f"  {METHOD_NAMES[m]:58s} {pct_iv(ho, m)}  per seed {_spread(ho['per_seed_spread'][m])}")
    return out


def select_only_summary(r: dict) -> str:
    """The ``--select-only`` text (console and report)."""
    e = r["extension"]
    lines = [f"radar-vision --select-only ({r['command']}):",
             f"  extension selected on {r['calibration_scenes']} calibration scenes ({r['calibration_vehicles']} "
             f"vehicles, calibration accuracy {pct(r.get('calibration_accuracy'))}): "
             + ", ".join(f"{k}={e[k]}" for k in GP_KEYS),
             f"  GP_REFERENCE (used by 'depthfusion associate'): "
             + ", ".join(f"{k}={r['gp_reference'][k]}" for k in GP_KEYS),
             f"  matches GP_REFERENCE: {'yes' if r['matches_gp_reference'] else 'NO'}"]
    t = r.get("heldout_tuning")
    if t:
        lines.append(f"  held-out run, tuning split ({t['tuning_scenarios']} scenarios, {t['tuning_vehicles']} "
                     "vehicles): extension " + ", ".join(f"{k}={t['extension'][k]}" for k in GP_KEYS)
                     + "; gates " + ", ".join(f"{m}={_gate_m2(g)}" for m, g in t["gates"].items()))
    return "\n".join(lines)

