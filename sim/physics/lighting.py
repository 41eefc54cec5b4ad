"""Scene lighting as a camera sees it: a schedule of gains and colour casts.

A :class:`LightingSchedule` is a list of events; from event ``k``'s time
``t_s`` (s) on, the colour image is multiplied per channel by
``gain * color`` (``gain`` >= 0, ``color`` an RGB cast in [0, 2]). An event
with ``ramp_s`` > 0 blends linearly from the previous state to its own over
``ramp_s`` seconds (a dimmer); ``ramp_s`` = 0 is a sudden switch. Before the
first event the factor is 1 in every channel.

Only the colour image is affected: depth comes from the sensor's own active
illumination (time of flight), so a tracker on depth does not feel the change
while an appearance-only tracker does -- the point of the lighting scenario.

In a camera's ``params`` the schedule is written as::

    [[rig.camera.params.lighting]]
    t_s = 2.0
    gain = 0.35
    color = [1.0, 0.85, 0.6]
    ramp_s = 0.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pydantic

from sensors.validation import StrictModel, validate


class LightingEvent(StrictModel):
    """From ``t_s`` (s): channel factors ``gain * color``, reached after ``ramp_s`` (s)."""

    t_s: float = pydantic.Field(ge=0)
    gain: float = pydantic.Field(1.0, ge=0, le=4)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ramp_s: float = pydantic.Field(0.0, ge=0)

    @pydantic.field_validator("color")
    @classmethod
    def _cast(cls, c):
        if not all(0.0 <= v <= 2.0 for v in c):
            raise ValueError("colour-cast components must lie in [0, 2]")
        return c


@dataclass(frozen=True)
class LightingSchedule:
    """Piecewise (constant or ramped) per-channel gain as a function of time."""

    events: tuple[LightingEvent, ...] = ()

    @classmethod
    def from_params(cls, items: Sequence[dict] | None, where: str = "lighting") -> "LightingSchedule":
        """Validate a list of event tables (raises :class:`sensors.InputError`)."""
        if not items:
            return cls(())
        if not isinstance(items, (list, tuple)):
            from sensors.errors import InputError

            raise InputError(where, None, "expected a list of lighting events ([[...lighting]] tables)")
        evs = [validate(LightingEvent, it, where, prefix=f"lighting[{i}]") for i, it in enumerate(items)]
        return cls(tuple(sorted(evs, key=lambda e: e.t_s)))

    def factors(self, t: float) -> np.ndarray:
        """The (3,) RGB multiplier at time ``t`` (s)."""
        f = np.ones(3)
        for ev in self.events:
            if t < ev.t_s:
                break
            target = ev.gain * np.asarray(ev.color, dtype=float)
            if ev.ramp_s > 0 and t < ev.t_s + ev.ramp_s:
                a = (t - ev.t_s) / ev.ramp_s
                f = (1 - a) * f + a * target
            else:
                f = target
        return f

    def apply(self, rgb: np.ndarray, t: float) -> np.ndarray:
        """``rgb`` (H, W, 3) uint8 or float lit at time ``t``; returns float32 (0..255, unclipped)."""
        return rgb.astype(np.float32) * self.factors(t).astype(np.float32)
