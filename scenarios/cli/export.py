"""``depthfusion export ptb|rosbag DATASET --out DIR``: a dataset as a Princeton RGB-D Tracking Benchmark sequence
or as a ROS 2 bag (:mod:`scenarios.ros`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.cli.common import add_out, add_overwrite, add_quiet

ORDER = 60


def register(sub) -> None:
    from sim.indoor.rgbd import TARGET_ID

    p = sub.add_parser(
        "export",
        help="export a dataset to another tool's format (ptb: Princeton RGB-D Tracking Benchmark; rosbag: ROS 2 bag)",
        description="Export a dataset to another tool's format.",
    )
    esub = p.add_subparsers(dest="format", metavar="FORMAT", parser_class=type(p))
    esub.required = True
    ptb = esub.add_parser(
        "ptb",
        help="write one Princeton RGB-D Tracking Benchmark sequence (rgb/, depth/, frames.json, init.txt, NAME.txt)",
        description=(
            "Write the RGB-D stream of DATASET and its target's ground-truth boxes as one sequence in "
            "the layout of the Princeton RGB-D Tracking Benchmark (Song & Xiao 2013), so external RGB-D "
            "trackers run on our scenarios: rgb/r-<timestamp>-<frame>.png, depth/d-<timestamp>-<frame>.png "
            "(16-bit mm with the benchmark's 3-bit circular shift), frames.json (timestamps, frame IDs, K), "
            "init.txt (the first box) and DIR-name.txt (one x,y,w,h per frame: the target's visible box, "
            "NaN,NaN,NaN,NaN where it is fully occluded). The directory appears only once complete."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ptb.add_argument("dataset", type=Path, metavar="DATASET", help="dataset directory with an RGB-D stream")
    add_out(ptb, required=True, what="the sequence directory to create (its name names the ground-truth file)")
    ptb.add_argument("--camera", default=None, help="RGB-D stream to export (default: the first)")
    ptb.add_argument("--target", default=TARGET_ID, help=f"object id of the target (default: {TARGET_ID})")
    add_overwrite(ptb)
    ptb.set_defaults(func=_run_ptb)
    _register_rosbag(esub)


def _register_rosbag(esub) -> None:
    from scenarios.ros.export import STORAGES

    r = esub.add_parser(
        "rosbag",
        help="write a ROS 2 bag (MCAP) that RViz and Foxglove open, and 'import rosbag' reads back",
        description=(
            "Write every stream of DATASET as a ROS 2 bag directory: IR as sensor_msgs/Range (+ an exact "
            "[range_m, voltage_v] Float64MultiArray), RGB-D and colour frames as sensor_msgs/Image (rgb8, depth "
            "16UC1 mm) with CameraInfo, radar profiles/detections as Float64MultiArray (layout in "
            "scenarios.ros.topics), ground truth as visualization_msgs/MarkerArray (3-D boxes, world frame) and "
            "ImageMarker (image boxes), the rig as /tf_static. Streams record by record; the bag appears only "
            "once complete."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("dataset", type=Path, metavar="DATASET", help="dataset directory")
    add_out(r, required=True, what="the bag directory to create (metadata.yaml + OUT.mcap)")
    r.add_argument("--storage", choices=STORAGES, default=STORAGES[0],
                   help=f"bag storage (default: {STORAGES[0]}; sqlite3 for ROS 2 distributions before Iron)")
    r.add_argument("--compress", action="store_true",
                   help="zstd-compress the MCAP chunks (smaller, slower to write; ROS 2 and Foxglove read them)")
    add_overwrite(r)
    add_quiet(r)
    r.set_defaults(func=_run_rosbag)


def _run_rosbag(args) -> int:
    from scenarios.ros.export import export_rosbag

    res = export_rosbag(args.dataset, args.out, storage=args.storage, compress=args.compress, overwrite=args.overwrite,
                        progress=not args.quiet)
    print(f"wrote {args.out} ({res['messages']} messages on {res['topics']} topics, {res['storage']} storage)")
    return 0


def _run_ptb(args) -> int:
    from scenarios.datasets.rgbd import export_ptb

    n, n_nan = export_ptb(args.dataset, args.out, camera=args.camera, target=args.target, overwrite=args.overwrite)
    print(f"wrote {args.out} ({n} frames, {n_nan} without a visible target)")
    return 0
