"""``depthfusion import rosbag``: a ROS 1 bag or a ROS 2 bag (sqlite3 or MCAP) into a depthfusion dataset.

The bag is read once, in log-time order, through ``rosbags``' :class:`~rosbags.highlevel.AnyReader`; each
mapped topic feeds a stream of :mod:`scenarios.ros.streams` (images and profiles go to disk as they come).
Header stamps are the dataset clock (the log time for the std_msgs layouts, which have no header); each
topic keeps its own stamps. Sensor poses come from the rig file; a mapped sensor the rig leaves out is
added from ``/tf_static`` (or the first ``/tf`` of each edge) and, for a camera, its CameraInfo. The
dataset is written in a temporary directory and renamed into place only when complete.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenarios.ros import convert as cv
from scenarios.ros import streams as st
from scenarios.ros import topics as tp
from scenarios.ros.mapping import Mapping
from sensors.atomic import atomic_dir
from sensors.errors import InputError
from sensors.records import Pose
from sensors.rig import Rig
from sensors.validation import validate

EXPECTED = {
    "ir": (st.RANGE, st.ARRAY), "image": (st.IMAGE, st.COMPRESSED), "info": (st.INFO,),
    "array": (st.ARRAY,), "string": (st.STRING,),
}


@dataclass
class ImportResult:
    """What an import wrote and what it left out (counts of records, messages)."""

    out: Path
    counts: dict = field(default_factory=dict)
    dropped: dict = field(default_factory=dict)
    added_from_tf: list = field(default_factory=list)


def _bag_error(bag: Path, exc: Exception) -> InputError:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return InputError(str(bag), None, f"not a readable ROS bag ({text})")


def open_bag(bag: Path):
    """An opened ``AnyReader`` over ``bag`` (a ROS 2 bag directory, a .mcap/.db3 file or a ROS 1 .bag)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if not bag.exists():
        raise InputError(str(bag), None, "file not found")
    if bag.is_dir() and bag.suffix == ".bag":
        raise InputError(str(bag), None, "a ROS 2 bag directory whose name ends in .bag is taken for a ROS 1 bag by "
                                         "rosbags; rename it")
    try:
        reader = AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own errors, struct/zstd/sqlite ones on damaged files
        raise _bag_error(bag, exc) from None
    return reader


def list_topics(bag: str | Path) -> list[tuple[str, str, int]]:
    """``(topic, message type, message count)`` of every topic of ``bag``, sorted by topic."""
    reader = open_bag(Path(bag))
    try:
        return [(t, i.msgtype or "(several)", i.msgcount) for t, i in sorted(reader.topics.items())]
    finally:
        reader.close()


def _messages(reader, bag: Path, connections):
    """(connection, log time ns, message) in log-time order; a damaged file is an :class:`InputError`."""
    if not connections:
        return  # rosbags reads every topic when given none
    it = reader.messages(connections=connections)
    while True:
        try:
            conn, ns, raw = next(it)
            msg = reader.deserialize(raw, conn.msgtype)
        except StopIteration:
            return
        except Exception as exc:
            raise _bag_error(bag, exc) from None
        yield conn, ns, msg


def _embedded(reader, bag: Path) -> dict | None:
    """The ``/depthfusion/dataset`` JSON of a bag depthfusion wrote, or ``None``."""
    conns = [c for c in reader.connections if c.topic == tp.DATASET_TOPIC and c.msgtype == st.STRING]
    for _, _, msg in _messages(reader, bag, conns):
        try:
            meta = json.loads(str(msg.data))
        except json.JSONDecodeError as exc:
            raise InputError(str(bag), f"topic {tp.DATASET_TOPIC}", f"not valid JSON: {exc}") from None
        return meta if isinstance(meta, dict) and meta.get("format") == tp.BAG_FORMAT else None
    return None


class _Import:
    """One import: the mapping's topics checked against the bag, one stream per sensor, the tf edges."""

    def __init__(self, reader, bag: Path, mapping: Mapping, rig: Rig, tmp: Path, origin_ns: int):
        self.reader, self.bag, self.mapping, self.rig, self.tmp = reader, bag, mapping, rig, tmp
        self.types = {c.topic: c.msgtype for c in reader.connections}
        self.handlers: dict[str, list] = {}
        self.edges: dict[str, tuple[str, Pose, bool]] = {}
        self.tf_poses: dict[str, Pose] = {}
        o = origin_ns
        self.ir = {e.sensor: st.IRStream(e.sensor, o) for e in mapping.ir}
        self.camera = {e.sensor: st.CameraStream(tmp, e.sensor, o) for e in mapping.camera}
        self.rgbd = {e.sensor: st.RGBDStream(tmp, e.sensor, o, e.sync_tolerance_s) for e in mapping.rgbd}
        self.radar = {e.sensor: st.RadarStream(tmp, e.sensor, o) for e in mapping.radar}
        self.truth = st.TruthStream(o) if mapping.groundtruth else None
        self._check_rig_kinds()
        for e in mapping.ir:
            self._on(e.topic, "ir", e.sensor, self.ir[e.sensor].add)
        for e in mapping.camera:
            s = self.camera[e.sensor]
            self._on(e.topic, "image", e.sensor, s.add)
            self._on(e.info_topic, "info", e.sensor, s.add_info)
            self._on(e.detections_topic, "string", e.sensor, s.add_detections)
        for e in mapping.rgbd:
            s = self.rgbd[e.sensor]
            self._on(e.color_topic, "image", e.sensor, s.add_color)
            self._on(e.depth_topic, "image", e.sensor, s.add_depth)
            self._on(e.info_topic, "info", e.sensor, s.add_info)
        for e in mapping.radar:
            self._on(e.profile_topic, "array", e.sensor, self.radar[e.sensor].add)
            self._on(e.detections_topic, "array", e.sensor, self.radar[e.sensor].add_detections)
        if self.truth is not None:
            self._on(mapping.groundtruth, "string", "ground truth", self.truth.add)

    def _on(self, topic: str | None, kind: str, sensor: str, fn) -> None:
        if topic is None:
            return
        if topic not in self.types:
            names = sorted(self.types)
            have = ", ".join(names[:12]) + (f" and {len(names) - 12} more (--list-topics)" if len(names) > 12 else "")
            raise InputError(str(self.bag), f"topic {topic}", f"not in the bag (mapped to {sensor}); the bag has: {have or '(none)'}")
        if self.types[topic] not in EXPECTED[kind]:
            raise InputError(str(self.bag), f"topic {topic}", f"is {self.types[topic]}, but {sensor} needs "
                                                                f"{' or '.join(EXPECTED[kind])}")
        self.handlers.setdefault(topic, []).append(fn)

    def _check_rig_kinds(self) -> None:
        kinds = {**{s.name: "ir" for s in self.rig.ir_sensor}, **{c.name: c.kind for c in self.rig.camera},
                 **{r.name: "radar" for r in self.rig.radar}}
        want = {**{s: "ir" for s in self.ir}, **{s: "rgb" for s in self.camera}, **{s: "rgbd" for s in self.rgbd},
                **{s: "radar" for s in self.radar}}
        for sensor, kind in want.items():
            if sensor in kinds and kinds[sensor] != kind and {kinds[sensor], kind} != {"rgb", "rgbd"}:
                raise InputError("mapping", sensor, f"is mapped as {kind} but the rig describes it as {kinds[sensor]}")

    def _tf(self, msg, log_ns: int, where: str) -> None:
        static = where.endswith(tp.TF_STATIC)
        for t in msg.transforms:
            child, parent = str(t.child_frame_id).lstrip("/"), str(t.header.frame_id).lstrip("/")
            if child in self.edges and (self.edges[child][2] or not static):
                continue  # /tf_static wins; of /tf only the first transform of an edge (a sensor mount)
            try:
                self.edges[child] = (parent, cv.transform_to_pose(t.transform), static)
            except ValueError as exc:
                raise InputError(where, f"transform {parent} -> {child}", str(exc)) from None

    def place_sensors(self) -> None:
        """Before the long pass: read tf and place every mapped sensor the rig leaves out (fail fast)."""
        tf = [c for c in self.reader.connections if c.topic in (tp.TF_STATIC, tp.TF) and c.msgtype == st.TFMSG]
        for conn, ns, msg in _messages(self.reader, self.bag, tf):
            self._tf(msg, ns, f"{self.bag}: topic {conn.topic}")
        have = {s.name for s in (*self.rig.ir_sensor, *self.rig.camera, *self.rig.radar)}
        m = self.mapping
        todo = [(e.sensor, e.frame_id, e.topic, True) for e in m.ir]
        todo += [(e.sensor, None, e.topic, e.info_topic) for e in m.camera]
        todo += [(e.sensor, None, e.color_topic, e.info_topic) for e in m.rgbd]
        todo += [(e.sensor, e.frame_id, None, True) for e in m.radar]
        for name, frame, topic, info in todo:
            if name in have:
                continue
            if not info:
                raise InputError(str(self.bag), name, "is not in the rig file and has no CameraInfo to take its "
                                                      "intrinsics from (give info_topic in the mapping)")
            self.tf_poses[name] = self.pose_in_rig(frame or self._first_frame_id(topic), name)

    def _first_frame_id(self, topic: str | None) -> str | None:
        conns = [c for c in self.reader.connections if c.topic == topic] if topic else []
        for _, _, msg in _messages(self.reader, self.bag, conns):
            return str(msg.header.frame_id) if hasattr(msg, "header") else None
        return None

    def run(self, progress: bool) -> None:
        from tqdm import tqdm

        conns = [c for c in self.reader.connections if c.topic in self.handlers]
        bar = tqdm(total=sum(c.msgcount for c in conns), unit="msg", desc="import rosbag", disable=not progress)
        for conn, ns, msg in _messages(self.reader, self.bag, conns):
            where = f"{self.bag}: topic {conn.topic}"
            for fn in self.handlers[conn.topic]:
                fn(msg, ns, where)
            bar.update()
        bar.close()

    # --- poses ---------------------------------------------------------------------------------------
    def pose_in_rig(self, frame: str | None, sensor: str) -> Pose:
        """``frame -> rig`` from the tf edges, in depthfusion's rig axes."""
        root = self.mapping.rig_frame.lstrip("/")
        if not frame:
            raise InputError(str(self.bag), sensor, "is not in the rig file and its messages name no frame_id "
                                                    "(add it to the rig, or give frame_id in the mapping)")
        frame = frame.lstrip("/")

        up = self._to_ancestors(frame)
        down = self._to_ancestors(root)
        common = next((f for f in up if f in down), None)
        if common is None:
            raise InputError(str(self.bag), sensor, f"is not in the rig file and tf has no transform from its frame "
                                                    f"{frame!r} to the rig frame {root!r}")
        pose = down[common].inverse().compose(up[common])
        if self.mapping.rig_axes == "rep103":
            pose = cv.rotate(cv.REP103_TO_RIG, pose)
        return pose

    def _to_ancestors(self, frame: str) -> dict[str, Pose]:
        """Every ancestor of ``frame`` (itself included) with the pose ``frame -> ancestor``."""
        out, pose = {frame: Pose()}, Pose()
        while frame in self.edges:
            parent, p, _ = self.edges[frame]
            pose = p.compose(pose)
            if parent in out:
                break
            out[parent] = pose
            frame = parent
        return out

    # --- the dataset ---------------------------------------------------------------------------------
    def complete_rig(self) -> tuple[Rig, list[str]]:
        """The rig with every mapped sensor it leaves out added from tf (and CameraInfo); the names added."""
        from sensors.rig import CameraSpec, IRSensorSpec, RadarSpec

        have = {s.name for s in (*self.rig.ir_sensor, *self.rig.camera, *self.rig.radar)}
        data, added = self.rig.to_dict(), []
        for kind, streams, spec in (("ir_sensor", self.ir, IRSensorSpec), ("radar", self.radar, RadarSpec)):
            for name in streams:
                if name in have:
                    continue
                pose = self.tf_poses[name]
                beam = np.asarray(pose.rotation)[:, 0]  # a ROS range sensor / radar looks along its +x
                yaw = math.degrees(math.atan2(-beam[0], beam[1]))
                data[kind] = [*data[kind], spec(name=name, position_m=pose.position_m, yaw_deg=yaw).model_dump()]
                added.append(name)
        for kind, streams in (("rgb", self.camera), ("rgbd", self.rgbd)):
            for name, s in streams.items():
                if name in have:
                    continue
                if s.intrinsics is None:
                    raise InputError(str(self.bag), name, "is not in the rig file and its CameraInfo topic has no "
                                                          "message to take its intrinsics from")
                pose = self.tf_poses[name]
                z = np.asarray(pose.rotation)[:, 2]
                k = s.intrinsics
                data["camera"] = [*data["camera"], CameraSpec(
                    name=name, kind=kind, position_m=pose.position_m,
                    yaw_deg=math.degrees(math.atan2(-z[0], z[1])), pitch_deg=math.degrees(math.asin(np.clip(z[2], -1, 1))),
                    width=k.width, height=k.height, hfov_deg=math.degrees(2 * math.atan(k.width / (2 * k.fx))),
                    vfov_deg=math.degrees(2 * math.atan(k.height / (2 * k.fy)))).model_dump()]
                added.append(name)
        return validate(Rig, data, f"{self.bag}: rig"), added

    def camera_geometry(self, rig: Rig, name: str, stream):
        """(intrinsics, extrinsics) of a camera stream: CameraInfo, else the rig's; the rig's pose, else tf's."""
        spec = next(c for c in rig.camera if c.name == name)
        intr = stream.intrinsics or spec.intrinsics
        size = stream.files.size
        if size is not None and size != (intr.width, intr.height):
            raise InputError(str(self.bag), name, f"images are {size[0]}x{size[1]} but the intrinsics are for "
                                                  f"{intr.width}x{intr.height}")
        return intr, self.tf_poses.get(name, spec.extrinsics)


def _camera_entries(imp: _Import, rig: Rig, tmp: Path, extras: dict) -> tuple[dict, dict]:
    from sensors.formats.camera import CameraStreamWriter
    from sensors.formats.rgbd import RGBDStreamWriter
    from sensors.validation import csv_table

    rgbd, camera = {}, {}
    for name, s in imp.rgbd.items():
        intr, extr = imp.camera_geometry(rig, name, s)
        w = RGBDStreamWriter(tmp, name)
        for i, t in enumerate(s.files.finish()):
            w.add(i, t, intr, extr)
        rgbd[name] = {**w.finish(), **extras.get("rgbd", {}).get(name, {})}
    for name, s in imp.camera.items():
        intr, extr = imp.camera_geometry(rig, name, s)
        w = CameraStreamWriter(tmp, name)
        times = s.files.finish()
        for i, t in enumerate(times):
            w.add(i, t, intr, extr)
        entry = w.finish()
        if s.detections is not None:
            dets, dw = csv_table(("frame", "t", "x0", "y0", "x1", "y1", "score", "label"))
            for i, (t, ns) in enumerate(zip(times, s.files.stamps)):
                for box, score, label in s.detections.get(ns, ()):
                    dw.writerow([i, repr(t), *(repr(v) for v in box), repr(score), label])
            rel = Path("camera") / name / "detections.csv"
            (tmp / rel).write_text(dets.getvalue(), encoding="utf-8")
            entry["detections"] = str(rel)
        camera[name] = {**entry, **extras.get("camera", {}).get(name, {})}
    return rgbd, camera


def _write(imp: _Import, tmp: Path, meta: dict | None, origin_ns: int) -> ImportResult:
    from sensors.formats.dataset import DatasetContents, write_dataset_files

    rig, added = imp.complete_rig()
    extras = (meta or {}).get("stream_extras") or {}
    rgbd, camera = _camera_entries(imp, rig, tmp, extras)
    radar = {n: e for n, s in imp.radar.items() if (e := s.write(tmp)) is not None}
    ir = sorted((r for s in imp.ir.values() for r in s.readings), key=lambda r: r.t)
    truth = imp.truth.read(tmp, f"{imp.bag}: topic {imp.mapping.groundtruth}") if imp.truth else []
    generator = dict((meta or {}).get("generator") or {})
    generator["rosbag"] = {"bag": imp.bag.name, "time_origin_ns": origin_ns,
                           "mapping": imp.mapping.model_dump(mode="json")}
    contents = DatasetContents(
        rig=rig, seed=int((meta or {}).get("seed") or 0), scenario_text=(meta or {}).get("scenario_text") or "",
        scenario=(meta or {}).get("scenario") or {}, ir=ir, truth=truth, created_utc=(meta or {}).get("created_utc"),
        rgbd_streams=rgbd, camera_streams=camera, generator=generator)
    write_dataset_files(tmp, contents)
    if radar:
        # radar profiles were streamed to disk; the manifest lists them like write_dataset_files would
        mpath = tmp / "manifest.json"
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
        manifest["streams"]["radar"] = {n: {**e, **extras.get("radar", {}).get(n, {})} for n, e in radar.items()}
        manifest["counts"]["radar"] = {n: e["count"] for n, e in radar.items()}
        mpath.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    counts = {"ir": len(ir), "groundtruth": len(truth)}
    for kind, entries in (("rgbd", rgbd), ("camera", camera), ("radar", radar)):
        counts.update({f"{kind}.{n}": e["count"] for n, e in entries.items()})
    dropped = {**{f"ir.{n}": s.dropped for n, s in imp.ir.items() if s.dropped},
               **{f"rgbd.{n}": s.leftover() for n, s in imp.rgbd.items() if s.leftover()}}
    return ImportResult(Path(), counts, dropped, added)


def import_rosbag(bag: str | Path, out: str | Path, *, rig_path: str | Path | None = None,
                  mapping: Mapping | None = None, time_origin: str | None = None, overwrite: bool = False,
                  progress: bool = False) -> ImportResult:
    """Import ``bag`` into the dataset directory ``out``.

    ``mapping`` (topics -> sensors) may be left out for a bag ``depthfusion export rosbag`` wrote (it carries
    its own); ``rig_path`` is the rig TOML (it may describe only some of the mapped sensors; default: the rig
    the bag carries, else an empty one); ``time_origin`` overrides the mapping's. Bad input is an
    :class:`InputError`; ``out`` then stays as it was.
    """
    from sensors.validation import read_toml

    bag, out = Path(bag), Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(str(out))
    reader = open_bag(bag)
    try:
        meta = _embedded(reader, bag)
        if mapping is None or mapping.is_empty():
            if meta is None:
                raise InputError(str(bag), None, "no topic mapping: give --mapping FILE or --ir/--camera/--rgbd/--radar "
                                                 "(the bag was not written by depthfusion, so it carries none)")
            mapping = validate(Mapping, meta.get("mapping", {}), f"{bag}: topic {tp.DATASET_TOPIC}: mapping")
        if time_origin is not None:
            mapping = validate(Mapping, {**mapping.model_dump(), "time_origin": time_origin}, "--time-origin")
        if rig_path is not None:
            rig = validate(Rig, read_toml(rig_path), str(rig_path))
        elif meta is not None and meta.get("rig"):
            rig = validate(Rig, meta["rig"], f"{bag}: topic {tp.DATASET_TOPIC}: rig")
        else:
            rig = Rig(name=bag.stem)
        origin = 0
        if mapping.time_origin == "bag_start" and reader.message_count:
            origin = (reader.start_time // cv.NS_PER_S) * cv.NS_PER_S
        with atomic_dir(out, overwrite=overwrite) as tmp:
            imp = _Import(reader, bag, mapping, rig, tmp, origin)
            imp.place_sensors()
            imp.run(progress)
            result = _write(imp, tmp, meta, origin)
    finally:
        reader.close()
    result.out = out
    return result
