"""A simulated array of Sharp GP2Y0A710K0F IR range sensors (section 2.2) in the PyBullet scene.

Every parameter comes from the rig: sensor poses from ``rig.ir_sensor`` (rig
frame) and ``rig.pose`` (rig -> world), the physics from ``rig.ir_model``
(:class:`sensors.rig.IRSensorModel`). One reading per sensor per sample
period ``1 / sample_rate_hz``. The world-frame rays are computed once for a
static rig; on a moving platform :meth:`SharpIRArray.set_rig_pose` places
them at the rig's pose of each sample time (:mod:`sim.indoor.platform`).

The rays of :func:`sim.physics.sharp_ir.beam_pattern` for the whole array are
cast with ONE ``rayTestBatch`` per sample (split only beyond PyBullet's
16,383-ray limit), each ``max_ray_length_m`` long; the spot centroid, voltage,
noise, ADC, Eq. (1) and the multiplexed read-out times are
:mod:`sim.physics.sharp_ir`'s.

Timing: sensor ``i`` (rig order) is stamped ``i * mux_interval_s`` after the
sample time ``t`` (:func:`sim.physics.sharp_ir.mux_offsets_s`). The scene
is posed once at ``t`` for the whole array (at 1.2 m/s a person moves ~1 cm
in 10 ms). The sensor's own 16.5 ms output delay is not modelled.
"""

from __future__ import annotations

import numpy as np

from sensors.records import IRReading, Pose
from sensors.rig import Rig
from sim._pybullet import p
from sim.physics.sharp_ir import MUX_INTERVAL_S, beam_pattern, mux_offsets_s, sensor_readout, spot

MAX_RAYS_PER_BATCH = 16383  # PyBullet silently returns nothing for 16,384 or more


class SharpIRArray:
    """All IR sensors of ``rig`` in PyBullet client ``client``; a ``SimSensor``.

    ``sample(client, t, rng)`` casts the array's rays in the scene as it is
    posed and returns one :class:`IRReading` per sensor, in rig order, stamped
    ``t + offsets_s[i]`` (the multiplexed read-out, ``mux_interval_s`` (s) apart
    at most). After each sample, ``last_distance_m``
    (noise-free effective range per sensor, NaN = no return) and
    ``last_hit_bodies`` ((sensors, rays) PyBullet body ids, -1 = no hit) are
    available for ground truth.
    """

    def __init__(self, rig: Rig, client: int, *, mux_interval_s: float = MUX_INTERVAL_S):
        self.rig = rig
        self.client = client
        self.model = rig.ir_model
        self.period_s = 1.0 / self.model.sample_rate_hz
        self.names = rig.ir_names
        n = len(self.names)
        self._pattern = beam_pattern(self.model)                             # (R, 3) sensor frame
        self.rays_per_beam = self._pattern.shape[0]
        self.set_rig_pose(rig.pose)
        self.offsets_s = mux_offsets_s(n, self.model.sample_rate_hz, mux_interval_s)
        self._offsets_list = self.offsets_s.tolist()
        self.last_distance_m = np.full(n, np.nan)
        self.last_hit_bodies = np.full((n, self.rays_per_beam), -1, dtype=int)
        self._w = np.zeros((n, self.rays_per_beam))
        self._sw = np.zeros(n)
        self._hit_set: set | None = None

    def set_rig_pose(self, rig_pose: Pose) -> None:
        """Place the array's rays for rig pose ``rig_pose`` (rig -> world): the static rig's at
        construction, a moving platform's before every sample."""
        n = len(self.names)
        pattern = self._pattern
        rig_rot = np.asarray(rig_pose.rotation)
        origins, dirs, axes = [], [], []
        for spec in self.rig.ir_sensor:
            rot = rig_rot @ np.asarray(spec.pose.rotation)                  # sensor -> world
            origins.append(rig_pose.apply(spec.position_m))
            dirs.append(pattern @ rot.T)
            axes.append(rot[:, 1])
        self.origins = np.asarray(origins, dtype=float).reshape(n, 3)        # world (m)
        self.axes = np.asarray(axes, dtype=float).reshape(n, 3)              # beam axis, world
        self.directions = np.asarray(dirs, dtype=float).reshape(n, self.rays_per_beam, 3)
        L = self.model.max_ray_length_m
        self.ray_from = np.repeat(self.origins, self.rays_per_beam, axis=0)
        self.ray_to = self.ray_from + L * self.directions.reshape(-1, 3)
        # distance along the beam axis per unit of ray length
        self.axial = np.einsum("srk,sk->sr", self.directions, self.axes)
        # PyBullet reads contiguous float64 arrays faster than lists of lists
        self._from_arr = np.ascontiguousarray(self.ray_from)
        self._to_arr = np.ascontiguousarray(self.ray_to)
        self._axial_length = self.axial * L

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
                res = p.rayTestBatch(self._from_arr[start:stop], self._to_arr[start:stop], numThreads=1,
                                     physicsClientId=client)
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
        d_eff, w, sw = spot(dist, bodies >= 0)            # w: returned power per ray, 0 = no hit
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
