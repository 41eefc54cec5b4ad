"""RGB-D frames on disk, in the RGB-D benchmark convention.

* colour: 8-bit, 3-channel (RGB) PNG;
* depth: 16-bit, 1-channel PNG of millimetres along the optical axis,
  0 = invalid (values are rounded to the nearest mm; anything beyond
  65.535 m is stored as invalid).

A dataset's RGB-D stream of camera ``<sensor>`` lives in
``rgbd/<sensor>/``::

    index.csv            frame, t, color, depth   (paths relative to the dataset)
    color/000000.png ... 8-bit colour
    depth/000000.png ... 16-bit depth, mm

and the manifest's ``streams.rgbd.<sensor>`` holds the index path, the frame
count, the image size, the intrinsics and the extrinsics (optical -> rig).
Every reader checks what it reads: a missing or unreadable file, or an image
of the wrong size or type, is an :class:`sensors.InputError` naming the file.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Iterator

import numpy as np

from sensors.errors import InputError
from sensors.formats.png import SIGNATURE as _PNG_SIGNATURE, decode_png, encode_png
from sensors.records import CameraIntrinsics, Pose, RGBDFrame
from sensors.validation import csv_rows, dataset_path, finite

INDEX_COLUMNS = ("frame", "t", "color", "depth")
DEPTH_UNIT_M = 0.001


def _cv2():
    import cv2  # imported lazily: the interface stays light for readers that need no images

    return cv2


# --- depth encoding ------------------------------------------------------------------
def depth_to_mm(depth_m: np.ndarray) -> np.ndarray:
    """Metres (float, 0/NaN = invalid) -> uint16 millimetres (0 = invalid)."""
    d = np.asarray(depth_m, dtype=np.float64)
    mm = np.rint(np.nan_to_num(d, nan=0.0, posinf=0.0, neginf=0.0) / DEPTH_UNIT_M)
    mm[(mm < 0) | (mm > 65535)] = 0
    return mm.astype(np.uint16)


def mm_to_depth(mm: np.ndarray) -> np.ndarray:
    """uint16 millimetres -> float32 metres (0 stays 0 = invalid)."""
    return (np.asarray(mm).astype(np.float32) * np.float32(DEPTH_UNIT_M)).astype(np.float32)


# --- single images -----------------------------------------------------------------------
def _write_png(path: Path, img: np.ndarray) -> None:
    """Write ``img`` (``(H, W)`` grey or ``(H, W, 3)`` RGB, uint8 or uint16) as a PNG (:mod:`sensors.formats.png`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(encode_png(img))


def write_color_png(path: str | Path, rgb: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 RGB image as an 8-bit PNG."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"colour image must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    _write_png(Path(path), rgb)


def write_depth_png(path: str | Path, depth_m: np.ndarray) -> None:
    """Write an (H, W) depth image (m, 0 = invalid) as a 16-bit PNG of millimetres."""
    d = np.asarray(depth_m)
    if d.ndim != 2:
        raise ValueError(f"depth image must be (H, W), got {d.shape}")
    _write_png(Path(path), depth_to_mm(d))


MAX_IMAGE_SIDE_PX = 16384
"""Largest accepted image width or height (px), in a manifest or a PNG header."""


def _check_png_header(path: Path, head: bytes, size: tuple[int, int] | None, what: str) -> None:
    """A PNG's size from its header (``head``, the file's first 24 bytes), checked before decoding: a corrupt or
    hostile header claiming a huge image would otherwise make the decoder allocate gigabytes."""
    if head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        return  # not a PNG: OpenCV decodes it or refuses
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    if not (1 <= w <= MAX_IMAGE_SIDE_PX and 1 <= h <= MAX_IMAGE_SIDE_PX):
        raise InputError(str(path), None, f"{what} image header says {w}x{h} px (at most {MAX_IMAGE_SIDE_PX} a side)")
    if size is not None and (w, h) != tuple(size):
        raise InputError(str(path), None, f"{what} image is {w}x{h}, expected {size[0]}x{size[1]}")


def _read(path: Path, what: str, size: tuple[int, int] | None = None) -> np.ndarray:
    """The image in ``path`` as stored (``(H, W)`` or ``(H, W, C)``, channels RGB(A)): PNGs as this package
    writes them through :func:`~sensors.formats.png.decode_png`, anything else through OpenCV."""
    try:
        if not path.is_file():
            raise InputError(str(path), None, f"{what} file not found")
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(str(path)[:200], None, f"cannot open the {what} file ({exc.strerror})") from None
    _check_png_header(path, data[:24], size, what)
    img = decode_png(data)
    if img is not None:
        return img
    cv2 = _cv2()
    img = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED) if data else None
    if img is None:
        raise InputError(str(path), None, f"cannot read the {what} image (not a PNG OpenCV can decode)")
    if img.ndim == 3 and img.shape[2] in (3, 4):        # OpenCV's channel order is BGR(A)
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB if img.shape[2] == 3 else cv2.COLOR_BGRA2RGBA)
    return img


def _check_size(path: Path, img: np.ndarray, size: tuple[int, int] | None, what: str) -> None:
    if size is not None and (img.shape[1], img.shape[0]) != tuple(size):
        raise InputError(str(path), None, f"{what} image is {img.shape[1]}x{img.shape[0]}, expected {size[0]}x{size[1]}")


def read_color_png(path: str | Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """Read an 8-bit colour PNG as (H, W, 3) uint8 RGB; ``size`` = expected (width, height)."""
    path = Path(path)
    img = _read(path, "colour", size)
    if img.dtype != np.uint8:
        raise InputError(str(path), None, f"colour image must be 8-bit, got {img.dtype}")
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    elif img.shape[2] == 4:
        img = img[:, :, :3]
    elif img.shape[2] != 3:
        raise InputError(str(path), None, f"colour image must have 3 channels, got {img.shape[2]}")
    _check_size(path, img, size, "colour")
    return np.ascontiguousarray(img)


def read_depth_raw(path: str | Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """Read a 16-bit 1-channel depth PNG as stored (uint16)."""
    path = Path(path)
    img = _read(path, "depth", size)
    if img.dtype != np.uint16 or img.ndim != 2:
        raise InputError(str(path), None, f"depth image must be 16-bit single-channel, got {img.dtype} with shape {img.shape}")
    _check_size(path, img, size, "depth")
    return img


def read_depth_png(path: str | Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """Read a 16-bit millimetre depth PNG as (H, W) float32 metres (0 = invalid)."""
    return mm_to_depth(read_depth_raw(path, size))


# --- intrinsics / extrinsics as JSON ------------------------------------------------------------
def intrinsics_to_dict(k: CameraIntrinsics) -> dict:
    return {"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}


def intrinsics_from_dict(d: dict, where: str) -> CameraIntrinsics:
    """Intrinsics from a manifest: sizes whole numbers in 1..MAX_IMAGE_SIDE_PX px, fx, fy > 0 and cx, cy finite."""
    if not isinstance(d, dict):
        raise InputError(where, "intrinsics", f"expected an object, got {type(d).__name__}")
    missing = [k for k in ("width", "height", "fx", "fy", "cx", "cy") if k not in d]
    if missing:
        raise InputError(where, f"intrinsics.{missing[0]}", "required key is missing")
    size = []
    for k in ("width", "height"):
        v = d[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v != int(v) \
                or not 1 <= v <= MAX_IMAGE_SIDE_PX:
            raise InputError(where, f"intrinsics.{k}", f"expected a whole number of pixels in 1..{MAX_IMAGE_SIDE_PX}, "
                                                        f"got {v!r}")
        size.append(int(v))
    fx, fy = (finite(d[k], where, f"intrinsics.{k}", low=0.0, what="a focal length > 0 px") for k in ("fx", "fy"))
    cx, cy = (finite(d[k], where, f"intrinsics.{k}") for k in ("cx", "cy"))
    check_pinhole(fx, fy, cx, cy, where, "intrinsics")
    return CameraIntrinsics(size[0], size[1], fx, fy, cx, cy)


MAX_FOCAL_PX = 1e6
"""Largest accepted focal length or principal-point offset (px): a field of view of 0.001 degrees on a
16384 px image; beyond it the value is corrupt."""


def check_pinhole(fx: float, fy: float, cx: float, cy: float, where: str, field: str) -> None:
    """Focal lengths in (0, MAX_FOCAL_PX] px and a principal point within MAX_FOCAL_PX px of the origin."""
    if not (0 < fx <= MAX_FOCAL_PX and 0 < fy <= MAX_FOCAL_PX):
        raise InputError(where, field, f"expected focal lengths fx, fy in (0, {MAX_FOCAL_PX:g}] px, got {fx:g}, {fy:g}")
    if not (abs(cx) <= MAX_FOCAL_PX and abs(cy) <= MAX_FOCAL_PX):
        raise InputError(where, field, f"expected a principal point within {MAX_FOCAL_PX:g} px, got {cx:g}, {cy:g}")


def pose_to_dict(pose: Pose) -> dict:
    return {"position_m": list(pose.position_m), "rotation": [list(r) for r in pose.rotation]}


def pose_from_dict(d: dict, where: str) -> Pose:
    try:
        m = np.eye(4)
        m[:3, :3] = np.asarray(d["rotation"], dtype=float).reshape(3, 3)
        m[:3, 3] = np.asarray(d["position_m"], dtype=float).reshape(3)
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise InputError(where, "extrinsics", f"expected position_m (3) and rotation (3x3) ({type(exc).__name__})") from None
    if not np.all(np.isfinite(m)):
        raise InputError(where, "extrinsics", "expected finite numbers, got NaN or infinity")
    r = m[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-4) or not np.linalg.det(r) > 0:
        raise InputError(where, "extrinsics.rotation", "expected a rotation matrix (orthonormal, determinant +1)")
    return Pose.from_matrix(m)


# --- a dataset stream --------------------------------------------------------------------------------
class RGBDStreamWriter:
    """Write the frames of one camera into ``<dataset>/rgbd/<sensor>/``.

    ``write(frame)`` writes both PNGs (in any order, e.g. from worker
    processes: use :meth:`write_at` with an explicit frame number);
    ``finish()`` writes ``index.csv`` and returns the manifest entry.
    """

    def __init__(self, dataset_dir: str | Path, sensor: str):
        self.root = Path(dataset_dir)
        self.sensor = sensor
        self.rel = Path("rgbd") / sensor
        self.rows: dict[int, tuple[float, str, str]] = {}
        self.intrinsics: CameraIntrinsics | None = None
        self.extrinsics: Pose | None = None

    def paths(self, index: int) -> tuple[str, str]:
        """Relative (colour, depth) paths of frame ``index``."""
        return (str(self.rel / "color" / f"{index:06d}.png"), str(self.rel / "depth" / f"{index:06d}.png"))

    def write_at(self, index: int, frame: RGBDFrame) -> tuple[float, str, str]:
        c, d = self.paths(index)
        write_color_png(self.root / c, frame.color)
        write_depth_png(self.root / d, frame.depth_m)
        self.add(index, frame.t, frame.intrinsics, frame.extrinsics)
        return self.rows[index]

    def add(self, index: int, t: float, intrinsics: CameraIntrinsics, extrinsics: Pose) -> None:
        """Record a frame whose PNGs are already written at :meth:`paths` ``(index)``."""
        if self.intrinsics is None:
            self.intrinsics, self.extrinsics = intrinsics, extrinsics
        elif intrinsics != self.intrinsics:
            raise ValueError(f"frame {index} of {self.sensor!r} has other intrinsics than the stream")
        c, d = self.paths(index)
        self.rows[index] = (float(t), c, d)

    def write(self, frame: RGBDFrame) -> None:
        self.write_at(len(self.rows), frame)

    def finish(self) -> dict:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(INDEX_COLUMNS)
        for i in sorted(self.rows):
            t, c, d = self.rows[i]
            w.writerow([i, repr(t), c, d])
        index = self.rel / "index.csv"
        (self.root / index).parent.mkdir(parents=True, exist_ok=True)
        (self.root / index).write_text(buf.getvalue(), encoding="utf-8")
        k = self.intrinsics
        return {
            "index": str(index),
            "count": len(self.rows),
            "width": k.width if k else 0,
            "height": k.height if k else 0,
            "depth_unit_m": DEPTH_UNIT_M,
            "intrinsics": intrinsics_to_dict(k) if k else None,
            "extrinsics": pose_to_dict(self.extrinsics) if self.extrinsics else None,
        }


def write_rgbd_stream(dataset_dir: str | Path, sensor: str, frames) -> dict:
    """Write ``frames`` (RGBDFrame, one camera) as a stream; returns the manifest entry."""
    w = RGBDStreamWriter(dataset_dir, sensor)
    for f in frames:
        w.write(f)
    return w.finish()


def read_rgbd_index(dataset_dir: str | Path, sensor: str, entry: dict) -> list[tuple[int, float, str, str]]:
    """The validated index rows ``(frame, t, color path, depth path)`` of a stream."""
    root = Path(dataset_dir)
    where = f"{root / 'manifest.json'}: streams.rgbd.{sensor}"
    if not isinstance(entry, dict) or "index" not in entry:
        raise InputError(where, "index", "required key is missing")
    path = dataset_path(root, entry["index"], where, "index")
    rows = []
    for line, row in csv_rows(path, INDEX_COLUMNS, "RGB-D index"):
        try:
            rows.append((int(row["frame"]), float(row["t"]), row["color"], row["depth"]))
        except (TypeError, ValueError):
            raise InputError(str(path), f"line {line}", "frame must be an integer and t a number") from None
        if not math.isfinite(rows[-1][1]):
            raise InputError(str(path), f"line {line}: t", "expected a finite time (s)")
        for col in ("color", "depth"):
            dataset_path(root, row[col], str(path), f"line {line}: {col}")
    return rows


def iter_rgbd_stream(dataset_dir: str | Path, sensor: str, entry: dict) -> Iterator[RGBDFrame]:
    """Read a stream's frames lazily, in index order (sizes checked against the manifest)."""
    root = Path(dataset_dir)
    where = f"{root / 'manifest.json'}: streams.rgbd.{sensor}"
    intr = intrinsics_from_dict(entry.get("intrinsics") or {}, where)
    extr = pose_from_dict(entry.get("extrinsics") or {}, where)
    size = (intr.width, intr.height)
    for _, t, c, d in read_rgbd_index(root, sensor, entry):
        color = read_color_png(root / c, size)
        depth = read_depth_png(root / d, size)
        yield RGBDFrame(t=t, sensor=sensor, color=color, depth_m=depth, intrinsics=intr, extrinsics=extr)
