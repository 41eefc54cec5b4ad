"""Sparse HOG block features and sparse linear-SVM scoring for :mod:`algorithms.detection.hog`.

The numbers are ``cv2.HOGDescriptor``'s (unsigned gradients, a Gaussian spatial window of sigma =
block / 4, bilinear interpolation into cells and bins, L2-Hys normalisation; float32 summation order
aside), computed only where the image has a gradient. A block whose pixels all have zero gradient has
an all-zero histogram, so its normalised features are exactly zero and it adds nothing to a window's
score; rendered frames are mostly flat (a few per cent of the pixels of a highway frame have a
gradient), so working on the non-zero pixels, cells and blocks only does a small fraction of
OpenCV's per-block work. Levels where many pixels or cells have a gradient (``DENSE_FRACTION``,
``DENSE_CELL_FRACTION``) are left to the caller's dense path.

Layout supported: square cells of ``cell`` px, square blocks of ``ncell x ncell`` cells, block stride
= one cell (the detector's 8/4/4 layout). Pixel coordinates: x right, y down.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

DENSE_FRACTION = 0.25
"""Above this share of pixels with a gradient a level is described densely (OpenCV), without looking further."""
DENSE_CELL_FRACTION = 0.3
"""Above this share of cells with a gradient a level is described densely (OpenCV). The sparse path's cost
grows with the cells and blocks it touches: on a 640x480 level measured here ~25 ms times the share of cells
with a gradient, OpenCV's 7-12 ms whatever the content (scattered salt noise touching 47 % of the cells:
10 vs 7 ms; a rendered highway frame, 3-5 % of the cells: 1-3 ms vs 12-42 ms at 1x-2x)."""


def supported(cell_px: int, block_px: int, block_stride_px: int) -> bool:
    """Whether this module handles the HOG layout (block stride one cell, whole cells per block)."""
    return block_stride_px == cell_px and block_px % cell_px == 0


@lru_cache(maxsize=8)
def _pixel_weights(cell: int, ncell: int) -> np.ndarray:
    """``(Q, K, cell*cell)`` float32: weight with which a pixel of phase ``(py, px)`` (its position in its
    cell) adds to cell ``k = cx * ncell + cy`` of the block it sits in at quadrant ``q = qy * ncell + qx``
    (the block ``qy`` cells up and ``qx`` cells left of the pixel's cell) -- OpenCV's Gaussian window
    times its bilinear cell weights (``HOGCache::init``)."""
    bp = cell * ncell
    sigma = bp / 4.0  # HOGDescriptor::getWinSigma() for a square block: (w + h) / 8
    scale = np.float32(1.0 / (sigma * sigma * 2))
    d2 = (np.arange(bp, dtype=np.float32) - np.float32(bp * 0.5)) ** 2
    gauss = np.exp(-(d2[:, None] + d2[None, :]) * scale).astype(np.float32)  # (i, j) as OpenCV's weights(i, j)
    # per axis: position t in the block -> weight of each cell (a cell outside the block drops its share)
    w1 = np.zeros((bp, ncell), np.float32)
    for t in range(bp):
        f = np.float32((t + 0.5) / cell - 0.5)
        i0 = math.floor(f)
        fr = np.float32(f - i0)
        if 0 <= i0 < ncell:
            w1[t, i0] = np.float32(1.0) - fr
        if 0 <= i0 + 1 < ncell:
            w1[t, i0 + 1] = fr
    g = gauss.reshape(ncell, cell, ncell, cell).transpose(0, 2, 1, 3)  # (qy, qx, py, px)
    w = w1.reshape(ncell, cell, ncell).transpose(0, 2, 1)  # (q, cell of the block, p) along one axis
    cells = w[None, :, :, None, None, :] * w[:, None, None, :, :, None]  # (qy, qx, cx, cy, py, px)
    out = g[:, :, None, None, :, :] * cells
    return out.reshape(ncell * ncell, ncell * ncell, cell * cell).astype(np.float32)


@lru_cache(maxsize=4)
def _bin_tables(nbins: int) -> tuple[np.ndarray, np.ndarray]:
    """Bins ``(q0, q1)`` of ``floor(a) + 1`` for ``floor(a)`` in ``[-1, 2 nbins - 1]`` (unsigned gradients:
    angles in ``[0, 2 pi)`` fold onto ``[0, pi)``), as ``computeGradient`` wraps them."""
    h = np.arange(-1, 2 * nbins)
    q0 = h % nbins
    return q0, (q0 + 1) % nbins


def _gradients(img: np.ndarray, nbins: int, max_fraction: float = 1.0):
    """Pixels of ``img`` (uint8) with a gradient, as ``HOGDescriptor::computeGradient`` computes it (central
    differences, reflect-101 border): their ``y, x`` (px), bins ``q0, q1`` and weighted magnitudes ``g0, g1``;
    ``None`` if more than ``max_fraction`` of the pixels have one."""
    h, w = img.shape
    pad = cv2.copyMakeBorder(img, 1, 1, 1, 1, cv2.BORDER_REFLECT_101)
    # which pixels have a gradient: uint8 comparisons over the image, arithmetic over those pixels only
    mask = cv2.bitwise_or(cv2.absdiff(pad[1:-1, 2:], pad[1:-1, :-2]), cv2.absdiff(pad[2:, 1:-1], pad[:-2, 1:-1]))
    n = cv2.countNonZero(mask)
    if n > max_fraction * mask.size:
        return None
    pts = cv2.findNonZero(mask)
    if pts is None:
        e = np.zeros(0, np.intp)
        return e, e, e, e, np.zeros(0, np.float32), np.zeros(0, np.float32)
    x, y = pts[:, 0, 0], pts[:, 0, 1]
    w2 = w + 2
    at = (y + 1) * w2 + (x + 1)
    flat = pad.ravel()
    fx = flat[at + 1].astype(np.float32) - flat[at - 1]
    fy = flat[at + w2].astype(np.float32) - flat[at - w2]
    mag, ang = cv2.cartToPolar(fx, fy)  # OpenCV's own atan approximation, as computeGradient uses
    a = ang.ravel() * np.float32(nbins / math.pi) - np.float32(0.5)
    hidx = np.floor(a)
    fr = a - hidx
    mag = mag.ravel()
    g0 = mag * (np.float32(1.0) - fr)
    g1 = mag * fr
    t0, t1 = _bin_tables(nbins)
    k = hidx.astype(np.intp) + 1
    return y, x, t0[k], t1[k], g0, g1


def level_blocks(level: np.ndarray, cell: int, ncell: int, nbins: int):
    """Non-zero HOG blocks of a whole uint8 image, or ``None`` when too many pixels have a gradient.

    Returns ``(shape, ids, feats)``: the block grid ``(n_blocks_y, n_blocks_x)``, the flat (row-major)
    indices of its blocks that are not all zero, and their features ``(n, ncell * ncell * nbins)``
    float32 in OpenCV's order (cells x-major, then bins). Every other block's features are zero.
    """
    bp = cell * ncell
    h, w = level.shape
    nbx, nby = (w - bp) // cell + 1, (h - bp) // cell + 1
    hh, ww = bp + (nby - 1) * cell, bp + (nbx - 1) * cell
    img = np.ascontiguousarray(level[:hh, :ww])  # HOGDescriptor sees the window only (its border too)
    grads = _gradients(img, nbins, DENSE_FRACTION)
    if grads is None:
        return None
    y, x, q0, q1, g0, g1 = grads
    dim = ncell * ncell * nbins
    if not len(y):
        return (nby, nbx), np.zeros(0, np.intp), np.zeros((0, dim), np.float32)
    hc, wc = hh // cell, ww // cell
    cy, py = np.divmod(y, cell)
    cx, px = np.divmod(x, cell)
    cell_id = cy * wc + cx
    # compact the cells that have a gradient
    used = np.zeros(hc * wc, bool)
    used[cell_id] = True
    cells = np.flatnonzero(used)
    if len(cells) > DENSE_CELL_FRACTION * used.size:
        return None
    lut = np.empty(hc * wc, np.intp)
    lut[cells] = np.arange(len(cells))
    nph = cell * cell
    d = np.zeros((nph, len(cells), nbins), np.float32)  # each (phase, cell) holds exactly one pixel
    base = (py * cell + px) * (len(cells) * nbins) + lut[cell_id] * nbins
    flat = d.reshape(-1)
    flat[base + q0] = g0
    flat[base + q1] = g1
    wts = _pixel_weights(cell, ncell)  # (Q, K, phases)
    nq, nk = wts.shape[:2]
    t = (wts.reshape(nq * nk, nph) @ d.reshape(nph, -1)).reshape(nq, nk, len(cells), nbins)
    ccy, ccx = np.divmod(cells, wc)
    # the blocks these cells sit in, one quadrant at a time (a cell is in a block at most once)
    bys, bxs = [], []
    for q in range(nq):
        qy, qx = divmod(q, ncell)
        bys.append(ccy - qy)
        bxs.append(ccx - qx)
    by, bx = np.stack(bys), np.stack(bxs)
    ok = (by >= 0) & (by < nby) & (bx >= 0) & (bx < nbx)
    bid = by * nbx + bx
    seen = np.zeros(nby * nbx, bool)
    seen[bid[ok]] = True
    ids = np.flatnonzero(seen)
    blut = np.empty(nby * nbx, np.intp)
    blut[ids] = np.arange(len(ids))
    hist = np.zeros((len(ids), nk, nbins), np.float32)
    for q in range(nq):
        m = ok[q]
        hist[blut[bid[q, m]]] += t[q][:, m].transpose(1, 0, 2)
    return (nby, nbx), ids, _l2hys(hist.reshape(len(ids), dim))


def _l2hys(v: np.ndarray, clip: float = 0.2) -> np.ndarray:
    """OpenCV's L2-Hys block normalisation (``HOGCache::normalizeBlockHistogram``), rows of ``v`` in place."""
    eps = np.float32(v.shape[1] * np.float32(0.1))
    s = np.sqrt(np.einsum("ij,ij->i", v, v))
    v *= (np.float32(1.0) / (s + eps))[:, None]
    np.minimum(v, np.float32(clip), out=v)
    s = np.sqrt(np.einsum("ij,ij->i", v, v))
    v *= (np.float32(1.0) / (s + np.float32(1e-3)))[:, None]
    return v


def sparse_scores(shape, ids: np.ndarray, feats: np.ndarray, template: np.ndarray, intercept: float) -> np.ndarray:
    """Linear-SVM score of every window of a level: ``(ny, nx)`` float32, window ``(jy, jx)`` covering blocks
    ``jy..jy+nb-1`` x ``jx..jx+nb-1``; ``template`` ``(nb, nb, dim)`` the weights per block, ``ids``/``feats``
    the level's non-zero blocks (:func:`level_blocks`)."""
    nby, nbx = shape
    nb = template.shape[0]
    ny, nx = nby - nb + 1, nbx - nb + 1
    if ny <= 0 or nx <= 0:
        return np.zeros((max(ny, 0), max(nx, 0)), np.float32)
    if not len(ids):
        return np.full((ny, nx), intercept, np.float32)
    r = feats @ template.reshape(nb * nb, -1).T  # (n, nb*nb): each block's dot with every template block
    pw = nbx + nb - 1  # padded window grid: window (jy, jx) at ((jy + nb - 1), (jx + nb - 1))
    by, bx = np.divmod(ids, nbx)
    a, b = np.divmod(np.arange(nb * nb), nb)
    idx = ((by + nb - 1) * pw + bx + nb - 1)[:, None] - (a * pw + b)[None, :]
    acc = np.bincount(idx.ravel(), weights=r.ravel(), minlength=(nby + nb - 1) * pw).reshape(nby + nb - 1, pw)
    return (acc[nb - 1:nb - 1 + ny, nb - 1:nb - 1 + nx] + intercept).astype(np.float32)


def dense_scores(fmap: np.ndarray, template: np.ndarray, intercept: float) -> np.ndarray:
    """:func:`sparse_scores` of a whole block map ``(n_blocks_y, n_blocks_x, dim)``: each block's dot with every
    template block in one matrix product, then the ``nb * nb`` shifted sums."""
    nby, nbx, dim = fmap.shape
    nb = template.shape[0]
    ny, nx = nby - nb + 1, nbx - nb + 1
    if ny <= 0 or nx <= 0:
        return np.zeros((max(ny, 0), max(nx, 0)), np.float32)
    r = (template.reshape(nb * nb, dim) @ fmap.reshape(-1, dim).T).reshape(nb * nb, nby, nbx)
    acc = np.full((ny, nx), intercept, np.float32)
    for a in range(nb):
        for b in range(nb):
            acc += r[a * nb + b, a:a + ny, b:b + nx]
    return acc
