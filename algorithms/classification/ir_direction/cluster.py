"""The :class:`Cluster` record: the readings believed to come from one object, with their features and label."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from algorithms.classification.ir_direction.constants import FEATURE_NAMES


@dataclass
class Cluster:
    """A set of readings believed to come from one object.

    Arrays share one length: ``t`` (s), ``x`` lateral and ``y`` longitudinal
    position of each reading in the rig frame (m), ``range_m`` (m) and
    ``sensor`` (index into the rig's IR sensors). ``window_start`` (s) is the
    start of the window the cluster was found in; ``features`` are its
    ``[x-t slope, y-t slope]`` (m/s); ``label`` is filled in by a classifier.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    range_m: np.ndarray
    sensor: np.ndarray
    window_start: float = math.nan
    features: np.ndarray | None = None
    label: str | None = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def t_start(self) -> float:
        """Time (s) of the first reading."""
        return float(self.t.min())

    @property
    def t_end(self) -> float:
        """Time (s) of the last reading."""
        return float(self.t.max())

    @property
    def mean_range_m(self) -> float:
        """Mean range (m) of the readings."""
        return float(self.range_m.mean())

    @property
    def lateral_m(self) -> float:
        """Mean lateral position (m, rig frame ``x``) of the readings."""
        return float(self.x.mean())

    def take(self, idx) -> "Cluster":
        """The readings ``idx`` (indices or a boolean mask) as a new cluster, without features or label."""
        return Cluster(self.t[idx], self.x[idx], self.y[idx], self.range_m[idx], self.sensor[idx], self.window_start)

    @staticmethod
    def concat(parts: Sequence["Cluster"]) -> "Cluster":
        """The readings of ``parts`` in one cluster, in time order (stable); the first part's window."""
        cat = [np.concatenate([getattr(p, a) for p in parts]) for a in ("t", "x", "y", "range_m", "sensor")]
        order = np.argsort(cat[0], kind="stable")
        return Cluster(*(c[order] for c in cat), window_start=parts[0].window_start)

    def to_dict(self) -> dict:
        """The JSON view: times (s), mean range (m), mean lateral position (m), label, slopes (m/s)."""
        out = {
            "t_start": self.t_start,
            "t_end": self.t_end,
            "range_m": self.mean_range_m,
            "lateral_m": self.lateral_m,
            "n_readings": len(self),
            "label": self.label,
        }
        if self.features is not None:
            out.update({name: float(v) for name, v in zip(FEATURE_NAMES, self.features)})
        return out
