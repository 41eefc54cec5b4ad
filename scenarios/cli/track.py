"""``depthfusion track SEQ_DIR``: run an RGB-D tracker on a Princeton-layout sequence.

The tracker names, their construction, the seed default and the scoring are
the ``xz-occlusion`` experiment's (:mod:`scenarios.experiments.xz_occlusion`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from scenarios.cli.common import add_json, add_seed

ORDER = 45


def register(sub) -> None:
    from scenarios.experiments.xz_occlusion import TRACKERS, Config

    p = sub.add_parser(
        "track",
        help="run the section 3 x-z tracker (or a baseline) on an RGB-D sequence in the Princeton layout",
        description=(
            "Track the target of a Princeton RGB-D Tracking Benchmark sequence (rgb/, depth/, frames.json, "
            "init.txt; a real one, or ours from 'depthfusion export ptb'). Starts from init.txt and prints "
            "one box per frame (x0 y0 x1 y1 in pixels, or 'occluded'/'lost'); when the sequence has "
            "ground truth (NAME.txt), also the Princeton success rate, success AUC and precision at 20 px, "
            "scored as in 'depthfusion experiment xz-occlusion'."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("sequence", type=Path, metavar="SEQ_DIR", help="sequence directory in the Princeton layout")
    p.add_argument("--tracker", choices=TRACKERS, default=TRACKERS[0],
                   help=f"which tracker (default: {TRACKERS[0]}, the section 3 tracker)")
    add_seed(p, Config.model_fields["seed"].default, "seed of the tracker's particle filter")
    p.add_argument("--max-frames", type=int, default=None, metavar="N", help="track only the first N frames")
    add_json(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    from scenarios.experiments.xz_occlusion import track_ptb
    from sensors.errors import InputError

    if args.max_frames is not None and args.max_frames < 2:
        raise InputError("--max-frames", None, f"expected at least 2 frames, got {args.max_frames}")
    res = track_ptb(args.sequence, args.tracker, args.seed, args.max_frames)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    for k, (box, status) in enumerate(zip(res["boxes"], res["status"]), start=1):
        shown = " ".join(f"{v:.1f}" for v in box) if box is not None else "-"
        print(f"{k:6d}  {status:9s} {shown}")
    if "success" in res:
        print(f"{res['frames']} frames: success {res['success']:.3f}, AUC {res['auc']:.3f}, "
              f"precision@20px {res['precision']:.3f}")
    return 0
