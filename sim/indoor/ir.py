"""A simulated array of Sharp GP2Y0A710K0F IR range sensors (section 2.2).

Every parameter comes from the rig: sensor poses from ``rig.ir_sensor`` (rig
frame) and ``rig.pose`` (rig -> world), the physics from ``rig.ir_model``
(:class:`sensors.rig.IRSensorModel`). One reading per sensor per sample
period ``1 / sample_rate_hz``.

Model, step by step
-------------------
1. **Beam.** Each sensor's beam is ``rays_per_beam`` rays filling a circular
   cone of full angle ``beam_width_deg`` about the sensor's +y axis (3.5 deg
   is ~16 cm wide at 2.6 m), laid out as a Vogel (sunflower) spiral so that
   every ray stands for an equal share of the spot's area; with one ray the
   beam is its axis. The rays of the whole array are cast with ONE
   ``rayTestBatch`` per sample (split only beyond PyBullet's 16,383-ray
   limit), each ``max_ray_length_m`` long.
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

Timing: the sensors are read by one multiplexed ADC; sensor ``i`` (rig
order) is stamped ``t + i * mux_interval_s`` after the sample time ``t``
(default 1 ms, shrunk to fit in the period for very large arrays). The
scene is posed once at ``t`` for the whole array (at 1.2 m/s a person moves
~1 cm in 10 ms). The sensor's own 16.5 ms output delay is not modelled.

Noise-figure rule of thumb: Eq. (1) gives ``dV/dd = -1.0943 V m / (d - 0.2441 m)^2``,
so 6 mV of noise is ~0.3 cm at 1 m, ~4 cm at 3 m, ~12 cm at 5 m, ~15 cm at
5.5 m; a 10-bit LSB over 5 V (4.9 mV) is ~10 cm at 5 m.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sensors.records import IRReading
from sensors.rig import IRSensorModel, Rig
from sensors.sharp import A, B, V0, range_to_voltage_v
from sim._pybullet import p

MAX_RAYS_PER_BATCH = 16383  # PyBullet silently returns nothing for 16,384 or more
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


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


def _spot(hit_distance_m: np.ndarray, hit: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    return _spot(np.asarray(hit_distance_m, dtype=float), np.asarray(hit, dtype=bool))[0]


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


class SharpIRArray:
    """All IR sensors of ``rig`` in PyBullet client ``client``; a ``SimSensor``.

    ``sample(client, t, rng)`` casts the array's rays in the scene as it is
    posed and returns one :class:`IRReading` per sensor, in rig order, stamped
    ``t + i * mux_interval_s``. After each sample, ``last_distance_m``
    (noise-free effective range per sensor, NaN = no return) and
    ``last_hit_bodies`` ((sensors, rays) PyBullet body ids, -1 = no hit) are
    available for ground truth.
    """

    def __init__(self, rig: Rig, client: int, *, mux_interval_s: float = 1e-3):
        self.rig = rig
        self.client = client
        self.model = rig.ir_model
        self.period_s = 1.0 / self.model.sample_rate_hz
        self.names = rig.ir_names
        n = len(self.names)
        self.mux_interval_s = min(mux_interval_s, self.period_s / max(n, 1))
        pattern = beam_pattern(self.model)                                   # (R, 3) sensor frame
        rig_rot = np.asarray(rig.pose.rotation)
        origins, dirs, axes = [], [], []
        for spec in rig.ir_sensor:
            rot = rig_rot @ np.asarray(spec.pose.rotation)                  # sensor -> world
            origins.append(rig.pose.apply(spec.position_m))
            dirs.append(pattern @ rot.T)
            axes.append(rot[:, 1])
        self.rays_per_beam = pattern.shape[0]
        self.origins = np.asarray(origins, dtype=float).reshape(n, 3)        # world (m)
        self.axes = np.asarray(axes, dtype=float).reshape(n, 3)              # beam axis, world
        self.directions = np.asarray(dirs, dtype=float).reshape(n, self.rays_per_beam, 3)
        L = self.model.max_ray_length_m
        self.ray_from = np.repeat(self.origins, self.rays_per_beam, axis=0)
        self.ray_to = self.ray_from + L * self.directions.reshape(-1, 3)
        # distance along the beam axis per unit of ray length
        self.axial = np.einsum("srk,sk->sr", self.directions, self.axes)
        self.offsets_s = np.arange(n) * self.mux_interval_s
        self._offsets_list = self.offsets_s.tolist()
        # PyBullet reads contiguous float64 arrays faster than lists of lists
        self._from_arr = np.ascontiguousarray(self.ray_from)
        self._to_arr = np.ascontiguousarray(self.ray_to)
        self._axial_length = self.axial * L
        self.last_distance_m = np.full(n, np.nan)
        self.last_hit_bodies = np.full((n, self.rays_per_beam), -1, dtype=int)
        self._w = np.zeros((n, self.rays_per_beam))
        self._sw = np.zeros(n)
        self._hit_set: set | None = None

    def cast(self, client: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Cast every ray; returns ``(body ids (S, R), hit distance along the axis (S, R) m)``."""
        client = self.client if client is None else client
        n = len(self.names)
        total = n * self.rays_per_beam
        if total <= MAX_RAYS_PER_BATCH:
            res = p.rayTestBatch(self._from_arr, self._to_arr, numThreads=1, physicsClientId=client)
            cols = list(zip(*res))
            bodies = np.array(cols[0], dtype=int)
            frac = np.array(cols[2], dtype=float)
        else:
            bodies = np.full(total, -1, dtype=int)
            frac = np.ones(total)
            for start in range(0, total, MAX_RAYS_PER_BATCH):
                stop = min(start + MAX_RAYS_PER_BATCH, total)
                res = p.rayTestBatch(self._from_arr[start:stop], self._to_arr[start:stop], numThreads=1, physicsClientId=client)
                cols = list(zip(*res))
                bodies[start:stop] = cols[0]
                frac[start:stop] = cols[2]
        bodies = bodies.reshape(n, self.rays_per_beam)
        dist = frac.reshape(n, self.rays_per_beam) * self._axial_length
        return bodies, dist

    def sample(self, client: int, t: float, rng: np.random.Generator) -> list[IRReading]:
        if not self.names:
            return []
        bodies, dist = self.cast(client)
        d_eff, w, sw = _spot(dist, bodies >= 0)            # w: returned power per ray, 0 = no hit
        volts, ranges = sensor_readout(d_eff, self.model, rng)
        self.last_distance_m = d_eff
        self.last_hit_bodies = bodies
        self._w, self._sw = w, sw
        self._hit_set = None
        times = self._times(t)
        return [IRReading(tt, name, r, v) for tt, name, r, v in zip(times, self.names, ranges.tolist(), volts.tolist())]

    def _times(self, t: float) -> list[float]:
        return [round(float(t + off), 9) for off in self._offsets_list]

    @property
    def last_weights(self) -> np.ndarray:
        """(sensors, rays) share of each ray in its beam's returned power (last sample)."""
        sw = self._sw[:, None]
        return np.divide(self._w, sw, out=np.zeros_like(self._w), where=sw > 0)

    def weight_of(self, body: int) -> np.ndarray:
        """Per sensor, the share (0..1) of the last sample's returned power that came from ``body``."""
        if self._hit_set is None:
            self._hit_set = set(np.unique(self.last_hit_bodies).tolist())
        if body not in self._hit_set:
            return np.zeros(len(self.names))
        return (self.last_weights * (self.last_hit_bodies == body)).sum(axis=1)
