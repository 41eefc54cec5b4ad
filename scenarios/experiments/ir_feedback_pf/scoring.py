"""``ir-feedback-pf``'s tracks and errors: the synthetic line runs, the simulated array walks, both filters on each.

(a) The dissertation's synthetic set-up
(:func:`sim.synthetic.line_run.synthetic_line_run`). (b) Walks on the
simulated 10-sensor array (:func:`sim.indoor.walks.simulate_walk_set`): the
section 2.4 peak classifier is chosen and trained on the first half of the
walks (:func:`algorithms.detection.ir_peaks.select_and_fit`, the default
:class:`~algorithms.detection.ir_peaks.PeakPipeline`), the trackers run on the
SVM-accepted peaks of the other half.

Both trackers are :func:`algorithms.tracking.ir_array.make_tracker`,
initialised at the first true-motion detection with the velocity from the
first two (noise peaks are never used to initialise). Error: the mean
Euclidean distance between the posterior mean and the true position at every
observation after initialisation, averaged over runs (m). For (b) the true
position is the body's centre; an observation is (the peak's sensor's lateral
position, the peak's range + :data:`~.config.BODY_RADIUS_M`), the near surface
mapped to the centre.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from algorithms.detection.ir_peaks import PeakPipeline, select_and_fit
from algorithms.tracking.ir_array import IRArrayParams, make_tracker
from scenarios import load_rig
from scenarios.experiments.ir_feedback_pf.config import (BODY_RADIUS_M, DEFAULT_COEFFICIENT, LOST_M,
                                                         SENSITIVITY_VELOCITY_STD)
from sim.indoor import walks
from sensors.units import FT
from sim.synthetic.line_run import LineRunConfig, synthetic_line_run


def _bar(total, progress, desc):
    from tqdm import tqdm

    return tqdm(total=total, disable=not progress, desc=desc, leave=False)


def _track(kind, coeff, t, obs, init, rng, params: IRArrayParams):
    return make_tracker(kind, params, coeff=coeff, rng=rng).run(t, obs, init=init)


def _errors(est, truth, start):
    return np.hypot(est[start:, 0] - truth[start:, 0], est[start:, 2] - truth[start:, 1])


def _coefficient_stream(c: float) -> int:
    """A filter's random stream is keyed by its coefficient's value (not its place in the list),
    so the 0.6 filter gives the same answer whichever other coefficients are swept beside it."""
    return int(round(c * 1_000_000))


def _run_filters(tracks, coeffs, sens, seed: int, tag: int, params: IRArrayParams, bar):
    """Every filter on every track: ``(per_fixed, per_fb, per_sens, example)`` mean errors (m) per run."""
    per_fixed, per_fb, per_sens = [], {c: [] for c in coeffs}, {s: [] for s in sens}
    example = None
    for k, (t, obs, truth, init) in enumerate(tracks):
        start = init[1] + 1
        fixed = _track("fixed", 0.0, t, obs, init, np.random.default_rng([seed, tag, k, 0]), params)
        per_fixed.append(float(_errors(fixed, truth, start).mean()))
        bar.update()
        fb_default = None
        for c in coeffs:
            est = _track("feedback", c, t, obs, init,
                         np.random.default_rng([seed, tag, k, 1, _coefficient_stream(c)]), params)
            per_fb[c].append(float(_errors(est, truth, start).mean()))
            if c == DEFAULT_COEFFICIENT:
                fb_default = est
            bar.update()
        for si, s in enumerate(sens):
            est = _track("fixed", 0.0, t, obs, init, np.random.default_rng([seed, tag, k, 2, si]),
                         dataclasses.replace(params, velocity_std_mps=s))
            per_sens[s].append(float(_errors(est, truth, start).mean()))
            bar.update()
        if k == 0:
            example = {"t": np.round(t, 4).tolist(), "obs": np.round(obs, 4).tolist(),
                       "truth": np.round(truth, 4).tolist(), "start": int(init[1]),
                       "fixed": np.round(fixed[:, [0, 2]], 4).tolist(),
                       "feedback": np.round(fb_default[:, [0, 2]], 4).tolist()}
    return per_fixed, per_fb, per_sens, example


def evaluate(tracks, coefficients, seed: int, tag: int, params: IRArrayParams, progress=False, desc="tracking",
             sensitivity=False) -> dict:
    """``tracks``: list of ``(t, obs, truth, (i, j))``. Returns the metrics of both filters (m, ft)."""
    coeffs = list(dict.fromkeys([*coefficients, DEFAULT_COEFFICIENT]))
    sens = SENSITIVITY_VELOCITY_STD if sensitivity else ()
    with _bar(len(tracks) * (1 + len(coeffs) + len(sens)), progress, desc) as bar:
        per_fixed, per_fb, per_sens, example = _run_filters(tracks, coeffs, sens, seed, tag, params, bar)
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
        "example": example,
    }
    if sens:
        out["baseline_sensitivity"] = [{"velocity_std_mps": s, "fixed_model_error_m": float(np.mean(v)),
                                        "fixed_model_median_error_m": float(np.median(v))} for s, v in per_sens.items()]
    return out


def synthetic_tracks(n_runs: int, seed: int, cfg: LineRunConfig):
    """``n_runs`` synthetic line runs as tracks ``(t, obs, truth, init)``."""
    rng = np.random.default_rng([seed, 24])
    tracks = []
    for _ in range(n_runs):
        r = synthetic_line_run(rng, cfg)
        tracks.append((r.t, r.obs, r.truth, r.init_indices()))
    return tracks


def _init_pair(pk, lab):
    """``(i, j)``: the first true-motion peak and the next later one on another sensor, or ``None``."""
    true_idx = np.flatnonzero(lab == 1)
    if not len(true_idx):
        return None
    i = int(true_idx[0])
    later = [int(j) for j in true_idx[1:] if pk.t[j] > pk.t[i] and pk.sensor[j] != pk.sensor[i]]
    return (i, later[0]) if later else None


def array_tracks(n_walks: int, seed: int, source: str, progress=False):
    """Tracks from the simulated array walks: the SVM-accepted peaks of the test half, in time order.

    Returns ``(tracks, skipped, source)``; a walk is skipped when it gives no initialisation pair
    with at least two observations after it."""
    rig = load_rig("sec2_4")
    lat = walks.lateral_positions(rig)
    runs = walks.simulate_walk_set(n_walks, rig, seed, source, progress)
    pipeline = PeakPipeline()
    extractor = pipeline.make_extractor()
    peaks = [extractor.extract(r.t, r.sensor, r.range_m, lat) for r in runs]
    labels = [walks.label_peaks(pk, r, lat) for pk, r in zip(peaks, runs)]
    n_train = max(1, n_walks // 2)
    clf, _, _ = select_and_fit(list(zip(peaks, labels))[:n_train], pipeline)
    tracks, skipped = [], 0
    for k in range(n_train, len(runs)):
        keep = np.flatnonzero(clf.predict_peaks(peaks[k]) == 1)
        pk, lab = peaks[k].select(keep), labels[k][keep]
        order = np.argsort(pk.t, kind="stable")
        pk, lab = pk.select(order), lab[order]
        init = _init_pair(pk, lab)
        if init is None or init[1] >= len(pk) - 2:
            skipped += 1
            continue
        obs = pk.points() + np.array([0.0, BODY_RADIUS_M])
        tracks.append((pk.t, obs, walks.centre_at(runs[k], pk.t), init))
    return tracks, skipped, runs[0].source if runs else "none"
