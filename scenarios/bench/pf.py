"""Benchmarks of the particle-filter core: against a minimal numpy filter, and batched against sequential.

Both run the same problem: a 2-D constant-velocity target (``[x, vx, y, vy]``, m and m/s) observed in x and
y with 5 cm noise at 10 Hz, 500 particles, systematic resampling every step -- the problem of
``numpy_pf_ceiling.py`` among the project's peer programs. The minimal filter below is that program's loop
(CV model, Gaussian position likelihood, systematic resampling) with no abstraction at all: the ceiling a
core with motion models, likelihoods and resamplers as parts is compared with, in the same run.
"""

from __future__ import annotations

import time

import numpy as np

from algorithms.filters.batch import BatchParticleFilter
from algorithms.filters.likelihoods import GaussianPositionLikelihood
from algorithms.filters.motion import ConstantVelocity
from algorithms.filters.particle_filter import ParticleFilter

N_PARTICLES = 500
DT_S = 0.1
VELOCITY_NOISE_MPS = 0.05
"""Per-step velocity noise of the target model (m/s); the core's CV model gets it as an acceleration."""
MEASUREMENT_STD_M = 0.05
TARGET_CORE_RATIO = 1.5
TARGET_BATCH_SPEEDUP = 10.0
N_FILTERS = 30


def _problem(n_steps: int, n_runs: int = 1, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(n_runs, n_steps, 4)`` truths and ``(n_runs, n_steps, 2)`` measurements (m)."""
    rng = np.random.default_rng(seed)
    f = np.array([[1, DT_S, 0, 0], [0, 1, 0, 0], [0, 0, 1, DT_S], [0, 0, 0, 1]])
    start = np.column_stack([rng.normal(0, 1, n_runs), 0.5 + rng.normal(0, 0.2, n_runs),
                             2.0 + rng.normal(0, 1, n_runs), rng.normal(0, 0.2, n_runs)])
    truth = np.empty((n_runs, n_steps, 4))
    x = start
    for k in range(n_steps):
        x = x @ f.T
        truth[:, k] = x
    z = truth[..., [0, 2]] + rng.normal(0, MEASUREMENT_STD_M, (n_runs, n_steps, 2))
    return truth, z


def minimal_numpy_filter(truth: np.ndarray, z: np.ndarray, seed: int = 1) -> tuple[float, np.ndarray]:
    """The peer program's filter on one run: ``(seconds, (n_steps, 4) estimates)``."""
    rng = np.random.default_rng(seed)
    n, q, r = N_PARTICLES, VELOCITY_NOISE_MPS, MEASUREMENT_STD_M
    f = np.array([[1, DT_S, 0, 0], [0, 1, 0, 0], [0, 0, 1, DT_S], [0, 0, 0, 1]])
    x = rng.normal(truth[0], 0.1, (n, 4))
    logw = np.full(n, -np.log(n))
    est = np.empty((len(z), 4))
    start = time.perf_counter()
    for k in range(len(z)):
        x = x @ f.T
        x[:, 1] += rng.normal(0, q, n)
        x[:, 3] += rng.normal(0, q, n)
        d2 = (x[:, 0] - z[k, 0]) ** 2 + (x[:, 2] - z[k, 1]) ** 2
        logw = logw - 0.5 * d2 / r ** 2
        logw -= logw.max()
        w = np.exp(logw)
        w /= w.sum()
        est[k] = w @ x
        c = np.cumsum(w)
        c[-1] = 1.0
        x = x[np.searchsorted(c, (rng.random() + np.arange(n)) / n)]
        logw = np.full(n, -np.log(n))
    return time.perf_counter() - start, est


def _core(seed: int = 1) -> ParticleFilter:
    return ParticleFilter(ConstantVelocity(VELOCITY_NOISE_MPS / DT_S),
                          GaussianPositionLikelihood((0, 2), MEASUREMENT_STD_M), n_particles=N_PARTICLES,
                          resampler="systematic", ess_threshold=1.0, rng=np.random.default_rng(seed))


def core_filter(truth: np.ndarray, z: np.ndarray, seed: int = 1) -> tuple[float, np.ndarray]:
    """The project's core on one run: ``(seconds, (n_steps, 4) estimates)``."""
    pf = _core(seed).initialize_gaussian(truth[0], 0.1)
    est = np.empty((len(z), 4))
    start = time.perf_counter()
    for k in range(len(z)):
        est[k] = pf.step(z[k], DT_S)
    return time.perf_counter() - start, est


def batched_filter(truth: np.ndarray, z: np.ndarray, seed: int = 1) -> tuple[float, np.ndarray]:
    """``B`` runs as one :class:`BatchParticleFilter`: ``(seconds, (B, n_steps, 4) estimates)``."""
    b, n_steps = z.shape[:2]
    pf = BatchParticleFilter(ConstantVelocity(VELOCITY_NOISE_MPS / DT_S),
                             GaussianPositionLikelihood((0, 2), MEASUREMENT_STD_M), n_filters=b,
                             n_particles=N_PARTICLES, resampler="systematic", ess_threshold=1.0,
                             rng=np.random.default_rng(seed)).initialize_gaussian(truth[:, 0], 0.1)
    est = np.empty((b, n_steps, 4))
    start = time.perf_counter()
    for k in range(n_steps):
        est[:, k] = pf.step(z[:, k], DT_S)
    return time.perf_counter() - start, est


def _draws_only(n_steps: int, n_filters: int, seed: int = 1) -> float:
    """Seconds to draw the batched filter's motion noise alone: ``(B, N, 2)`` standard normals a step."""
    rng, buf = np.random.default_rng(seed), np.empty((n_filters, N_PARTICLES, 2))
    start = time.perf_counter()
    for _ in range(n_steps):
        rng.standard_normal(out=buf)
    return time.perf_counter() - start


def _error(truth: np.ndarray, est: np.ndarray) -> float:
    return float(np.mean(np.hypot(est[..., 0] - truth[..., 0], est[..., 2] - truth[..., 2])))


def pf_core_vs_numpy(n_steps: int = 2000, repeats: int = 3) -> dict:
    """Steps/s of the core over the minimal numpy filter's on the same problem, alternated ``repeats``
    times in this run (best of each), with both filters' mean position errors (m) as a sanity check."""
    truth, z = _problem(n_steps)
    t_min = t_core = t_draws = np.inf
    for _ in range(repeats):
        t, est_min = minimal_numpy_filter(truth[0], z[0])
        t_min = min(t_min, t)
        t, est_core = core_filter(truth[0], z[0])
        t_core = min(t_core, t)
        t_draws = min(t_draws, _draws_only(n_steps, 1))
    ratio = t_min / t_core
    return {"value": ratio, "unit": "x", "target": f">= {TARGET_CORE_RATIO:g}",
            "meets_target": bool(ratio >= TARGET_CORE_RATIO), "ratio": ratio,
            "core_steps_per_s": n_steps / t_core, "numpy_steps_per_s": n_steps / t_min,
            "core_error_m": _error(truth[0], est_core), "numpy_error_m": _error(truth[0], est_min),
            "draws_share_of_core": t_draws / t_core,
            "note": f"{N_PARTICLES} particles, systematic resampling every step; ratio = core steps/s over "
                    "the minimal numpy filter's, same run; draws_share_of_core = the share of the core's "
                    "time its Gaussian motion noise alone takes (both filters draw the same number)"}


def pf_batched_speedup(n_steps: int = 300, n_filters: int = N_FILTERS, repeats: int = 2) -> dict:
    """Wall time of ``n_filters`` sequential core filters over one :class:`BatchParticleFilter` of them,
    on ``n_filters`` different runs of the problem (best of ``repeats``), with both mean errors (m)."""
    truth, z = _problem(n_steps, n_filters)
    t_seq = t_batch = t_draws = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        seq = np.stack([core_filter(truth[i], z[i], seed=1 + i)[1] for i in range(n_filters)])
        t_seq = min(t_seq, time.perf_counter() - start)
        t, est = batched_filter(truth, z)
        t_batch = min(t_batch, t)
        t_draws = min(t_draws, _draws_only(n_steps, n_filters))
    speedup = t_seq / t_batch
    return {"value": speedup, "unit": "x", "target": f">= {TARGET_BATCH_SPEEDUP:g}",
            "meets_target": bool(speedup >= TARGET_BATCH_SPEEDUP), "ratio": speedup,
            "batched_filter_steps_per_s": n_filters * n_steps / t_batch,
            "sequential_filter_steps_per_s": n_filters * n_steps / t_seq,
            "batched_error_m": _error(truth, est), "sequential_error_m": _error(truth, seq),
            "draws_share_of_batched": t_draws / t_batch, "speedup_bound_from_draws": t_seq / t_draws,
            "note": f"B = {n_filters} filters of {N_PARTICLES} particles, {n_steps} steps; ratio = sequential "
                    "wall time over batched, same run; speedup_bound_from_draws = sequential wall time over "
                    "that of the batch's Gaussian draws alone (one per particle and axis, which batching "
                    "cannot share)"}


BENCHMARKS = {"pf_core_vs_numpy": pf_core_vs_numpy, "pf_batched_speedup": pf_batched_speedup}
