"""Colour-camera frames (with optional detections) on disk.

A dataset's camera stream of camera ``<sensor>`` lives in ``camera/<sensor>/``::

    index.csv          frame, t, color            (colour path relative to the dataset)
    color/000000.png   8-bit colour PNG (the RGB-D benchmark's colour convention)
    detections.csv     frame, t, x0, y0, x1, y1, score, label   (pixels; optional)

and the manifest's ``streams.camera.<sensor>`` holds the index and detections
paths, the frame count, the image size, the intrinsics and the extrinsics
(optical -> rig). ``detections.csv`` is what a detector (or the simulator's
ground-truth boxes) found in each frame: a frame with no row has no
detections; a stream without the file has ``detections=None`` (not run).
Readers check what they read and raise :class:`sensors.InputError` naming the
file and line.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator

from sensors.errors import InputError
from sensors.records import CameraFrame, Detection
from sensors.validation import csv_rows, csv_table, dataset_path
from sensors.formats.rgbd import (
    intrinsics_from_dict,
    intrinsics_to_dict,
    pose_from_dict,
    pose_to_dict,
    read_color_png,
    write_color_png,
)

INDEX_COLUMNS = ("frame", "t", "color")
DETECTION_COLUMNS = ("frame", "t", "x0", "y0", "x1", "y1", "score", "label")


class CameraStreamWriter:
    """Write the frames of one colour camera into ``<dataset>/camera/<sensor>/`` in any order (e.g. from
    worker processes): :meth:`write_at` writes a frame's PNG, :meth:`add` records a frame whose PNG is
    already at :meth:`path`, :meth:`finish` writes ``index.csv`` (frames in number order, no detections)
    and returns the manifest entry."""

    def __init__(self, dataset_dir: str | Path, sensor: str):
        self.root = Path(dataset_dir)
        self.sensor = sensor
        self.rel = Path("camera") / sensor
        self.rows: dict[int, float] = {}
        self.intrinsics = None
        self.extrinsics = None

    def path(self, index: int) -> str:
        """The colour PNG of frame ``index``, relative to the dataset."""
        return str(self.rel / "color" / f"{index:06d}.png")

    def write_at(self, index: int, frame: CameraFrame) -> None:
        write_color_png(self.root / self.path(index), frame.image)
        self.add(index, frame.t, frame.intrinsics, frame.extrinsics)

    def add(self, index: int, t: float, intrinsics, extrinsics) -> None:
        if self.intrinsics is None:
            self.intrinsics, self.extrinsics = intrinsics, extrinsics
        elif intrinsics != self.intrinsics:
            raise ValueError(f"frame {index} of camera {self.sensor!r} has other intrinsics than the stream")
        self.rows[int(index)] = float(t)

    def finish(self) -> dict:
        index, iw = csv_table(INDEX_COLUMNS)
        for i in sorted(self.rows):
            iw.writerow([i, repr(self.rows[i]), self.path(i)])
        (self.root / self.rel).mkdir(parents=True, exist_ok=True)
        (self.root / self.rel / "index.csv").write_text(index.getvalue(), encoding="utf-8")
        intr, extr = self.intrinsics, self.extrinsics
        return {"index": str(self.rel / "index.csv"), "count": len(self.rows),
                "width": intr.width if intr else 0, "height": intr.height if intr else 0,
                "intrinsics": intrinsics_to_dict(intr) if intr else None,
                "extrinsics": pose_to_dict(extr) if extr else None}


def write_camera_stream(dataset_dir: str | Path, sensor: str, frames) -> dict:
    """Write ``frames`` (:class:`CameraFrame`, one camera, in time order); returns the manifest entry."""
    root = Path(dataset_dir)
    rel = Path("camera") / sensor
    index, iw = csv_table(INDEX_COLUMNS)
    dets, dw = csv_table(DETECTION_COLUMNS)
    intr = extr = None
    any_detections = False
    n = 0
    for i, f in enumerate(frames):
        if intr is None:
            intr, extr = f.intrinsics, f.extrinsics
        elif f.intrinsics != intr:
            raise ValueError(f"frame {i} of camera {sensor!r} has other intrinsics than the stream")
        color = rel / "color" / f"{i:06d}.png"
        write_color_png(root / color, f.image)
        iw.writerow([i, repr(float(f.t)), str(color)])
        if f.detections is not None:
            any_detections = True
            for d in f.detections:
                dw.writerow([i, repr(float(f.t)), *(repr(float(v)) for v in d.box_xyxy), repr(float(d.score)),
                             d.label])
        n = i + 1
    (root / rel).mkdir(parents=True, exist_ok=True)
    (root / rel / "index.csv").write_text(index.getvalue(), encoding="utf-8")
    entry = {"index": str(rel / "index.csv"), "count": n,
             "width": intr.width if intr else 0, "height": intr.height if intr else 0,
             "intrinsics": intrinsics_to_dict(intr) if intr else None,
             "extrinsics": pose_to_dict(extr) if extr else None}
    if any_detections:
        (root / rel / "detections.csv").write_text(dets.getvalue(), encoding="utf-8")
        entry["detections"] = str(rel / "detections.csv")
    return entry


def read_camera_index(dataset_dir: str | Path, sensor: str, entry: dict) -> list[tuple[int, float, str]]:
    """The validated index rows ``(frame, t, colour path)`` of a camera stream."""
    root = Path(dataset_dir)
    if not isinstance(entry, dict) or "index" not in entry:
        raise InputError(f"{root / 'manifest.json'}: streams.camera.{sensor}", "index", "required key is missing")
    path = dataset_path(root, entry["index"], f"{root / 'manifest.json'}: streams.camera.{sensor}", "index")
    rows = []
    for line, row in csv_rows(path, INDEX_COLUMNS, "camera index"):
        try:
            rows.append((int(row["frame"]), float(row["t"]), row["color"]))
        except (TypeError, ValueError):
            raise InputError(str(path), f"line {line}", "frame must be an integer and t a number") from None
        if not math.isfinite(rows[-1][1]):
            raise InputError(str(path), f"line {line}: t", "expected a finite time (s)")
        dataset_path(root, row["color"], str(path), f"line {line}: color")
    return rows


def read_camera_detections(dataset_dir: str | Path, sensor: str, entry: dict,
                           frames: set[int] | None = None) -> dict[int, tuple[Detection, ...]] | None:
    """Detections per frame number, or ``None`` when the stream has no detections file."""
    root = Path(dataset_dir)
    name = (entry or {}).get("detections")
    if not name:
        return None
    path = dataset_path(root, name, f"{root / 'manifest.json'}: streams.camera.{sensor}", "detections")
    out: dict[int, list[Detection]] = {}
    for line, row in csv_rows(path, DETECTION_COLUMNS, "detections"):
        try:
            frame = int(row["frame"])
            box = tuple(float(row[c]) for c in ("x0", "y0", "x1", "y1"))
            score = float(row["score"]) if row["score"].strip() else 1.0
        except (TypeError, ValueError):
            raise InputError(str(path), f"line {line}", "frame must be an integer, x0 y0 x1 y1 and score numbers") \
                from None
        if not all(math.isfinite(v) for v in (*box, score)):
            raise InputError(str(path), f"line {line}", "box and score must be finite, got NaN or infinity")
        if box[2] <= box[0] or box[3] <= box[1]:
            raise InputError(str(path), f"line {line}", f"expected x1 > x0 and y1 > y0, got {box}")
        if frames is not None and frame not in frames:
            raise InputError(str(path), f"line {line}: frame", f"frame {frame} is not in the camera index")
        out.setdefault(frame, []).append(Detection(box, score, row["label"] or "object"))
    return {k: tuple(v) for k, v in out.items()}


def iter_camera_stream(dataset_dir: str | Path, sensor: str, entry: dict) -> Iterator[CameraFrame]:
    """Read a camera stream's frames lazily, in index order, with their detections."""
    root = Path(dataset_dir)
    where = f"{root / 'manifest.json'}: streams.camera.{sensor}"
    intr = intrinsics_from_dict((entry or {}).get("intrinsics") or {}, where)
    extr = pose_from_dict((entry or {}).get("extrinsics") or {}, where)
    rows = read_camera_index(root, sensor, entry)
    dets = read_camera_detections(root, sensor, entry, {r[0] for r in rows})
    for frame, t, color in rows:
        image = read_color_png(root / color, (intr.width, intr.height))
        yield CameraFrame(t=t, sensor=sensor, image=image, intrinsics=intr, extrinsics=extr,
                          detections=None if dets is None else dets.get(frame, ()))
