"""Likelihoods: ``log_likelihood(particles, observation) -> (N,)`` log p(observation | particle) + const.

* :class:`GaussianPositionLikelihood` -- Gaussian on chosen state columns;
* :class:`RobustPointLikelihood` -- Gaussian (x, y) with a uniform outlier floor (section 2.4).
"""

from __future__ import annotations

import math

import numpy as np


class GaussianPositionLikelihood:
    """Gaussian likelihood of an observed position over given state columns.

    ``columns`` index the particle state (e.g. ``(0, 2)`` for x and y);
    ``std`` is the measurement standard deviation (m) per column.
    """

    def __init__(self, columns=(0, 2), std=0.1):
        self.columns = tuple(columns)
        self.std = std

    def log_likelihood(self, particles, observation):
        d = (particles[:, self.columns] - np.asarray(observation, dtype=float)) / np.asarray(self.std, dtype=float)
        return -0.5 * np.einsum("ij,ij->i", d, d)


class RobustPointLikelihood:
    """Gaussian likelihood of an observed (x, y) point with a uniform outlier floor.

    ``std_m`` (m) per axis; ``outlier_prob`` the prior probability that a
    measurement is a noise peak, spread uniformly over ``area_m2`` (m^2). The
    floor keeps a single noise peak from collapsing the particle cloud.
    """

    def __init__(self, std_m, outlier_prob: float, area_m2: float = 20.0):
        self.std_m = np.broadcast_to(np.asarray(std_m, dtype=float), (2,)).copy()
        self.outlier_prob = float(outlier_prob)
        self.area_m2 = float(area_m2)
        norm = 1.0 / (2 * math.pi * self.std_m[0] * self.std_m[1])
        self._log_in = math.log((1 - self.outlier_prob) * norm)
        self._log_out = math.log(self.outlier_prob / self.area_m2) if self.outlier_prob > 0 else -math.inf
        self._inv_std = 1.0 / self.std_m

    def log_likelihood(self, particles: np.ndarray, observation) -> np.ndarray:
        dx = particles[:, 0] - float(observation[0])
        dx *= self._inv_std[0]
        dy = particles[:, 2] - float(observation[1])
        dy *= self._inv_std[1]
        dx *= dx
        dy *= dy
        dx += dy
        dx *= -0.5
        dx += self._log_in
        return np.logaddexp(dx, self._log_out, out=dx)
