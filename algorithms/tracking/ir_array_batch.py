"""Many section 2.4 trackers at once: :func:`run_trackers` steps B of them as one batched filter.

Each tracker is :func:`algorithms.tracking.ir_array.make_tracker` ``(kind, params, coeff=...)`` run on its
own stream ``(t, observations, init)`` with its own generator, and :func:`run_trackers` returns, bit for
bit, what :meth:`~algorithms.tracking.ir_array.IRArrayTracker.run` returns for each: the batch
(:class:`algorithms.filters.batch.BatchParticleFilter` with one generator per filter) draws each filter's
noise from that filter's generator in the same order and does the core's arithmetic row by row; the
motion models below are :class:`~algorithms.filters.motion.FeedbackVelocityModel` and
:class:`~algorithms.filters.motion.FixedLinearModel` with one velocity, gain or noise per filter and one
time step per filter (the streams are not synchronous). Filters whose streams end leave the batch;
a stream with a non-finite observation runs as a lone tracker (the batch would read it as a missing one).

What a sweep gains: numpy's per-call overhead is paid once per step for all B filters; the Gaussian draws
(one per particle and axis) are not shared and stay. Units: seconds, metres, metres per second.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from algorithms.filters.batch import BatchParticleFilter
from algorithms.filters.likelihoods import RobustPointLikelihood
from algorithms.filters.motion import feedback_corrections
from algorithms.tracking.ir_array import IRArrayParams, make_tracker


class _FeedbackModels:
    """B :class:`~algorithms.filters.motion.FeedbackVelocityModel` s: gains ``coeff`` ``(B,)`` (1/s), one
    position diffusion (m per sqrt(s)); velocities ``(B, 2)`` (m/s)."""

    feedback_on = True

    def __init__(self, coeff, position_std_m: float, tau_s: float = 1.0):
        self.coeff = np.asarray(coeff, dtype=float)
        self.position_std_m, self.tau_s = float(position_std_m), float(tau_s)
        self.v0 = self.velocity = np.zeros((len(self.coeff), 2))

    def start(self, velocity0) -> None:
        self.v0 = np.array(velocity0, dtype=float)
        self.velocity = self.v0.copy()

    def keep(self, rows) -> None:
        self.coeff, self.v0, self.velocity = self.coeff[rows], self.v0[rows], self.velocity[rows]

    def propagate(self, p: np.ndarray, dt: np.ndarray, rngs) -> np.ndarray:
        moving = dt > 0
        shift = self.velocity * dt[:, None]                               # (vx dt, vy dt) per filter
        # column by column, as the lone model: a (.., 2) pair broadcast over rows is numpy's slow case
        if self.position_std_m > 0:
            step = np.zeros(p.shape[:2] + (2,))
            for b in np.flatnonzero(moving):                              # a filter that does not move
                rngs[b].standard_normal(out=step[b])                      # does not draw
            step *= (self.position_std_m * np.sqrt(dt))[:, None, None]
            for axis in (0, 1):
                col = step[..., axis]
                col += shift[:, axis, None]
                p[..., 2 * axis] += col
        else:
            for axis in (0, 1):
                p[..., 2 * axis] += shift[:, axis, None]
        for axis in (0, 1):
            p[..., 2 * axis + 1] = self.velocity[:, axis, None]
        return p

    def feedback(self, observations: np.ndarray, predicted: np.ndarray) -> None:
        """Eqs. 5-7 for every filter (:func:`~algorithms.filters.motion.feedback_corrections`)."""
        self.velocity = self.velocity + feedback_corrections(observations, predicted, self.v0, self.coeff,
                                                             self.tau_s)


class _FixedModels:
    """B :class:`~algorithms.filters.motion.FixedLinearModel` s: velocity noises ``velocity_std_mps``
    ``(B,)`` (m/s), one position diffusion (m per sqrt(s))."""

    feedback_on = False

    def __init__(self, velocity_std_mps, position_std_m: float):
        self.velocity_std_mps = np.asarray(velocity_std_mps, dtype=float)
        self.position_std_m = float(position_std_m)
        self.v0 = np.zeros((len(self.velocity_std_mps), 2))

    def start(self, velocity0) -> None:
        self.v0 = np.array(velocity0, dtype=float)

    def keep(self, rows) -> None:
        self.velocity_std_mps, self.v0 = self.velocity_std_mps[rows], self.v0[rows]

    def propagate(self, p: np.ndarray, dt: np.ndarray, rngs) -> np.ndarray:
        noise = np.empty(p.shape[:2] + (4,))
        for g, row in zip(rngs, noise):                                   # drawn even when dt = 0, as
            g.standard_normal(out=row)                                    # the lone model does
        moving = dt > 0
        c = (self.position_std_m * np.sqrt(np.where(moving, dt, 0.0)))[:, None]
        still = ~moving
        for axis in (0, 1):                                               # the lone model's arithmetic
            vel = self.velocity_std_mps[:, None] * noise[..., axis]
            vel += self.v0[:, axis, None]
            p[..., 2 * axis + 1] = vel
            vel *= dt[:, None]
            vel += c * noise[..., 2 + axis]
            if still.any():
                vel[still] = 0.0                                          # a filter that does not move
            p[..., 2 * axis] += vel
        return p

    def feedback(self, observations, predicted) -> None:  # the fixed model ignores it
        return None


def run_trackers(kind: str, params: IRArrayParams, values, streams, rngs) -> list[np.ndarray]:
    """B trackers of ``kind`` at once: tracker ``b`` is ``make_tracker(kind, params_b, coeff=...,
    rng=rngs[b]).run(t_b, obs_b, init=init_b)`` for ``streams[b] = (t_b, obs_b, init_b)``, where
    ``values[b]`` is its controller gain (``"feedback"``, 1/s) or its velocity noise (``"fixed"``, m/s,
    replacing ``params.velocity_std_mps``). Returns the B ``(K_b, 4)`` estimates (NaN before ``j_b``),
    identical to the lone trackers'."""
    if kind not in ("feedback", "fixed"):
        raise ValueError(f"kind must be 'feedback' or 'fixed', got {kind!r}")
    n = len(streams)
    if n == 0:
        return []
    if len(values) != n or len(rngs) != n:
        raise ValueError(f"need one value and one generator per stream ({n}), got {len(values)} and {len(rngs)}")
    ts = [np.asarray(s[0], dtype=float) for s in streams]
    zs = [np.asarray(s[1], dtype=float) for s in streams]
    lone = [b for b, z in enumerate(zs) if not np.isfinite(z).all()]
    if lone:
        # the batch reads a NaN row as "no measurement", a lone tracker weighs it: those run alone
        out = [None] * n
        for b in lone:
            out[b] = _lone(kind, params, values[b], streams[b], rngs[b])
        rest = [b for b in range(n) if out[b] is None]
        for b, est in zip(rest, run_trackers(kind, params, [values[b] for b in rest], [streams[b] for b in rest],
                                             [rngs[b] for b in rest])):
            out[b] = est
        return out
    out = [np.full((len(t), 4), np.nan) for t in ts]
    first = np.array([s[2][1] for s in streams])
    v0 = np.zeros((n, 2))
    for b, (t, z, (i, j)) in enumerate(zip(ts, zs, (s[2] for s in streams))):
        dt = t[j] - t[i]
        if dt > 0:
            v0[b] = (z[j] - z[i]) / dt
        out[b][j] = [z[j, 0], v0[b, 0], z[j, 1], v0[b, 1]]
    model = (_FeedbackModels(values, params.position_std_m) if kind == "feedback"
             else _FixedModels(values, params.position_std_m))
    model.start(v0)
    pf = BatchParticleFilter(model, RobustPointLikelihood(params.obs_std_m, params.outlier_prob), n_filters=n,
                             n_particles=params.n_particles, rng=list(rngs))
    pos0 = np.array([z[j] for z, j in zip(zs, first)])
    s0 = float(params.init_std_m)
    pf.initialize_gaussian(np.column_stack([pos0[:, 0], v0[:, 0], pos0[:, 1], v0[:, 1]]), [s0, 0.0, s0, 0.0])
    _step_all(pf, model, ts, zs, first, out)
    return out


def _lone(kind: str, params: IRArrayParams, value, stream, rng) -> np.ndarray:
    p = dataclasses.replace(params, velocity_std_mps=float(value)) if kind == "fixed" else params
    return make_tracker(kind, p, coeff=float(value), rng=rng).run(stream[0], stream[1], init=stream[2])


def _step_all(pf: BatchParticleFilter, model, ts, zs, first, out) -> None:
    """Every filter from observation ``first[b] + 1`` to its stream's end, the batch shrinking as they end."""
    k_max = max(len(t) for t in ts)
    T = np.full((len(ts), k_max), np.nan)                 # streams padded to one array
    Z = np.full((len(ts), k_max, 2), np.nan)
    for b, (t, z) in enumerate(zip(ts, zs)):
        T[b, :len(t)], Z[b, :len(t)] = t, z
    length = np.array([len(t) for t in ts])
    alive = np.arange(len(ts))                            # original number of each batch row
    t_last = T[alive, first]
    k = first + 1
    while True:
        live = k < length[alive]
        if not live.all():
            if not live.any():
                return
            pf.keep(live)
            model.keep(live)
            alive, k, t_last = alive[live], k[live], t_last[live]
        t_now = T[alive, k]
        pf.predict(np.maximum(0.0, t_now - t_last))
        obs = Z[alive, k]
        predicted = pf.estimate()[:, 0::2] if model.feedback_on else None
        pf.update(obs)
        if predicted is not None:
            model.feedback(obs, predicted)
        pf.resample()
        est = pf.estimate()
        for row, b in enumerate(alive.tolist()):
            out[b][k[row]] = est[row]
        t_last = t_now
        k = k + 1
