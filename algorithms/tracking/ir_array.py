"""Section 2.4: tracking a person along a linear IR array with a feedback-corrected particle filter.

The tracker is the project's one particle-filter core
(:class:`algorithms.filters.particle_filter.ParticleFilter`) with state
``[x, vx, y, vy]`` (m, m/s; x = lateral position along the array, y = range
in front of it), a robust point likelihood, and one of two motion models:

* :class:`FeedbackVelocityModel` -- the dissertation's model. Particles move
  with the model's *current* velocity ``(Xdot, Ydot)`` plus position
  diffusion; after each measurement the velocity is corrected by the
  proportional controller of Eqs. 5-7::

      difference = sqrt((obs_x - x)^2 + (obs_y - y)^2)              (5)
      Xdot_t = Xdot_{t-1} + coeff * difference  if obs_x - x >  |Xdot_0| tau / 2
             = Xdot_{t-1} - coeff * difference  if obs_x - x < -|Xdot_0| tau / 2   (6)
      (likewise for Ydot with obs_y - y and Ydot_0)                 (7)

  where ``x, y`` are the motion model's *prediction* (the prior mean before
  the measurement, as the text defines them) and ``Xdot_0, Ydot_0`` the
  initial velocity. Eqs. 6-7 compare a position (m) with half a velocity
  (m/s); we read the bound as the distance covered at the initial speed in
  ``tau / 2`` with ``tau = 1 s`` (numerically the literal equation), and
  ``coeff`` in 1/s (a velocity change per metre of error). Note the
  correction's size is the full 2-D ``difference``, not the per-axis lag.

* :class:`FixedLinearModel` -- the baseline ("a traditional particle filter
  with a fixed linear model"): every particle moves with the fixed initial
  velocity plus fresh random velocity noise each step, and the same position
  diffusion; the velocity is never corrected.

Initialisation (section 2.4.3: "from the first true-motion detection, with
the velocity from the first two"): a tracker cannot know which detections are
true, so :func:`initial_pair` picks the pair from the observations alone --
the first two consecutive detections (on different sensors) whose implied
speed is a walking one; 500 particles drawn around the second from a normal
distribution.

Units: seconds, metres, metres per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from algorithms.filters.likelihoods import RobustPointLikelihood
from algorithms.filters.motion import FeedbackVelocityModel, FixedLinearModel
from algorithms.filters.particle_filter import ParticleFilter

STATE = ("x", "vx", "y", "vy")

INIT_MAX_SPEED_MPS = 2.5
"""The fastest speed (m/s) :func:`initial_pair` accepts between its two detections: fixed a priori, not tuned --
the text's fastest walker (3 ft/s = 0.91 m/s) plus the scatter two detections a few tenths of a second apart
give a velocity (10 cm range noise over 0.15-0.5 s is up to ~1 m/s); a noise peak (a range jump of a metre or
more in that time) is usually faster."""


@dataclass(frozen=True)
class IRArrayParams:
    """Settings of the section 2.4 tracker (both motion models), SI units.

    ``n_particles`` -- 500 in the dissertation; ``position_std_m`` -- position
    diffusion of the particles (m per sqrt(s)); ``velocity_std_mps`` -- the
    fixed model's random velocity noise (m/s; the feedback model has none);
    ``obs_std_m`` -- likelihood std (m) per axis (x, y); ``outlier_prob`` --
    the likelihood's prior probability of a noise peak; ``init_std_m`` --
    spread (m) of the initial particle cloud around the first detection.
    """

    n_particles: int = 500
    position_std_m: float = 0.05
    velocity_std_mps: float = 0.1
    obs_std_m: tuple[float, float] = (0.1, 0.1)
    outlier_prob: float = 0.1
    init_std_m: float = 0.1


class IRArrayTracker:
    """The section 2.4 tracker: the particle-filter core + a motion model + :class:`RobustPointLikelihood`.

    ``model`` -- :class:`FeedbackVelocityModel` or :class:`FixedLinearModel`;
    ``params`` -- the likelihood, particle count and initial spread
    (:class:`IRArrayParams`; its motion settings are the model's business);
    ``rng`` -- the run's random generator. The core's resampling settings are
    its defaults (systematic, when the ESS falls below half the particles).
    """

    def __init__(self, model, params: IRArrayParams = IRArrayParams(), *, rng: np.random.Generator | None = None):
        self.model = model
        self.params = params
        self.likelihood = RobustPointLikelihood(params.obs_std_m, params.outlier_prob)
        self.init_std_m = float(params.init_std_m)
        self.pf = ParticleFilter(model, self.likelihood, n_particles=params.n_particles, rng=rng)
        self.t = None
        self._uses_feedback = not isinstance(model, FixedLinearModel)

    def start(self, t0: float, position, velocity) -> None:
        """Initialise at ``position`` (x, y) (m) at ``t0`` (s) with ``velocity`` (m/s)."""
        self.model.start(velocity)
        pos = np.asarray(position, dtype=float)
        v = np.asarray(velocity, dtype=float)
        self.pf.initialize_gaussian([pos[0], v[0], pos[1], v[1]], [self.init_std_m, 0.0, self.init_std_m, 0.0])
        self.t = float(t0)

    def step(self, t: float, observation) -> np.ndarray:
        """Advance to ``t`` (s) and absorb ``observation`` (x, y) m (or ``None``); returns the
        ``[x, vx, y, vy]`` estimate (m, m/s)."""
        dt = max(0.0, float(t) - self.t)
        self.t = float(t)
        self.pf.predict(dt)
        if observation is not None:
            predicted = self.pf.estimate()[0::2] if self._uses_feedback else None
            self.pf.update(observation)
            if predicted is not None:
                self.model.feedback(observation, predicted)
        self.pf.resample()
        return self.pf.estimate()

    def run(self, t, observations, init=(0, 1)) -> np.ndarray:
        """Track a whole stream: ``t`` (K,) s, ``observations`` (K, 2) m.

        ``init = (i, j)``: start at observation ``j`` with the velocity from
        observations ``i`` and ``j`` (e.g. :func:`initial_pair`). Returns
        ``(K, 4)`` estimates, NaN before ``j``.
        """
        t = np.asarray(t, dtype=float)
        z = np.asarray(observations, dtype=float)
        i, j = init
        out = np.full((len(t), 4), np.nan)
        dt = t[j] - t[i]
        v0 = (z[j] - z[i]) / dt if dt > 0 else np.zeros(2)
        self.start(t[j], z[j], v0)
        out[j] = [z[j, 0], v0[0], z[j, 1], v0[1]]
        for k in range(j + 1, len(t)):
            out[k] = self.step(t[k], z[k])
        return out


def initial_pair(t, observations, sensor=None, max_speed_mps: float = INIT_MAX_SPEED_MPS):
    """``(i, j)`` to start a tracker from (:meth:`IRArrayTracker.run`), chosen from the observations alone.

    ``t`` (K,) s in time order, ``observations`` (K, 2) m, ``sensor`` (K,) the
    detecting sensor (``None``: every observation its own). For each ``i`` in
    order, ``j`` is the next later observation on another sensor; the first
    pair whose implied speed ``|z_j - z_i| / (t_j - t_i)`` is at most
    ``max_speed_mps`` is returned, ``None`` if there is none. No truth (noise
    flags, labels) is read: the same rule for every motion model.
    """
    t = np.asarray(t, dtype=float)
    z = np.asarray(observations, dtype=float)
    s = np.arange(len(t)) if sensor is None else np.asarray(sensor)
    for i in range(len(t) - 1):
        later = np.flatnonzero((t[i + 1:] > t[i]) & (s[i + 1:] != s[i]))
        if not len(later):
            continue
        j = i + 1 + int(later[0])
        if np.hypot(*(z[j] - z[i])) <= max_speed_mps * (t[j] - t[i]):
            return i, j
    return None


def make_tracker(kind: str, params: IRArrayParams = IRArrayParams(), *, coeff: float | None = None,
                 rng: np.random.Generator | None = None) -> IRArrayTracker:
    """The section 2.4 tracker with motion model ``kind``: ``"feedback"`` (Eqs. 5-7, controller gain
    ``coeff`` in 1/s, required) or ``"fixed"`` (the baseline; ``coeff`` is ignored)."""
    if kind == "feedback":
        if coeff is None:
            raise ValueError("the feedback tracker needs its controller coefficient coeff (1/s)")
        model = FeedbackVelocityModel(coeff=coeff, position_std_m=params.position_std_m)
    elif kind == "fixed":
        model = FixedLinearModel(velocity_std_mps=params.velocity_std_mps, position_std_m=params.position_std_m)
    else:
        raise ValueError(f"kind must be 'feedback' or 'fixed', got {kind!r}")
    return IRArrayTracker(model, params, rng=rng)
