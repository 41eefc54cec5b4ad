"""The report's discussion: what the measured figures say, one string per bullet (text only).

Each function reads the run's metrics (the JSON) and words what they show: why Eq. 29 falls short where it
does, what the ground-plane extension changes, what the cost families, the learned RCS prior, the Swerling-1
checks and the HOG pipeline's box regression add.
"""

from __future__ import annotations

import numpy as np

from scenarios.experiments.radar_vision.config import EXTENSION, TARGET_ACCURACY
from scenarios.experiments.radar_vision.labels import gate, metres, pct, variant_bests, cost_name, cue_name, rank_name


def comment(r: dict) -> list[str]:
    by = r["by_scene_type"]
    parts = []
    m = by.get("mixed_cars_trucks")
    if m and m["accuracy"]["rank_constrained"] is not None:
        a, b = m["accuracy"]["rank_constrained"], m["accuracy"]["hungarian"]
        verdict = "meets" if a >= TARGET_ACCURACY else "misses"
        parts.append(f"On mixed traffic the rank constraint is what makes the association work: {pct(a)} against "
                     f"{pct(b)} for plain Hungarian, whose size-only depth puts a distant truck or bus nearer than the "
                     f"car in front of it (staged pairs: {pct(m['staged_accuracy']['rank_constrained'])} vs "
                     f"{pct(m['staged_accuracy']['hungarian'])}). Eq. 29 as written {verdict} the 98 % target.")
    err = r.get("rank_constrained_errors")
    if err and sum(err.values()):
        n = sum(err.values())
        parts.append(
            f"Of the {n} wrong rank-constrained associations over all scenes, {err['vehicle_gave_no_return']} are "
            f"detections whose vehicle gave no return (radar_miss: the min(n, m) rule of Eq. 29 must still pair "
            f"every return, so the silent vehicle's detection takes a neighbour's range), "
            f"{err['box_order_contradicts_ranges']} come from scenes where the box-bottom order contradicts the "
            f"true range order (a bottom edge measures depth, not range: vehicles in other lanes at nearly the "
            f"same depth, 1 px box noise at 50+ m), {err['undetected_return_nearer']} from a return of an "
            f"undetected vehicle (beside the ego, half out of the image) nearer than every detection, which the "
            f"nearest detection -- often a truck whose size says it is nearer still -- takes, and "
            f"{err['other']} others (size estimates far off: trucks, buses, partly hidden vehicles, so a spare "
            f"return fits better). Eq. 29 discards spare returns for free, so any return nearer to a detection's "
            f"size estimate than its own, and in rank order, wins.")
    parts += extension_comment(r)
    s = by.get("same_size_cars")
    if s and s["accuracy"]["rank_constrained"] is not None:
        parts.append(f"With cars of one size Eq. 29 and Hungarian nearly agree ({pct(s['accuracy']['rank_constrained'])}"
                     f" vs {pct(s['accuracy']['hungarian'])}), as the dissertation found on Fig. 30(a).")
    o = by.get("occluded_vehicle")
    if o and o["false_return_rejection"]["rank_constrained"] is not None:
        parts.append(f"In occluded_vehicle scenes the returns that belong to no detected vehicle (the hidden car "
                     f"and others) are discarded {pct(o['false_return_rejection']['rank_constrained'])} of the time "
                     f"by Eq. 29 ({pct(o['false_return_rejection'].get(EXTENSION))} by the ground-plane extension); "
                     "the dissertation's single Fig. 30(b) case was right.")
    h = r.get("hog")
    if h and h["accuracy"]["rank_constrained"] is not None:
        v = h["vision"]
        parts.append(f"With the HOG detector (precision {pct(v['precision'])}, recall {pct(v['recall'])}) the "
                     f"association accuracy is {pct(h['accuracy']['rank_constrained'])} (Hungarian "
                     f"{pct(h['accuracy']['hungarian'])}, ground-plane extension "
                     f"{pct(h['accuracy'].get(EXTENSION))}): missed vehicles leave spare returns, false detections take "
                     "returns, and HOG boxes misstate sizes and bottoms."
                     + (f" Without the box regression (the same detections' square windows) it is "
                        f"{pct(h['unrefined_windows']['accuracy']['rank_constrained'])} / "
                        f"{pct(h['unrefined_windows']['accuracy']['hungarian'])} / "
                        f"{pct(h['unrefined_windows']['accuracy'].get(EXTENSION))}"
                        + regression_effect(h) if h.get("unrefined_windows") else "")
                     + " That is the honest figure for the complete pipeline on these synthetic images; the "
                     "dissertation reports no detector statistics.")
    parts.append("The scenes are synthetic (box-shaped vehicles, a flat straight road, a noise-only radar with "
                 "class-mean RCS (Swerling 0 unless stated) and no multipath; vehicles ahead are placed at least 3 m apart in distance), so the "
                 "figures describe the method under controlled conditions, not real roads.")
    return parts


def regression_effect(h: dict) -> str:
    """What the box regression changed for Eq. 29 and for the extension, from the measured accuracies."""
    ref, win = h["accuracy"], h["unrefined_windows"]["accuracy"]

    def verb(m):
        a, b = ref.get(m), win.get(m)
        if a is None or b is None:
            return "n/a"
        return "helps" if a > b + 0.005 else "hurts" if a < b - 0.005 else "does not change"

    return (f": the regression {verb(EXTENSION)} the ground-plane extension (it reads depth off the box bottom) "
            f"and {verb('rank_constrained')} Eq. 29 (size law on box area).")


def cost_family_comment(ext: dict) -> str:
    """Best calibration accuracy per cost family (log/metric, range-normalized, + amplitude cue) and what the
    selected one means, for the text."""
    grid = [g for g in ext.get("grid", []) if g.get("accuracy") is not None]
    if not grid:
        return ""

    def best(pred):
        a = [g["accuracy"] for g in grid if pred(g)]
        return pct(max(a)) if a else "n/a"

    out = (" Cost families on the calibration scenes (best over cue, rank order, sigma and gate): log-ratio or metric "
           f"cost {best(lambda g: g['cost'] in ('log', 'squared'))}; range-normalized cost (residual over its "
           "expected st. dev. sigma(z) = sigma_px z^2 / (f h) + sigma_0, f h from the intrinsics and the camera "
           f"height, gate in sigmas) {best(lambda g: g['cost'] == 'normalized' and not g.get('amp_weight'))}; "
           "range-normalized plus the amplitude cue (apparent RCS amplitude^2 R^4 by the radar equation against the "
           "RCS expected of the box's physical height at that range, a log-RCS residual with a weight) "
           f"{best(lambda g: bool(g.get('amp_weight')))}.")
    prior = ext.get("rcs_prior")
    if ext.get("amp_weight") and prior:
        out += (f" The amplitude cue's height-to-RCS relation is learned, not given: isotonic regression of the "
                f"apparent RCS on the physical height over the calibration scenes' {prior['n_samples']} labelled "
                f"returns ({rcs_prior_summary(prior)}; residual st. dev. {prior['sigma_db']:.1f} dB). It is "
                "informative because the simulated radar gives each class one mean RCS without fluctuation "
                "(Swerling 0, as the issue's radar model states: car 10 m^2, truck 100 m^2), so a return's "
                "apparent RCS tells a car from a truck almost exactly; real rear-view RCS varies by about +-10 dB "
                "with aspect, which the Swerling-1 check below imitates.")
    return out


def rcs_prior_summary(prior: dict) -> str:
    """The learned prior at van and truck heights relative to car height (dB), for the text."""
    h, d = np.asarray(prior["heights_m"], dtype=float), np.asarray(prior["rcs_db"], dtype=float)
    car, van, truck = (float(np.interp(x, h, d)) for x in (1.5, 2.0, 3.5))
    return (f"against a 1.5 m tall vehicle, a 2.0 m one {van - car:+.1f} dB and a 3.5 m one {truck - car:+.1f} dB; "
            "the simulator's class table, never read by the method: van +3.0 dB, truck +10.0 dB")


def fluctuation_comment(r: dict) -> list[str]:
    out = []
    for key in ("fluctuation_check", "fluctuation_check_integrated"):
        fc = r.get(key)
        if not fc:
            continue
        b = fc["best_calibration_accuracy"]
        e = fc["extension"]
        mix = fc["by_scene_type"].get("mixed_cars_trucks", {})
        k = fc.get("radar_scans", 1)
        head = (f" Robustness check with fluctuating returns (Swerling 1, Rayleigh amplitude per scan; {fc['scenes']} "
                "scenes, the extension and its RCS prior re-learned on fluctuating calibration scenes)"
                if k <= 1 else
                f" The same check with each return's power integrated over {k} consecutive scans "
                f"({(k - 1) * 50} ms at 20 Hz, returns followed in range from scan to scan; the vehicles move between "
                "scans; Swerling 1 makes every scan's fluctuation independent, so a slowly decorrelating real echo "
                "would gain less)")
        out.append(head.strip() + f": best calibration accuracy log/metric {pct(b['log_or_squared'])}, range-normalized "
                f"{pct(b['normalized'])}, with the amplitude cue {pct(b['normalized_with_amplitude'])}"
                + (f" (the learned prior's residual st. dev. {e['rcs_prior']['sigma_db']:.1f} dB)"
                   if e.get("rcs_prior") else "")
                + f"; selected {cost_name(e)}, gate {gate(e)}; mixed_cars_trucks Eq. 29 "
                f"{pct(mix.get('rank_constrained'))}, Hungarian {pct(mix.get('hungarian'))}, extension "
                f"{pct(mix.get(EXTENSION))}; all scenes extension {pct(fc['accuracy'].get(EXTENSION))}"
                + ((" -- the 98 % target is " + ("met" if mix[EXTENSION] >= TARGET_ACCURACY else "not met")
                    + " by our extension (point estimate; the interval is in the targets above).")
                   if mix.get(EXTENSION) is not None else "."))
    return out


def extension_comment(r: dict) -> list[str]:
    """Why Eq. 29 alone falls short, what the ground-plane extension changes, and who meets the target: one
    string per point (a bullet of the report)."""
    by = r["by_scene_type"]

    def acc(st, m):
        return by.get(st, {}).get("accuracy", {}).get(m)

    out = ["Why Eq. 29 alone falls short: its only depth cue is box size, and a truck or bus is calibrated as if it "
           "were an average car, so a distant truck looks near (and a car seen obliquely in another lane too); the "
           "rank order repairs the order of the pairs but not the depths, so a spare return that happens to sit "
           "nearer a wrong size estimate wins. And Eq. 29 must make min(n, m) pairs: when a visible vehicle gives no "
           "return (radar_miss) some detection is forced onto another vehicle's or a hidden vehicle's return, and "
           "the errors cascade along the rank order."]
    e_mix, e_miss = acc("mixed_cars_trucks", EXTENSION), acc("radar_miss", EXTENSION)
    if e_mix is None:
        return out
    ext = r.get("extension") or {}
    out.append(f"The ground-plane extension (ours) removes the size bias -- a box bottom on a flat road gives depth "
            f"whatever the vehicle's size -- and its gate ({gate(ext) if ext else 'selected separately'}) lets a "
            f"detection stay unassigned: mixed_cars_trucks {pct(acc('mixed_cars_trucks', 'rank_constrained'))} -> "
            f"{pct(e_mix)}, occluded_vehicle {pct(acc('occluded_vehicle', 'rank_constrained'))} -> "
            f"{pct(acc('occluded_vehicle', EXTENSION))}, radar_miss {pct(acc('radar_miss', 'rank_constrained'))} -> "
            f"{pct(e_miss)}, same_size_cars {pct(acc('same_size_cars', 'rank_constrained'))} -> "
            f"{pct(acc('same_size_cars', EXTENSION))}.")
    out += [x.strip() for x in (cost_family_comment(ext), *fluctuation_comment(r)) if x]
    diag = r.get("extension_diagnostics") or {}
    bands = diag.get("cue_error_by_range") or {}
    near, mid, far = (bands.get(k, {}) for k in ("below_20m", "20_to_40m", "40m_and_beyond"))
    if ext:
        best = variant_bests(ext)
        out.append(f"Selected variant: {cue_name(ext)}, rank order {rank_name(ext)}"
                   + (f" (best calibration accuracy per variant over its costs and gates: {best}; a tie keeps the "
                      "a-priori variant)." if best else "."))
    if far.get("vehicles"):
        def err(b, c, key="median_abs_error_m"):
            return metres(b.get(c, {}).get(key))

        out.append("Predicted radar range (nearest point of the box-bottom road segment, horizontal) against the "
                "a-priori cue, the bottom-centre road point, median |cue - true radar range| below 20 m / 20-40 m / "
                f">= 40 m: {err(near, 'range')} / {err(mid, 'range')} / {err(far, 'range')} against "
                f"{err(near, 'depth')} / {err(mid, 'depth')} / {err(far, 'depth')} (the two cues differ by a median "
                f"{metres(near.get('median_abs_cue_difference_m'))} below 20 m, "
                f"{metres(far.get('median_abs_cue_difference_m'))} beyond 40 m). So the geometry was not what limits "
                f"the extension: box-bottom noise is (90th percentile of the range cue's error at >= 40 m: "
                f"{err(far, 'range', 'p90_abs_error_m')}), as one pixel of box bottom is z^2 / (f h) metres -- "
                "several metres at 50-75 m -- while vehicles ahead are only >= 3 m apart in range; of its "
                f"{diag['wrong_with_return']} wrong associations of vehicles that did return, "
                f"{diag['wrong_at_40m_and_beyond']} are at 40 m or beyond (median true range "
                f"{metres(diag.get('wrong_median_range_m'))}).")
        ek = diag.get("errors") or {}
        if sum(ek.values()):
            out.append(f"Its {sum(ek.values())} wrong associations by kind: took the return of a vehicle no detection "
                    f"belongs to (hidden, too small to detect, out of the image) {ek['took_undetected_vehicles_return']}, "
                    f"another detected vehicle's {ek['took_another_detected_vehicles_return']}, a return of nobody "
                    f"{ek['took_unowned_return']}; left unassigned although its vehicle returned "
                    f"{ek['left_unassigned_despite_own_return']}; a silent vehicle's detection took a return "
                    f"{ek['silent_vehicle_took_a_return']}.")
    meets = [name for name, m in (("Eq. 29 (rank-constrained)", "rank_constrained"), ("Hungarian", "hungarian"),
                                  ("the ground-plane extension", EXTENSION))
             if acc("mixed_cars_trucks", m) is not None and acc("mixed_cars_trucks", m) >= TARGET_ACCURACY]
    if "the ground-plane extension" in meets and ext.get("amp_weight"):
        def mixed(key):
            return (r.get(key) or {}).get("by_scene_type", {}).get("mixed_cars_trucks", {}).get(EXTENSION)

        fc, fi = mixed("fluctuation_check"), mixed("fluctuation_check_integrated")
        k = (r.get("fluctuation_check_integrated") or {}).get("radar_scans")
        out.append("The 98 % is reached with the amplitude cue (its prior learned on the calibration scenes; "
                   "without it the best calibration accuracy is the range-normalized cost's, above), which is this "
                   "clean only with the issue's non-fluctuating class-mean RCS"
                + (f"; with Swerling-1 returns the extension reaches {pct(fc)} from one scan" if fc is not None
                   else "")
                + (f" and {pct(fi)} with {k} scans integrated (checks above)." if fi is not None else "."))
    return out
