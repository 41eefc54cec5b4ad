"""Motion models: how particles move between measurements (``propagate(particles, dt, rng)``).

* :class:`ConstantVelocity` -- white-acceleration constant velocity, any number of axes;
* :class:`FeedbackVelocityModel` -- section 2.4's proportional velocity controller (Eqs. 5-7);
* :class:`FixedLinearModel` -- section 2.4's baseline, a fixed velocity plus random velocity noise;
* :class:`XZMotion` -- section 3's x-z walker (Eqs. 22-25): speed noise with the sign kept, a speed limit;
* :class:`ScaleConstantVelocity` -- constant velocity in the image plus a random walk of the box's log-scale
  (the colour-histogram baseline of section 3);
* :class:`OmnidirectionalMotion` -- section 2.5's IR model (Eqs. 11-12): a random speed up to a limit, any heading;
* :class:`ConstantAcceleration` -- section 2.5's camera model (Eqs. 14-15): position, velocity, acceleration per axis.

Units: seconds, metres, metres per second (pixels and px/s for the image-plane model).
"""

from __future__ import annotations

import math

import numpy as np

from algorithms.filters.base import standard_normal


class ConstantVelocity:
    """``[x, vx, y, vy, ...]`` constant-velocity model with white acceleration noise.

    ``accel_std`` (m/s^2) per axis; the state holds (position, velocity) pairs. Particles may carry
    leading batch axes, ``(B, N, D)`` (:mod:`algorithms.filters.batch`): the noise of all of them is one
    draw into a buffer the model keeps per particle shape (``rng`` one generator, or one per filter).
    """

    def __init__(self, accel_std=0.5):
        self.accel_std = accel_std
        self._shape: tuple | None = None                 # the particle shape the buffers below are for
        self._noise = self._step = None

    def propagate(self, particles, dt, rng):
        p = particles
        if p.shape != self._shape:                       # buffers made once per particle shape
            k = p.shape[:-1] + (p.shape[-1] // 2,)
            self._shape, self._noise, self._step = p.shape, np.empty(k), np.empty(k)
        a, step = self._noise, self._step
        standard_normal(rng, a)
        s = self.accel_std
        np.multiply(a, s if isinstance(s, (float, int)) else np.asarray(s, dtype=float), out=a)
        if p.flags.c_contiguous:
            # every (position, velocity) pair in a row of pairs: positions at the even elements of the flat
            # array, velocities at the odd ones, in the noise buffer's (particle, axis) order -- 1-D views with
            # one inner loop each, where the (N, axes) column views run numpy's inner loop 2 elements at a time
            flat = p.reshape(-1)
            pos, vel, a, step = flat[0::2], flat[1::2], a.reshape(-1), step.reshape(-1)
        else:
            pos, vel = p[..., 0::2], p[..., 1::2]
        np.multiply(a, 0.5 * dt, out=step)
        step += vel
        step *= dt
        pos += step                                            # x + v dt + a dt^2 / 2
        a *= dt
        vel += a
        return p


class FeedbackVelocityModel:
    """Motion model with the proportional velocity controller of Eqs. 5-7.

    ``coeff`` (1/s) the controller gain; ``position_std_m`` (m per sqrt(s))
    position diffusion of the particles; ``tau_s`` (s) the time constant of
    the bound ``|v0| tau / 2`` of Eqs. 6-7 (1 s makes the bound numerically
    the text's ``|v0| / 2``). The tracker's settings are
    :class:`algorithms.tracking.ir_array.IRArrayParams`.
    """

    def __init__(self, coeff: float, position_std_m: float, tau_s: float = 1.0):
        self.coeff = float(coeff)
        self.position_std_m = float(position_std_m)
        self.tau_s = float(tau_s)
        self.v0 = np.zeros(2)
        self.velocity = np.zeros(2)

    def start(self, velocity0) -> None:
        """Set the initial velocity ``(Xdot_0, Ydot_0)`` (m/s)."""
        self.v0 = np.asarray(velocity0, dtype=float).copy()
        self.velocity = self.v0.copy()

    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        p = particles
        vx, vy = float(self.velocity[0]), float(self.velocity[1])
        # column by column: broadcasting a (2,) pair over (N, 2) rows runs numpy's inner loop two
        # elements at a time and costs several times the arithmetic
        if dt > 0:
            if self.position_std_m > 0:
                step = rng.standard_normal((p.shape[0], 2))
                step *= self.position_std_m * math.sqrt(dt)
                step[:, 0] += vx * dt
                step[:, 1] += vy * dt
                p[:, 0] += step[:, 0]
                p[:, 2] += step[:, 1]
            else:
                p[:, 0] += vx * dt
                p[:, 2] += vy * dt
        p[:, 1] = vx
        p[:, 3] = vy
        return p

    def correction(self, observation, predicted) -> np.ndarray:
        """The velocity change (m/s) Eqs. 5-7 make for ``observation`` vs ``predicted`` (x, y); scalar
        code, the fastest for one filter (:func:`feedback_corrections` is the same rule for many)."""
        lag_x = float(observation[0]) - float(predicted[0])
        lag_y = float(observation[1]) - float(predicted[1])
        difference = math.hypot(lag_x, lag_y)                                  # Eq. 5
        out = np.zeros(2)
        for axis, lag in ((0, lag_x), (1, lag_y)):                             # Eqs. 6-7
            bound = 0.5 * abs(float(self.v0[axis])) * self.tau_s
            if lag > bound:
                out[axis] = self.coeff * difference
            elif lag < -bound:
                out[axis] = -self.coeff * difference
        return out

    def feedback(self, observation, predicted) -> None:
        """Apply Eqs. 5-7 to the model velocity."""
        self.velocity = self.velocity + self.correction(observation, predicted)


def feedback_corrections(observations, predicted, v0, coeff, tau_s: float) -> np.ndarray:
    """``(B, 2)`` velocity changes (m/s) Eqs. 5-7 make for B filters at once: ``observations`` and
    ``predicted`` ``(B, 2)`` (x, y) m, initial velocities ``v0`` ``(B, 2)`` m/s, gains ``coeff`` ``(B,)``
    1/s, the bound's time constant ``tau_s`` (s). Each row is what the per-axis rule gives (``math.hypot``
    per row, so one filter's figure does not depend on the others')."""
    lag = observations - predicted
    difference = np.array([math.hypot(x, y) for x, y in lag.tolist()])          # Eq. 5
    bound = 0.5 * np.abs(v0) * tau_s                                           # Eqs. 6-7
    step = coeff * difference
    out = np.where(lag > bound, step[:, None], 0.0)
    return np.where(lag < -bound, -coeff[:, None] * difference[:, None], out)


class FixedLinearModel:
    """The baseline: fixed initial velocity plus random velocity noise ``velocity_std_mps`` (m/s)
    drawn afresh every step, and the same position diffusion (m per sqrt(s))."""

    def __init__(self, velocity_std_mps: float, position_std_m: float):
        self.velocity_std_mps = float(velocity_std_mps)
        self.position_std_m = float(position_std_m)
        self.v0 = np.zeros(2)

    def start(self, velocity0) -> None:
        self.v0 = np.asarray(velocity0, dtype=float).copy()

    @property
    def velocity(self) -> np.ndarray:
        return self.v0

    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        p = particles
        noise = rng.standard_normal((p.shape[0], 4))
        c = self.position_std_m * math.sqrt(dt) if dt > 0 else 0.0
        for axis in (0, 1):                     # column by column (see FeedbackVelocityModel.propagate)
            vel = self.velocity_std_mps * noise[:, axis]
            vel += float(self.v0[axis])
            p[:, 2 * axis + 1] = vel
            if dt > 0:
                vel *= dt
                vel += c * noise[:, 2 + axis]
                p[:, 2 * axis] += vel
        return p

    def feedback(self, observation, predicted) -> None:  # the fixed model ignores it
        return None


class XZMotion:
    """Section 3's x-z walker (Eqs. 22-25) on ``[X, Xdot, Z, Zdot]`` (m, m/s).

    Positions advance with the previous velocity; the speed magnitudes get
    N(0, sigma^2) per step (``sigma_vx``, ``sigma_vz`` in m/s), signs kept, and
    are clipped to ``max_speed_mps`` (m/s); plus a position jitter of
    ``sigma_pos_m`` (m) per step. :meth:`scale_velocity_noise` scales both
    velocity noises (e.g. while the target is hidden).
    """

    def __init__(self, sigma_vx: float, sigma_vz: float, sigma_pos_m: float, max_speed_mps: float):
        self.sigma_vx, self.sigma_vz, self.sigma_pos_m, self.max_speed = sigma_vx, sigma_vz, sigma_pos_m, max_speed_mps
        self.noise_scale = 1.0

    def scale_velocity_noise(self, factor: float) -> None:
        """From the next step on, velocity noise = ``factor`` x (``sigma_vx``, ``sigma_vz``); 1 restores it."""
        self.noise_scale = float(factor)

    def propagate(self, p, dt, rng):
        n = p.shape[0]
        p[:, 0] += p[:, 1] * dt
        p[:, 2] += p[:, 3] * dt
        if self.sigma_pos_m > 0:
            p[:, (0, 2)] += self.sigma_pos_m * rng.standard_normal((n, 2))
        for col, s in ((1, self.sigma_vx * self.noise_scale), (3, self.sigma_vz * self.noise_scale)):
            sign = np.where(p[:, col] < 0, -1.0, 1.0)
            p[:, col] = sign * (np.abs(p[:, col]) + s * rng.standard_normal(n))
            np.clip(p[:, col], -self.max_speed, self.max_speed, out=p[:, col])
        return p


class ScaleConstantVelocity(ConstantVelocity):
    """``[u, u_dot, v, v_dot, log_s]``: constant velocity with white acceleration ``accel_std`` on the
    (position, velocity) pairs of the first four columns (units of the state, e.g. px/s^2), and a random
    walk of ``scale_std`` per step on the log-scale in the last column."""

    def __init__(self, accel_std, scale_std):
        super().__init__(accel_std)
        self.scale_std = scale_std

    def propagate(self, particles, dt, rng):
        super().propagate(particles[:, :4], dt, rng)           # in place on the view
        particles[:, 4] += self.scale_std * rng.standard_normal(len(particles))
        return particles


class OmnidirectionalMotion:
    """Section 2.5's omnidirectional model (Eqs. 11-12) on ``[forward, lateral]`` (m).

    Every particle moves ``v dt`` along a heading ``theta``, both drawn afresh each step for each particle:
    ``v`` uniform in [``min_speed_mps``, ``max_speed_mps``] (m/s; the text's 0-45 cm/s, a speed, hence the
    ``dt``) and ``theta`` uniform in [0, 2 pi). ``x += v dt cos(theta)`` on column 0, ``y += v dt sin(theta)`` on
    column 1: motion in any direction at any speed up to the limit, rest included -- no velocity is kept, so a
    sudden turn costs nothing.
    """

    def __init__(self, min_speed_mps: float, max_speed_mps: float):
        if not 0.0 <= min_speed_mps <= max_speed_mps:
            raise ValueError("need 0 <= min_speed_mps <= max_speed_mps")
        self.min_speed_mps, self.max_speed_mps = float(min_speed_mps), float(max_speed_mps)

    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        if dt <= 0:
            return particles
        n = particles.shape[0]
        step = rng.uniform(self.min_speed_mps, self.max_speed_mps, n) * dt
        heading = rng.uniform(0.0, 2.0 * math.pi, n)
        particles[:, 0] += step * np.cos(heading)
        particles[:, 1] += step * np.sin(heading)
        return particles


class ConstantAcceleration:
    """Section 2.5's constant-acceleration model (Eqs. 14-15) on ``[x, x_dot, x_ddot, y, y_dot, y_ddot]``.

    Per axis ``X_k = F X_{k-1} + v_{k-1}`` with ``F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]`` and white,
    zero-mean Gaussian process noise ``v``, independent per component, of standard deviation
    ``noise_std * sqrt(dt)``: ``noise_std = (position, velocity, acceleration)`` in units of the state per
    sqrt(s) (px/sqrt(s), px/s/sqrt(s), px/s^2/sqrt(s) for the image-plane tracker), so the spread after one
    second does not depend on the frame rate.
    """

    def __init__(self, noise_std):
        self.noise_std = np.broadcast_to(np.asarray(noise_std, dtype=float), (3,)).copy()

    def propagate(self, particles: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        if dt <= 0:
            return particles
        p = particles
        for a in range(p.shape[1] // 3):
            x, v, acc = 3 * a, 3 * a + 1, 3 * a + 2
            p[:, x] += p[:, v] * dt + 0.5 * dt * dt * p[:, acc]
            p[:, v] += p[:, acc] * dt
        noise = rng.standard_normal(p.shape[:1] + (p.shape[1] // 3, 3))
        noise *= self.noise_std * math.sqrt(dt)
        p += noise.reshape(p.shape)
        return p
