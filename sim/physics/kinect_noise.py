"""Kinect v2-like depth and colour noise (section 3.4), pure numpy: no renderer needed.

The renderer (:mod:`sim.indoor.kinect`) gives clean depth (m, ``inf`` where
nothing was hit) and colour; these functions turn them into what the sensor
reports. ``params`` are the camera's (``DEFAULT_PARAMS`` of
:mod:`sim.indoor.kinect`); all randomness comes from the ``rng`` passed in, in
a fixed order, so a frame's noise depends only on its seed.

Noise model (all vectorised over the image, randomness from the ``rng`` passed in)
------------------------------------------------------------------------------
* **axial**: ``sigma_z(z) = a + k (z - z0)^2`` (m), Gaussian, with
  ``a = 1.2 mm``, ``k = 1.9 mm/m^2``, ``z0 = 0.4 m`` -- the model of C. V.
  Nguyen, S. Izadi, D. Lovell, "Modeling Kinect sensor noise for improved 3D
  reconstruction and tracking", 3DIMPVT 2012, Eq. 3 (fitted on a Kinect v1
  for surfaces 10-60 deg off the normal; the angle term is neglected). It is
  a conservative stand-in for a Kinect v2 (whose time-of-flight noise is a
  few mm); the coefficients are ``params`` (``axial_sigma0_m``,
  ``axial_k_per_m``, ``axial_z0_m``). At 1 / 2 / 3 / 4 / 4.5 m it gives
  1.9 / 6.1 / 14.0 / 25.8 / 33.1 mm.
* **lateral**: every pixel takes its depth from a neighbour displaced by
  ``round(N(0, sigma_L))`` pixels in u and in v (drawn by inverse-CDF table
  look-up from 16-bit uniforms), ``sigma_L = 0.8 px``
  (Nguyen et al. Eq. 1 at normal incidence, ``lateral_sigma_px``), which
  jitters depth edges by about a pixel.
* **edge dropout** (flying pixels): a pixel whose (clean) depth differs from
  any 4-neighbour by more than ``max(edge_min_m, edge_rel * z)``
  (defaults 0.05 m, 4 %) is invalid (0) -- a vectorised test with shifted
  arrays. A floor seen at grazing angle from 1 m (about 1.2 % of z per row at
  4.5 m) survives it; a person's silhouette against the wall does not.
* **random dropout** with probability ``dropout_probability`` (default 0).
* **quantisation** to ``quantum_m`` (1 mm), then **range**: values outside
  ``[spec.min_range_m, spec.max_range_m]`` (and pixels that hit nothing) are 0.
"""

from __future__ import annotations

import functools
import math

import numpy as np


def axial_sigma_m(z, sigma0_m=0.0012, k_per_m=0.0019, z0_m=0.4):
    """Axial depth noise (m) at depth ``z`` (m), Nguyen et al. 2012 Eq. 3."""
    s = np.array(z, dtype=float)  # a copy, worked on in place
    s -= z0_m
    s *= s
    s *= k_per_m
    s += sigma0_m
    return s


@functools.lru_cache(maxsize=8)
def rounded_normal_table(sigma: float, size: int = 65536) -> np.ndarray:
    """``round(N(0, sigma))`` by table look-up: integer ``k`` fills a share
    ``Phi((k + 1/2) / sigma) - Phi((k - 1/2) / sigma)`` of the ``size`` entries
    (exact to 1/65536), so a uniform 16-bit index draws it."""
    kmax = max(1, int(math.ceil(6 * sigma)))
    ks = np.arange(-kmax, kmax + 1)
    cdf = np.array([0.5 * (1 + math.erf((k + 0.5) / (sigma * math.sqrt(2)))) for k in ks])
    edges = np.rint(np.concatenate([[0.0], cdf]) * size).astype(int)
    edges[-1] = size
    return np.repeat(ks, np.diff(edges)).astype(np.int32)


def edge_mask(z: np.ndarray, min_jump_m: float, rel: float) -> np.ndarray:
    """Pixels whose depth jumps to a 4-neighbour by more than ``max(min_jump_m, rel*z)``.

    ``z`` (H, W) metres, ``inf`` where nothing was hit; returns a bool mask.
    """
    zz = np.asarray(z, dtype=np.float32).copy()
    zz[~np.isfinite(zz)] = np.float32(1e6)
    thr = np.minimum(zz, np.float32(1e3))
    thr *= np.float32(rel)
    np.maximum(thr, np.float32(min_jump_m), out=thr)
    m = np.zeros(zz.shape, dtype=bool)
    for axis in (0, 1):
        d = np.abs(np.diff(zz, axis=axis))
        lo = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        hi = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        m[lo] |= d > thr[lo]
        m[hi] |= d > thr[hi]
    return m


def noisy_depth(z: np.ndarray, params: dict, min_range_m: float, max_range_m: float,
                rng: np.random.Generator) -> np.ndarray:
    """The sensor's depth image (m, float32, 0 = invalid) from clean depth ``z`` (m, ``inf`` = no hit)."""
    prm = params
    z = np.asarray(z, dtype=np.float32)
    h, w = z.shape
    if prm["noise"] and prm["lateral_sigma_px"] > 0:
        table = rounded_normal_table(float(prm["lateral_sigma_px"]))
        dv, du = np.take(table, rng.integers(0, table.size, size=(2, h, w), dtype=np.uint16))   # take: ~1.5x indexing
        dv += np.arange(h, dtype=np.int32)[:, None]
        du += np.arange(w, dtype=np.int32)[None, :]
        np.clip(dv, 0, h - 1, out=dv)
        np.clip(du, 0, w - 1, out=du)
        dv *= w
        dv += du
        z = np.take(z.ravel(), dv)  # z[v + dv, u + du], by flat index (several times faster)
    edge = edge_mask(z, float(prm["edge_min_m"]), float(prm["edge_rel"]))
    finite = np.isfinite(z)
    out = z.copy()
    if prm["noise"]:
        sig = axial_sigma_m(np.where(finite, out, np.float32(0.0)), prm["axial_sigma0_m"], prm["axial_k_per_m"],
                            prm["axial_z0_m"])
        n = rng.standard_normal((h, w))
        n *= sig
        out += n.astype(np.float32)
        if prm["dropout_probability"] > 0:
            edge |= rng.random((h, w)) < float(prm["dropout_probability"])
    q = float(prm["quantum_m"])
    if q > 0:
        out /= np.float32(q)
        np.round(out, out=out)
        out *= np.float32(q)
    bad = ~finite
    bad |= edge
    bad |= out < min_range_m
    bad |= out > max_range_m
    out[bad] = 0.0
    return out


def lit_color(rgb: np.ndarray, factors: np.ndarray, params: dict, rng: np.random.Generator) -> np.ndarray:
    """Colour under per-channel lighting gains ``factors`` (rounded, saturated; ``cv2.transform``), plus
    integer pixel noise ``round(N(0, color_noise))`` by table look-up, clipped to 0..255; uint8 RGB."""
    import cv2

    f = np.asarray(factors)
    img = np.ascontiguousarray(rgb)
    if not np.all(f == 1.0):
        img = cv2.transform(img, np.diag(f).astype(np.float32))
    if params["noise"] and params["color_noise"] > 0:
        table = rounded_normal_table(float(params["color_noise"])).astype(np.int16)
        noise = np.take(table, rng.integers(0, table.size, size=img.shape, dtype=np.uint16))
        return cv2.add(img, noise, dtype=cv2.CV_8U)  # saturating: clipped to 0..255
    return img.copy() if img is rgb else img
