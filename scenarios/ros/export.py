"""``depthfusion export rosbag``: a dataset as a ROS 2 bag (MCAP storage) that RViz and Foxglove open.

Records are read from the dataset one tick at a time (:class:`sensors.Dataset`'s merged replay) and written
as they come, so memory stays flat with the dataset's length. The topics are those of
:func:`scenarios.ros.topics.export_mapping`; the bag also carries the mapping (``/depthfusion/dataset``),
so ``depthfusion import rosbag BAG`` reads it back without one.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from scenarios.ros import convert as cv
from scenarios.ros import topics as tp
from sensors.errors import InputError
from sensors.formats.dataset import Dataset
from sensors.records import CameraFrame, GroundTruth, IRReading, Pose, RadarScan, RGBDFrame

STORAGES = ("mcap", "sqlite3")


@contextmanager
def atomic_bag(final: Path, overwrite: bool) -> Iterator[Path]:
    """Yield a not-yet-existing path whose bag directory is renamed to ``final`` once complete.

    The bag is written as ``<stage>/<final name>/`` (so its storage file carries the final name) inside a
    hidden staging directory beside ``final``, removed on any failure; ``final`` is replaced only then.
    """
    final = Path(final)
    if final.exists() and not overwrite:
        raise FileExistsError(str(final))
    final.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
    try:
        yield stage / final.name
        if final.exists():
            old = final.with_name(f".{final.name}.old-{os.getpid()}")
            os.replace(final, old)
            os.replace(stage / final.name, final)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage / final.name, final)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


class _Out:
    """The open writer, its typestore and one connection per topic (added on first use)."""

    def __init__(self, writer, typestore):
        from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

        self.writer, self.ts, self.types = writer, typestore, typestore.types
        self.conns: dict[str, object] = {}
        zero = QosTime(0, 0)
        # /tf_static is latched (transient local), as robot_state_publisher offers it, so players replay it
        self.latched = [Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
                            zero, zero, QosLiveliness.AUTOMATIC, zero, False)]
        self.count = 0

    def put(self, topic: str, msg, ns: int) -> None:
        kind = msg.__msgtype__
        if topic not in self.conns:
            qos = self.latched if topic in (tp.TF_STATIC, tp.DATASET_TOPIC) else ()
            self.conns[topic] = self.writer.add_connection(topic, kind, typestore=self.ts, offered_qos_profiles=qos)
        self.writer.write(self.conns[topic], ns, self.ts.serialize_cdr(msg, kind))
        self.count += 1

    def string(self, topic: str, text: str, ns: int) -> None:
        self.put(topic, self.types["std_msgs/msg/String"](data=text), ns)


PLATFORM = ("platform", "robot")
"""(object id, class) of a moving rig's platform in the ground truth (:mod:`sim.indoor.platform`)."""


def _platform_to_world(g: GroundTruth) -> Pose:
    """Platform -> world from its ground-truth row: at ``position_m``, turned ``Rz(heading - 90 deg) @
    Rx(pitch) @ Ry(roll)`` (the rig frame's +y is the direction of travel; roll/pitch in ``extra``, rad)."""
    from scipy.spatial.transform import Rotation

    extra = g.extra or {}
    angles = [g.heading_rad - np.pi / 2, float(extra.get("pitch_rad", 0.0)), float(extra.get("roll_rad", 0.0))]
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("ZXY", angles).as_matrix()  # intrinsic Z, X, Y = Rz @ Rx @ Ry
    m[:3, 3] = g.position_m
    return Pose.from_matrix(m)


def _static_tfs(out: _Out, ds: Dataset, ns: int, moving: bool) -> None:
    """The rig as ``/tf_static``: world -> rig (unless the rig moves: then ``/tf``), rig -> every sensor frame
    (ROS beam and optical conventions)."""
    T, rig = out.types, ds.rig
    tfs = [] if moving else [cv.transform_stamped(T, rig.pose, ns, tp.WORLD_FRAME, tp.RIG_FRAME)]
    for s in rig.ir_sensor:
        tfs.append(cv.transform_stamped(T, cv.rotate(np.eye(3), s.pose, cv.BEAM_X_TO_Y), ns, tp.RIG_FRAME, s.name))
    for s in rig.radar:
        pose = Pose.from_yaw(s.position_m, np.radians(s.yaw_deg))
        tfs.append(cv.transform_stamped(T, cv.rotate(np.eye(3), pose, cv.BEAM_X_TO_Y), ns, tp.RIG_FRAME, s.name))
    streams = ds.manifest.get("streams", {})
    from sensors.formats.rgbd import pose_from_dict

    for kind in ("rgbd", "camera"):
        for name, entry in (streams.get(kind) or {}).items():
            pose = pose_from_dict(entry.get("extrinsics") or {}, f"{ds.path}: streams.{kind}.{name}")
            tfs.append(cv.transform_stamped(T, pose, ns, tp.RIG_FRAME, tp.optical_frame(name)))
    out.put(tp.TF_STATIC, T["tf2_msgs/msg/TFMessage"](transforms=tfs), ns)


def _ir(out: _Out, r: IRReading, ns: int, rig) -> None:
    T, m = out.types, rig.ir_model
    fov = float(np.radians(m.beam_width_deg))
    out.put(tp.ir_range(r.sensor), T["sensor_msgs/msg/Range"](
        header=cv.header(T, ns, r.sensor), radiation_type=1, field_of_view=fov, min_range=m.min_range_m,
        max_range=m.max_range_m, range=float(r.range_m)), ns)
    out.put(tp.ir_sample(r.sensor), cv.multiarray(T, np.array([r.range_m, r.voltage_v]), [("field", 2)]), ns)


def _rgbd(out: _Out, f: RGBDFrame, ns: int) -> None:
    from sensors.formats.rgbd import depth_to_mm

    T, frame = out.types, tp.optical_frame(f.sensor)
    color, depth, info = tp.rgbd_topics(f.sensor)
    out.put(color, cv.rgb_image_msg(T, f.color, ns, frame), ns)
    out.put(depth, cv.depth_image_msg(T, depth_to_mm(f.depth_m), ns, frame), ns)
    out.put(info, cv.camera_info_msg(T, f.intrinsics, ns, frame), ns)


def _camera(out: _Out, f: CameraFrame, ns: int) -> None:
    T, frame = out.types, tp.optical_frame(f.sensor)
    image, info, dets = tp.camera_topics(f.sensor)
    out.put(image, cv.rgb_image_msg(T, f.image, ns, frame), ns)
    out.put(info, cv.camera_info_msg(T, f.intrinsics, ns, frame), ns)
    if f.detections is not None:
        out.string(dets, tp.detections_json(f.detections), ns)


def _radar(out: _Out, s: RadarScan, ns: int) -> None:
    bins = np.asarray(s.range_bins_m, dtype=np.float64)
    profile, dets = tp.radar_topics(s.sensor)
    out.put(profile, cv.multiarray(out.types, np.stack([bins, np.asarray(s.profile, np.float64)]),
                                   [("row", 2), ("bin", bins.size)]), ns)
    d = np.array([[x.range_m, x.amplitude] for x in s.detections], dtype=np.float64).reshape(-1, 2)
    out.put(dets, cv.multiarray(out.types, d, [("detection", len(d)), ("field", 2)]), ns)


def _truth(out: _Out, truth: list[GroundTruth], ns: int, rig, moving: bool) -> None:
    from sensors.formats.groundtruth import format_groundtruth_csv

    for g in truth:
        if moving and (g.object_id, g.cls) == PLATFORM:
            pose = _platform_to_world(g).compose(rig.pose)
            tf = cv.transform_stamped(out.types, pose, ns, tp.WORLD_FRAME, tp.RIG_FRAME)
            out.put(tp.TF, out.types["tf2_msgs/msg/TFMessage"](transforms=[tf]), ns)

    out.string(tp.TRUTH_TOPIC, format_groundtruth_csv(truth), ns)
    out.put(tp.TRUTH_MARKERS, tp.marker_array(out.types, truth, ns), ns)
    for camera, marker in tp.image_box_markers(out.types, truth, ns).items():
        out.put(tp.truth_boxes(camera), marker, ns)


def export_rosbag(dataset: str | Path, out: str | Path, *, storage: str = "mcap", compress: bool = False,
                  overwrite: bool = False, progress: bool = False) -> dict:
    """Write ``dataset`` as a ROS 2 bag directory ``out``; returns ``{"messages", "topics", "storage"}``.

    ``compress`` zstd-compresses the MCAP chunks (ROS 2 and Foxglove read them natively); sqlite3 bags are
    written uncompressed.
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    from tqdm import tqdm

    if storage not in STORAGES:
        raise InputError("--storage", None, f"expected one of {', '.join(STORAGES)}, got {storage!r}")
    if Path(out).suffix == ".bag":
        raise InputError(str(out), None, "a ROS 2 bag is a directory; readers take a name ending in .bag for a ROS 1 "
                                         "bag file, so pick another name")
    ds = Dataset(dataset)
    counts = ds.manifest.get("counts", {})
    total = sum(v if isinstance(v, int) else sum(v.values()) for v in counts.values())
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with atomic_bag(Path(out), overwrite) as path:
        writer = Writer(path, version=Writer.VERSION_LATEST, storage_plugin=plugin)
        if compress and storage == "mcap":
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer:
            o = _Out(writer, ts)
            rig = ds.reset()
            # a scenario's [platform] drives the rig: world -> rig then comes from the platform's truth rows
            moving = bool((ds.manifest.get("scenario") or {}).get("platform")) and any(
                (g.object_id, g.cls) == PLATFORM for g in ds.ground_truth())
            bar = tqdm(total=total, unit="rec", desc="export rosbag", disable=not progress)
            started = False
            while (tick := ds.step()) is not None:
                ns = cv.t_to_ns(tick[0].t, str(ds.path))
                if not started:
                    o.string(tp.DATASET_TOPIC, json.dumps(tp.dataset_message(ds), sort_keys=True), ns)
                    _static_tfs(o, ds, ns, moving)
                    started = True
                truth = [r for r in tick if isinstance(r, GroundTruth)]
                for r in tick:
                    if isinstance(r, IRReading):
                        _ir(o, r, ns, rig)
                    elif isinstance(r, RGBDFrame):
                        _rgbd(o, r, ns)
                    elif isinstance(r, CameraFrame):
                        _camera(o, r, ns)
                    elif isinstance(r, RadarScan):
                        _radar(o, r, ns)
                if truth:
                    _truth(o, truth, ns, rig, moving)
                bar.update(len(tick))
            bar.close()
            if not started:
                o.string(tp.DATASET_TOPIC, json.dumps(tp.dataset_message(ds), sort_keys=True), 0)
                _static_tfs(o, ds, 0, moving)
            ds.close()
    return {"messages": o.count, "topics": len(o.conns), "storage": storage}
