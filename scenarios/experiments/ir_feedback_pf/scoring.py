"""``ir-feedback-pf``'s tracks and errors: the synthetic line runs, the simulated array walks, one filter on each.

(a) The dissertation's synthetic set-up
(:func:`sim.synthetic.line_run.synthetic_line_run`). (b) Walks on the
simulated 10-sensor array (:func:`sim.indoor.walks.simulate_walk_set`): the
section 2.4 peak classifier is chosen and trained on the first half of the
walks (:func:`algorithms.detection.ir_peaks.select_and_fit`, the default
:class:`~algorithms.detection.ir_peaks.PeakPipeline`; the only place the
walks' peak labels are read), the trackers run on the SVM-accepted peaks of
the other half.

Where truth enters: the training half's peak labels (to train the SVM) and,
for scoring only, the true positions. Both trackers start from
:func:`algorithms.tracking.ir_array.initial_pair` on the observations alone
(every synthetic observation, the SVM-accepted array peaks): the synthetic
runs' noise flags and the tracked walks' labels are never read. Error: the
mean Euclidean distance between the posterior mean and the true position at
every observation after initialisation, per run (m). For (b) the true
position is the body's centre; an observation is (the peak's sensor's lateral
position, the peak's range + :data:`~.config.BODY_RADIUS_M`), the near surface
mapped to the centre.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from algorithms.detection.ir_peaks import PeakPipeline, select_and_fit
from algorithms.tracking.ir_array import IRArrayParams, initial_pair, make_tracker
from scenarios import load_rig
from scenarios.experiments.ir_feedback_pf.config import BODY_RADIUS_M
from sim.indoor import walks
from sim.synthetic.line_run import LineRunConfig, synthetic_line_run

MODELS = {"fixed": 0, "feedback": 1}
"""A filter's random stream is keyed by its model, its parameter's value, the run and the filter seed."""


def _bar(total, progress, desc):
    from tqdm import tqdm

    return tqdm(total=total, disable=not progress, desc=desc, leave=False)


def _value_stream(v: float) -> int:
    """A filter's random stream is keyed by its parameter's value (not its place in a grid), so a filter
    gives the same answer whichever other values are swept beside it."""
    return int(round(float(v) * 1_000_000))


def run_filter(track, k: int, kind: str, value: float, params: IRArrayParams, seed: int, tag: int,
               filter_seed: int = 0) -> np.ndarray:
    """One filter on track ``k`` = ``(t, obs, truth, (i, j))``: its ``(K, 4)`` estimates (NaN before ``j``).

    ``kind`` ``"feedback"`` (``value`` = controller coefficient, 1/s) or ``"fixed"`` (``value`` = velocity
    noise, m/s); ``tag`` keeps the data sets' streams apart, ``filter_seed`` repeats a filter."""
    t, obs, _, init = track
    if kind == "fixed":
        p, coeff = dataclasses.replace(params, velocity_std_mps=float(value)), None
    else:
        p, coeff = params, float(value)
    rng = np.random.default_rng([seed, tag, k, MODELS[kind], _value_stream(value), filter_seed])
    return make_tracker(kind, p, coeff=coeff, rng=rng).run(t, obs, init=init)


def errors(est: np.ndarray, track) -> np.ndarray:
    """Per-observation position error (m) after initialisation (observations ``j + 1 ...``)."""
    truth, start = track[2], track[3][1] + 1
    return np.hypot(est[start:, 0] - truth[start:, 0], est[start:, 2] - truth[start:, 1])


def run_errors(tracks, kind: str, value: float, params: IRArrayParams, seed: int, tag: int,
               filter_seed: int = 0, bar=None) -> np.ndarray:
    """``(R,)`` each run's mean position error (m) under one filter."""
    out = np.empty(len(tracks))
    for k, tr in enumerate(tracks):
        out[k] = errors(run_filter(tr, k, kind, value, params, seed, tag, filter_seed), tr).mean()
        if bar is not None:
            bar.update()
    return out


def synthetic_tracks(n_runs: int, seed: int, cfg: LineRunConfig):
    """``n_runs`` synthetic line runs as tracks ``(t, obs, truth, init)``; ``init`` from the observations
    alone (:func:`initial_pair`), the runs' noise flags are not read. A run without a plausible pair
    (none in practice) is dropped."""
    rng = np.random.default_rng([seed, 24])
    tracks = []
    for _ in range(n_runs):
        r = synthetic_line_run(rng, cfg)
        init = initial_pair(r.t, r.obs)
        if init is not None and init[1] < len(r.t) - 1:
            tracks.append((r.t, r.obs, r.truth, init))
    return tracks


def array_tracks(n_walks: int, seed: int, source: str, progress=False):
    """Tracks from the simulated array walks: the SVM-accepted peaks of the test half, in time order.

    Returns ``(tracks, skipped, source)``; a walk is skipped when its accepted peaks give no
    initialisation pair with at least two observations after it."""
    rig = load_rig("sec2_4")
    lat = walks.lateral_positions(rig)
    runs = walks.simulate_walk_set(n_walks, rig, seed, source, progress)
    pipeline = PeakPipeline()
    extractor = pipeline.make_extractor()
    peaks = [extractor.extract(r.t, r.sensor, r.range_m, lat) for r in runs]
    n_train = max(1, n_walks // 2)
    labels = [walks.label_peaks(pk, r, lat) for pk, r in zip(peaks[:n_train], runs[:n_train])]
    clf, _, _ = select_and_fit(list(zip(peaks[:n_train], labels)), pipeline)
    tracks, skipped = [], 0
    for k in range(n_train, len(runs)):
        pk = peaks[k].select(np.flatnonzero(clf.predict_peaks(peaks[k]) == 1))
        pk = pk.select(np.argsort(pk.t, kind="stable"))
        obs = pk.points() + np.array([0.0, BODY_RADIUS_M])
        init = initial_pair(pk.t, obs, pk.sensor)
        if init is None or init[1] >= len(pk) - 2:
            skipped += 1
            continue
        tracks.append((pk.t, obs, walks.centre_at(runs[k], pk.t), init))
    return tracks, skipped, runs[0].source if runs else "none"
