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
from algorithms.tracking.ir_array_batch import run_trackers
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


BATCH_FILTERS = 300
"""Filters stepped as one batch (:func:`batch_errors`); ~2.4 MB of particles per 100 at 500 particles."""


def _rng(seed: int, tag: int, k: int, kind: str, value: float, filter_seed: int) -> np.random.Generator:
    return np.random.default_rng([seed, tag, k, MODELS[kind], _value_stream(value), filter_seed])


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
    return make_tracker(kind, p, coeff=coeff, rng=_rng(seed, tag, k, kind, value, filter_seed)).run(t, obs, init=init)


def errors(est: np.ndarray, track) -> np.ndarray:
    """Per-observation position error (m) after initialisation (observations ``j + 1 ...``)."""
    truth, start = track[2], track[3][1] + 1
    return np.hypot(est[start:, 0] - truth[start:, 0], est[start:, 2] - truth[start:, 1])


def batch_errors(tracks, kind: str, jobs, params: IRArrayParams, seed: int, tag: int, bar=None) -> np.ndarray:
    """``(J, R)`` each run's mean position error (m) under each job of ``jobs`` = ``[(value, filter_seed),
    ...]``: the figures of :func:`run_filter` job by job and run by run (each filter keeps its own random
    stream), but all ``J x R`` filters stepped together in batches of :data:`BATCH_FILTERS`
    (:func:`algorithms.tracking.ir_array_batch.run_trackers`, bit-identical to the lone filters)."""
    pairs = [(j, k) for j in range(len(jobs)) for k in range(len(tracks))]
    out = np.empty((len(jobs), len(tracks)))
    for lo in range(0, len(pairs), BATCH_FILTERS):
        chunk = pairs[lo:lo + BATCH_FILTERS]
        values = [float(jobs[j][0]) for j, _ in chunk]
        streams = [(tracks[k][0], tracks[k][1], tracks[k][3]) for _, k in chunk]
        rngs = [_rng(seed, tag, k, kind, jobs[j][0], jobs[j][1]) for j, k in chunk]
        for (j, k), est in zip(chunk, run_trackers(kind, params, values, streams, rngs)):
            out[j, k] = errors(est, tracks[k]).mean()
        if bar is not None:
            bar.update(len(chunk))
    return out


def run_errors(tracks, kind: str, value: float, params: IRArrayParams, seed: int, tag: int,
               filter_seed: int = 0, bar=None) -> np.ndarray:
    """``(R,)`` each run's mean position error (m) under one filter (one job of :func:`batch_errors`)."""
    return batch_errors(tracks, kind, [(value, filter_seed)], params, seed, tag, bar)[0]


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
