"""Likelihoods: ``log_likelihood(particles, observation) -> (N,)`` log p(observation | particle) + const.

* :class:`GaussianPositionLikelihood` -- Gaussian on chosen state columns;
* :class:`RobustPointLikelihood` -- Gaussian (x, y) with a uniform outlier floor (section 2.4);
* :class:`XZPositionLikelihood` -- the particle-dependent factor of Eq. 26 in the x-z plane (section 3);
* :class:`HistogramBoxLikelihood` -- the colour-histogram likelihood of a box per particle (Pérez et al.),
  with :func:`box_histograms` and :func:`bhattacharyya_distance`;
* :class:`ColourHOGLikelihood` -- section 2.5's camera likelihood, Eqs. 18-19: colour x HOG [x IR proximity].
"""

from __future__ import annotations

import math

import numpy as np


class GaussianPositionLikelihood:
    """Gaussian likelihood of an observed position over given state columns.

    ``columns`` index the particle state (e.g. ``(0, 2)`` for x and y);
    ``std`` is the measurement standard deviation (m) per column (a scalar or one per column).
    Particles may carry leading batch axes, ``(..., N, D)``; the observation is then ``(..., k)``,
    one position per filter (see :mod:`algorithms.filters.batch`).
    """

    def __init__(self, columns=(0, 2), std=0.1):
        self.columns = tuple(columns)
        self.std = std

    def log_likelihood(self, particles, observation):
        obs = np.asarray(observation, dtype=float)
        batched = particles.ndim > 2 and obs.ndim == particles.ndim - 1
        scalar = isinstance(self.std, (float, int)) or np.ndim(self.std) == 0
        std = None if scalar else np.broadcast_to(np.asarray(self.std, dtype=float), (len(self.columns),))
        # one column at a time: contiguous (N,) temporaries, no broadcast over a strided (N, k) view and no
        # reduction along a short last axis (both cost more than the arithmetic here); same sums, same order
        out = None
        for i, c in enumerate(self.columns):
            d = np.subtract(particles[..., c], obs[..., i, None] if batched else obs[..., i])
            if not scalar:
                d /= std[i]
            d *= d
            if out is None:
                out = d
            else:
                out += d
        out *= (-0.5 / float(self.std) ** 2) if scalar else -0.5
        return out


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
        """``(N,)`` for ``(N, D)`` particles and an ``(x, y)`` observation, or ``(B, N)`` for a batch's
        ``(B, N, D)`` particles and ``(B, 2)`` observations (:mod:`algorithms.filters.batch`)."""
        if particles.ndim == 2:
            ox, oy = float(observation[0]), float(observation[1])
        else:
            obs = np.asarray(observation, dtype=float)
            ox, oy = obs[:, 0, None], obs[:, 1, None]
        dx = particles[..., 0] - ox
        dx *= self._inv_std[0]
        dy = particles[..., 2] - oy
        dy *= self._inv_std[1]
        dx *= dx
        dy *= dy
        dx += dy
        dx *= -0.5
        dx += self._log_in
        return np.logaddexp(dx, self._log_out, out=dx)


def bhattacharyya_distance(p, q) -> np.ndarray:
    """``sqrt(1 - rho)`` between normalised histograms along the last axis (broadcasts)."""
    rho = np.sum(np.sqrt(np.asarray(p) * np.asarray(q)), axis=-1)
    return np.sqrt(np.clip(1.0 - rho, 0.0, 1.0))


def bhattacharyya_to(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``(M,)`` distances of :func:`bhattacharyya_distance` from the rows of ``p`` ``(M, D)`` (float, changed in
    place) to one histogram ``q`` ``(D,)``, the coefficient as one matrix-vector product of square roots:
    for many candidates against one reference several times faster (its sums round differently, so the two
    are not interchangeable inside one tracker's results)."""
    rho = np.sqrt(p, out=p) @ np.sqrt(q)
    return np.sqrt(np.clip(1.0 - rho, 0.0, 1.0, out=rho), out=rho)


class XZPositionLikelihood:
    """The particle-dependent factor of Eq. 26: ``exp(-d_Euc^2 / 2 sigma_3^2)`` in the x-z plane.

    Particles ``[X, Xdot, Z, Zdot]``; the observation ``(x, z)``; ``sigma_m`` (m) is sigma_3.
    """

    def __init__(self, sigma_m: float):
        self.sigma_m = sigma_m

    def log_likelihood(self, particles, observation):
        dx = particles[:, 0] - observation[0]
        dz = particles[:, 2] - observation[1]
        return -(dx * dx + dz * dz) / (2 * self.sigma_m ** 2)


def box_histograms(bin_image: np.ndarray, centres_u, centres_v, widths, heights, grid: int,
                   n_bins: int) -> np.ndarray:
    """``(M, n_bins)`` normalised histograms of the bin indices of ``bin_image`` (``(H, W)`` ints in
    ``[0, n_bins)``) inside M boxes (centres, widths and heights in px), each sampled on a fixed
    ``grid x grid`` lattice so that all M come from one ``np.bincount``."""
    g = (np.arange(grid) + 0.5) / grid - 0.5
    H, W = bin_image.shape
    us = np.clip((centres_u[:, None] + widths[:, None] * g[None, :]).astype(np.int64), 0, W - 1)   # (M, g)
    vs = np.clip((centres_v[:, None] + heights[:, None] * g[None, :]).astype(np.int64), 0, H - 1)
    samples = bin_image[vs[:, :, None], us[:, None, :]].reshape(len(us), -1)                      # (M, g*g)
    offs = np.arange(len(us))[:, None] * n_bins
    h = np.bincount((samples + offs).ravel(), minlength=len(us) * n_bins).reshape(len(us), n_bins)
    return h / h.sum(axis=1, keepdims=True)


class HistogramBoxLikelihood:
    """The colour-histogram likelihood of Pérez et al. (2002): ``exp(-d_B^2 / 2 sigma^2)``.

    Particles ``[u, u_dot, v, v_dot, log_s]`` (box centre in px, log of the box
    scale); each particle's box is ``box_size_px`` (w, h) times ``exp(log_s)``;
    the observation is the frame's per-pixel bin image; ``d_B`` the
    Bhattacharyya distance of each box's histogram (:func:`box_histograms`) to
    ``reference`` (``(n_bins,)``), which :meth:`blend` can adapt.
    """

    def __init__(self, reference: np.ndarray, box_size_px, sigma: float, grid: int):
        self.reference = np.asarray(reference, dtype=float)
        self.w0, self.h0 = float(box_size_px[0]), float(box_size_px[1])
        self.sigma, self.grid = sigma, grid

    def blend(self, histogram: np.ndarray, rate: float) -> None:
        """Reference <- (1 - rate) reference + rate histogram."""
        self.reference = (1 - rate) * self.reference + rate * histogram

    def distances(self, particles, bin_image) -> np.ndarray:
        s = np.exp(particles[:, 4])
        hist = box_histograms(bin_image, particles[:, 0], particles[:, 2], self.w0 * s, self.h0 * s, self.grid,
                              self.reference.size)
        return bhattacharyya_distance(hist, self.reference[None, :])

    def log_likelihood(self, particles, observation):
        d = self.distances(particles, observation)
        return -d * d / (2 * self.sigma ** 2)


class ColourHOGLikelihood:
    """Section 2.5's camera likelihood, Eq. 18 (colour x HOG x IR proximity) or Eq. 19 (colour x HOG)::

        p(z | X) ~ exp(-d_color^2 / 2 s1^2) exp(-d_hog^2 / 2 s2^2) [exp(-d_euc^2 / 2 s3^2)]

    The observation is ``(d_color, d_hog, point_px)``: the ``(N,)`` Bhattacharyya distances (in [0, 1]) of
    every particle's patch to the reference colour histogram and HOG feature, already computed for the
    current particles (the patch features are the tracker's, all particles at once), and the IR tracker's
    projected point ``(x, y)`` in px, or ``None`` for Eq. 19. ``d_euc`` (px) is the distance from the
    particle's centre, state columns ``columns`` (default ``(0, 3)``: x and y of ``[x, x_dot, x_ddot, y, ...]``),
    to that point. ``sigma_color``, ``sigma_hog`` (distance units) and ``sigma_px`` (px) are s1, s2, s3.
    """

    def __init__(self, sigma_color: float, sigma_hog: float, sigma_px: float, columns=(0, 3)):
        self.sigma_color, self.sigma_hog, self.sigma_px = float(sigma_color), float(sigma_hog), float(sigma_px)
        self.columns = tuple(columns)

    def log_likelihood(self, particles, observation):
        d_color, d_hog, point = observation
        d_color, d_hog = np.asarray(d_color, dtype=float), np.asarray(d_hog, dtype=float)
        out = -(d_color * d_color) / (2 * self.sigma_color ** 2) - (d_hog * d_hog) / (2 * self.sigma_hog ** 2)
        if point is not None:
            dx = particles[:, self.columns[0]] - float(point[0])
            dy = particles[:, self.columns[1]] - float(point[1])
            out -= (dx * dx + dy * dy) / (2 * self.sigma_px ** 2)
        return out
