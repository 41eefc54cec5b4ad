"""The camera tracker's patch features -- colour histograms and HOG -- for many patches of one size at once.

Every patch is the user's initial box size (``width_px`` x ``height_px``, fixed), placed with its top-left
pixel at ``round(centre - size / 2)``; the part outside the image is ignored. For a frame:

1. the region of interest (ROI) is the bounding box of all patches, clipped to the image;
2. over the ROI, two stacks of per-bin images: the one-hot Pérez HSV colour bin of every pixel
   (:func:`~algorithms.tracking.rgb.hsv_bins`) and the gradient magnitude shared between the two nearest
   unsigned orientation bins (:func:`orientation_channels`, [-1, 0, 1] derivatives of the grey image with
   replicated image borders);
3. one integral image per bin (``cv2.integral`` on the whole stack; the colour bins in groups of four
   channels -- each pixel's group one ``uint32`` of four one-hot bytes -- since OpenCV's integral has a
   vectorised path for up to four channels and none for 36: three times faster);
4. every patch's cells (the ``color_cells`` and ``hog_cells`` grids, cell edges ``origin + k size // n``) by
   four look-ups per cell corner grid: ``(M, rows+1, cols+1)`` indices into each group's flattened stack;
5. normalisation (:func:`color_feature`, :func:`hog_feature`): the colour cells concatenated and divided by
   their sum; the HOG cells grouped into blocks, L2-Hys normalised (Dalal & Triggs), concatenated and
   divided by their sum -- both are then distributions, as the Bhattacharyya coefficient needs.

No Python loop runs over patches or pixels. Units: pixels; features are dimensionless.

A patch's features do not depend on the region its integral images were taken over: every per-bin image is
exact per pixel (the orientation channels are rounded to :data:`HOG_QUANTUM`, so their float64 integral
sums are exact), which lets trackers stepping through the same frames share one frame's stacks
(:func:`shared_frames`) without changing a single feature.
"""

from __future__ import annotations

import contextlib
import contextvars
from dataclasses import dataclass

import cv2
import numpy as np

from algorithms.filters.likelihoods import bhattacharyya_to
from algorithms.tracking.ir_camera.params import IRCameraParams
from algorithms.tracking.rgb import hsv_bins

_EPS = 1e-6
HOG_QUANTUM = 2.0 ** -12
"""Orientation-channel values are rounded to multiples of this (grey levels per pixel): their float64 sums are
then exact while below 2^41 grey levels (2^53 quanta, far above any image's total), so a cell's sum read
from any region's integral image is the same number."""
MIN_REGION_WIDTH_PX = 32
"""Regions are at least this wide (px, the image permitting): OpenCV's vectorised ``cartToPolar`` computes
the last pixels of rows narrower than its vector width another way, which would make a pixel's channel value
depend on the region around it."""


@dataclass(frozen=True)
class PatchLayout:
    """The patch size (px) and the feature layout (:class:`IRCameraParams` fields of the same names)."""

    width_px: int
    height_px: int
    params: IRCameraParams

    @classmethod
    def of_box(cls, box_xyxy, params: IRCameraParams) -> "PatchLayout":
        x0, y0, x1, y1 = box_xyxy
        return cls(max(1, int(round(x1 - x0))), max(1, int(round(y1 - y0))), params)

    def origins(self, centres_px) -> np.ndarray:
        """``(M, 2)`` integer top-left ``(col, row)`` of patches centred on ``centres_px`` ``(M, 2)`` (x, y)."""
        c = np.asarray(centres_px, dtype=float).reshape(-1, 2)
        size = np.array([self.width_px, self.height_px], dtype=float)
        return np.floor(c - 0.5 * size + 0.5).astype(np.int64)

    def centres(self, origins) -> np.ndarray:
        """``(M, 2)`` centres (px) of patches with top-left ``origins``: the inverse of :meth:`origins`."""
        return np.asarray(origins, dtype=float) + 0.5 * np.array([self.width_px, self.height_px]) - 0.5

    def contains(self, centres_px, point_px) -> np.ndarray:
        """``(M,)`` whether each patch centred on ``centres_px`` contains ``point_px`` (x, y)."""
        o = self.origins(centres_px)
        p = np.asarray(point_px, dtype=float)
        inside_x = (p[0] >= o[:, 0] - 0.5) & (p[0] < o[:, 0] + self.width_px - 0.5)
        inside_y = (p[1] >= o[:, 1] - 0.5) & (p[1] < o[:, 1] + self.height_px - 0.5)
        return inside_x & inside_y

    def box(self, centre_px) -> tuple[float, float, float, float]:
        """The box ``(x0, y0, x1, y1)`` (px) of the patch centred on ``centre_px``."""
        x, y = (float(v) for v in centre_px)
        return (x - self.width_px / 2, y - self.height_px / 2, x + self.width_px / 2, y + self.height_px / 2)


def orientation_channels(gray_ext: np.ndarray, crop: tuple[int, int, int, int], n_bins: int) -> np.ndarray:
    """``(h, w, n_bins)`` float32: each pixel's gradient magnitude split linearly between its two nearest
    unsigned orientation bins (bin centres ``(k + 0.5) 180 / n_bins`` deg).

    ``gray_ext`` is the grey image of the ROI with up to one pixel of context on each side (none at the image
    border, where the border is replicated); ``crop`` = (x0, y0, x1, y1) the ROI inside ``gray_ext``.
    """
    g = gray_ext.astype(np.float32)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)
    x0, y0, x1, y1 = crop
    mag, ang = cv2.cartToPolar(gx[y0:y1, x0:x1], gy[y0:y1, x0:x1], angleInDegrees=True)
    # unsigned orientation: ang - 180 above 180 deg is exactly np.mod(ang, 180) (Sterbenz), at a tenth of the cost
    ang -= np.float32(180.0) * (ang >= 180.0)
    pos = ang.ravel() * (n_bins / 180.0) - 0.5
    lo = np.floor(pos)
    shape = mag.shape
    mag = _quantised(mag.ravel())
    upper = _quantised(mag * (pos - lo))                                   # the share of the upper bin
    lower_bin = lo.astype(np.intp)                                         # -1 .. n_bins - 1
    upper_bin = lower_bin + 1                                              # 0 .. n_bins
    lower_bin[lower_bin < 0] = n_bins - 1                                  # orientation wraps at 180 deg
    upper_bin[upper_bin == n_bins] = 0
    base = np.arange(0, mag.size * n_bins, n_bins, dtype=np.intp)
    lower_bin += base
    upper_bin += base
    out = np.zeros(mag.size * n_bins, dtype=np.float32)
    out[lower_bin] = mag - upper                                           # exact: both are multiples of the quantum
    out[upper_bin] = upper                                                 # another bin of the same pixel
    return out.reshape(*shape, n_bins)


def _quantised(v: np.ndarray) -> np.ndarray:
    """``v`` (float32) rounded to multiples of :data:`HOG_QUANTUM`, in place."""
    v *= 1.0 / HOG_QUANTUM
    np.rint(v, out=v)
    v *= HOG_QUANTUM
    return v


def color_bins(image_rgb: np.ndarray, params: IRCameraParams) -> np.ndarray:
    """``(H, W)`` uint8 Pérez HSV bin of every pixel (``params.n_color_bins`` bins)."""
    return hsv_bins(image_rgb, params.hue_bins, params.sat_bins, params.val_bins, params.sat_min,
                    params.val_min).astype(np.uint8, copy=False)


def color_feature(cells: np.ndarray) -> np.ndarray:
    """``(M, D)`` colour features from ``(M, rows, cols, bins)`` cell counts: concatenated, summing to 1."""
    return _sum_to_one(cells.reshape(len(cells), -1).astype(float))


def hog_feature(cells: np.ndarray, block: int, clip: float) -> np.ndarray:
    """``(M, D)`` HOG features from ``(M, rows, cols, bins)`` cell histograms: ``block`` x ``block`` blocks
    with stride one cell, each L2-Hys normalised (clipped at ``clip``), concatenated and summing to 1."""
    m, ny, nx, nb = cells.shape
    by, bx = ny - block + 1, nx - block + 1
    cells = np.asarray(cells, dtype=float)
    offsets = [(i, j) for i in range(block) for j in range(block)]
    v = np.empty((m, by, bx, len(offsets) * nb))                          # (M, by, bx, block^2 bins)
    for k, (i, j) in enumerate(offsets):
        v[..., k * nb:(k + 1) * nb] = cells[:, i:i + by, j:j + bx]
    # a block's squared norm is the sum of its cells' (each cell's computed once, not once per block)
    energy = np.einsum("...k,...k->...", cells, cells)
    norm = sum(energy[:, i:i + by, j:j + bx] for i, j in offsets)
    v *= _inverse_norm(norm)[..., None]
    np.minimum(v, clip, out=v)
    v *= _inverse_norm(np.einsum("...k,...k->...", v, v))[..., None]
    return _sum_to_one(v.reshape(m, -1))


def _inverse_norm(squared: np.ndarray) -> np.ndarray:
    """``1 / sqrt(squared + eps)``, in place."""
    squared += _EPS
    np.sqrt(squared, out=squared)
    return np.divide(1.0, squared, out=squared)


def _sum_to_one(flat: np.ndarray) -> np.ndarray:
    """Rows of ``flat`` (floats, changed in place) divided by their sums; rows summing to 0 become 0."""
    total = np.add.reduce(flat, axis=1)
    ok = total > 0
    np.divide(1.0, total, out=total, where=ok)
    total[~ok] = 0.0
    flat *= total[:, None]
    return flat


def _cell_sums(integral: np.ndarray, origins: np.ndarray, size: tuple[int, int], cells: tuple[int, int],
               channels: int | None = None):
    """``(M, rows, cols, C)`` sums of an integral stack over every patch's cell grid: ``integral`` is
    ``(G, h+1, w+1, c)``, G groups of c channels, channel ``j`` of group ``g`` being channel ``g c + j`` of
    the ``channels`` (default all ``G c``; the last group may be padded).

    ``origins`` ``(M, 2)`` patch top-left in ROI coordinates; ``size`` (w, h) px; ``cells`` (cols, rows).
    """
    g, hi, wi, c = integral.shape
    (w, h), (nx, ny) = size, cells
    xs = np.minimum(np.maximum(origins[:, :1] + (np.arange(nx + 1) * w) // nx, 0), wi - 1)     # (M, nx+1)
    ys = np.minimum(np.maximum(origins[:, 1:] + (np.arange(ny + 1) * h) // ny, 0), hi - 1)     # (M, ny+1)
    corner = ys[:, :, None] * wi + xs[:, None, :]                                              # in group 0
    if g > 1:
        corner = corner[..., None] + np.arange(0, g * hi * wi, hi * wi)
    s = np.take(integral.reshape(-1, c), corner, axis=0).reshape(*corner.shape[:3], g * c)
    if channels is not None and channels < g * c:
        s = s[..., :channels]
    out = np.subtract(s[:, 1:, 1:], s[:, :-1, 1:])
    out -= s[:, 1:, :-1]
    out += s[:, :-1, :-1]
    return out


def _roi(origins: np.ndarray, layout: PatchLayout, width: int, height: int) -> tuple[int, int, int, int]:
    x0 = int(np.clip(origins[:, 0].min(), 0, width - 1))
    y0 = int(np.clip(origins[:, 1].min(), 0, height - 1))
    x1 = int(np.clip(origins[:, 0].max() + layout.width_px, x0 + 1, width))
    y1 = int(np.clip(origins[:, 1].max() + layout.height_px, y0 + 1, height))
    return x0, y0, x1, y1


def _integral(stack: np.ndarray, sdepth: int) -> np.ndarray:
    """``(1, h+1, w+1, C)``: the integral image of an ``(h, w, C)`` stack, as one group."""
    ii = cv2.integral(np.ascontiguousarray(stack), sdepth=sdepth)
    return ii.reshape(1, ii.shape[0], ii.shape[1], -1)


COLOR_GROUP = 4
"""Colour bins per channel group of the colour integral (:func:`_color_integral`)."""


def _color_integral(bins: np.ndarray, n_bins: int) -> np.ndarray:
    """``(G, h+1, w+1, 4)`` int32 pixel counts of the one-hot colour bins ``bins`` (``(h, w)`` uint8 < n_bins)
    in ``G = ceil(n_bins / 4)`` groups of four bins: per group, a pixel's four one-hot bytes are written as
    one ``uint32`` (``1 << 8 (bin mod 4)`` in its own group, zero in the others), then integrated as a
    four-channel image. The counts are those of the 36-channel integral, number for number."""
    g = -(-n_bins // COLOR_GROUP)
    h, w = bins.shape
    codes = np.zeros((g, h * w), dtype="<u4")                   # byte k of a pixel = bin 4 g + k on any machine
    b = bins.ravel()
    byte = (b % COLOR_GROUP).astype(np.uint32)                  # the bin's byte in its group's uint32
    codes[b // COLOR_GROUP, np.arange(h * w)] = np.left_shift(np.uint32(1), 8 * byte)
    out = np.empty((g, h + 1, w + 1, COLOR_GROUP), dtype=np.int32)
    for k in range(g):                            # a loop over groups (9), each one vectorised integral
        cv2.integral(codes[k].view(np.uint8).reshape(h, w, COLOR_GROUP), sum=out[k], sdepth=cv2.CV_32S)
    return out


@dataclass(frozen=True)
class FrameStacks:
    """One frame's integral images over a region ``(x0, y0, x1, y1)`` (image px, end exclusive):
    ``color`` ``(G, h+1, w+1, 4)`` int32 pixel counts per colour bin in groups of four (:func:`_color_integral`),
    ``hog`` ``(1, h+1, w+1, hog_bins)`` float64 orientation-channel sums."""

    region: tuple[int, int, int, int]
    color: np.ndarray
    hog: np.ndarray

    def covers(self, region) -> bool:
        return (self.region[0] <= region[0] and self.region[1] <= region[1]
                and region[2] <= self.region[2] and region[3] <= self.region[3])


def _stacks_key(params: IRCameraParams) -> tuple:
    """The settings :func:`frame_stacks` reads (:func:`color_bins` and the HOG bins): trackers whose keys are
    equal can share a frame's stacks."""
    return (params.hue_bins, params.sat_bins, params.val_bins, params.sat_min, params.val_min, params.hog_bins)


def frame_stacks(image_rgb: np.ndarray, region, params: IRCameraParams) -> FrameStacks:
    """The integral stacks of ``image_rgb`` over ``region`` (x0, y0, x1, y1 px, inside the image), widened to
    :data:`MIN_REGION_WIDTH_PX` where the image allows."""
    height, width = image_rgb.shape[:2]
    x0, y0, x1, y1 = (int(v) for v in region)
    if x1 - x0 < MIN_REGION_WIDTH_PX:
        x0 = max(0, min(x0, width - MIN_REGION_WIDTH_PX))
        x1 = min(width, x0 + MIN_REGION_WIDTH_PX)
    ex0, ey0, ex1, ey1 = max(x0 - 1, 0), max(y0 - 1, 0), min(x1 + 1, width), min(y1 + 1, height)
    ext = np.ascontiguousarray(image_rgb[ey0:ey1, ex0:ex1])
    crop = (x0 - ex0, y0 - ey0, x1 - ex0, y1 - ey0)
    bins = color_bins(ext[crop[1]:crop[3], crop[0]:crop[2]], params)
    grey = cv2.cvtColor(ext, cv2.COLOR_RGB2GRAY)
    hog_ch = orientation_channels(grey, crop, params.hog_bins)
    return FrameStacks((x0, y0, x1, y1), _color_integral(bins, params.n_color_bins), _integral(hog_ch, cv2.CV_64F))


class _FrameShare:
    """The stacks of the last image asked about, per feature setting, for the trackers of a
    :func:`shared_frames` block.

    A request no stack covers computes one over its region joined with the previous image's requests that
    overlapped it (trackers move little between frames, so that union usually holds the other trackers'
    requests too), widened by the margin. Regions are only joined where that costs no more than computing
    them apart (the union's area at most the sum of theirs): trackers far apart -- one of them lost -- get
    stacks of their own instead of one stack spanning the space between them.
    """

    def __init__(self, margin_px: int):
        self.margin_px = int(margin_px)
        self.image: np.ndarray | None = None
        self.stacks: dict[tuple, list[list]] = {}     # per setting: [stacks, union of the requests they served]
        self.before: dict[tuple, list[tuple]] = {}    # per setting: the previous image's request unions

    def get(self, image_rgb: np.ndarray, region, params: IRCameraParams) -> FrameStacks:
        if image_rgb is not self.image:
            self.before = {k: [asked for _, asked in v] for k, v in self.stacks.items()}
            self.image, self.stacks = image_rgb, {}
        key = _stacks_key(params)
        entries = self.stacks.setdefault(key, [])
        for entry in entries:
            if entry[0].covers(region):
                entry[1] = _union(region, entry[1])
                return entry[0]
        asked = region
        for entry in list(entries):                  # a stack this request overlaps is replaced by a joint one
            if _overlap(entry[1], region) and _cheap(region, entry[1]):
                asked = _union(asked, entry[1])
                entries.remove(entry)
        target = asked
        for before in self.before.get(key, ()):
            if _overlap(before, asked) and _cheap(target, before):
                target = _union(target, before)
        height, width = image_rgb.shape[:2]
        m = self.margin_px
        grown = (max(target[0] - m, 0), max(target[1] - m, 0), min(target[2] + m, width), min(target[3] + m, height))
        stacks = frame_stacks(image_rgb, grown, params)
        entries.append([stacks, asked])
        return stacks


def _union(a, b):
    return a if b is None else (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _area(r) -> int:
    return max(0, r[2] - r[0]) * max(0, r[3] - r[1])


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _cheap(a, b) -> bool:
    """Whether one region over ``a`` and ``b`` costs no more than two."""
    return _area(_union(a, b)) <= _area(a) + _area(b)


_SHARE: contextvars.ContextVar[_FrameShare | None] = contextvars.ContextVar("ir_camera_frame_share", default=None)


@contextlib.contextmanager
def shared_frames(margin_px: int = 8):
    """Within the block, patch features of the same image *object* reuse its integral stacks: for trackers
    stepped together through one sequence (each frame's image handed to all of them before the next).
    Features are the same numbers either way (see the module's note); only the time changes. ``margin_px``
    (px) widens the region a frame's stacks are computed over (:class:`_FrameShare`). The images must not
    change while the block runs -- a source that reuses one buffer for every frame must not be read inside it."""
    token = _SHARE.set(_FrameShare(margin_px))
    try:
        yield
    finally:
        _SHARE.reset(token)


def patch_features(image_rgb: np.ndarray, centres_px, layout: PatchLayout) -> tuple[np.ndarray, np.ndarray]:
    """``(colour (M, Dc), hog (M, Dh))`` features of the patches centred on ``centres_px`` ``(M, 2)`` (x, y px)."""
    p = layout.params
    height, width = image_rgb.shape[:2]
    origins = layout.origins(centres_px)
    region = _roi(origins, layout, width, height)
    share = _SHARE.get()
    stacks = share.get(image_rgb, region, p) if share is not None else frame_stacks(image_rgb, region, p)
    local = origins - np.array(stacks.region[:2])
    size = (layout.width_px, layout.height_px)
    color_cells = _cell_sums(stacks.color, local, size, p.color_cells, p.n_color_bins)
    hog_cells = _cell_sums(stacks.hog, local, size, p.hog_cells)
    return color_feature(color_cells), hog_feature(hog_cells, p.hog_block_cells, p.hog_clip)


@dataclass(frozen=True)
class Reference:
    """The reference model: the colour and HOG features of the user's initial box (``(Dc,)``, ``(Dh,)``)."""

    color: np.ndarray
    hog: np.ndarray

    @classmethod
    def of_box(cls, image_rgb: np.ndarray, box_xyxy, layout: PatchLayout) -> "Reference":
        x0, y0, x1, y1 = box_xyxy
        c, h = patch_features(image_rgb, [[0.5 * (x0 + x1), 0.5 * (y0 + y1)]], layout)
        return cls(c[0], h[0])

    def distances(self, image_rgb: np.ndarray, centres_px, layout: PatchLayout) -> tuple[np.ndarray, np.ndarray]:
        """``(d_color (M,), d_hog (M,))`` Bhattacharyya distances of the patches to the reference."""
        c, h = patch_features(image_rgb, centres_px, layout)
        return bhattacharyya_to(c, self.color), bhattacharyya_to(h, self.hog)


def match_distance(d_color, d_hog) -> np.ndarray:
    """``d_ref = sqrt((d_color^2 + d_hog^2) / 2)``: one patch-to-reference distance in [0, 1] (Eq. 17's match)."""
    d_color, d_hog = np.asarray(d_color, dtype=float), np.asarray(d_hog, dtype=float)
    return np.sqrt(0.5 * (d_color * d_color + d_hog * d_hog))
