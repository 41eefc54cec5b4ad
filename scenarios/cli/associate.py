"""``depthfusion associate DATASET``: section 4.3's radar-vision association on a recorded or simulated log.

Parses the flags, runs :func:`scenarios.experiments.radar_vision.dataset.associate_dataset` (the experiment's
methods, parameters and scoring) and prints one line per detection, or the JSON.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from scenarios.cli.common import add_json
from scenarios.experiments.radar_vision.config import AVERAGE_CAR_REAR_M2, EXTENSION, GP_REFERENCE, HOG_MODEL, METHODS
from scenarios.experiments.radar_vision.dataset import associate_dataset, load_hog_detector, load_rcs_prior
from sensors.validation import dumps_strict

ORDER = 35


def register(sub) -> None:
    p = sub.add_parser(
        "associate",
        help="associate radar returns with camera detections in a dataset (section 4.3) and print ranges and "
             "3-D positions",
        description=(
            "Section 4.3 on a dataset (a recorded log or one from 'depthfusion generate "
            "scenarios/highway/FILE.toml'): each colour-camera frame's detections (camera/<sensor>/detections.csv) "
            "are associated with the returns of the radar scan nearest in time (radar/<sensor>/detections.csv). "
            "Methods, as in 'depthfusion experiment radar-vision': rank_constrained -- the dissertation's Eq. 29, "
            "size-law depth v = sqrt(const / box area) under the box-bottom rank order, exactly min(n, m) pairs, "
            f"solved exactly; hungarian -- the unconstrained baseline on the same costs; {EXTENSION} -- our "
            "extension: the same exact rank-constrained DP with each box's depth from where its bottom meets a "
            "flat road (camera height and pitch from the rig), with the parameters the experiment's reference run "
            "selects (here a predicted-range cue, a range-normalized cost, a "
            f"{GP_REFERENCE['skip_cost'] ** 0.5:g}-sigma gate) and, with --rcs-prior, the radar-amplitude cue. "
            "Prints one line per detection: time (s), detection index, label, box (px), assigned range (m) or "
            "'-', and the 3-D position in the rig frame (m)."),
        epilog=(
            "The size constant (px^2 m^2) of Eq. 28 defaults to fx * fy * "
            f"{AVERAGE_CAR_REAR_M2:g} m^2 (an average car's rear) from the camera intrinsics; measure it for "
            "your camera with a calibration like Figs. 27-28 and pass --size-const. The RCS prior for the "
            "amplitude cue is learned on labelled scenes: 'depthfusion experiment radar-vision --json' prints it "
            "under extension.rcs_prior (the whole JSON file, or just that object, is accepted). With ground truth "
            "the summary gives the fraction of detected vehicles assigned their own return (or left unassigned "
            "when their vehicle gave none), scored as the experiment scores. Bad input (missing streams, NaN "
            "values, unknown frames) is a one-line error, exit 2."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dataset", type=Path, metavar="DATASET", help="dataset directory")
    p.add_argument("--method", choices=METHODS, default=METHODS[0], help=f"association method (default {METHODS[0]})")
    p.add_argument("--size-const", type=float, default=None, metavar="PX2M2",
                   help=f"Eq. 28 size constant, px^2 m^2 (default: fx * fy * {AVERAGE_CAR_REAR_M2:g} m^2)")
    p.add_argument("--rcs-prior", type=Path, default=None, metavar="JSON",
                   help=f"{EXTENSION}: learned RCS prior for the amplitude cue (experiment JSON or its "
                        "extension.rcs_prior object)")
    p.add_argument("--amp-weight", type=float, default=GP_REFERENCE["amp_weight"], metavar="X",
                   help=f"{EXTENSION}: weight of the amplitude cue with --rcs-prior "
                        f"(default {GP_REFERENCE['amp_weight']:g})")
    p.add_argument("--hog", action="store_true",
                   help="detect vehicles in the camera images with the HOG + linear SVM detector instead of reading "
                        "the stream's detections.csv")
    p.add_argument("--hog-model", type=Path, default=None, metavar="NPZ",
                   help=f"the HOG detector model; implies --hog (default: the shipped scenarios/models/{HOG_MODEL.name})")
    p.add_argument("--camera", default=None, help="camera stream name (default: the first)")
    p.add_argument("--radar", default=None, help="radar stream name (default: the first)")
    add_json(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    prior = load_rcs_prior(args.rcs_prior) if args.rcs_prior is not None else None
    detector = load_hog_detector(args.hog_model or HOG_MODEL) if args.hog or args.hog_model else None
    res = associate_dataset(args.dataset, args.method, size_const=args.size_const, rcs_prior=prior,
                            amp_weight=args.amp_weight, camera=args.camera, radar=args.radar, detector=detector)
    if args.json:
        sys.stdout.write(dumps_strict(res, indent=2) + "\n")
        return 0
    print("t_s  det  label  box_x0,y0,x1,y1_px  range_m  rig_x_m,rig_y_m,rig_z_m" + ("  correct" if
          res["summary"]["scored_vehicles"] else ""))
    for fr in res["frames"]:
        for d in fr["detections"]:
            box = ",".join(f"{v:.1f}" for v in d["box_xyxy"])
            rng = f"{d['range_m']:.2f}" if d["range_m"] is not None else "-"
            pos = ",".join(f"{v:.2f}" for v in d["position_rig_m"]) if d["position_rig_m"] else "-"
            ok = "" if "correct" not in d else ("  yes" if d["correct"] else "  NO")
            print(f"{fr['t']:.3f}  {d['index']}  {d['label']}  {box}  {rng}  {pos}{ok}")
    s = res["summary"]
    line = (f"# {s['method']}: {s['frames']} frames, {s['detections']} detections, {s['assigned']} assigned a range")
    if s["accuracy"] is not None:
        line += f"; ground truth: {100 * s['accuracy']:.1f} % of {s['scored_vehicles']} detected vehicles correct"
    print(line)
    return 0
