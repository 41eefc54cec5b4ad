"""The topics, frames and std_msgs layouts of a depthfusion bag, and the markers that show ground truth.

Topics ``depthfusion export rosbag`` writes (every message's log time equals its stamp):

===================================  ==============================================  ============================
topic                                type                                            holds
===================================  ==============================================  ============================
``/tf_static``                       tf2_msgs/msg/TFMessage (latched)                world -> rig -> each sensor
``/tf``                              tf2_msgs/msg/TFMessage                          world -> rig of a moving rig
``/depthfusion/dataset``             std_msgs/msg/String (latched)                   JSON: seed, scenario, rig,
                                                                                     the topic mapping
``/ir/<s>/range``                    sensor_msgs/msg/Range (INFRARED)                range (m, float32)
``/ir/<s>/sample``                   std_msgs/msg/Float64MultiArray                  ``[range_m, voltage_v]``
``/<c>/color/image_raw``,            sensor_msgs/msg/Image rgb8 / 16UC1 (mm)          an RGB-D camera
``/<c>/depth/image_raw``,
``/<c>/color/camera_info``           sensor_msgs/msg/CameraInfo
``/<c>/image_raw``, ``/<c>/camera_info``  Image rgb8, CameraInfo                     a colour camera
``/<c>/detections``                  std_msgs/msg/String                             JSON detections of a frame
``/radar/<r>/profile``               std_msgs/msg/Float64MultiArray                  range profile (layout below)
``/radar/<r>/detections``            std_msgs/msg/Float64MultiArray                  detected returns
``/groundtruth/markers``             visualization_msgs/msg/MarkerArray              3-D boxes, world frame
``/groundtruth/<c>/boxes``           visualization_msgs/msg/ImageMarker LINE_LIST    image boxes (px)
``/depthfusion/groundtruth``         std_msgs/msg/String                             groundtruth.csv rows
===================================  ==============================================  ============================

Layouts without a standard ROS message (there is no ROS radar-profile message), all
``std_msgs/msg/Float64MultiArray`` with ``data_offset = 0``, row-major, the message's *log time* being the
scan's time (the type has no header):

* IR sample: ``dim = [("field", 2)]``, ``data = [range_m, voltage_v]`` (voltage NaN when unknown);
* radar profile: ``dim = [("row", 2), ("bin", n)]``, row 0 the bin centre ranges (m), row 1 the
  pulse-compressed magnitude (linear);
* radar detections: ``dim = [("detection", k), ("field", 2)]``, each row ``(range_m, amplitude)``, one
  message per scan (``k = 0`` allowed).

Camera detections are ``std_msgs/msg/String`` JSON ``{"boxes_xyxy": [[x0, y0, x1, y1], ...], "scores":
[...], "labels": [...]}`` (px), log time = the frame's stamp. Frames: ``world``, ``rig`` (depthfusion's
axes: x right, y forward, z up), ``<s>`` for an IR sensor or radar (beam along +x, REP 103),
``<c>_optical`` for a camera (x right, y down, z forward).
"""

from __future__ import annotations

import json
import math

import numpy as np

from scenarios.ros import convert as cv
from scenarios.ros.mapping import CameraTopic, IRTopic, Mapping, RadarTopic, RGBDTopic

TF_STATIC = "/tf_static"
TF = "/tf"
DATASET_TOPIC = "/depthfusion/dataset"
TRUTH_TOPIC = "/depthfusion/groundtruth"
TRUTH_MARKERS = "/groundtruth/markers"
WORLD_FRAME = "world"
RIG_FRAME = "rig"
BAG_FORMAT = "depthfusion-rosbag"
STANDARD_ENTRY_KEYS = {"index", "count", "width", "height", "intrinsics", "extrinsics", "depth_unit_m",
                       "detections", "range_bins", "profiles", "bins"}


def optical_frame(camera: str) -> str:
    return f"{camera}_optical"


def ir_range(sensor: str) -> str:
    return f"/ir/{sensor}/range"


def ir_sample(sensor: str) -> str:
    return f"/ir/{sensor}/sample"


def rgbd_topics(camera: str) -> tuple[str, str, str]:
    """(colour, depth, camera info) topics of an RGB-D camera."""
    return f"/{camera}/color/image_raw", f"/{camera}/depth/image_raw", f"/{camera}/color/camera_info"


def camera_topics(camera: str) -> tuple[str, str, str]:
    """(image, camera info, detections) topics of a colour camera."""
    return f"/{camera}/image_raw", f"/{camera}/camera_info", f"/{camera}/detections"


def radar_topics(radar: str) -> tuple[str, str]:
    """(profile, detections) topics of a radar."""
    return f"/radar/{radar}/profile", f"/radar/{radar}/detections"


def truth_boxes(camera: str) -> str:
    return f"/groundtruth/{camera}/boxes"


def export_mapping(ds) -> Mapping:
    """The mapping that reads back what :func:`scenarios.ros.export.export_rosbag` writes for ``ds``."""
    streams, counts = ds.manifest.get("streams", {}), ds.manifest.get("counts", {})
    have_ir = set(ds.ir_log().sensor.tolist()) if counts.get("ir", 1) else set()
    ir = [IRTopic(sensor=s.name, topic=ir_sample(s.name), frame_id=s.name) for s in ds.rig.ir_sensor
          if s.name in have_ir]
    rgbd = [RGBDTopic(sensor=c, color_topic=rgbd_topics(c)[0], depth_topic=rgbd_topics(c)[1],
                      info_topic=rgbd_topics(c)[2], sync_tolerance_s=0.0)
            for c, e in (streams.get("rgbd") or {}).items() if e.get("count")]
    camera = [CameraTopic(sensor=c, topic=camera_topics(c)[0], info_topic=camera_topics(c)[1],
                          detections_topic=camera_topics(c)[2] if e.get("detections") else None)
              for c, e in (streams.get("camera") or {}).items() if e.get("count")]
    radar = [RadarTopic(sensor=r, profile_topic=radar_topics(r)[0], detections_topic=radar_topics(r)[1], frame_id=r)
             for r, e in (streams.get("radar") or {}).items() if e.get("count")]
    return Mapping(rig_frame=RIG_FRAME, rig_axes="depthfusion", time_origin="zero", ir=tuple(ir),
                   camera=tuple(camera), rgbd=tuple(rgbd), radar=tuple(radar),
                   groundtruth=TRUTH_TOPIC if counts.get("groundtruth") else None)


def dataset_message(ds) -> dict:
    """The ``/depthfusion/dataset`` JSON: what a dataset holds beyond its records, and the topic mapping."""
    m = ds.manifest
    extras = {kind: {name: {k: v for k, v in e.items() if k not in STANDARD_ENTRY_KEYS}
                     for name, e in (m.get("streams", {}).get(kind) or {}).items()}
              for kind in ("rgbd", "camera", "radar")}
    return {"format": BAG_FORMAT, "format_version": 1, "seed": m.get("seed"), "scenario_text": m.get("scenario_text", ""),
            "scenario": m.get("scenario", {}), "rig": m.get("rig"), "created_utc": m.get("created_utc"),
            "generator": m.get("generator", {}), "stream_extras": extras,
            "mapping": export_mapping(ds).model_dump(mode="json")}


def detections_json(detections) -> str:
    return json.dumps({"boxes_xyxy": [list(map(float, d.box_xyxy)) for d in detections],
                       "scores": [float(d.score) for d in detections], "labels": [d.label for d in detections]})


# --- ground-truth markers ------------------------------------------------------------------------------
_COLORS = {"person": (0.2, 0.6, 1.0), "car": (0.2, 0.9, 0.3), "truck": (1.0, 0.6, 0.1)}


def _color(T, g, alpha: float = 0.5):
    r, gg, b = (1.0, 0.1, 0.1) if g.target else _COLORS.get(g.cls, (0.8, 0.8, 0.8))
    return T["std_msgs/msg/ColorRGBA"](r=r, g=gg, b=b, a=alpha)


def _cube(T, g, ns: int, index: int):
    """A CUBE marker of one object: its world box, else its size about its position, turned to its heading."""
    from sensors.records import Pose

    if g.bbox_min_m is not None and g.bbox_max_m is not None:
        lo, hi = np.asarray(g.bbox_min_m), np.asarray(g.bbox_max_m)
        pose, scale = Pose(tuple((lo + hi) / 2)), hi - lo
    else:
        size = np.asarray(g.size_m, dtype=float)
        heading = g.heading_rad if math.isfinite(g.heading_rad) else 0.0
        pose = Pose.from_yaw(np.asarray(g.position_m) + (0.0, 0.0, size[2] / 2), heading)
        scale = size
    v, q = cv.pose_msg_parts(T, pose)
    return T["visualization_msgs/msg/Marker"](
        header=cv.header(T, ns, WORLD_FRAME), ns=g.object_id, id=index, type=1, action=0,
        pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=v.x, y=v.y, z=v.z), orientation=q),
        scale=T["geometry_msgs/msg/Vector3"](x=max(float(scale[0]), 1e-3), y=max(float(scale[1]), 1e-3),
                                             z=max(float(scale[2]), 1e-3)),
        color=_color(T, g), lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False,
        points=[], colors=[], texture_resource="", texture=T["sensor_msgs/msg/CompressedImage"](
            header=cv.header(T, 0, ""), format="", data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text=g.cls, mesh_resource="",
        mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False)


def marker_array(T, truth, ns: int):
    """``visualization_msgs/msg/MarkerArray``: DELETEALL, then one CUBE per object of the tick."""
    import dataclasses

    clear = dataclasses.replace(_cube(T, truth[0], ns, 0), action=3, ns="")
    return T["visualization_msgs/msg/MarkerArray"](markers=[clear, *(_cube(T, g, ns, 0) for g in truth)])


def image_box_markers(T, truth, ns: int) -> dict:
    """Per camera, one ImageMarker LINE_LIST with every visible object's box (its visible part, px)."""
    per: dict[str, list] = {}
    for g in truth:
        im = g.image
        box = None if im is None else (im.visible_box_xyxy or im.box_xyxy)
        if im is None or im.camera is None or box is None:
            continue
        x0, y0, x1, y1 = box
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        segs = [p for i in range(4) for p in (corners[i], corners[(i + 1) % 4])]
        per.setdefault(im.camera, []).extend(T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
                                             for x, y in segs)
    out = {}
    for camera, points in per.items():
        col = T["std_msgs/msg/ColorRGBA"](r=1.0, g=0.1, b=0.1, a=1.0)
        out[camera] = T["visualization_msgs/msg/ImageMarker"](
            header=cv.header(T, ns, optical_frame(camera)), ns="groundtruth", id=0, type=2, action=0,
            position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0), scale=2.0, outline_color=col, filled=0,
            fill_color=col, lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), points=points,
            outline_colors=[col] * len(points))
    return out
