"""The indoor simulation: a :class:`sensors.source.Source` over a PyBullet scene.

Clock and ticks
---------------
One clock, starting at 0 s. A *tick* is one IR sample period
``T = 1 / rig.ir_model.sample_rate_hz``; tick ``k`` covers ``[k T, (k+1) T)``
and there are ``ceil(duration_s / T)`` of them (t = 0, 0.1, ..., 9.9 s for a
10 s scenario at 10 Hz). ``step()`` returns the records of one tick, in time
order:

* the IR readings sampled at ``k T`` (stamped ``k T + i * 1 ms`` by the
  multiplexed ADC, see :mod:`sim.indoor.ir`),
* one :class:`GroundTruth` per person at ``k T``,
* the records of every extra :class:`SimSensor` (e.g. an RGB-D camera added
  later) whose sample times ``j P`` (its own period ``P``, same clock, first
  sample at 0 s, last before ``duration_s``) fall inside the tick. A sensor
  faster than the IR contributes several samples to one tick, a slower one
  none to some ticks.

Before every sample the scene is posed (people moved kinematically) at that
sample's time. A scenario with a ``[platform]`` moves the rig too
(:class:`sim.indoor.platform.RigMotion`): before every sample the IR rays and
every extra sensor that has ``set_rig_pose`` are placed at the rig's pose of
that time, each tick's ground truth gives ``position_rig_m`` in that pose's
rig frame, and one more record per tick is the platform's own
(``object_id = "platform"``, after the people's). Without a platform nothing of
this runs: the rays are the static rig's, computed once. Times are computed as ``k / rate`` and ``j * P`` (never
accumulated), so they do not drift.

Randomness: ``reset(seed=...)`` makes one ``numpy.random.Generator``
(``default_rng(seed)``; ``seed=None`` uses ``scenario.seed``) and every sensor
draws from it, in time order, so a scenario + rig + seed gives bit-identical
records.
"""

from __future__ import annotations

import math
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from sensors.records import GroundTruth, IRReading, Record
from sensors.rig import Rig
from sensors.source import SourceBase
from sim._pybullet import p
from sim.indoor.config import IndoorScenario
from sim.indoor.ir import SharpIRArray
from sim.indoor.platform import RigMotion, check_platform
from sim.indoor.scene import Scene


@runtime_checkable
class SimSensor(Protocol):
    """A simulated sensor the loop samples every ``period_s`` seconds.

    ``sample`` sees the scene already posed at ``t`` in PyBullet client
    ``client`` and draws any noise from ``rng``."""

    period_s: float

    def sample(self, client: int, t: float, rng: np.random.Generator) -> list[Record]: ...


class IndoorSimulation(SourceBase):
    """A PyBullet indoor scene with walking people, sampled by the rig's IR array
    (and any ``extra_sensors``); implements :class:`sensors.source.Source`.

    Use as a context manager (or call :meth:`close`) to release the PyBullet
    client. ``client`` is the PyBullet ``physicsClientId``; ``time_s`` the
    start time (s) of the last tick returned; ``scene`` the
    :class:`sim.indoor.scene.Scene`; ``ir`` the :class:`sim.indoor.ir.SharpIRArray`.
    """

    def __init__(self, scenario: IndoorScenario, rig: Rig, extra_sensors: Sequence[SimSensor] = ()):
        self.scenario = scenario
        self.rig = rig
        check_platform(scenario, rig, scenario.scenario.name)
        self.motion: RigMotion | None = None
        self.client = p.connect(p.DIRECT)
        try:
            self.scene = Scene(scenario, self.client)
            self.ir = SharpIRArray(rig, self.client)
        except BaseException:
            p.disconnect(physicsClientId=self.client)
            raise
        self.extra_sensors = list(extra_sensors)
        for s in self.extra_sensors:
            if not (isinstance(s.period_s, (int, float)) and s.period_s > 0 and math.isfinite(s.period_s)):
                p.disconnect(physicsClientId=self.client)
                raise ValueError(f"extra sensor {s!r}: period_s must be a finite number > 0 (s), got {s.period_s!r}")
        self.rate_hz = rig.ir_model.sample_rate_hz
        self.period_s = 1.0 / self.rate_hz
        self.duration_s = scenario.scenario.duration_s
        self.n_ticks = max(1, math.ceil(self.duration_s * self.rate_hz - 1e-9))
        self._rig_inv = rig.pose.inverse()
        self._rig_inv_m = self._rig_inv.matrix.tolist()
        self.scene.plan(np.arange(self.n_ticks) / self.rate_hz)
        self._rng: np.random.Generator | None = None
        self._tick = 0
        self._next_sample = [0] * len(self.extra_sensors)
        self._closed = False
        self.time_s = 0.0

    # --- Source -----------------------------------------------------------
    def reset(self, *, seed: int | None = None) -> Rig:
        """Start again at t = 0 with a fresh generator; returns the rig."""
        self._check_open()
        seed = self.scenario.scenario.seed if seed is None else seed
        self._rng = np.random.default_rng(seed)
        if self.scenario.platform is not None:
            self.motion = RigMotion(self.rig, self.scenario.platform, int(seed))
        self._tick = 0
        self._next_sample = [0] * len(self.extra_sensors)
        self.time_s = 0.0
        return self.rig

    def step(self) -> list[Record] | None:
        """The records of the next tick (see the module docstring), or ``None`` after the end."""
        self._check_open()
        if self._rng is None:
            raise RuntimeError("IndoorSimulation.step() called before reset()")
        if self._tick >= self.n_ticks:
            return None
        k = self._tick
        t = k / self.rate_hz
        t_end = (k + 1) / self.rate_hz
        states = self.scene.pose_at(t)
        rig_pose = self._place_rig(t, self.ir)
        records: list[Record] = list(self.ir.sample(self.client, t, self._rng))
        records += self._truth(t, states, rig_pose)
        # extra sensors due in [t, t_end), in time order (ties: the order they were given)
        due: list[tuple[float, int]] = []
        for i, s in enumerate(self.extra_sensors):
            j = self._next_sample[i]
            while True:
                ts = j * s.period_s
                if ts >= t_end - 1e-12 or ts >= self.duration_s - 1e-12:
                    break
                due.append((ts, i))
                j += 1
            self._next_sample[i] = j
        due.sort()
        posed_at = t
        for ts, i in due:
            if ts != posed_at:
                self.scene.pose_at(ts)
                posed_at = ts
            if hasattr(self.extra_sensors[i], "set_rig_pose"):
                self._place_rig(ts, self.extra_sensors[i])
            records += self.extra_sensors[i].sample(self.client, ts, self._rng)
        self._tick += 1
        self.time_s = t
        return records

    def _place_rig(self, t: float, sensor):
        """On a moving platform: put ``sensor`` at the rig's pose of time ``t`` and return that pose."""
        if self.motion is None:
            return None
        pose = self.motion.rig_pose(t)
        sensor.set_rig_pose(pose)
        return pose

    def _truth(self, t: float, states, rig_pose=None) -> list[GroundTruth]:
        out = []
        m = self._rig_inv_m if rig_pose is None else rig_pose.inverse().matrix.tolist()
        for h, (pos, vel, heading, dist) in zip(self.scene.humans, states):
            lo, hi = h.aabb_tuple()
            x, y = float(pos[0]), float(pos[1])
            rig_xyz = tuple(m[i][0] * x + m[i][1] * y + m[i][3] for i in range(3))
            share = self.ir.weight_of(h.body)
            ir_share = ({n: round(w, 4) for n, w in zip(self.ir.names, share.tolist()) if w > 0}
                        if share.any() else None)
            out.append(GroundTruth(
                t=float(t),
                object_id=h.id,
                cls="person",
                position_m=(x, y, 0.0),
                heading_rad=float(heading),
                velocity_mps=(float(vel[0]), float(vel[1]), 0.0),
                size_m=h.size_m,
                position_rig_m=rig_xyz,
                bbox_min_m=lo,
                bbox_max_m=hi,
                ir_share=ir_share,
                distance_walked_m=round(float(dist), 6),
            ))
        if rig_pose is not None:
            out.append(self.motion.truth(t, rig_pose))
        return out

    # --- lifetime ---------------------------------------------------------
    def _check_open(self):
        if self._closed:
            raise RuntimeError("IndoorSimulation is closed")

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                p.disconnect(physicsClientId=self.client)
            except Exception:  # already gone (e.g. interpreter shutdown)
                pass

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass


def run_scenario(scenario: IndoorScenario, rig: Rig, seed: int, progress: bool = False) -> tuple[list[IRReading], list[GroundTruth]]:
    """Simulate the whole scenario; returns ``(IR readings, ground truth)`` in time order.

    ``progress=True`` shows a tqdm bar over the ticks (on stderr)."""
    from tqdm import tqdm

    irs: list[IRReading] = []
    truth: list[GroundTruth] = []
    with IndoorSimulation(scenario, rig) as sim:
        sim.reset(seed=seed)
        with tqdm(total=sim.n_ticks, disable=not progress, desc=scenario.scenario.name, unit="tick", leave=False) as bar:
            while (tick := sim.step()) is not None:
                for r in tick:
                    if isinstance(r, IRReading):
                        irs.append(r)
                    elif isinstance(r, GroundTruth):
                        truth.append(r)
                bar.update(1)
    return irs, truth
