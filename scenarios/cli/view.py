"""``depthfusion view DATASET [--out FILE.mp4] [--tracks RESULT.json]``: an annotated video and contact sheet."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from scenarios.cli.common import add_json, add_quiet

ORDER = 14
LIGHT = True
"""Imports nothing heavy at registration (the CLI may register this command alone)."""


def register(sub) -> None:
    p = sub.add_parser(
        "view",
        help="draw a dataset as an annotated video (mp4) and a contact sheet (PNG)",
        description=(
            "Write an mp4 video (OpenCV, mp4v codec) and a contact-sheet PNG of DATASET: the colour frames with "
            "every object's ground-truth box (thin: whole silhouette; thick green: its visible part) and id and "
            "visible share, the dataset's detections (cyan), the depth frame colour-mapped beside the colour one "
            "(RGB-D datasets), every IR sensor's range as a live plot (datasets with IR), the radar's range "
            "profile with its CFAR returns and the true ranges under the camera (highway datasets). With "
            "--tracks, the boxes of a tracker (the JSON of 'depthfusion track --json', or of an experiment with "
            "per-frame boxes) are drawn too."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dataset", type=Path, metavar="DATASET", help="a dataset directory (depthfusion generate)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.mp4",
                   help="the video to write (default: <dataset directory name>-view.mp4 in the current directory)")
    p.add_argument("--sheet", type=Path, default=None, metavar="PNG",
                   help="the contact sheet to write (default: the video's name with .png)")
    p.add_argument("--tracks", type=Path, default=None, metavar="RESULT.json",
                   help="draw a tracker's boxes from this JSON (track --json, or an experiment's output)")
    p.add_argument("--camera", default=None, help="the image stream to draw (default: the first RGB-D, else colour one)")
    p.add_argument("--every", type=int, default=1, metavar="N", help="draw every N-th frame (default: 1)")
    p.add_argument("--max-frames", type=int, default=None, metavar="N", help="draw at most N frames")
    add_json(p, "print what was written as JSON")
    add_quiet(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    from scenarios.authoring.view import view

    res = view(args.dataset, args.out, sheet=args.sheet, tracks=args.tracks, max_frames=args.max_frames,
               every=args.every, camera=args.camera, progress=not args.quiet)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"wrote {res['video']} ({res['frames']} frames at {res['fps']:g} fps) and {res['sheet']}")
    return 0
