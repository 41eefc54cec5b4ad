"""``depthfusion track PATH``: run and score a tracker on an RGB-D dataset directory or a Princeton sequence
(section 3), or on a dataset with an IR array and a colour camera (section 2.5).

The tracker names, their construction, the seed default and the scoring are the experiments' --
``xz-occlusion`` (:mod:`scenarios.experiments.xz_occlusion.track`) for RGB-D datasets and Princeton sequences,
``ir-camera-fusion`` (:mod:`scenarios.experiments.ir_camera_fusion.track`) for IR + camera datasets.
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


DESCRIPTION = """\
PATH is one of
  * an RGB-D dataset directory (manifest.json + rgbd/<camera>/, e.g. from 'depthfusion generate
    scenarios/xz/FILE.toml' or your own recording), read directly, tracked with the section 3 trackers
    ({rgbd});
  * a Princeton RGB-D Tracking Benchmark sequence (rgb/, depth/, frames.json, init.txt; a real one or ours
    from 'depthfusion export ptb'), with the same trackers;
  * a dataset with an IR array and a colour camera (ir.csv, camera/<name>/, the rig in manifest.json),
    tracked with the section 2.5 trackers ({fusion}; ir_camera is the fused
    IR-guided camera tracker).

Start (where truth enters): the first box is the target's ground-truth box on the start frame -- the box a
user would draw -- unless --init-box gives it. On an RGB-D dataset tracking starts on the first frame where
the target is at least 50 % visible (a target that walks in later starts there; the xz-occlusion experiment
waits for 95 %), on a Princeton sequence on frame 0 with init.txt, on an IR + camera dataset on the first
frame it is >= 95 % visible (as ir-camera-fusion); --init-frame N starts on frame N instead.

Scoring (the one function the xz-occlusion experiment uses, on every frame after the start): success
(overlap > 0.5), AUC, precision@20px, hidden frames answered correctly (Princeton rule: a target under 10 %
visible, or with a NaN box, must get no box), switches to an occluder, RMSE in px and in x-z (m). A
dataset's frames are scored against the target's full or visible box, whichever the tracker's overlaps
more; a Princeton sequence's against its box (the visible part). Prints one box per frame (x0 y0 x1 y1 px)
with its status, then the start and the metrics; --json for machines.
"""


def register(sub) -> None:
    from scenarios.experiments import ir_camera_fusion as icf
    from scenarios.experiments.ir_camera_fusion.track import ALIASES
    from scenarios.experiments.xz_occlusion import TRACKERS, Config
    from scenarios.experiments.xz_occlusion.config import TARGET_ID

    rgbd, fusion = list(TRACKERS), [*ALIASES, *(t for t in icf.TRACKERS if t not in TRACKERS)]
    p = sub.add_parser(
        "track",
        help="run and score a tracker on an RGB-D dataset, a Princeton RGB-D sequence or an IR + camera dataset",
        description=DESCRIPTION.format(rgbd=", ".join(rgbd), fusion=", ".join(fusion)),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("path", type=Path, metavar="PATH", help="dataset directory or Princeton sequence directory")
    p.add_argument("--tracker", choices=rgbd + [t for t in fusion if t not in rgbd], default=None,
                   help=f"which tracker (default: {TRACKERS[0]} on RGB-D data, ir_camera on an IR + camera dataset)")
    add_seed(p, Config.model_fields["seed"].default, "seed of the tracker's particle filters")
    p.add_argument("--max-frames", type=int, default=None, metavar="N", help="use only the first N frames")
    p.add_argument("--init-frame", type=int, default=None, metavar="N",
                   help="start on frame N (0-based; default: the first frame with the target >= 50 %% visible on "
                        "an RGB-D dataset, frame 0 on a Princeton sequence, the first >= 95 %% visible on an IR + "
                        "camera dataset as in ir-camera-fusion)")
    p.add_argument("--target", default=TARGET_ID, metavar="ID",
                   help=f"RGB-D datasets: the object id of the target in groundtruth.csv (default: {TARGET_ID})")
    p.add_argument("--init-box", default=None, metavar="X0,Y0,X1,Y1",
                   help="the target's box on the start frame (px; default: its ground truth)")
    p.add_argument("--init-point", default=None, metavar="X,Y",
                   help="IR + camera datasets: the target's position in the rig frame at the first frame (m, right "
                        "and forward; default: its ground truth)")
    p.add_argument("--camera", default=None, help="datasets: the camera stream (default: the first)")
    add_json(p)
    p.set_defaults(func=_run)


def _kind(path: Path, tracker: str | None) -> str:
    """``"rgbd"``, ``"ptb"`` or ``"ir_camera"``: what PATH is and which trackers run on it."""
    from scenarios.experiments.xz_occlusion import TRACKERS
    from sensors.errors import InputError

    if not path.is_dir():
        raise InputError(str(path), None, "not a dataset or Princeton sequence directory (it does not exist)")
    if (path / "manifest.json").is_file():
        from sensors.formats.dataset import Dataset

        ds = Dataset(path)
        has_rgbd, has_cam = bool(ds.rgbd_sensors()), bool(ds.camera_sensors())
        if tracker is None:
            return "rgbd" if has_rgbd else "ir_camera"
        if tracker in TRACKERS:
            if not has_rgbd:
                raise InputError(str(path), "--tracker", f"{tracker!r} runs on RGB-D data, and this dataset has no "
                                                         "RGB-D stream; use ir_camera, camera_only, ir_only")
            return "rgbd"
        if not has_cam:
            raise InputError(str(path), "--tracker", f"{tracker!r} runs on IR + camera datasets, and this one has no "
                                                     f"colour-camera stream; use one of {', '.join(TRACKERS)}")
        return "ir_camera"
    if (path / "init.txt").is_file() or (path / "rgb").is_dir():
        return "ptb"
    raise InputError(str(path), None, "not a dataset (no manifest.json) nor a Princeton sequence (no init.txt)")


def _run(args) -> int:
    from scenarios.experiments.xz_occlusion import TRACKERS
    from sensors.errors import InputError

    if args.max_frames is not None and args.max_frames < 2:
        raise InputError("--max-frames", None, f"expected at least 2 frames, got {args.max_frames}")
    if args.init_frame is not None and args.init_frame < 0:
        raise InputError("--init-frame", None, f"expected a frame number >= 0, got {args.init_frame}")
    kind = _kind(args.path, args.tracker)
    if kind == "ir_camera":
        return _run_dataset(args)
    tracker = args.tracker or TRACKERS[0]
    if tracker not in TRACKERS:
        raise InputError("--tracker", None, f"{tracker!r} runs on IR + camera datasets; for RGB-D data use one of "
                                            f"{', '.join(TRACKERS)}")
    if args.init_point:
        raise InputError("--init-point", None, "only the section 2.5 trackers of an IR + camera dataset take a "
                                               "rig-frame start point")
    if kind == "rgbd":
        from scenarios.experiments.xz_occlusion.track import track_rgbd_dataset

        box = _floats(args.init_box, 4, "--init-box") if args.init_box else None
        res = track_rgbd_dataset(args.path, tracker, args.seed, target=args.target, camera=args.camera,
                                 init_frame=args.init_frame, init_box=box, max_frames=args.max_frames)
    else:
        from scenarios.experiments.xz_occlusion.track import track_ptb

        if args.init_box:
            raise InputError("--init-box", None, "a Princeton sequence starts from init.txt or, with --init-frame, "
                                                 "its ground truth")
        res = track_ptb(args.path, tracker, args.seed, args.max_frames, args.init_frame)
    if args.json:
        print(dumps_strict(res, indent=2))
        return 0
    _print_rgbd(res)
    return 0


def _fmt(v, spec: str, unit: str = "") -> str:
    return "n/a" if v is None or v != v else f"{v:{spec}}{unit}"


def _print_rgbd(res: dict) -> None:
    """One line per frame, then where it started and the metrics (human-readable)."""
    k0 = res["init_frame"]
    for i, (box, status) in enumerate(zip(res["boxes"], res["status"])):
        shown = " ".join(f"{v:.1f}" for v in box) if box is not None else "-"
        print(f"{k0 + 1 + i:6d}  {status:9s} {shown}")
    vis = res["init_visible_fraction"]
    print(f"started on frame {k0} with box {' '.join(f'{v:.1f}' for v in res['init_box'])} px from "
          f"{res['init_box_source']}" + (f" (target {vis:.0%} visible)" if vis is not None else ""))
    if not res["scored"]:
        print(f"{res['frames']} frames tracked; no ground truth, so no score")
        return
    print(f"scored on frames {k0 + 1}..{k0 + res['frames']} ({res['frames']}) against {res['scored_against']}")
    sw = res["switches"]
    print(f"success {_fmt(res['success'], '.3f')}, AUC {_fmt(res['auc'], '.3f')}, precision@20px "
          f"{_fmt(res['precision'], '.3f')}; hidden frames answered correctly {res['hidden_frames_correct']}/"
          f"{res['hidden_frames']}; switches to an occluder "
          + ("n/a (no occluder truth)" if sw is None else f"{sw} ({res['frames_on_occluder']} frames)")
          + f"; RMSE x-z {_fmt(res['rmse_m'], '.3f', ' m')}, centre {_fmt(res['rmse_px'], '.1f', ' px')}")
def _run_dataset(args) -> int:
    from scenarios.experiments import ir_camera_fusion as icf
    from scenarios.experiments.ir_camera_fusion.track import ALIASES, track_dataset
    from sensors.errors import InputError

    tracker = args.tracker or "ir_camera"
    if tracker not in ALIASES and tracker not in icf.TRACKERS:
        raise InputError("--tracker", None, f"{tracker!r} runs on Princeton RGB-D sequences; for an IR + camera "
                                            f"dataset use one of {', '.join([*ALIASES, *icf.TRACKERS])}")
    from scenarios.experiments.ir_camera_fusion.config import TARGET_ID

    if args.target != TARGET_ID:
        raise InputError("--target", None, f"the section 2.5 trackers follow the object {TARGET_ID!r} of an IR + "
                                           f"camera dataset, got {args.target!r}")
    box = _floats(args.init_box, 4, "--init-box") if args.init_box else None
    point = _floats(args.init_point, 2, "--init-point") if args.init_point else None
    res = track_dataset(args.path, tracker, args.seed, init_box=box, init_point=point, camera=args.camera,
                        max_frames=args.max_frames, init_frame=args.init_frame)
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
        m = res["metrics"]
        print(f"as track scores RGB-D data: success {_fmt(m['success'], '.3f')}, AUC {_fmt(m['auc'], '.3f')}, "
              f"precision@20px {_fmt(m['precision'], '.3f')}; hidden frames answered correctly "
              f"{m['hidden_frames_correct']}/{m['hidden_frames']}; switches to another person {m['switches']} "
              f"({m['frames_on_occluder']} frames); RMSE x-z n/a (the trackers give no x-z)")
    return 0
