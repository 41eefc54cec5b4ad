"""Step 1 of section 2.3: :class:`BackgroundFilter`, which drops out-of-range and background readings."""

from __future__ import annotations

import math

import numpy as np

from algorithms.classification.ir_direction.constants import (
    DEFAULT_BACKGROUND_MARGIN_M,
    DEFAULT_THRESHOLD_M,
    DEFAULT_VALID_RANGE_M,
)
from sensors.formats.irlog import IRLog
from sensors.rig import Rig

MODES = ("fixed", "learned")


class BackgroundFilter:
    """Drop readings that are out of range or belong to the background.

    ``mode="fixed"``: keep readings with ``valid_min <= range <= threshold_m``
    (m; the dissertation ignores everything above 12 ft).

    ``mode="learned"``: :meth:`fit` on a few observations of the empty scene
    learns, per sensor, the background range (m, the median of its valid
    readings -- a wall); :meth:`transform` then keeps readings nearer than
    ``background - margin_m``. A sensor that saw nothing valid while learning
    (open space) keeps everything in its valid interval. ``learn_s`` (s):
    learn from the log's first seconds only (default: all of it).

    In both modes readings outside the sensor's valid interval
    ``valid_range_m = (min, max)`` (m) are dropped.
    """

    def __init__(self, mode: str = "fixed", threshold_m: float = DEFAULT_THRESHOLD_M,
                 valid_range_m: tuple[float, float] = DEFAULT_VALID_RANGE_M,
                 margin_m: float = DEFAULT_BACKGROUND_MARGIN_M, learn_s: float | None = None):
        if mode not in MODES:
            raise ValueError(f"mode must be 'fixed' or 'learned', got {mode!r}")
        self.mode = mode
        self.threshold_m = float(threshold_m)
        self.valid_range_m = (float(valid_range_m[0]), float(valid_range_m[1]))
        self.margin_m = float(margin_m)
        self.learn_s = learn_s
        self.background_m_: dict[str, float] | None = None

    @classmethod
    def from_rig(cls, rig: Rig, **kwargs) -> "BackgroundFilter":
        """A filter using the rig's IR valid interval."""
        kwargs.setdefault("valid_range_m", (rig.ir_model.min_range_m, rig.ir_model.max_range_m))
        return cls(**kwargs)

    def fit(self, log: IRLog) -> "BackgroundFilter":
        """Learn the per-sensor background from ``log`` (its first ``learn_s``
        seconds if set). A no-op for ``mode="fixed"``."""
        if self.mode == "fixed":
            return self
        sel = log
        if self.learn_s is not None and len(log):
            sel = log.select(log.t <= log.t[0] + self.learn_s)
        lo, hi = self.valid_range_m
        bg: dict[str, float] = {}
        for name in np.unique(sel.sensor.astype(str)):
            r = sel.range_m[(sel.sensor == name)]
            r = r[(r >= lo) & (r <= hi)]
            bg[str(name)] = float(np.median(r)) if len(r) else math.inf
        self.background_m_ = bg
        return self

    def mask(self, log: IRLog) -> np.ndarray:
        """Boolean mask of the readings kept."""
        lo, hi = self.valid_range_m
        r = log.range_m
        keep = (r >= lo) & (r <= hi)
        if self.mode == "fixed":
            return keep & (r <= self.threshold_m)
        if self.background_m_ is None:
            raise RuntimeError("BackgroundFilter(mode='learned') must be fitted before transform")
        limit = np.array([self.background_m_.get(str(s), math.inf) for s in log.sensor], dtype=float) - self.margin_m
        return keep & (r < limit)

    def transform(self, log: IRLog) -> IRLog:
        """The readings of ``log`` that are in range and not background."""
        return log.select(self.mask(log))

    def fit_transform(self, log: IRLog) -> IRLog:
        """:meth:`fit` on ``log``, then :meth:`transform` it."""
        return self.fit(log).transform(log)
