"""``depthfusion track PATH``: run a tracker on an RGB-D sequence (Princeton layout) or on a dataset with an
IR array and a colour camera (section 2.5).

The tracker names, their construction, the seed default and the scoring are the experiments' --
``xz-occlusion`` (:mod:`scenarios.experiments.xz_occlusion`) for Princeton sequences and ``ir-camera-fusion``
(:mod:`scenarios.experiments.ir_camera_fusion`) for IR + camera datasets.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from scenarios.cli.common import add_json, add_seed
from sensors.validation import dumps_strict

ORDER = 45


def _floats(text: str, n: int, flag: str):
    from sensors.errors import InputError

    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(flag, None, f"expected {n} comma-separated numbers, got {text!r}") from None
    if len(vals) != n:
        raise InputError(flag, None, f"expected {n} comma-separated numbers, got {text!r}")
    return vals


def register(sub) -> None:
    from scenarios.experiments import ir_camera_fusion as icf
    from scenarios.experiments.ir_camera_fusion.track import ALIASES
    from scenarios.experiments.xz_occlusion import TRACKERS, Config

    rgbd, fusion = list(TRACKERS), [*ALIASES, *(t for t in icf.TRACKERS if t not in TRACKERS)]
    p = sub.add_parser(
        "track",
        help="run a tracker on an RGB-D sequence (Princeton layout, section 3) or an IR + camera dataset (section 2.5)",
        description=(
            "PATH is either a Princeton RGB-D Tracking Benchmark sequence (rgb/, depth/, frames.json, init.txt; a "
            "real one, or ours from 'depthfusion export ptb'), tracked from init.txt with the section 3 trackers "
            f"({', '.join(rgbd)}) and scored as in 'depthfusion experiment xz-occlusion'; or a dataset with an "
            "IR array and a colour camera (ir.csv, camera/<name>/, the rig in manifest.json -- e.g. from "
            "'depthfusion generate scenarios/ir_camera/FILE.toml', or your own recording), tracked with the "
            f"section 2.5 trackers ({', '.join(fusion)}; ir_camera is the fused IR-guided camera tracker) from "
            "--init-box and --init-point (or the dataset's ground truth) and scored as in 'depthfusion experiment "
            "ir-camera-fusion'. Prints one box per frame (x0 y0 x1 y1 px) with its status."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("path", type=Path, metavar="PATH", help="Princeton sequence directory or dataset directory")
    p.add_argument("--tracker", choices=rgbd + [t for t in fusion if t not in rgbd], default=None,
                   help=f"which tracker (default: {TRACKERS[0]} on a Princeton sequence, ir_camera on a dataset)")
    add_seed(p, Config.model_fields["seed"].default, "seed of the tracker's particle filters")
    p.add_argument("--max-frames", type=int, default=None, metavar="N", help="track only the first N frames")
    p.add_argument("--init-box", default=None, metavar="X0,Y0,X1,Y1",
                   help="IR + camera datasets: the target's box in the first frame (px; default: its ground truth)")
    p.add_argument("--init-point", default=None, metavar="X,Y",
                   help="IR + camera datasets: the target's position in the rig frame at the first frame (m, right "
                        "and forward; default: its ground truth)")
    p.add_argument("--camera", default=None, help="IR + camera datasets: the camera stream (default: the first)")
    add_json(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    from sensors.errors import InputError

    if args.max_frames is not None and args.max_frames < 2:
        raise InputError("--max-frames", None, f"expected at least 2 frames, got {args.max_frames}")
    if (args.path / "manifest.json").is_file():
        return _run_dataset(args)
    from scenarios.experiments.xz_occlusion import TRACKERS, track_ptb

    tracker = args.tracker or TRACKERS[0]
    if tracker not in TRACKERS:
        raise InputError("--tracker", None, f"{tracker!r} runs on IR + camera datasets; for a Princeton sequence "
                                            f"use one of {', '.join(TRACKERS)}")
    res = track_ptb(args.path, tracker, args.seed, args.max_frames)
    if args.json:
        print(dumps_strict(res, indent=2))
        return 0
    for k, (box, status) in enumerate(zip(res["boxes"], res["status"]), start=1):
        shown = " ".join(f"{v:.1f}" for v in box) if box is not None else "-"
        print(f"{k:6d}  {status:9s} {shown}")
    if "success" in res:
        print(f"{res['frames']} frames: success {res['success']:.3f}, AUC {res['auc']:.3f}, "
              f"precision@20px {res['precision']:.3f}")
    return 0


def _run_dataset(args) -> int:
    from scenarios.experiments import ir_camera_fusion as icf
    from scenarios.experiments.ir_camera_fusion.track import ALIASES, track_dataset
    from sensors.errors import InputError

    tracker = args.tracker or "ir_camera"
    if tracker not in ALIASES and tracker not in icf.TRACKERS:
        raise InputError("--tracker", None, f"{tracker!r} runs on Princeton RGB-D sequences; for an IR + camera "
                                            f"dataset use one of {', '.join([*ALIASES, *icf.TRACKERS])}")
    box = _floats(args.init_box, 4, "--init-box") if args.init_box else None
    point = _floats(args.init_point, 2, "--init-point") if args.init_point else None
    res = track_dataset(args.path, tracker, args.seed, init_box=box, init_point=point, camera=args.camera,
                        max_frames=args.max_frames)
    for w in res.get("warnings", []):
        print(f"depthfusion: warning: {w}", file=sys.stderr)
    if args.json:
        print(dumps_strict(res, indent=2))
        return 0
    k0 = res["start_frame"]
    for i, (box, status, mode) in enumerate(zip(res["boxes"], res["status"], res["modes"])):
        shown = " ".join(f"{v:.1f}" for v in box) if box is not None else "-"
        print(f"{k0 + 1 + i:6d}  {status:9s} {mode or '':9s} {shown}")
    vis = res["init_visible_fraction"]
    print(f"started on frame {k0} with box {' '.join(f'{v:.1f}' for v in res['init_box'])} px"
          + (f" (target {vis:.0%} visible)" if vis is not None else ""))
    s = res.get("score")
    if s:
        print(f"{res['frames']} frames: mean track error {s['mean_track_error_px']} px (Eq. 20, 3 Hz), success "
              f"{s['success']}, precision@20px {s['precision_20px']}, failures {len(s['failures'])}, restarts "
              f"{len(s['restarts'])}")
    return 0
