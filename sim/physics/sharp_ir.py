"""The Sharp GP2Y0A710K0F IR range sensor (section 2.2) without any engine: one model, pure numpy.

A ray caster -- the PyBullet scene (:mod:`sim.indoor.ir`) or the 2-D line-of-sight
walks (:mod:`sim.indoor.geometric`) -- finds where the rays of
:func:`beam_pattern` hit; everything from there to the number the
microcontroller reads is here, so every simulated IR reading in the project
comes from the same physics. The parameters are a rig's ``ir_model``
(:class:`sensors.rig.IRSensorModel`).

Model, step by step
-------------------
1. **Beam.** Each sensor's beam is ``rays_per_beam`` rays filling a circular
   cone of full angle ``beam_width_deg`` about the sensor's +y axis (3.5 deg
   is ~16 cm wide at 2.6 m), laid out as a Vogel (sunflower) spiral so that
   every ray stands for an equal share of the spot's area; with one ray the
   beam is its axis; each ray is ``max_ray_length_m`` long.
2. **Spot centroid.** The sensor triangulates the centroid of the reflected
   spot on its position-sensitive detector, so a beam that straddles an
   edge reports a range *between* the near and the far surface (the
   in-between readings of section 2.4). Each ray that hits contributes its
   hit distance ``d`` measured along the beam axis, weighted by the power
   it returns to the receiver; the illuminated patch of a ray grows as
   ``d^2`` while the receiver's solid angle shrinks as ``1/d^2`` and the
   irradiance of the patch as ``1/d^2``, so with equal (Lambertian, normal
   incidence) reflectance the returned power is ``w = 1/d^2``. The effective
   range is ``sum(w d) / sum(w)``. Rays that hit nothing within
   ``max_ray_length_m`` contribute nothing; if no ray hits, the output is
   ``no_return_voltage_v``. Surface colour/albedo and incidence angle are not
   modelled (the triangulating sensor is largely insensitive to them).
3. **Voltage.** Within and beyond the valid range the output follows the
   inverse of Eq. (1) (:func:`sensors.sharp.range_to_voltage_v`): beyond
   ``max_range_m`` it keeps falling towards the law's asymptote (1.155 V), so
   the converted range grows large and, with noise, unreliable -- as on the
   real sensor. Below ``min_range_m`` the real sensor *folds back*: the spot
   leaves the detector and the output falls again as the object comes
   closer: an object inside the minimum range always reads *farther* than it
   is (ambiguously, e.g. 0.5 m reads ~1.7 m) and a very close one reads as
   far. Modelled as a linear fall from ``V(min_range_m)`` at ``min_range_m``
   to ``no_return_voltage_v`` at 0 m (touching the sensor looks like no
   return).
4. **Noise.** Additive Gaussian voltage noise of std ``voltage_noise_v``;
   with probability ``spurious_probability`` the reading is replaced by a
   spurious voltage drawn uniformly between ``V(max_ray_length_m)`` and
   ``V(min_range_m)`` (anything a real object could produce).
5. **ADC.** Quantised to ``adc_bits`` over ``0 .. adc_vref_v`` (LSB =
   ``adc_vref_v / 2**adc_bits``, round to nearest, clipped to the top code);
   codes at or below the asymptote of Eq. (1) are raised to the first code
   above it so the converted range is always finite.
6. **Range.** The quantised voltage converted back with Eq. (1)
   (:func:`sensors.sharp.voltage_to_range_m`). Readings outside the valid
   interval are reported as they are -- filtering is the algorithm's job.
7. **Timing.** An array's sensors share one multiplexed ADC: sensor ``i`` (rig
   order) is read ``i * MUX_INTERVAL_S`` after the sample time, the interval
   shrunk to fit in the sample period for very large arrays
   (:func:`mux_offsets_s`).

Noise-figure rule of thumb: Eq. (1) gives ``dV/dd = -1.0943 V m / (d - 0.2441 m)^2``,
so 6 mV of noise is ~0.3 cm at 1 m, ~4 cm at 3 m, ~12 cm at 5 m, ~15 cm at
5.5 m; a 10-bit LSB over 5 V (4.9 mV) is ~10 cm at 5 m.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sensors.rig import IRSensorModel
from sensors.sharp import A, B, V0, range_to_voltage_v

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
MUX_INTERVAL_S = 1e-3
"""Time (s) between the readings of two consecutive sensors on the multiplexed ADC."""


def beam_pattern(model: IRSensorModel) -> np.ndarray:
    """Unit ray directions ``(rays_per_beam, 3)`` in the sensor frame (beam = +y).

    A Vogel spiral filling the cone of full angle ``beam_width_deg``."""
    n = model.rays_per_beam
    half = math.radians(model.beam_width_deg) / 2.0
    if n == 1:
        return np.array([[0.0, 1.0, 0.0]])
    k = np.arange(n)
    r = half * np.sqrt((k + 0.5) / n)          # angular radius of each ray (rad)
    phi = k * GOLDEN_ANGLE
    ax, az = r * np.cos(phi), r * np.sin(phi)  # angles off the axis, horizontal / vertical
    d = np.stack([np.tan(ax), np.ones(n), np.tan(az)], axis=1)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def spot(hit_distance_m: np.ndarray, hit: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(effective distance (S,), ray weights w = hit / d^2 (S, R), sum of weights (S,))``."""
    d = np.maximum(hit_distance_m, 1e-6)
    w = hit / (d * d)
    sw = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        d_eff = np.where(sw > 0, (w * d).sum(axis=1) / sw, np.nan)
    return d_eff, w, sw


def effective_distance(hit_distance_m: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """Spot-centroid range per beam: ``sum(d / d^2) / sum(1 / d^2)`` over the rays that hit.

    ``hit_distance_m`` and ``hit`` are ``(beams, rays)``; returns ``(beams,)``
    metres, NaN where no ray hit."""
    return spot(np.asarray(hit_distance_m, dtype=float), np.asarray(hit, dtype=bool))[0]


@functools.lru_cache(maxsize=64)
def _constants(model: IRSensorModel) -> tuple[float, float, float, float, int, int]:
    """Per-model constants: V(min_range), spurious band (lo, hi), ADC LSB, lowest and top code."""
    v_min = float(range_to_voltage_v(model.min_range_m))
    lo = float(range_to_voltage_v(max(model.max_ray_length_m, model.max_range_m)))
    lsb = model.adc_vref_v / (2**model.adc_bits)
    return v_min, lo, v_min, lsb, math.floor(V0 / lsb) + 1, 2**model.adc_bits - 1


def clean_voltage_v(distance_m, model: IRSensorModel) -> np.ndarray:
    """Noise-free output voltage (V) for an effective distance (m); NaN = no return.

    Eq. (1) inverted at and above ``min_range_m``; the fold-back below it."""
    d = np.asarray(distance_m, dtype=float)
    v_min = _constants(model)[0]
    v_nr = model.no_return_voltage_v
    dm = np.fmax(d, model.min_range_m) * 100.0                    # NaN -> min range, fixed below
    law = (B + V0 * dm) / (dm - A)                                # inverse of Eq. (1), d in cm
    fold = v_nr + (v_min - v_nr) * np.clip(d, 0.0, None) / model.min_range_m
    v = np.where(d >= model.min_range_m, law, fold)
    return np.where(np.isnan(d), v_nr, v)


def adc_quantise_v(voltage_v, model: IRSensorModel) -> np.ndarray:
    """Voltage after the ADC: nearest code, clipped to the top code and to the
    first code above the asymptote of Eq. (1) (so its range is finite)."""
    _, _, _, lsb, lowest, top = _constants(model)
    code = np.clip(np.rint(np.asarray(voltage_v, dtype=float) / lsb), lowest, top)
    return code * lsb


def spurious_band_v(model: IRSensorModel) -> tuple[float, float]:
    """The voltage band (V) spurious readings are drawn from: ``V(max(max_ray_length_m,
    max_range_m))`` .. ``V(min_range_m)``."""
    c = _constants(model)
    return c[1], c[2]


def sensor_readout(distance_m, model: IRSensorModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Steps 3-6 of the model: effective distances (m, NaN = no return) ->
    ``(voltage_v, range_m)`` as the microcontroller would read them.

    Always draws ``3 * n`` numbers from ``rng`` (normal noise, spurious flags,
    spurious voltages) so the stream stays aligned whatever is hit."""
    d = np.asarray(distance_m, dtype=float).reshape(-1)
    n = d.size
    v = clean_voltage_v(d, model)
    noise = rng.standard_normal(n)
    flags = rng.random(n)
    lo, hi = spurious_band_v(model)
    spurious = rng.uniform(lo, hi, n)
    v = v + model.voltage_noise_v * noise
    v = np.where(flags < model.spurious_probability, spurious, v)
    vq = adc_quantise_v(v, model)
    return vq, (A * vq + B) / (vq - V0) / 100.0                 # Eq. (1); vq > V0 after the ADC


def mux_offsets_s(n_sensors: int, sample_rate_hz: float, interval_s: float = MUX_INTERVAL_S) -> np.ndarray:
    """``(n_sensors,)`` read-out delays (s) of an array's sensors after the sample time (step 7):
    ``i * min(interval_s, period / n_sensors)``."""
    step = min(interval_s, (1.0 / sample_rate_hz) / max(n_sensors, 1))
    return np.arange(n_sensors) * step
