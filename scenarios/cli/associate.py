"""``depthfusion associate DATASET``: section 4.3's radar-vision association on a recorded or simulated log.

Reads a dataset with a colour-camera stream that carries detections
(``camera/<sensor>/detections.csv``) and a radar stream (``radar/<sensor>/``:
CFAR returns with amplitudes), pairs each camera frame with the radar scan
nearest in time, associates the returns with the detections and prints, per
detection, its assigned range and 3-D position (rig frame). When the dataset
has ground truth with image boxes and true radar ranges (``depthfusion
generate`` on a ``scenarios/highway/`` file writes it) the association is also
scored as in ``depthfusion experiment radar-vision``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from sensors.errors import InputError

ORDER = 35

METHODS = ("eq29", "hungarian", "ground-plane")
AVERAGE_CAR_REAR_M2 = 1.8 * 1.5
"""Width x height (m^2) of an average car's rear: the default size constant of Eq. 28 is
``fx * fy * AVERAGE_CAR_REAR_M2`` (a fronto-parallel patch of that area), which the calibration of
Figs. 27-28 in ``depthfusion experiment radar-vision`` reproduces within a few per cent."""
RETURN_TOL_M = 0.3
"""Scoring: a return within this of a vehicle's true radar range (m) is that vehicle's."""


def register(sub) -> None:
    p = sub.add_parser(
        "associate",
        help="associate radar returns with camera detections in a dataset (section 4.3) and print ranges and "
             "3-D positions",
        description=(
            "Section 4.3 on a dataset (a recorded log or one from 'depthfusion generate "
            "scenarios/highway/FILE.toml'): each colour-camera frame's detections (camera/<sensor>/detections.csv) "
            "are associated with the returns of the radar scan nearest in time (radar/<sensor>/detections.csv). "
            "Methods: eq29 -- the dissertation's Eq. 29, size-law depth v = sqrt(const / box area) under the "
            "box-bottom rank order, exactly min(n, m) pairs, solved exactly; hungarian -- the unconstrained "
            "baseline on the same costs; ground-plane -- our extension: the same exact rank-constrained DP with "
            "each box's predicted radar range from where its bottom meets a flat road (camera height and pitch "
            "from the rig), a range-normalized cost, a 5-sigma gate and, with --rcs-prior, the radar-amplitude "
            "cue. Prints one line per detection: time (s), detection index, label, box (px), assigned range (m) "
            "or '-', and the 3-D position in the rig frame (m)."),
        epilog=(
            "The size constant (px^2 m^2) of Eq. 28 defaults to fx * fy * 2.7 m^2 (an average car's rear, "
            "1.8 m x 1.5 m) from the camera intrinsics; measure it for your camera with a calibration like "
            "Figs. 27-28 and pass --size-const. The RCS prior for the amplitude cue is learned on labelled "
            "scenes: 'depthfusion experiment radar-vision --json' prints it under extension.rcs_prior (the "
            "whole JSON file, or just that object, is accepted). With ground truth the summary gives the "
            "fraction of detected vehicles assigned their own return (or left unassigned when their vehicle "
            "gave none). Bad input (missing streams, NaN values, unknown frames) is a one-line error, exit 2."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dataset", type=Path, metavar="DATASET", help="dataset directory")
    p.add_argument("--method", choices=METHODS, default="eq29", help="association method (default eq29)")
    p.add_argument("--size-const", type=float, default=None, metavar="PX2M2",
                   help="Eq. 28 size constant, px^2 m^2 (default: fx * fy * 2.7 m^2)")
    p.add_argument("--rcs-prior", type=Path, default=None, metavar="JSON",
                   help="ground-plane: learned RCS prior for the amplitude cue (experiment JSON or its "
                        "extension.rcs_prior object)")
    p.add_argument("--amp-weight", type=float, default=3.0,
                   help="ground-plane: weight of the amplitude cue with --rcs-prior (default 3)")
    p.add_argument("--hog-model", type=Path, default=None, metavar="NPZ",
                   help="detect vehicles in the camera images with this HOG + linear SVM model (e.g. "
                        "results/radar_vision_hog_detector.npz, written by the radar-vision experiment) instead of "
                        "reading the stream's detections.csv")
    p.add_argument("--camera", default=None, help="camera stream name (default: the first)")
    p.add_argument("--radar", default=None, help="radar stream name (default: the first)")
    p.add_argument("--json", action="store_true", help="print the result as JSON instead of text")
    p.set_defaults(func=_run)


def _load_prior(path: Path):
    from algorithms.association.radar_vision import RcsPrior

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(str(path), None, "RCS prior file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(path), None, f"not valid JSON: {exc}") from None
    if isinstance(data, dict) and "extension" in data:
        data = (data.get("extension") or {}).get("rcs_prior")
    if not isinstance(data, dict):
        raise InputError(str(path), "rcs_prior", "no RCS prior in the file (expected extension.rcs_prior)")
    try:
        return RcsPrior.from_dict(data)
    except InputError as exc:
        raise InputError(str(path), "rcs_prior", exc.message) from None


def _truth_owners(boxes: np.ndarray, truths, ranges: np.ndarray):
    """``(ids, want)``: the vehicle id of each detection (``None``: matches no vehicle, IoU < 0.5) and the index
    of the return it should get (its vehicle's own return; -1: its vehicle gave none; -2: not a vehicle), from
    the ground truth's image boxes and true radar ranges."""
    import scipy.optimize

    from algorithms.detection.hog import box_iou

    vis = [g for g in truths if g.image is not None and g.image.box_xyxy is not None and g.image.visible() > 0]
    ids: list[str | None] = [None] * len(boxes)
    if vis and len(boxes):
        iou = box_iou(boxes, np.array([g.image.box_xyxy for g in vis], dtype=float))
        rows, cols = scipy.optimize.linear_sum_assignment(-iou)
        for r, c in zip(rows, cols):
            if iou[r, c] >= 0.5:
                ids[r] = vis[c].object_id
    # one-to-one: each returning vehicle owns the return nearest its true radar range, within RETURN_TOL_M
    returning = [g for g in truths if g.radar is not None and g.radar.returns and g.radar.range_m is not None]
    owner = {}
    if returning and ranges.size:
        cost = np.abs(ranges[:, None] - np.array([g.radar.range_m for g in returning])[None, :])
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        owner = {returning[c].object_id: int(r) for r, c in zip(rows, cols) if cost[r, c] <= RETURN_TOL_M}
    want = [(-2 if i is None else owner.get(i, -1)) for i in ids]
    return ids, want


def associate_dataset(path: Path, method: str = "eq29", *, size_const: float | None = None, rcs_prior=None,
                      amp_weight: float = 3.0, camera: str | None = None, radar: str | None = None,
                      detector=None) -> dict:
    """Associate every camera frame of the dataset at ``path``; returns ``{"frames": [...], "summary": {...}}``.
    ``detector``: a fitted ``HOGVehicleDetector`` run on each image (its boxes refined by its box regression)
    instead of the stream's detections."""
    from algorithms.association.radar_vision import (
        associate_hungarian,
        associate_rank_constrained,
        ground_plane_sigma,
        positions_3d,
    )
    from scenarios.experiments.radar_vision import ground_plane_depths
    from sensors.formats.dataset import Dataset
    from sensors.records import Detection

    if method not in METHODS:
        raise InputError("--method", None, f"expected one of {', '.join(METHODS)}, got {method!r}")
    if size_const is not None and not (math.isfinite(size_const) and size_const > 0):
        raise InputError("--size-const", None, f"expected a number > 0 (px^2 m^2), got {size_const}")
    if not (math.isfinite(amp_weight) and amp_weight >= 0):
        raise InputError("--amp-weight", None, f"expected a number >= 0, got {amp_weight}")
    ds = Dataset(path)
    cam_name = camera or (ds.camera_sensors() or [None])[0]
    if cam_name is None:
        raise InputError(str(path / "manifest.json"), "streams.camera", "the dataset has no colour-camera stream")
    rad_name = radar or (ds.radar_sensors() or [None])[0]
    if rad_name is None:
        raise InputError(str(path / "manifest.json"), "streams.radar", "the dataset has no radar stream")
    radar_spec = next((r for r in ds.rig.radar if r.name == rad_name), None)
    if radar_spec is None:
        raise InputError(str(path / "manifest.json"), "rig.radar", f"no radar {rad_name!r} in the rig")
    scans = ds.radar_scans(rad_name)
    if not scans:
        raise InputError(str(path / "manifest.json"), f"streams.radar.{rad_name}", "the radar stream has no scans")
    scan_t = np.array([s.t for s in scans])
    truth_by_t: dict[float, list] = {}
    for g in ds.ground_truth():
        truth_by_t.setdefault(g.t, []).append(g)
    radar_pos = np.asarray(radar_spec.position_m, dtype=float)
    frames, correct, scored = [], 0, 0
    for f in ds.camera_frames(cam_name):
        if detector is not None:
            win = np.array([d.box_xyxy for d in detector.detect(f.image)], dtype=float).reshape(-1, 4)
            f = dataclasses.replace(f, detections=tuple(Detection(tuple(float(v) for v in b), 1.0, "vehicle")
                                                        for b in detector.refine(f.image, win)))
        if f.detections is None:
            raise InputError(str(path / "manifest.json"), f"streams.camera.{cam_name}",
                             "the camera stream has no detections (detections.csv): run a detector first, "
                             "or pass --hog-model")
        k = int(np.argmin(np.abs(scan_t - f.t)))
        scan = scans[k]
        boxes = np.array([d.box_xyxy for d in f.detections], dtype=float).reshape(-1, 4)
        ranges = np.array([d.range_m for d in scan.detections], dtype=float)
        amps = np.array([d.amplitude for d in scan.detections], dtype=float)
        const = size_const if size_const is not None else f.intrinsics.fx * f.intrinsics.fy * AVERAGE_CAR_REAR_M2
        if method == "eq29":
            a = associate_rank_constrained(ranges, boxes, const)
        elif method == "hungarian":
            a = associate_hungarian(ranges, boxes, const)
        else:
            # the experiment's cue: predicted radar range, size law for boxes above the horizon
            depth = ground_plane_depths(boxes, const, f.intrinsics, f.extrinsics, radar_pos, cue="range")
            kw = {"depth_m": depth, "cost": "normalized", "skip_cost": 25.0,
                  "sigma_m": ground_plane_sigma(depth, f.intrinsics, float(f.extrinsics.position_m[2]),
                                                sigma_px=0.5, sigma_0_m=0.3)}
            if rcs_prior is not None and amp_weight > 0 and len(boxes) and ranges.size:
                kw["pair_cost"] = amp_weight * rcs_prior.pair_cost(boxes, ranges, amps, f.intrinsics.fy)
            a = associate_rank_constrained(ranges, boxes, None, **kw)
        d2r = np.asarray(a.detection_to_return, dtype=int).reshape(-1)
        sel = np.flatnonzero(d2r >= 0)
        pos = np.full((len(boxes), 3), np.nan)
        if sel.size:
            pos[sel] = positions_3d(boxes[sel], ranges[d2r[sel]], f.intrinsics, f.extrinsics,
                                    radar_position_m=radar_pos)
        truths = truth_by_t.get(f.t, [])
        ids, want = _truth_owners(boxes, truths, ranges) if truths else ([None] * len(boxes), [-2] * len(boxes))
        dets = []
        for i, d in enumerate(f.detections):
            row = {"index": i, "label": d.label, "box_xyxy": [float(x) for x in d.box_xyxy],
                   "range_m": float(ranges[d2r[i]]) if d2r[i] >= 0 else None,
                   "position_rig_m": pos[i].tolist() if d2r[i] >= 0 else None}
            if truths and want[i] != -2:
                row["vehicle"] = ids[i]
                row["correct"] = bool(d2r[i] == want[i])
                scored += 1
                correct += int(row["correct"])
            dets.append(row)
        frames.append({"t": f.t, "radar_scan_t": scan.t, "returns": len(ranges), "detections": dets})
    summary = {"dataset": str(path), "method": method, "frames": len(frames),
               "detections": sum(len(x["detections"]) for x in frames),
               "assigned": sum(r["range_m"] is not None for x in frames for r in x["detections"]),
               "scored_vehicles": scored, "accuracy": (correct / scored) if scored else None}
    return {"frames": frames, "summary": summary}


def _run(args) -> int:
    prior = _load_prior(args.rcs_prior) if args.rcs_prior is not None else None
    detector = None
    if args.hog_model is not None:
        from algorithms.detection.hog import HOGVehicleDetector

        if not args.hog_model.is_file():
            raise InputError(str(args.hog_model), None, "HOG model file not found")
        detector = HOGVehicleDetector.load(args.hog_model)
    if prior is not None and args.method != "ground-plane":
        raise InputError("--rcs-prior", None, "the amplitude cue is used by --method ground-plane only")
    res = associate_dataset(args.dataset, args.method, size_const=args.size_const, rcs_prior=prior,
                            amp_weight=args.amp_weight, camera=args.camera, radar=args.radar, detector=detector)
    if args.json:
        json.dump(res, sys.stdout, indent=2)
        sys.stdout.write("\n")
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
