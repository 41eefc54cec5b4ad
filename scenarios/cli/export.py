"""``depthfusion export ptb DATASET --out DIR``: a dataset as a Princeton RGB-D Tracking Benchmark sequence."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

ORDER = 60


def register(sub) -> None:
    p = sub.add_parser(
        "export",
        help="export a dataset to another tool's format (ptb: Princeton RGB-D Tracking Benchmark)",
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
    ptb.add_argument("--out", type=Path, required=True, metavar="DIR", help="sequence directory to create (its name names the ground-truth file)")
    ptb.add_argument("--camera", default=None, help="RGB-D stream to export (default: the first)")
    ptb.add_argument("--target", default="target", help="object id of the target (default: target)")
    ptb.add_argument("--overwrite", action="store_true", help="replace DIR if it exists (only once the new one is complete)")
    ptb.set_defaults(func=_run_ptb)


def target_boxes(truth, times, target: str, camera: str, where: str) -> list:
    """One visible box (``None`` when fully occluded or out of view) per frame time ``times`` (s)."""
    from sensors.errors import InputError

    by_t = {}
    for g in truth:
        if g.object_id == target and (g.image is None or (g.image.camera or camera) == camera):
            by_t[round(g.t, 6)] = g
    if not by_t:
        raise InputError(where, "groundtruth.csv", f"no ground truth for target {target!r} seen by camera {camera!r}")
    boxes = []
    for t in times:
        g = by_t.get(round(t, 6))
        if g is None:
            raise InputError(where, "groundtruth.csv", f"no ground truth for {target!r} at the frame time t={t}")
        boxes.append(None if g.image is None or _fully_occluded(g.image) else g.image.visible_box_xyxy)
    return boxes


def _fully_occluded(image) -> bool:
    """PTB marks a frame NaN when the target cannot be seen: out of view, nothing visible, or
    ``occlusion == "full"`` (visible fraction below ``sim.indoor.kinect.FULL_OCCLUSION_BELOW``)."""
    if image.visible_box_xyxy is None:
        return True
    if image.occlusion is not None:
        return image.occlusion in ("full", "out_of_view")
    vf = image.visible_fraction
    return vf is not None and not math.isnan(float(vf)) and float(vf) <= 0.0


def _run_ptb(args) -> int:
    from sensors.formats.dataset import Dataset
    from sensors.formats.ptb import write_ptb

    ds = Dataset(args.dataset)
    camera = args.camera or (ds.rgbd_sensors() or [None])[0]
    # frame times from the index (cheap); the images are streamed one at a time by write_ptb
    times = [t for _, t, _, _ in ds.rgbd_index(camera)]
    boxes = target_boxes(ds.ground_truth(), times, args.target, camera, str(args.dataset))
    init = boxes[0]
    if init is None:
        from sensors.errors import InputError

        raise InputError(str(args.dataset), args.target, "the target is not visible in the first frame, so PTB's init.txt cannot be written")
    write_ptb(args.out, ds.rgbd_frames(camera), boxes, init, overwrite=args.overwrite)
    n_nan = sum(b is None for b in boxes)
    print(f"wrote {args.out} ({len(boxes)} frames, {n_nan} without a visible target)")
    return 0
