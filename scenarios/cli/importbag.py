"""``depthfusion import rosbag BAG --out DIR``: a ROS 1/ROS 2 bag into a dataset (see :mod:`scenarios.ros`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from scenarios.cli.common import add_json, add_out, add_overwrite, add_quiet

ORDER = 58


def register(sub) -> None:
    from scenarios.ros.mapping import SYNC_TOLERANCE_S

    p = sub.add_parser("import", help="import a recording from another tool's format (rosbag: a ROS 1 or ROS 2 bag)",
                       description="Import a recording from another tool's format into a dataset.")
    isub = p.add_subparsers(dest="format", metavar="FORMAT", parser_class=type(p))
    isub.required = True
    r = isub.add_parser(
        "rosbag",
        help="a ROS 1 .bag or a ROS 2 bag (sqlite3 or MCAP) into a dataset",
        description=(
            "Read BAG (a ROS 2 bag directory, a .mcap or .db3 file, or a ROS 1 .bag) once, streaming, and write the "
            "mapped topics as a dataset: sensor_msgs/Range -> IR readings; sensor_msgs/Image (rgb8, bgr8, mono8, "
            "rgba8, bgra8; depth 16UC1/mono16 in mm, 32FC1 in m) and CompressedImage -> colour and RGB-D streams "
            "(colour and depth paired by stamp); CameraInfo -> intrinsics; /tf_static (and the first /tf of each "
            "edge) -> the pose of every mapped sensor the rig file leaves out; radar profiles and detections as "
            "std_msgs/Float64MultiArray in the layout of scenarios.ros.topics. Header stamps are the dataset clock. "
            "The topic mapping is a TOML file (--mapping) or flags; a bag written by 'depthfusion export rosbag' "
            "needs neither a mapping nor a rig. The dataset appears only once complete."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("bag", type=Path, metavar="BAG", help="ROS 2 bag directory, .mcap/.db3 file or ROS 1 .bag")
    r.add_argument("--rig", type=Path, default=None, metavar="RIG.toml",
                   help="rig file (sensors it leaves out are added from tf; default: the rig the bag carries)")
    r.add_argument("--mapping", type=Path, default=None, metavar="MAP.toml",
                   help="topic mapping (TOML: [[ir]], [[camera]], [[rgbd]], [[radar]] tables; see the README)")
    r.add_argument("--ir", action="append", metavar="SENSOR=TOPIC", help="an IR sensor's Range topic (repeatable)")
    r.add_argument("--camera", action="append", metavar="SENSOR=IMAGE[,INFO]",
                   help="a colour camera's Image/CompressedImage topic and CameraInfo topic (repeatable)")
    r.add_argument("--rgbd", action="append", metavar="SENSOR=COLOR,DEPTH[,INFO]",
                   help=f"an RGB-D camera's colour, registered depth and CameraInfo topics, paired by stamp within "
                        f"{SYNC_TOLERANCE_S} s (repeatable)")
    r.add_argument("--radar", action="append", metavar="SENSOR=PROFILE[,DETECTIONS]",
                   help="a radar's profile and detection topics (std_msgs layout; repeatable)")
    r.add_argument("--rig-frame", default=None, metavar="FRAME", help="tf frame of the rig (default: base_link)")
    r.add_argument("--rig-axes", choices=("rep103", "depthfusion"), default=None,
                   help="axes of the rig frame: rep103 = x forward, y left, z up (default); depthfusion = x right, "
                        "y forward, z up")
    r.add_argument("--time-origin", choices=("bag_start", "zero"), default=None,
                   help="t = 0 at the bag's first second (default) or at stamp 0")
    r.add_argument("--list-topics", action="store_true",
                   help="print the bag's topics (type, message count) to write a mapping from, and stop")
    add_out(r, what="the dataset directory to create (required unless --list-topics)")
    add_overwrite(r)
    add_quiet(r)
    add_json(r)
    r.set_defaults(func=_run)


def _run(args) -> int:
    from scenarios.ros.importer import import_rosbag, list_topics
    from scenarios.ros.mapping import load_mapping, mapping_from_flags
    from sensors.errors import InputError

    if args.list_topics:
        rows = list_topics(args.bag)
        if args.json:
            print(json.dumps([{"topic": t, "type": k, "count": n} for t, k, n in rows], indent=2))
        for t, k, n in rows if not args.json else ():
            print(f"{t:40s} {k:40s} {n:8d}")
        return 0
    if args.out is None:
        raise InputError("--out", None, "required: the dataset directory to create")

    base = load_mapping(args.mapping) if args.mapping else None
    mapping = mapping_from_flags(base, ir=args.ir, camera=args.camera, rgbd=args.rgbd, radar=args.radar,
                                 rig_frame=args.rig_frame, rig_axes=args.rig_axes)
    res = import_rosbag(args.bag, args.out, rig_path=args.rig, mapping=mapping, time_origin=args.time_origin,
                        overwrite=args.overwrite, progress=not args.quiet)
    if args.json:
        print(json.dumps({"out": str(res.out), "counts": res.counts, "dropped": res.dropped,
                          "added_from_tf": res.added_from_tf}, indent=2))
        return 0
    shown = ", ".join(f"{k} {v}" for k, v in res.counts.items() if v)
    print(f"wrote {res.out} ({shown or 'no records'})")
    if res.added_from_tf:
        print(f"  sensors placed from tf: {', '.join(res.added_from_tf)}")
    for k, v in res.dropped.items():
        print(f"  dropped {v} message(s) of {k} ({'non-finite range' if k.startswith('ir.') else 'no colour/depth partner'})")
    return 0
