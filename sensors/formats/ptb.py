"""The Princeton RGB-D Tracking Benchmark (PTB) sequence layout: writer and reader.

Layout of one sequence directory ``NAME/`` (Song & Xiao, "Tracking Revisited
using RGBD Camera", ICCV 2013; the layout its MATLAB toolkit reads)::

    NAME/
      rgb/r-<imageTimestamp>-<imageFrameID>.png     8-bit colour
      depth/d-<depthTimestamp>-<depthFrameID>.png   16-bit depth, see below
      frames.json    {"format", "length", "K", "imageTimestamp", "imageFrameID",
                      "depthTimestamp", "depthFrameID"}  (lists, one entry per frame)
      init.txt       "x,y,w,h" -- the target's box in the first frame
      NAME.txt       one "x,y,w,h" per frame, "NaN,NaN,NaN,NaN" where the target
                     is fully occluded (validation sequences only)

Depth PNGs carry a 3-bit circular shift of the 16-bit millimetre value: the
toolkit reads them with ``depth = bitor(bitshift(depth,-3), bitshift(depth,16-3))``,
i.e. ``mm = (raw >> 3) | (raw << 13)`` (mod 2^16), so the file holds
``raw = (mm << 3) | (mm >> 13)``. :func:`encode_ptb_depth` /
:func:`decode_ptb_depth` are these two rotations, exact inverses.

Boxes in PTB text files are ``x, y, w, h`` in pixels with ``(x, y)`` the
top-left pixel (column, row; taken as 0-based here). In memory this module
uses the project's convention ``[x0, y0, x1, y1]`` with pixel ``i`` spanning
``[i - 0.5, i + 0.5]`` (as in the ground truth of :mod:`sim.indoor.kinect`), so
``x = x0 + 0.5, w = x1 - x0``, written as integers (rounded; our boxes are
whole pixels already); ``None`` stands for a NaN box.

Timestamps: ours are written as integer microseconds (``round(t * 1e6)``);
the reader returns ``t = timestamp * timestamp_unit_s`` (default 1e-6 s),
minus the first frame's with ``relative_time=True`` (for real PTB sequences,
whose timestamps are the recorder's own counters). ``K`` is the 3x3 colour intrinsic
matrix (row-major nested lists); PTB has no extrinsics, so frames read back
carry the identity pose (camera = rig).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from sensors.atomic import atomic_dir
from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose, RGBDFrame
from sensors.validation import read_json, read_text
from sensors.formats.rgbd import (
    _write_png,
    check_pinhole,
    depth_to_mm,
    mm_to_depth,
    read_color_png,
    read_depth_raw,
    write_color_png,
)
from sensors.validation import dumps_strict

Box = tuple[float, float, float, float]


# --- depth bit rotation -------------------------------------------------------------------
def encode_ptb_depth(mm: np.ndarray) -> np.ndarray:
    """uint16 millimetres -> PTB's stored value ``(mm << 3) | (mm >> 13)``."""
    m = np.asarray(mm, dtype=np.uint16)
    return ((m << np.uint16(3)) | (m >> np.uint16(13))).astype(np.uint16)


def decode_ptb_depth(raw: np.ndarray) -> np.ndarray:
    """PTB's stored value -> uint16 millimetres ``(raw >> 3) | (raw << 13)``."""
    r = np.asarray(raw, dtype=np.uint16)
    return ((r >> np.uint16(3)) | (r << np.uint16(13))).astype(np.uint16)


# --- boxes ----------------------------------------------------------------------------------------
def xyxy_to_ptb(box) -> tuple[float, float, float, float]:
    """``[x0, y0, x1, y1]`` (or None) -> PTB ``(x, y, w, h)`` (NaNs for None)."""
    if box is None or any(v is None or (isinstance(v, float) and math.isnan(v)) for v in box):
        return (math.nan,) * 4
    x0, y0, x1, y1 = (float(v) for v in box)
    return (x0 + 0.5, y0 + 0.5, x1 - x0, y1 - y0)


def ptb_to_xyxy(xywh) -> Box | None:
    """PTB ``(x, y, w, h)`` -> ``[x0, y0, x1, y1]``, ``None`` if any value is NaN."""
    x, y, w, h = (float(v) for v in xywh)
    if any(math.isnan(v) for v in (x, y, w, h)):
        return None
    return (x - 0.5, y - 0.5, x - 0.5 + w, y - 0.5 + h)


def _fmt(v: float) -> str:
    # PTB's files hold integer pixels (some readers parse them with the regex \d+)
    return "NaN" if math.isnan(v) else str(int(round(v)))


def format_box_line(box) -> str:
    return ",".join(_fmt(v) for v in xyxy_to_ptb(box))


def parse_box_line(line: str, where: str, lineno: int) -> Box | None:
    parts = [s for s in re.split(r"[,\s]+", line.strip()) if s]
    if len(parts) != 4:
        raise InputError(where, f"line {lineno}", f"expected 4 comma-separated values x,y,w,h, got {line.strip()!r}")
    try:
        vals = [float(s) for s in parts]  # float() accepts "NaN"
    except ValueError:
        raise InputError(where, f"line {lineno}", f"expected numbers or NaN, got {line.strip()!r}") from None
    nan = [math.isnan(v) for v in vals]
    if any(nan) and not all(nan):
        raise InputError(where, f"line {lineno}", f"expected 4 numbers or NaN,NaN,NaN,NaN, got {line.strip()!r}")
    if not any(nan):
        if not all(math.isfinite(v) for v in vals):
            raise InputError(where, f"line {lineno}", f"expected finite numbers, got {line.strip()!r}")
        if vals[2] <= 0 or vals[3] <= 0:
            raise InputError(where, f"line {lineno}", f"expected a width and height > 0 px, got {line.strip()!r}")
    return ptb_to_xyxy(vals)


# --- writer -------------------------------------------------------------------------------------------
def write_ptb(
    out_dir: str | Path,
    frames: Iterable[RGBDFrame],
    boxes: Sequence | None = None,
    init_box=None,
    *,
    name: str | None = None,
    overwrite: bool = False,
) -> Path:
    """Write one PTB sequence atomically into ``out_dir`` (its name names the gt file).

    ``frames`` may be any iterable (e.g. a dataset's lazy stream: frames are
    written one at a time); ``boxes``: one ``[x0, y0, x1, y1]`` or ``None``
    (fully occluded) per frame; ``init_box`` defaults to ``boxes[0]``.
    Returns ``out_dir``.
    """
    out_dir = Path(out_dir)
    name = name or out_dir.name
    if init_box is None and boxes:
        init_box = boxes[0]
    if init_box is None:
        raise InputError(str(out_dir), "init.txt", "the target is not visible in the first frame, so there is no initial box")
    k = None
    stamps: list[int] = []
    with atomic_dir(out_dir, overwrite=overwrite) as tmp:
        (tmp / "rgb").mkdir()
        (tmp / "depth").mkdir()
        for f in frames:
            if k is None:
                k = f.intrinsics
            elif (f.intrinsics.width, f.intrinsics.height) != (k.width, k.height):
                raise InputError(str(out_dir), None, f"frame at t={f.t} is {f.intrinsics.width}x{f.intrinsics.height}, the first {k.width}x{k.height}")
            ts, fid = int(round(f.t * 1e6)), len(stamps) + 1
            write_color_png(tmp / "rgb" / f"r-{ts}-{fid}.png", f.color)
            _write_png(tmp / "depth" / f"d-{ts}-{fid}.png", encode_ptb_depth(depth_to_mm(f.depth_m)))
            stamps.append(ts)
        if k is None:
            raise InputError(str(out_dir), None, "no frames to export")
        if boxes is not None and len(boxes) != len(stamps):
            raise ValueError(f"{len(boxes)} boxes for {len(stamps)} frames")
        ids = list(range(1, len(stamps) + 1))
        meta = {
            "format": "PTB",
            "length": len(stamps),
            "K": [[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]],
            "fov": [2.0 * math.atan(k.width / (2.0 * k.fx)), 2.0 * math.atan(k.height / (2.0 * k.fy))],
            "imageTimestamp": stamps,
            "imageFrameID": ids,
            "depthTimestamp": stamps,
            "depthFrameID": ids,
        }
        (tmp / "frames.json").write_text(dumps_strict(meta) + "\n", encoding="utf-8")
        (tmp / "init.txt").write_text(format_box_line(init_box) + "\n", encoding="utf-8")
        if boxes is not None:
            (tmp / f"{name}.txt").write_text("".join(format_box_line(b) + "\n" for b in boxes), encoding="utf-8")
    return out_dir


# --- reader ---------------------------------------------------------------------------------------------
_NAME = re.compile(r"^[rd]-(\d+)-(\d+)\.png$")


def _list_frames(folder: Path, prefix: str) -> list[tuple[int, int, Path]]:
    out = []
    for f in folder.glob(f"{prefix}-*.png"):
        m = _NAME.match(f.name)
        if m:
            out.append((int(m.group(2)), int(m.group(1)), f))
    return sorted(out)


def _read_boxes(path: Path) -> list[Box | None]:
    lines = [ln for ln in read_text(path, "box file").splitlines() if ln.strip()]
    return [parse_box_line(ln, str(path), i) for i, ln in enumerate(lines, start=1)]


def _frame_files(seq: Path, meta_path: Path) -> tuple[list[tuple[int, Path, Path]], object]:
    """``([(timestamp, colour file, depth file), ...], K or None)`` from ``frames.json``, or from the file names."""
    if not meta_path.is_file():
        rgb = _list_frames(seq / "rgb", "r")
        dep = _list_frames(seq / "depth", "d")
        if not rgb:
            raise InputError(str(seq / "rgb"), None, "no r-<timestamp>-<frame>.png files (and no frames.json)")
        if len(dep) < len(rgb):
            raise InputError(str(seq / "depth"), None, f"{len(dep)} depth frames for {len(rgb)} colour frames")
        return [(ts, f, d[2]) for (_, ts, f), d in zip(rgb, dep)], None
    meta = read_json(meta_path, "frames.json")
    lists = {}
    for key in ("imageTimestamp", "imageFrameID", "depthTimestamp", "depthFrameID"):
        v = meta.get(key)
        if not isinstance(v, list):
            raise InputError(str(meta_path), key, "required key is missing (a list of integers)" if v is None
                             else f"expected a list of integers, got {type(v).__name__}")
        bad = next((i for i, x in enumerate(v) if isinstance(x, bool) or not isinstance(x, int) or x < 0), None)
        if bad is not None:
            raise InputError(str(meta_path), f"{key}[{bad}]", f"expected an integer >= 0, got {v[bad]!r}")
        lists[key] = v
    sizes = {k: len(v) for k, v in lists.items()}
    if len(set(sizes.values())) != 1:
        raise InputError(str(meta_path), None, "the frame lists differ in length: "
                         + ", ".join(f"{k} {n}" for k, n in sizes.items()))
    n = next(iter(sizes.values()))
    if "length" in meta and meta["length"] != n:
        raise InputError(str(meta_path), "length", f"expected {n} (the length of the frame lists), got {meta['length']!r}")
    its, iid, dts, did = lists.values()
    pairs = [(its[i], seq / "rgb" / f"r-{its[i]}-{iid[i]}.png", seq / "depth" / f"d-{dts[i]}-{did[i]}.png")
             for i in range(n)]
    return pairs, meta.get("K")


def read_ptb(
    seq_dir: str | Path,
    *,
    sensor: str = "ptb",
    timestamp_unit_s: float = 1e-6,
    relative_time: bool = False,
    max_frames: int | None = None,
) -> tuple[list[RGBDFrame], Box | None, list[Box | None] | None]:
    """Read a PTB sequence: ``(frames, init_box, gt_boxes or None)``.

    Boxes are ``[x0, y0, x1, y1]`` (``None`` = NaN, fully occluded). Frames are
    taken in ``frames.json`` order (or, without it, by frame ID from the file
    names). Errors -- a missing directory, ``init.txt`` or frame file, text that is not UTF-8, a
    ``frames.json`` that is not a JSON object with four equal-length lists of integers >= 0 (and
    ``length`` equal to them), a ``K`` that is not a finite 3x3 pinhole matrix, an initial box that is not
    finite with w, h > 0 or lies outside the image, a ground truth without exactly one box per frame, an
    all-zero first depth image, an unreadable image, a frame of another size than the first, depth and
    colour of different sizes -- are :class:`InputError`\\ s naming the file.
    """
    seq = Path(seq_dir)
    if not seq.is_dir():
        raise InputError(str(seq), None, "not a PTB sequence directory (it does not exist)")
    init_path = seq / "init.txt"
    if not init_path.is_file():
        raise InputError(str(init_path), None, "file not found (a PTB sequence needs the initial box)")
    init = _read_boxes(init_path)
    if not init:
        raise InputError(str(init_path), None, "empty: expected one line x,y,w,h")
    if len(init) != 1 or init[0] is None:
        raise InputError(str(init_path), None, "expected one line x,y,w,h of finite numbers (the first frame's box)")
    init_box = init[0]
    meta_path = seq / "frames.json"
    pairs, K = _frame_files(seq, meta_path)
    n_all = len(pairs)
    if max_frames is not None:
        pairs = pairs[:max_frames]
    if not pairs:
        raise InputError(str(meta_path), None, "the sequence has no frames")

    frames: list[RGBDFrame] = []
    size = None
    intr = None
    t0 = pairs[0][0] if relative_time else 0
    for ts, cpath, dpath in pairs:
        color = read_color_png(cpath, size)
        if size is None:
            size = (color.shape[1], color.shape[0])
            intr = _intrinsics(K, size, meta_path)
        raw = read_depth_raw(dpath, size)
        if not frames:
            _check_first_frame(init_box, size, raw, init_path, dpath)
        depth = mm_to_depth(decode_ptb_depth(raw))
        frames.append(RGBDFrame(t=(ts - t0) * timestamp_unit_s, sensor=sensor, color=color, depth_m=depth,
                                intrinsics=intr, extrinsics=Pose()))

    gt_path = seq / f"{seq.name}.txt"
    if not gt_path.is_file():
        cands = [f for f in sorted(seq.glob("*.txt")) if f.name != "init.txt"]
        gt_path = cands[0] if len(cands) == 1 else None
    gt = _read_boxes(gt_path) if gt_path is not None else None
    if gt is not None and len(gt) != n_all:
        raise InputError(str(gt_path), None, f"{len(gt)} boxes for the sequence's {n_all} frames")
    if gt is not None:
        gt = gt[:len(frames)]
    return frames, init_box, gt


def _check_first_frame(box: Box, size, raw_depth: np.ndarray, init_path: Path, depth_path: Path) -> None:
    """The initial box must overlap the image (``size`` = width, height px), and the first depth image must
    hold some valid (non-zero) depth to start the track from."""
    w, h = size
    x0, y0, x1, y1 = box
    if x1 <= -0.5 or y1 <= -0.5 or x0 >= w - 0.5 or y0 >= h - 0.5:
        raise InputError(str(init_path), None, f"the box x,y,w,h = {','.join(f'{v:g}' for v in xyxy_to_ptb(box))} "
                                               f"lies outside the {w}x{h} image")
    if not np.any(raw_depth):
        raise InputError(str(depth_path), None, "the first frame's depth is zero everywhere (no valid depth to "
                                                "start the track from)")


def _intrinsics(K, size: tuple[int, int], where: Path) -> CameraIntrinsics:
    w, h = size
    if K is None:  # PTB was recorded with a Kinect v1 at 640x480; fall back to its nominal 57 deg FOV
        return CameraIntrinsics.from_fov(w, h, math.radians(57.0))
    try:
        k = np.asarray(K, dtype=float).reshape(3, 3)
    except (TypeError, ValueError, OverflowError):
        raise InputError(str(where), "K", "expected a 3x3 matrix of numbers") from None
    if not np.all(np.isfinite(k)):
        raise InputError(str(where), "K", "expected finite numbers, got NaN or infinity")
    check_pinhole(k[0, 0], k[1, 1], k[0, 2], k[1, 2], str(where), "K")
    return CameraIntrinsics(w, h, float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]))
