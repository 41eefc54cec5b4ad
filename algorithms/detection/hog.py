"""The vehicle detector of the camera image (section 4.3.2): HOG features and a linear SVM.

:class:`HOGVehicleDetector` is the dissertation's choice: histogram-of-oriented-
gradient features (``cv2.HOGDescriptor``) and a linear SVM
(``sklearn.svm.LinearSVC``), a sliding window over an image pyramid and
non-maximum suppression (``cv2.dnn.NMSBoxes``). The window is square; a
detection's box is the window, so its size is ``side**2`` in pixels; a learned
bounding-box regression (:meth:`HOGVehicleDetector.refine`) corrects it to the
vehicle's box. :func:`square_box` is the window convention.

It consumes plain arrays only and makes :class:`sensors.Detection` records. Pixel
coordinates: x right, y down; boxes ``(x0, y0, x1, y1)`` in pixels. (The
ground-truth detector of the controlled ablations is a simulator:
:class:`sim.highway.truth_detector.TruthBoxDetector`.)

Sliding window, vectorised: the linear SVM's score of every window of a pyramid level is
the correlation of the level's HOG block map with the SVM weights laid out as a block
template -- the same numbers as ``HOGDescriptor.compute`` per window, without
materialising a descriptor per window. The block map is computed by
:mod:`.hog_sparse` from the pixels that have a gradient only (a block without one has
all-zero features and adds nothing to a score; a rendered highway frame is mostly flat),
with OpenCV's numbers; :meth:`HOGVehicleDetector.score_windows_reference` is the dense
per-level computation it replaces, kept as the reference. Training crops are described
by OpenCV's block map of the crop with one cell of context on every side, so training
and detection features agree (to float32 rounding, ~1e-7).
"""

from __future__ import annotations

import contextlib
import json
import math
import zipfile
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from algorithms.detection import hog_sparse
from sensors.errors import InputError
from sensors.records import Detection
from sensors.validation import dumps_strict


def square_box(box_xyxy) -> tuple[float, float, float, float]:
    """The square with the box's centre and side ``max(width, height)`` (pixels)."""
    x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    side = max(x1 - x0, y1 - y0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return (cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)


_BLAS = None
"""threadpoolctl's controller, made on first use (``False``: threadpoolctl is not installed)."""


def _one_blas_thread():
    """A context in which BLAS runs on one thread: the matrices here are small and skinny, and a BLAS
    thread pool costs more than it saves -- far more when other processes keep the cores busy."""
    global _BLAS
    if _BLAS is None:
        try:
            from threadpoolctl import ThreadpoolController  # scikit-learn's dependency

            _BLAS = ThreadpoolController()
        except ImportError:  # pragma: no cover - scikit-learn always brings it
            _BLAS = False
    return _BLAS.limit(limits=1, user_api="blas") if _BLAS else contextlib.nullcontext()


def _gray(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img[:, :, :3]), cv2.COLOR_RGB2GRAY)
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return img


class HOGVehicleDetector:
    """HOG + linear SVM vehicle detector with an image pyramid and NMS.

    Parameters (pixels unless stated): ``window_px`` side of the square detection
    window; ``cell_px``/``block_px``/``block_stride_px``/``nbins`` the HOG layout
    (window step = ``block_stride_px`` at each level); ``C`` the SVM's
    regularisation; ``min_side_px``/``max_side_px`` the range of vehicle box sides
    searched; ``scale_step`` the pyramid ratio; ``threshold`` the SVM score above
    which a window is a detection; ``nms_iou`` the overlap above which the weaker
    of two detections is suppressed.
    """

    def __init__(self, window_px: int = 32, cell_px: int = 4, block_px: int = 8, block_stride_px: int = 4,
                 nbins: int = 9, C: float = 0.01, min_side_px: float = 16.0, max_side_px: float = 320.0,
                 scale_step: float = 1.2, threshold: float = 0.0, nms_iou: float = 0.3):
        if window_px % cell_px or block_px % cell_px or (window_px - block_px) % block_stride_px:
            raise InputError("HOGVehicleDetector", "window_px", "window, block and cell sizes do not tile")
        self.window_px, self.cell_px, self.block_px = int(window_px), int(cell_px), int(block_px)
        self.block_stride_px, self.nbins, self.C = int(block_stride_px), int(nbins), float(C)
        self.min_side_px, self.max_side_px, self.scale_step = float(min_side_px), float(max_side_px), float(scale_step)
        self.threshold, self.nms_iou = float(threshold), float(nms_iou)
        self.coef_: np.ndarray | None = None
        self.intercept_: float = 0.0
        self.box_coef_: np.ndarray | None = None
        self.box_intercept_: np.ndarray | None = None

    # --------------------------------------------------------------- features
    @property
    def _blocks_per_window(self) -> int:
        return (self.window_px - self.block_px) // self.block_stride_px + 1

    @property
    def _block_dim(self) -> int:
        return (self.block_px // self.cell_px) ** 2 * self.nbins

    @property
    def context_px(self) -> int:
        """Context margin (pixels at window scale) a training crop carries on every side."""
        return self.block_stride_px

    def _block_map(self, gray: np.ndarray) -> np.ndarray:
        """HOG block features of a whole image: ``(n_blocks_y, n_blocks_x, block_dim)``."""
        h, w = gray.shape
        bs, bp = self.block_stride_px, self.block_px
        nbx, nby = (w - bp) // bs + 1, (h - bp) // bs + 1
        win = (bp + (nbx - 1) * bs, bp + (nby - 1) * bs)
        hog = cv2.HOGDescriptor(win, (bp, bp), (bs, bs), (self.cell_px, self.cell_px), self.nbins)
        feats = hog.compute(np.ascontiguousarray(gray[: win[1], : win[0]]))
        # OpenCV orders blocks column by column (x outer, y inner)
        return feats.reshape(nbx, nby, self._block_dim).transpose(1, 0, 2)

    def crop_for_training(self, image: np.ndarray, box_xyxy) -> np.ndarray:
        """The grey crop, resized for :meth:`fit`, of the square window around ``box_xyxy``
        plus its context margin (pixels outside the image are replicated)."""
        x0, y0, x1, y1 = square_box(box_xyxy)
        side = x1 - x0
        m = side * self.context_px / self.window_px
        size = self.window_px + 2 * self.context_px
        gray = _gray(image)
        h, w = gray.shape
        ix0, iy0 = int(round(x0 - m)), int(round(y0 - m))
        n = max(int(round(side + 2 * m)), 1)
        pad = ((max(0, -iy0), max(0, iy0 + n - h)), (max(0, -ix0), max(0, ix0 + n - w)))
        sub = gray[max(iy0, 0):min(iy0 + n, h), max(ix0, 0):min(ix0 + n, w)]
        if sub.size == 0:
            sub = np.zeros((1, 1), np.uint8)
        sub = cv2.copyMakeBorder(sub, pad[0][0], pad[0][1], pad[1][0], pad[1][1], cv2.BORDER_REPLICATE)
        return cv2.resize(sub, (size, size), interpolation=cv2.INTER_AREA if n > size else cv2.INTER_LINEAR)

    def features(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """``(n, d)`` HOG window descriptors of crops made by :meth:`crop_for_training`
        (any other crop is resized to that shape first)."""
        size = self.window_px + 2 * self.context_px
        k = self.context_px // self.block_stride_px
        nb = self._blocks_per_window
        out = []
        for c in crops:
            g = _gray(c)
            if g.shape != (size, size):
                g = cv2.resize(g, (size, size), interpolation=cv2.INTER_AREA)
            out.append(self._block_map(g)[k:k + nb, k:k + nb].ravel())
        return np.asarray(out, dtype=np.float32).reshape(len(out), nb * nb * self._block_dim)

    # ---------------------------------------------------------------- fitting
    def fit(self, positive_crops: Sequence[np.ndarray], negative_crops: Sequence[np.ndarray]) -> "HOGVehicleDetector":
        """Train the linear SVM on vehicle crops (label 1) and background crops (label 0)."""
        from sklearn.svm import LinearSVC

        if len(positive_crops) == 0 or len(negative_crops) == 0:
            raise InputError("HOGVehicleDetector.fit", "crops", "needs at least one positive and one negative crop")
        x = np.vstack([self.features(positive_crops), self.features(negative_crops)])
        y = np.r_[np.ones(len(positive_crops)), np.zeros(len(negative_crops))]
        svm = LinearSVC(C=self.C, loss="hinge", dual=True, max_iter=20000, class_weight="balanced", random_state=0)  # liblinear shuffles: seed it
        svm.fit(x, y)
        self.coef_ = svm.coef_.ravel().astype(np.float32)
        self.intercept_ = float(svm.intercept_[0])
        return self

    def fit_box_regressor(self, crops: Sequence[np.ndarray], windows_xyxy, boxes_xyxy,
                          alpha: float = 10.0) -> "HOGVehicleDetector":
        """Learn to correct a window's box to the vehicle's (R-CNN-style bounding-box regression).

        ``crops[i]`` is :meth:`crop_for_training` of the square window ``windows_xyxy[i]`` (pixels) and
        ``boxes_xyxy[i]`` the vehicle's true, generally not square, box. A ridge regression (``alpha``) from the
        window's HOG descriptor predicts the four edge offsets in units of the window side; :meth:`refine`
        applies it. The sliding window's box is quantised (pyramid ratio, block stride) and square, so its
        bottom edge -- where the vehicle meets the road -- is off by a few pixels; regression repairs most of it.
        """
        from sklearn.linear_model import Ridge

        w = np.asarray(windows_xyxy, dtype=float).reshape(-1, 4)
        b = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
        if len(crops) != len(w) or len(w) != len(b) or len(w) < 2:
            raise InputError("HOGVehicleDetector.fit_box_regressor", "crops",
                             "expected as many crops, windows and boxes (at least 2)")
        side = (w[:, 2] - w[:, 0])[:, None]
        reg = Ridge(alpha=float(alpha)).fit(self.features(crops), (b - w) / side)
        self.box_coef_ = reg.coef_.astype(np.float32)
        self.box_intercept_ = np.asarray(reg.intercept_, dtype=np.float32).reshape(4)
        return self

    def refine(self, image: np.ndarray, boxes_xyxy) -> np.ndarray:
        """Detection boxes corrected by the box regressor (unchanged without one); ``(n, 4)`` pixels, clipped
        to the image, at least 1 px wide and tall."""
        b = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
        if self.box_coef_ is None or not len(b):
            return b.copy()
        crops = [self.crop_for_training(image, x) for x in b]
        off = self.features(crops) @ self.box_coef_.T + self.box_intercept_
        out = b + off * (b[:, 2] - b[:, 0])[:, None]
        h, w = np.asarray(image).shape[:2]
        out[:, [0, 2]] = np.clip(out[:, [0, 2]], 0, w)
        out[:, [1, 3]] = np.clip(out[:, [1, 3]], 0, h)
        out[:, 2] = np.maximum(out[:, 2], out[:, 0] + 1.0)
        out[:, 3] = np.maximum(out[:, 3], out[:, 1] + 1.0)
        return out

    def decision_function(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        self._check_fitted()
        return self.features(crops) @ self.coef_ + self.intercept_

    def _check_fitted(self):
        if self.coef_ is None:
            raise RuntimeError("HOGVehicleDetector is not fitted (call fit() or load())")

    # -------------------------------------------------------------- detecting
    def _scales(self) -> np.ndarray:
        """Image down-scaling factors: level ``k`` sees vehicles of side ``window * scale``."""
        lo = self.min_side_px / self.window_px
        n = int(math.floor(math.log(self.max_side_px / self.min_side_px) / math.log(self.scale_step))) + 1
        return lo * self.scale_step ** np.arange(max(n, 1))

    def _levels(self, gray: np.ndarray):
        """The pyramid: ``(scale, level image)`` for every level the window fits in."""
        h, w = gray.shape
        for scale in self._scales():
            sw, sh = int(round(w / scale)), int(round(h / scale))
            if sw < self.window_px or sh < self.window_px:
                break
            yield scale, cv2.resize(gray, (sw, sh), interpolation=cv2.INTER_AREA if scale > 1 else cv2.INTER_LINEAR)

    def _score_map(self, level: np.ndarray) -> np.ndarray:
        """SVM score of every window of one pyramid level, ``(ny, nx)`` float32 (window ``(jy, jx)`` at block
        ``(jy, jx)``): :mod:`.hog_sparse` on the blocks with a gradient; OpenCV's block map where many pixels
        or cells have one (or the layout is not one :mod:`.hog_sparse` handles) -- the same numbers either way."""
        nb = self._blocks_per_window
        template = self.coef_.reshape(nb, nb, self._block_dim)
        if hog_sparse.supported(self.cell_px, self.block_px, self.block_stride_px):
            sparse = hog_sparse.level_blocks(level, self.cell_px, self.block_px // self.cell_px, self.nbins)
            if sparse is not None:
                return hog_sparse.sparse_scores(*sparse, template, self.intercept_)
        return hog_sparse.dense_scores(self._block_map(level), template, self.intercept_)

    def _window_boxes(self, scale: float, jy: np.ndarray, jx: np.ndarray) -> np.ndarray:
        """Boxes ``(n, 4)`` xyxy (image px) of the windows at block ``(jy, jx)`` of the level of ``scale``."""
        x0 = jx * self.block_stride_px * scale
        y0 = jy * self.block_stride_px * scale
        side = self.window_px * scale
        return np.stack([x0, y0, x0 + side, y0 + side], axis=1)

    def _scored_windows(self, image: np.ndarray, threshold: float | None):
        """``(boxes, scores)`` of the windows scoring above ``threshold`` (every window: ``None``), levels
        fine to coarse, each level's windows row by row."""
        self._check_fitted()
        boxes, scores = [], []
        with _one_blas_thread():
            for scale, level in self._levels(_gray(image)):
                acc = self._score_map(level)
                if acc.size == 0:
                    continue
                if threshold is None:
                    jy, jx = np.divmod(np.arange(acc.size), acc.shape[1])
                else:
                    jy, jx = np.nonzero(acc > threshold)
                boxes.append(self._window_boxes(scale, jy, jx))
                scores.append(acc[jy, jx])
        if not boxes:
            return np.zeros((0, 4)), np.zeros(0, np.float32)
        return np.vstack(boxes), np.concatenate(scores)

    def score_windows(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every window of the pyramid: ``boxes (n, 4)`` xyxy in image pixels and SVM ``scores (n,)``."""
        return self._scored_windows(image, None)

    def score_windows_reference(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`score_windows` as first written (OpenCV's block map of every whole level, the template
        correlated block by block): the reference the sparse path is tested and benchmarked against."""
        self._check_fitted()
        nb, bd = self._blocks_per_window, self._block_dim
        template = self.coef_.reshape(nb, nb, bd)
        boxes, scores = [], []
        for scale, level in self._levels(_gray(image)):
            fmap = self._block_map(level)
            ny, nx = fmap.shape[0] - nb + 1, fmap.shape[1] - nb + 1
            if ny <= 0 or nx <= 0:
                continue
            acc = np.full((ny, nx), self.intercept_, dtype=np.float32)
            for a in range(nb):  # correlation of the block map with the weight template
                for b in range(nb):
                    acc += fmap[a:a + ny, b:b + nx] @ template[a, b]
            jy, jx = np.mgrid[0:ny, 0:nx]
            boxes.append(self._window_boxes(scale, jy.ravel(), jx.ravel()))
            scores.append(acc.ravel())
        if not boxes:
            return np.zeros((0, 4)), np.zeros(0)
        return np.vstack(boxes), np.concatenate(scores)

    def detect(self, image: np.ndarray) -> list[Detection]:
        """Vehicles in an RGB (or grey) image, strongest first, after NMS."""
        boxes, scores = self._scored_windows(image, self.threshold)
        return self.detections_from_scores(boxes, scores, np.asarray(image).shape[:2])

    def detections_from_scores(self, boxes: np.ndarray, scores: np.ndarray, image_hw: tuple[int, int],
                               threshold: float | None = None) -> list[Detection]:
        """Threshold (default ``self.threshold``) and NMS on the output of :meth:`score_windows`."""
        thr = self.threshold if threshold is None else float(threshold)
        keep = scores > thr
        boxes, scores = boxes[keep], scores[keep]
        if not len(scores):
            return []
        xywh = np.c_[boxes[:, :2], boxes[:, 2:] - boxes[:, :2]]
        idx = cv2.dnn.NMSBoxes(xywh.tolist(), scores.astype(float).tolist(), thr, self.nms_iou)
        idx = np.asarray(idx, dtype=int).ravel()
        idx = idx[np.argsort(-scores[idx])]
        h, w = image_hw
        out = []
        for i in idx:
            x0, y0, x1, y1 = boxes[i]
            out.append(Detection((float(max(x0, 0)), float(max(y0, 0)), float(min(x1, w)), float(min(y1, h))),
                                 score=float(scores[i]), label="vehicle"))
        return out

    # ------------------------------------------------------------ persistence
    def get_params(self) -> dict:
        return {k: getattr(self, k) for k in ("window_px", "cell_px", "block_px", "block_stride_px", "nbins", "C",
                                              "min_side_px", "max_side_px", "scale_step", "threshold", "nms_iou")}

    def save(self, path) -> None:
        """Write the model as ``.npz`` (weights + JSON parameters; no pickle) to a path or a binary file."""
        self._check_fitted()
        extra = {} if self.box_coef_ is None else {"box_coef": self.box_coef_, "box_intercept": self.box_intercept_}
        np.savez(path if hasattr(path, "write") else Path(path), coef=self.coef_, intercept=np.array([self.intercept_]),
                 params=np.array(dumps_strict(self.get_params())), **extra)

    @classmethod
    def load(cls, path: str | Path) -> "HOGVehicleDetector":
        try:
            with np.load(Path(path), allow_pickle=False) as z:
                def arr(key):
                    # an npz member that is not a whole .npy array comes back as bytes
                    a = z[key]
                    if not isinstance(a, np.ndarray) or a.dtype.kind not in "biuf":
                        raise ValueError(f"{key} is not an array of real numbers")
                    return a.astype(np.float32)
                params = json.loads(str(z["params"]))
                det = cls(**params)
                det.coef_ = arr("coef")
                det.intercept_ = float(arr("intercept").reshape(-1)[0])
                if "box_coef" in z.files:
                    det.box_coef_ = arr("box_coef")
                    det.box_intercept_ = arr("box_intercept").reshape(4)
        except (OSError, KeyError, ValueError, TypeError, IndexError, EOFError, zipfile.BadZipFile) as exc:
            # a damaged archive or a missing, empty or mistyped array: not a model this class wrote
            raise InputError(str(path), None, f"not a HOG vehicle detector model ({type(exc).__name__}: {exc})") from None
        if not (np.all(np.isfinite(det.coef_)) and np.isfinite(det.intercept_)):
            raise InputError(str(path), "coef", "expected finite weights, got NaN or infinity")
        expected = det._blocks_per_window ** 2 * det._block_dim
        if det.coef_.shape != (expected,):
            raise InputError(str(path), "coef", f"expected {expected} weights, got {det.coef_.shape}")
        if det.box_coef_ is not None and det.box_coef_.shape != (4, expected):
            raise InputError(str(path), "box_coef", f"expected (4, {expected}) weights, got {det.box_coef_.shape}")
        return det
