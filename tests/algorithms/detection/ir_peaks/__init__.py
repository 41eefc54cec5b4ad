"""Tests of :mod:`algorithms.detection.ir_peaks`, and hand-made peaks and features they share."""

import numpy as np

from algorithms.detection.ir_peaks import Peaks


def make_peaks(t, sensor, rng_m, spacing=0.2, grad=None) -> Peaks:
    """Peaks at times ``t`` (s) on sensors ``sensor`` ``spacing`` (m) apart, ranges ``rng_m`` (m),
    gradients ``grad`` (m/s, default all -1: something entering)."""
    sensor = np.asarray(sensor)
    g = -np.ones(len(sensor)) if grad is None else np.asarray(grad, float)
    return Peaks(np.asarray(t, float), sensor, sensor * spacing, np.asarray(rng_m, float), g)


def toy_training(seed=0):
    """A separable-ish 4-feature training set: 60 true peaks (many close neighbours) and 60 noise peaks."""
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.integers(3, 7, 60), rng.uniform(0, 0.1, 60), rng.uniform(0.2, 0.4, 60),
                           rng.uniform(0, 0.05, 60)])
    neg = np.column_stack([rng.integers(0, 3, 60), rng.uniform(0, 1.0, 60), rng.uniform(0, 1.0, 60),
                           rng.uniform(0, 2.0, 60)])
    return np.vstack([pos, neg]), np.r_[np.ones(60, int), np.zeros(60, int)]
