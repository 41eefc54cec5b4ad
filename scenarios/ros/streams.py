"""What ``depthfusion import rosbag`` keeps of each mapped stream while the bag streams past.

Images and radar profiles go to disk as they arrive (PNG files, a raw float32 file), so memory stays flat
with the bag's length; per message only a few numbers stay in memory (time, frame number, an IR range, a
ground-truth CSV row of ~300 bytes). Every ``add`` takes a deserialised message and its log time (ns);
``where`` strings name the bag and topic for :class:`sensors.InputError`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from scenarios.ros import convert as cv
from sensors.errors import InputError
from sensors.formats.rgbd import _write_png, write_color_png
from sensors.records import IRReading

RANGE = "sensor_msgs/msg/Range"
IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
INFO = "sensor_msgs/msg/CameraInfo"
ARRAY = "std_msgs/msg/Float64MultiArray"
STRING = "std_msgs/msg/String"
TFMSG = "tf2_msgs/msg/TFMessage"

PAIR_WINDOW_NS = 2 * cv.NS_PER_S
"""An RGB-D image still unpaired this long (ns) after a newer one arrived is dropped (bounds the buffer)."""


class IRStream:
    """IR readings of one sensor from ``sensor_msgs/Range`` (header stamp) or the IR-sample layout (log time)."""

    def __init__(self, sensor: str, origin_ns: int):
        self.sensor, self.origin = sensor, origin_ns
        self.readings: list[IRReading] = []
        self.dropped = 0

    def add(self, msg, log_ns: int, where: str) -> None:
        if hasattr(msg, "range"):
            ns, r, v = cv.stamp_ns(msg.header), float(msg.range), math.nan
        else:
            row = cv.multiarray_rows(msg, ("field",), where)
            if row.size != 2:
                raise InputError(where, None, f"an IR sample is [range_m, voltage_v], got {row.size} values")
            ns, (r, v) = log_ns, row
        if not (math.isfinite(r) and r >= 0):
            self.dropped += 1  # REP 117: +inf no return, -inf too close, NaN invalid -- not a range
            return
        self.readings.append(IRReading(cv.ns_to_t(ns, self.origin), self.sensor, float(r), float(v)))


class FrameFiles:
    """Numbered PNG files of one image stream, renumbered into stamp order by :meth:`finish`."""

    def __init__(self, root: Path, rel_dirs: tuple[str, ...]):
        self.root, self.dirs = root, rel_dirs
        self.times: list[float] = []
        self.stamps: list[int] = []
        self.size: tuple[int, int] | None = None

    def path(self, d: str, i: int) -> Path:
        return self.root / d / f"{i:06d}.png"

    def check_size(self, img: np.ndarray, where: str) -> None:
        size = (img.shape[1], img.shape[0])
        if self.size is None:
            self.size = size
        elif size != self.size:
            raise InputError(where, None, f"image is {size[0]}x{size[1]}, earlier ones were {self.size[0]}x{self.size[1]}")

    def finish(self) -> list[float]:
        """Sort the frames by time (renaming their files) and return the times."""
        order = sorted(range(len(self.times)), key=lambda i: self.times[i])
        if order != list(range(len(order))):
            for d in self.dirs:
                for i in range(len(order)):
                    os.replace(self.path(d, i), self.path(d, i).with_suffix(".tmp"))
                for new, old in enumerate(order):
                    os.replace(self.path(d, old).with_suffix(".tmp"), self.path(d, new))
            self.times = [self.times[i] for i in order]
            self.stamps = [self.stamps[i] for i in order]
        return self.times


def _colour(msg, where: str) -> np.ndarray:
    return cv.compressed_to_rgb(msg, where) if hasattr(msg, "format") else cv.image_to_rgb(msg, where)


def _depth(msg, where: str) -> np.ndarray:
    return cv.compressed_to_depth_mm(msg, where) if hasattr(msg, "format") else cv.image_to_depth_mm(msg, where)


class CameraStream:
    """A colour camera: images to ``camera/<sensor>/color/``, its first CameraInfo, detections by stamp."""

    def __init__(self, root: Path, sensor: str, origin_ns: int):
        self.sensor, self.origin = sensor, origin_ns
        self.files = FrameFiles(root, (f"camera/{sensor}/color",))
        self.intrinsics = None
        self.detections: dict[int, list] | None = None

    def add(self, msg, log_ns: int, where: str) -> None:
        rgb = _colour(msg, where)
        self.files.check_size(rgb, where)
        write_color_png(self.files.path(self.files.dirs[0], len(self.files.times)), rgb)
        ns = cv.stamp_ns(msg.header)
        self.files.times.append(cv.ns_to_t(ns, self.origin))
        self.files.stamps.append(ns)

    def add_info(self, msg, log_ns: int, where: str) -> None:
        if self.intrinsics is None:
            self.intrinsics = cv.camera_info_to_intrinsics(msg, where)

    def add_detections(self, msg, log_ns: int, where: str) -> None:
        import json

        try:
            d = json.loads(str(msg.data))
            boxes, scores, labels = d["boxes_xyxy"], d["scores"], d["labels"]
            rows = [(tuple(float(v) for v in b), float(s), str(lab)) for b, s, lab in zip(boxes, scores, labels, strict=True)]
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(where, None, f"expected detections JSON {{boxes_xyxy, scores, labels}} ({exc})") from None
        if any(len(b) != 4 for b, _, _ in rows):
            raise InputError(where, None, "every box needs 4 numbers x0, y0, x1, y1 (px)")
        self.detections = self.detections or {}
        self.detections[log_ns] = rows


class RGBDStream:
    """An RGB-D camera: colour and depth images paired by stamp (nearest within the tolerance)."""

    def __init__(self, root: Path, sensor: str, origin_ns: int, tolerance_s: float):
        self.sensor, self.origin = sensor, origin_ns
        self.tol = int(round(tolerance_s * cv.NS_PER_S))
        self.files = FrameFiles(root, (f"rgbd/{sensor}/color", f"rgbd/{sensor}/depth"))
        self.pending: dict[str, list[tuple[int, np.ndarray]]] = {"color": [], "depth": []}
        self.intrinsics = None
        self.unpaired = 0

    def add_color(self, msg, log_ns: int, where: str) -> None:
        self._add("color", _colour(msg, where), msg, where)

    def add_depth(self, msg, log_ns: int, where: str) -> None:
        self._add("depth", _depth(msg, where), msg, where)

    def add_info(self, msg, log_ns: int, where: str) -> None:
        if self.intrinsics is None:
            self.intrinsics = cv.camera_info_to_intrinsics(msg, where)

    def _add(self, kind: str, img: np.ndarray, msg, where: str) -> None:
        self.files.check_size(img, where)
        ns = cv.stamp_ns(msg.header)
        other = self.pending["depth" if kind == "color" else "color"]
        best = min(range(len(other)), key=lambda i: abs(other[i][0] - ns), default=None)
        if best is not None and abs(other[best][0] - ns) <= self.tol:
            o_ns, o_img = other.pop(best)
            color, depth, t_ns = (img, o_img, ns) if kind == "color" else (o_img, img, o_ns)
            i = len(self.files.times)
            write_color_png(self.files.path(self.files.dirs[0], i), color)
            _write_png(self.files.path(self.files.dirs[1], i), depth)
            self.files.times.append(cv.ns_to_t(t_ns, self.origin))
            self.files.stamps.append(t_ns)
        else:
            self.pending[kind].append((ns, img))
        for k, buf in self.pending.items():
            keep = [(s, im) for s, im in buf if ns - s <= PAIR_WINDOW_NS]
            self.unpaired += len(buf) - len(keep)
            self.pending[k] = keep

    def leftover(self) -> int:
        return self.unpaired + sum(len(b) for b in self.pending.values())


class RadarStream:
    """A radar: profiles appended to a raw float32 file, detections kept by log time."""

    def __init__(self, root: Path, sensor: str, origin_ns: int):
        self.sensor, self.origin, self.root = sensor, origin_ns, root
        self.raw = root / f".radar-{sensor}.f32"
        self.fh = None
        self.bins: np.ndarray | None = None
        self.stamps: list[int] = []
        self.detections: dict[int, np.ndarray] = {}

    def add(self, msg, log_ns: int, where: str) -> None:
        rows = cv.multiarray_rows(msg, ("row", "bin"), where)
        if rows.shape[0] != 2:
            raise InputError(where, None, f"a radar profile has 2 rows (range bins, magnitude), got {rows.shape[0]}")
        if self.bins is None:
            self.bins = rows[0].copy()
            if not np.all(np.isfinite(self.bins)) or np.any(np.diff(self.bins) <= 0):
                raise InputError(where, None, "range bins (row 0) must be finite and increasing (m)")
            self.fh = open(self.raw, "wb")
        elif rows.shape[1] != self.bins.size or not np.array_equal(rows[0], self.bins):
            raise InputError(where, None, "range bins (row 0) differ from the first scan's")
        if not np.all(np.isfinite(rows[1])):
            raise InputError(where, None, "profile has NaN or infinite values")
        self.fh.write(np.ascontiguousarray(rows[1], dtype="<f4").tobytes())
        self.stamps.append(log_ns)

    def add_detections(self, msg, log_ns: int, where: str) -> None:
        d = cv.multiarray_rows(msg, ("detection", "field"), where)
        if d.size and (d.shape[1] != 2 or not np.all(np.isfinite(d)) or np.any(d[:, 0] < 0) or np.any(d[:, 1] <= 0)):
            raise InputError(where, None, "each detection is (range_m >= 0, amplitude > 0), finite")
        self.detections[log_ns] = d.reshape(-1, 2)

    def write(self, directory: Path) -> dict | None:
        """Write ``radar/<sensor>/`` as :func:`sensors.formats.radar.write_radar_stream` does; the manifest entry."""
        from numpy.lib.format import open_memmap

        from sensors.validation import csv_table

        if self.fh is None:
            return None
        self.fh.close()
        rel = Path("radar") / self.sensor
        (directory / rel).mkdir(parents=True, exist_ok=True)
        n, nb = len(self.stamps), self.bins.size
        src = np.memmap(self.raw, dtype="<f4", mode="r", shape=(n, nb))
        dst = open_memmap(directory / rel / "profiles.npy", mode="w+", dtype=np.float32, shape=(n, nb))
        for i in range(0, n, 4096):
            dst[i:i + 4096] = src[i:i + 4096]
        dst.flush()
        del dst, src
        self.raw.unlink()
        np.save(directory / rel / "range_bins_m.npy", self.bins.astype(np.float64), allow_pickle=False)
        index, iw = csv_table(("scan", "t"))
        dets, dw = csv_table(("scan", "t", "range_m", "amplitude"))
        for i, ns in enumerate(self.stamps):
            t = repr(cv.ns_to_t(ns, self.origin))
            iw.writerow([i, t])
            for r, a in self.detections.get(ns, ()):
                dw.writerow([i, t, repr(float(r)), repr(float(a))])
        (directory / rel / "index.csv").write_text(index.getvalue(), encoding="utf-8")
        (directory / rel / "detections.csv").write_text(dets.getvalue(), encoding="utf-8")
        return {"index": str(rel / "index.csv"), "range_bins": str(rel / "range_bins_m.npy"),
                "profiles": str(rel / "profiles.npy"), "detections": str(rel / "detections.csv"),
                "count": n, "bins": int(nb)}


class TruthStream:
    """Ground-truth rows (groundtruth.csv layout, one std_msgs/String per tick)."""

    def __init__(self, origin_ns: int):
        from sensors.formats.groundtruth import GT_COLUMNS

        self.header = ",".join(GT_COLUMNS)
        self.shift = cv.ns_to_t(origin_ns)
        self.rows: list[tuple[float, str]] = []

    def add(self, msg, log_ns: int, where: str) -> None:
        lines = str(msg.data).splitlines()
        if not lines or lines[0].strip() != self.header:
            raise InputError(where, None, "expected groundtruth.csv text whose first line is its header")
        for line in lines[1:]:
            if not line.strip():
                continue
            head, _, rest = line.partition(",")
            try:
                t = float(head) - self.shift
            except ValueError:
                raise InputError(where, None, f"ground-truth row starts with {head!r}, expected a time (s)") from None
            self.rows.append((t, f"{t!r},{rest}" if self.shift else line))

    def read(self, directory: Path, where: str):
        """The rows (stable-sorted by time) as validated :class:`GroundTruth` records."""
        from sensors.formats.groundtruth import read_groundtruth_csv

        path = directory / ".groundtruth-import.csv"
        self.rows.sort(key=lambda r: r[0])
        path.write_text("\n".join([self.header, *(r for _, r in self.rows)]) + "\n", encoding="utf-8")
        try:
            return read_groundtruth_csv(path)
        except InputError as exc:
            raise InputError(where, exc.field, exc.message) from None
        finally:
            path.unlink()
