"""Hand-made inputs for the section 2.3 tests: the 3-sensor rig, noise-free logs of a box person, toy clusters."""

from __future__ import annotations

import math

import numpy as np

from algorithms.classification.ir_direction import LABELS, Cluster
from sensors.formats.irlog import IRLog
from sensors.rig import IRSensorSpec, Rig

SENSOR_X = (0.1524, 0.3048, 0.4572)
"""Lateral positions (m) of the three sensors, as on the section 2.3 rig."""

NAMES = ("ir_left", "ir_middle", "ir_right")
WALL = 3.81
"""The back wall's range (m)."""

HEADING_DEG = {"away": 90, "towards": -90, "left_to_right": 0, "right_to_left": 180,
               "diagonal_left_to_right": -45, "diagonal_right_to_left": 135}
CROSSINGS = ("left_to_right", "right_to_left", "diagonal_left_to_right", "diagonal_right_to_left")


def rig() -> Rig:
    """Three forward-looking sensors at :data:`SENSOR_X`, 0.7376 m up."""
    return Rig(name="t", ir_sensor=tuple(IRSensorSpec(name=n, position_m=(x, 0.0, 0.7376)) for n, x in zip(NAMES, SENSOR_X)))


def ideal_log(label: str, speed: float = 1.0, width: float = 0.3, duration: float = 10.0, t_mid: float = 5.0) -> IRLog:
    """Noise-free readings of a box person (lateral width ``width`` m, ``speed`` m/s) in front of a wall;
    the walk lasts from ``t_mid - 1`` to ``t_mid + 1`` (s)."""
    xc = SENSOR_X[1]
    t, s, r = [], [], []
    for k in range(int(duration * 10)):
        tk = k / 10.0
        if label == "stationary":
            cx, cy = xc, 2.0
        else:
            h = math.radians(HEADING_DEG[label])
            # straight walks only during [t_mid - 1, t_mid + 1]; standing (out of the beams for crossings) otherwise
            tau = min(max(tk - t_mid, -1.0), 1.0)
            cx = xc + speed * tau * math.cos(h)
            cy = 2.2 + speed * tau * math.sin(h)
            if label in CROSSINGS and abs(tk - t_mid) > 1:
                cx = xc + 5.0
        for name, x in zip(NAMES, SENSOR_X):
            t.append(tk)
            s.append(name)
            r.append(cy if abs(x - cx) <= width / 2 else WALL)
    return IRLog(np.array(t), np.array(s, dtype=object), np.array(r), np.full(len(t), np.nan))


def cluster(t, y, x=0.3) -> Cluster:
    """A cluster of readings at times ``t`` (s) and ranges ``y`` (m), all at lateral ``x`` (m)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    return Cluster(t, np.full(len(t), x), y, y, np.zeros(len(t), int))


def walk(t0: float, t1: float, y_of_t, x: float = SENSOR_X[1], sensor: int = 1, label=None, window=math.nan) -> Cluster:
    """A cluster of one sensor's readings every 0.1 s over ``[t0, t1]`` (s), range ``y_of_t(t)`` (m)."""
    t = np.round(np.arange(round(t0 * 10), round(t1 * 10) + 1) / 10.0, 10)
    y = np.asarray(y_of_t(t), dtype=float) * np.ones_like(t)
    c = Cluster(t, np.full(len(t), x), y, y.copy(), np.full(len(t), sensor), window)
    c.label = label
    return c


def toy_training(rng: np.random.Generator, centres=None, n: int = 15, sd: float = 0.2):
    """``(X, y)``: ``n`` slope pairs (m/s) per class around one centre each."""
    centres = centres or [(0, 1), (0, -1), (1, 0), (-1, 0), (0.7, -0.7), (-0.7, 0.7), (0, 0)]
    X = np.vstack([rng.normal(c, sd, size=(n, 2)) for c in centres])
    return X, np.repeat(LABELS, n)
