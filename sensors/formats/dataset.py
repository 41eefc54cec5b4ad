"""The dataset format: a directory anyone can open without this package.

::

    DIR/
      manifest.json      scenario (file text and parsed), seed, package version, rig, streams
      ir.csv             t, sensor, voltage_v, range_m          (see sensors.formats.irlog;
                                                               only when the rig has IR sensors)
      groundtruth.csv    t, object_id, class, x_m, y_m, z_m, heading_rad, vx_mps, vy_mps,
                         vz_mps, length_m, width_m, height_m, rig_x_m, rig_y_m, rig_z_m,
                         min_x_m ... max_z_m, extra (JSON)

      rgbd/<sensor>/     index.csv (frame, t, color, depth), color/NNNNNN.png (8-bit),
                         depth/NNNNNN.png (16-bit, mm, 0 = invalid)   (see sensors.formats.rgbd)

      camera/<sensor>/   index.csv (frame, t, color), color/NNNNNN.png (8-bit),
                         detections.csv (frame, t, x0, y0, x1, y1, score, label)
                                                              (see sensors.formats.camera)
      radar/<sensor>/    index.csv (scan, t), range_bins_m.npy, profiles.npy (scans x bins),
                         detections.csv (scan, t, range_m, amplitude)   (see sensors.formats.radar)

A dataset holds only the streams its rig has; a reader finds an absent stream empty (``ir_readings()``
is ``[]``) or, asked for a camera or radar stream it does not have, raises :class:`InputError`.
Every stream is listed under ``streams`` in the manifest; RGB-D and camera streams
under ``streams.rgbd.<sensor>`` / ``streams.camera.<sensor>`` with their intrinsics and
extrinsics, radar streams under ``streams.radar.<sensor>``. Writers go through :func:`sensors.atomic.atomic_dir`,
so a failed or interrupted run leaves no directory that looks complete.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from sensors.errors import InputError
from sensors.formats.groundtruth import format_groundtruth_csv, read_groundtruth_csv
from sensors.formats.irlog import IRLog, format_ir_csv, read_ir_csv_checked
from sensors.provenance import package_version
from sensors.records import CameraFrame, GroundTruth, IRReading, RadarScan, RGBDFrame, Record
from sensors.rig import Rig
from sensors.source import SourceBase
from sensors.validation import dataset_path, dumps_strict, read_json

FORMAT = "depthfusion-dataset"
FORMAT_VERSION = 1

@dataclass
class DatasetContents:
    """Everything a dataset holds, in memory, ready to be written."""

    rig: Rig
    seed: int
    scenario_text: str = ""
    scenario: dict = field(default_factory=dict)
    ir: list[IRReading] = field(default_factory=list)
    truth: list[GroundTruth] = field(default_factory=list)
    truth_written: int | None = None
    """When not None: ``groundtruth.csv`` is already in the directory, streamed there with this many records
    (:class:`sensors.formats.groundtruth.GroundTruthCSVWriter`), and ``truth`` is ignored."""
    created_utc: str | None = None
    rgbd: list[RGBDFrame] = field(default_factory=list)
    """RGB-D frames to write (any number of cameras, told apart by ``sensor``)."""
    rgbd_streams: dict[str, dict] = field(default_factory=dict)
    """RGB-D streams already written into the directory (sensor -> manifest entry,
    from :class:`sensors.formats.rgbd.RGBDStreamWriter`)."""
    camera: list[CameraFrame] = field(default_factory=list)
    """Colour frames (with their detections) to write, any number of cameras."""
    camera_streams: dict[str, dict] = field(default_factory=dict)
    """Colour-camera streams already written into the directory (sensor -> manifest entry,
    from :class:`sensors.formats.camera.CameraStreamWriter`)."""
    radar: list[RadarScan] = field(default_factory=list)
    """Radar scans to write, any number of radars."""
    generator: dict = field(default_factory=dict)
    """What produced the data (e.g. ``{"sim_source_sha256": ...}``), so caches can tell a
    dataset made by other simulator code from a current one."""


def write_dataset_files(directory: Path, contents: DatasetContents) -> None:
    """Write the files of a dataset into an (empty, temporary) ``directory``."""
    directory = Path(directory)
    if contents.truth_written is None:
        (directory / "groundtruth.csv").write_text(format_groundtruth_csv(contents.truth), encoding="utf-8")
    streams: dict = {"groundtruth": "groundtruth.csv"}
    counts: dict = {"groundtruth": len(contents.truth) if contents.truth_written is None else contents.truth_written}
    if contents.rig.ir_sensor or contents.ir:
        # only a rig with IR sensors has an IR stream (a camera-only or radar rig gets no empty ir.csv)
        (directory / "ir.csv").write_text(format_ir_csv(contents.ir), encoding="utf-8")
        streams["ir"], counts["ir"] = "ir.csv", len(contents.ir)
    rgbd = dict(contents.rgbd_streams)
    if contents.rgbd:
        from sensors.formats.rgbd import write_rgbd_stream

        for sensor in dict.fromkeys(f.sensor for f in contents.rgbd):
            rgbd[sensor] = write_rgbd_stream(directory, sensor, [f for f in contents.rgbd if f.sensor == sensor])
    if rgbd:
        streams["rgbd"] = rgbd
        counts["rgbd"] = {k: v.get("count", 0) for k, v in rgbd.items()}
    camera = dict(contents.camera_streams)
    if contents.camera:
        from sensors.formats.camera import write_camera_stream

        camera.update({s: write_camera_stream(directory, s, [f for f in contents.camera if f.sensor == s])
                       for s in dict.fromkeys(f.sensor for f in contents.camera)})
    if camera:
        streams["camera"] = camera
        counts["camera"] = {k: v["count"] for k, v in camera.items()}
    if contents.radar:
        from sensors.formats.radar import write_radar_stream

        streams["radar"] = {s: write_radar_stream(directory, s, [x for x in contents.radar if x.sensor == s])
                            for s in dict.fromkeys(x.sensor for x in contents.radar)}
        counts["radar"] = {k: v["count"] for k, v in streams["radar"].items()}
    manifest = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "package_version": package_version(),
        "created_utc": contents.created_utc,
        "seed": contents.seed,
        "scenario_text": contents.scenario_text,
        "scenario": contents.scenario,
        "rig": contents.rig.to_dict(),
        "streams": streams,
        "counts": counts,
        "generator": contents.generator,
    }
    # the manifest is written last: its presence marks a complete dataset
    (directory / "manifest.json").write_text(dumps_strict(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def _check_streams(manifest: dict, where: str) -> None:
    """``streams`` is an object: ``ir``/``groundtruth`` file names, ``rgbd``/``camera``/``radar`` objects of
    objects (one per sensor)."""
    streams = manifest.get("streams", {})
    if not isinstance(streams, dict):
        raise InputError(where, "streams", f"expected an object, got {type(streams).__name__}")
    for kind in ("rgbd", "camera", "radar"):
        group = streams.get(kind) or {}
        if not isinstance(group, dict) or not all(isinstance(v, dict) for v in group.values()):
            raise InputError(where, f"streams.{kind}", "expected an object with one object per sensor")
    for kind in ("ir", "groundtruth"):
        if streams.get(kind) is not None and not isinstance(streams.get(kind), str):
            raise InputError(where, f"streams.{kind}", f"expected a file name, got {streams.get(kind)!r}")


class Dataset(SourceBase):
    """A dataset directory opened for reading; also a :class:`sensors.Source`.

    ``Dataset(path)`` validates the manifest; streams are read lazily.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        mpath = self.path / "manifest.json"
        if not self.path.is_dir():
            raise InputError(str(self.path), None, "not a dataset directory (it does not exist)")
        if not mpath.exists():
            raise InputError(str(self.path), None, "not a complete dataset: manifest.json is missing")
        self.manifest = read_json(mpath, "manifest")
        if self.manifest.get("format") != FORMAT:
            raise InputError(str(mpath), "format", f"expected {FORMAT!r}, got {self.manifest.get('format')!r}")
        _check_streams(self.manifest, str(mpath))
        rig = self.manifest.get("rig", {})
        if not isinstance(rig, dict):
            raise InputError(str(mpath), "rig", f"expected an object, got {type(rig).__name__}")
        self.rig = Rig.from_dict(rig, where=f"{mpath}: rig")
        self.seed = self.manifest.get("seed")
        self._ir: IRLog | None = None
        self._truth: list[GroundTruth] | None = None
        self._iter: Iterator[Record] | None = None
        self._pending: Record | None = None

    # --- streams ------------------------------------------------------------
    def ir_log(self) -> IRLog:
        if self._ir is None:
            name = self.manifest.get("streams", {}).get("ir")
            if name:
                path = dataset_path(self.path, name, str(self.path / "manifest.json"), "streams.ir")
                self._ir, faults = read_ir_csv_checked(path, self.rig)
                self._check_count(("ir",), len(self._ir) + len(faults.duplicates) + len(faults.conflicts), path)
            else:
                self._ir = IRLog.from_readings(())
        return self._ir

    def _check_count(self, key: tuple[str, ...], n: int, path) -> None:
        """``manifest.json``'s ``counts`` (where it has the entry ``key``) must match the ``n`` records read."""
        want = self.manifest.get("counts")
        for k in key:
            want = want.get(k) if isinstance(want, dict) else None
        if want is None:
            return
        if isinstance(want, bool) or not isinstance(want, int) or want != n:
            raise InputError(str(self.path / "manifest.json"), "counts." + ".".join(key),
                             f"says {want!r} records, but {path} holds {n}")

    def ir_readings(self) -> list[IRReading]:
        return list(self.ir_log().readings())

    def rgbd_sensors(self) -> list[str]:
        """Names of the cameras with an RGB-D stream."""
        return list(self.manifest.get("streams", {}).get("rgbd", {}) or {})

    def _rgbd_entry(self, sensor: str | None) -> tuple[str, dict]:
        streams = self.manifest.get("streams", {}).get("rgbd", {}) or {}
        if sensor is None:
            if not streams:
                raise InputError(str(self.path / "manifest.json"), "streams.rgbd", "the dataset has no RGB-D stream")
            sensor = next(iter(streams))
        if sensor not in streams:
            raise InputError(str(self.path / "manifest.json"), "streams.rgbd", f"no RGB-D stream {sensor!r}; have: {', '.join(streams) or '(none)'}")
        return sensor, streams[sensor]

    def rgbd_index(self, sensor: str | None = None) -> list[tuple[int, float, str, str]]:
        """An RGB-D stream's index rows ``(frame, t, colour path, depth path)`` (paths relative to the dataset)."""
        from sensors.formats.rgbd import read_rgbd_index

        sensor, entry = self._rgbd_entry(sensor)
        rows = read_rgbd_index(self.path, sensor, entry)
        self._check_count(("rgbd", sensor), len(rows), self.path / entry["index"])
        return rows

    def rgbd_count(self, sensor: str | None = None) -> int:
        """Number of frames of an RGB-D stream (from its index)."""
        return len(self.rgbd_index(sensor))

    def rgbd_frames(self, sensor: str | None = None) -> Iterator[RGBDFrame]:
        """The frames of one camera (default: the first), read lazily from the PNGs.

        A missing frame file or an image of the wrong size raises
        :class:`InputError` naming the file when that frame is reached.
        """
        from sensors.formats.rgbd import iter_rgbd_stream

        sensor, entry = self._rgbd_entry(sensor)
        self.rgbd_index(sensor)
        return iter_rgbd_stream(self.path, sensor, entry)

    def _entry(self, kind: str, sensor: str | None) -> tuple[str, dict]:
        streams = self.manifest.get("streams", {}).get(kind, {}) or {}
        where = str(self.path / "manifest.json")
        if sensor is None:
            if not streams:
                raise InputError(where, f"streams.{kind}", f"the dataset has no {kind} stream")
            sensor = next(iter(streams))
        if sensor not in streams:
            raise InputError(where, f"streams.{kind}", f"no {kind} stream {sensor!r}; have: {', '.join(streams) or '(none)'}")
        return sensor, streams[sensor]

    def camera_sensors(self) -> list[str]:
        """Names of the colour cameras with a stream."""
        return list(self.manifest.get("streams", {}).get("camera", {}) or {})

    def camera_frames(self, sensor: str | None = None) -> Iterator[CameraFrame]:
        """The frames of one colour camera (default: the first), read lazily, with their detections."""
        from sensors.formats.camera import iter_camera_stream, read_camera_index

        sensor, entry = self._entry("camera", sensor)
        self._check_count(("camera", sensor), len(read_camera_index(self.path, sensor, entry)),
                          self.path / entry["index"])
        return iter_camera_stream(self.path, sensor, entry)

    def radar_sensors(self) -> list[str]:
        """Names of the radars with a stream."""
        return list(self.manifest.get("streams", {}).get("radar", {}) or {})

    def radar_scans(self, sensor: str | None = None) -> list[RadarScan]:
        """The scans of one radar (default: the first), validated."""
        from sensors.formats.radar import read_radar_stream

        sensor, entry = self._entry("radar", sensor)
        scans = read_radar_stream(self.path, sensor, entry)
        self._check_count(("radar", sensor), len(scans), self.path / entry["index"])
        return scans

    def ground_truth(self) -> list[GroundTruth]:
        if self._truth is None:
            name = self.manifest.get("streams", {}).get("groundtruth")
            if name:
                path = dataset_path(self.path, name, str(self.path / "manifest.json"), "streams.groundtruth")
                self._truth = read_groundtruth_csv(path)
                self._check_count(("groundtruth",), len(self._truth), path)
            else:
                self._truth = []
        return self._truth

    # --- Source -------------------------------------------------------------
    def reset(self, *, seed: int | None = None) -> Rig:
        """Rewind to the first record (a recorded dataset ignores ``seed``)."""
        streams = [self.ir_readings(), self.ground_truth()]
        streams += [self.rgbd_frames(s) for s in self.rgbd_sensors()]
        streams += [self.camera_frames(s) for s in self.camera_sensors()]
        streams += [self.radar_scans(s) for s in self.radar_sensors()]
        self._iter = heapq.merge(*streams, key=lambda r: r.t)
        self._pending = next(self._iter, None)
        return self.rig

    def step(self) -> list[Record] | None:
        """The records sharing the next timestamp, or ``None`` at the end."""
        if self._iter is None:
            raise RuntimeError("call reset() before step()")
        if self._pending is None:
            return None
        t = self._pending.t
        tick = [self._pending]
        for rec in self._iter:
            if rec.t != t:
                self._pending = rec
                return tick
            tick.append(rec)
        self._pending = None
        return tick

    def close(self) -> None:
        """Forget the replay position (the files are read on demand, none is held open)."""
        self._iter = None
        self._pending = None
