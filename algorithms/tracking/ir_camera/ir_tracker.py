"""Section 2.5's secondary tracker: the IR array's particle filter in the rig frame (algorithm box, step 2).

State ``[forward, lateral]`` (m): the distance in front of the rig (rig +y) and the lateral position (rig +x,
right positive) -- the text's ``(x_ir, y_ir)``. The array's sensors are read one after the other (a
multiplexed read-out a few ms apart), so readings are gathered into *rounds*: a round closes when every
sensor has reported once, or when a sensor reports again before that (a reading was lost). For each round:

1. predict with the omnidirectional model (Eqs. 11-12, :class:`~algorithms.filters.motion.OmnidirectionalMotion`)
   over the time since the previous round;
2. gate: keep the round's valid points within the gate radius of the last estimate (``ir_gate_m``, grown by
   ``ir_gate_growth_mps`` per second since a point last passed, up to ``ir_gate_max_m``) and average them
   into one observation;
3. weight by the Gaussian likelihood of Eq. 13 (:class:`~algorithms.filters.likelihoods.GaussianPositionLikelihood`)
   and resample (residual by default);
4. the posterior mean is the estimate.

A round with no point in the gate is a prediction only (the cloud spreads; the estimate barely moves). The
last round of a call stays open until the next call's readings close it (a round may straddle two frames).
"""

from __future__ import annotations

import numpy as np

from algorithms.filters.likelihoods import GaussianPositionLikelihood
from algorithms.filters.motion import OmnidirectionalMotion
from algorithms.filters.particle_filter import ParticleFilter
from algorithms.tracking.ir_camera.inputs import IRSensors
from algorithms.tracking.ir_camera.params import IRCameraParams
from sensors.records import IRReading


class IRTracker:
    """The secondary IR tracker on the project's particle-filter core.

    ``sensors`` the rig's IR sensors (:class:`IRSensors`); ``params`` (the ``ir_*`` fields); ``rng`` the run's
    generator. :meth:`init` takes the user's point ``(x_right, y_forward)`` (m); :meth:`update` the readings
    since the last call; :attr:`estimate_rig_m` is ``(x_right, y_forward)`` (m); :meth:`fresh` whether a point
    passed the gate recently.
    """

    def __init__(self, sensors: IRSensors, params: IRCameraParams, rng: np.random.Generator):
        self.sensors, self.params = sensors, params
        self.pf = ParticleFilter(OmnidirectionalMotion(params.ir_min_speed_mps, params.ir_max_speed_mps),
                                 GaussianPositionLikelihood(columns=(0, 1), std=params.ir_sigma_m),
                                 n_particles=params.ir_n_particles, resampler=params.ir_resampler,
                                 ess_threshold=params.ir_ess_threshold, rng=rng)
        self._estimate = np.zeros(2)
        self._t = self._t_gated = 0.0
        self._round: dict[int, np.ndarray] = {}
        self._round_t = 0.0
        self.gated_points = 0

    def init(self, point_rig_m, t: float) -> "IRTracker":
        """Particles around the user's point ``(x_right, y_forward)`` (m) at time ``t`` (s)."""
        x_right, y_forward = (float(v) for v in point_rig_m)
        self.pf.initialize_gaussian([y_forward, x_right], self.params.ir_init_std_m)
        self._estimate = self.pf.estimate()
        self._t = self._t_gated = float(t)
        self._round = {}
        return self

    @property
    def estimate_rig_m(self) -> tuple[float, float]:
        """The posterior mean as ``(x_right, y_forward)`` (m, rig frame)."""
        return float(self._estimate[1]), float(self._estimate[0])

    @property
    def last_gated_s(self) -> float:
        """Time (s) of the last round with a point through the gate (or of :meth:`init`)."""
        return self._t_gated

    def fresh(self, t: float) -> bool:
        """Whether a point passed the gate within ``ir_stale_s`` before ``t`` (s) (or the user's point did)."""
        return t - self._t_gated <= self.params.ir_stale_s

    def gate_radius_m(self, t: float) -> float:
        """The gate's radius (m) at time ``t`` (s)."""
        p = self.params
        return min(p.ir_gate_max_m, p.ir_gate_m + p.ir_gate_growth_mps * max(0.0, t - self._t_gated))

    def update(self, readings: list[IRReading] | tuple[IRReading, ...]) -> tuple[float, float]:
        """Add ``readings`` to the rounds and run steps 1-4 for every round they close; returns
        :attr:`estimate_rig_m`."""
        times, sensors, points = self.sensors.parse(readings)
        for t, s, p in zip(times.tolist(), sensors.tolist(), points):
            if not np.isfinite(t):
                continue
            if s in self._round:
                self._close_round()
            self._round[s] = p
            self._round_t = t
            if len(self._round) == len(self.sensors.names):
                self._close_round()
        return self.estimate_rig_m

    def _close_round(self) -> None:
        pts = np.array(list(self._round.values()), dtype=float).reshape(-1, 2)
        self._round = {}
        self.step(self._round_t, pts[np.isfinite(pts[:, 0])])

    def step(self, t: float, points_rig_m: np.ndarray) -> None:
        """One round at time ``t`` (s) with its valid points ``(K, 2)`` ``(x_right, y_forward)`` (m)."""
        self.pf.predict(max(0.0, t - self._t))
        self._t = max(self._t, t)
        obs = self.gate(points_rig_m, t)
        if obs is not None:
            self.pf.update(obs)
            self.pf.resample()
        self._estimate = self.pf.estimate()

    def gate(self, points_rig_m: np.ndarray, t: float) -> np.ndarray | None:
        """The mean ``[forward, lateral]`` (m) of the points within the gate, or ``None`` if none is."""
        self.gated_points = 0
        if len(points_rig_m) == 0:
            return None
        state_pts = np.asarray(points_rig_m, dtype=float)[:, ::-1]          # (x_right, y_forward) -> state order
        inside = np.hypot(*(state_pts - self._estimate).T) <= self.gate_radius_m(t)
        self.gated_points = int(inside.sum())
        if not inside.any():
            return None
        self._t_gated = t
        return state_pts[inside].mean(axis=0)
