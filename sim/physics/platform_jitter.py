"""Vibration of a moving robot platform: band-limited random roll, pitch, yaw and height, pure numpy.

A wheeled platform driving over a floor shakes its sensor mast; the
dissertation (section 2.5.5) names this as why its IR data gets noisy when
the platform moves. The model perturbs the platform's pose by four channels
``(roll, pitch, yaw, height)``:

``offset_c(t) = a_c * s(t) * u_c(t)``

* ``u_c(t)`` is a band-limited random signal of unit RMS: the sum of
  ``components`` sinusoids with frequencies drawn uniformly, one in each of
  ``components`` equal sub-bands of ``band_hz`` (Hz), and phases uniformly
  from [0, 2 pi), each of amplitude
  ``sqrt(2 / components)``; so ``|u_c(t)| <= sqrt(2 * components)`` always.
  It is a closed-form function of time: any sensor sampling at time ``t``
  (the IR array at 10 Hz, the camera at 30 Hz, a worker process rendering
  frame 200 first) sees exactly the same perturbation.
* ``s(t)`` is the platform's effective speed (m/s): its ground speed plus
  ``lever_m`` times its turn rate (rad/s) -- a platform turning on the spot
  shakes too. Standing still, ``s = 0`` and the pose is unperturbed.
* ``a_c`` is the RMS amplitude per m/s of effective speed:
  ``roll_deg_per_mps``, ``pitch_deg_per_mps``, ``yaw_deg_per_mps`` (deg) and
  ``height_m_per_mps`` (m). Defaults (1 deg, 1.5 deg, 0.5 deg, 5 mm per m/s,
  2-8 Hz): at a walking pace of 1 m/s a beam 3 m out moves ~8 cm up and
  down and ~3 cm sideways, enough to make a person's edge flicker in and out
  of a beam. Zero amplitudes switch the channel off.

Randomness: the frequencies and phases come from
``default_rng(SeedSequence([seed, JITTER_STREAM]))`` -- a stream of its own, so
adding or removing the jitter changes no other random draw of a run.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic

from sensors.validation import StrictModel

JITTER_STREAM = 0x6A177E
"""The entropy word that separates the jitter's random stream from the run's other draws."""


class PlatformJitter(StrictModel):
    """Parameters of the vibration model (see the module docstring): RMS amplitudes per m/s of
    effective speed (deg, m), the frequency band (Hz), the number of sinusoids and the turn lever (m)."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    roll_deg_per_mps: float = pydantic.Field(1.0, ge=0, le=20)
    pitch_deg_per_mps: float = pydantic.Field(1.5, ge=0, le=20)
    yaw_deg_per_mps: float = pydantic.Field(0.5, ge=0, le=20)
    height_m_per_mps: float = pydantic.Field(0.005, ge=0, le=0.2)
    band_hz: tuple[float, float] = (2.0, 8.0)
    components: int = pydantic.Field(6, ge=1, le=64)
    lever_m: float = pydantic.Field(0.25, ge=0, le=2)

    @pydantic.field_validator("band_hz")
    @classmethod
    def _band(cls, b):
        if not (0 < b[0] <= b[1] <= 1000):
            raise ValueError(f"band_hz must be [low, high] with 0 < low <= high <= 1000 Hz, got {list(b)}")
        return b

    @property
    def amplitudes(self) -> np.ndarray:
        """(4,) RMS amplitude per m/s of roll, pitch, yaw (rad) and height (m)."""
        return np.array([math.radians(self.roll_deg_per_mps), math.radians(self.pitch_deg_per_mps),
                         math.radians(self.yaw_deg_per_mps), self.height_m_per_mps])


class JitterModel:
    """The seeded jitter of one run: ``offsets(t, speed)`` -> ``(..., 4)`` roll, pitch, yaw (rad), height (m)."""

    CHANNELS = ("roll_rad", "pitch_rad", "yaw_rad", "height_m")

    def __init__(self, params: PlatformJitter, seed: int):
        self.params = params
        rng = np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, JITTER_STREAM]))
        k = params.components
        lo, hi = params.band_hz
        # one frequency in each of k equal sub-bands: an even spectrum whatever the draw
        self.freq_hz = lo + (np.arange(k) + rng.uniform(0.0, 1.0, size=(4, k))) * ((hi - lo) / k)
        self.phase = rng.uniform(0.0, 2.0 * np.pi, size=(4, k))
        self.weight = math.sqrt(2.0 / k)
        self.amplitudes = params.amplitudes
        self.bound = math.sqrt(2.0 * k)
        """``|u_c(t)|`` never exceeds this (so ``|offset_c| <= bound * a_c * s``)."""

    def unit(self, t) -> np.ndarray:
        """``(..., 4)`` unit-RMS band-limited signals at times ``t`` (s)."""
        ta = np.asarray(t, dtype=float)[..., None, None]
        return self.weight * np.sin(2.0 * np.pi * self.freq_hz * ta + self.phase).sum(axis=-1)

    def offsets(self, t, speed_mps) -> np.ndarray:
        """``(..., 4)`` roll, pitch, yaw (rad) and height (m) offsets at times ``t`` (s) for effective
        speeds ``speed_mps`` (m/s, same shape as ``t``); exactly zero where the speed is zero."""
        s = np.asarray(speed_mps, dtype=float)[..., None]
        return np.where(s > 0, self.unit(t) * self.amplitudes * s, 0.0)
