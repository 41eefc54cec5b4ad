"""The experiment's association and scoring on a dataset (a recorded log or ``depthfusion generate`` of a
``scenarios/highway/`` file): what ``depthfusion associate`` runs.

:func:`associate_dataset` pairs each colour-camera frame with the radar scan nearest in time, associates the
scan's returns with the frame's detections by one of ``METHODS`` -- the ground-plane extension with the
reference run's selected parameters (``GP_REFERENCE``), since a dataset brings no calibration scenes -- and
gives each detection its range (m) and 3-D position (rig frame, m). With ground truth in the dataset
(image boxes and true radar ranges) every detection is scored as in the experiment
(:mod:`algorithms.metrics.association`: the same ownership tolerance and box matching).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from algorithms.association.hungarian import associate_hungarian
from algorithms.association.positions import positions_3d
from algorithms.association.rank_constrained import associate_rank_constrained
from algorithms.association.rcs_prior import RcsPrior
from algorithms.detection.hog import HOGVehicleDetector, square_box
from algorithms.metrics.association import match_detections, return_owners
from scenarios.experiments.radar_vision.config import AVERAGE_CAR_REAR_M2, EXTENSION, GP_REFERENCE, METHODS
from scenarios.experiments.radar_vision.scoring import extension_kwargs, ground_plane_depths
from sensors.errors import InputError
from sensors.formats.dataset import Dataset
from sensors.records import CameraFrame, Detection
from sensors.validation import check_regular_file


def load_rcs_prior(path: Path) -> RcsPrior:
    """The amplitude cue's learned prior from an experiment JSON (``extension.rcs_prior``) or that object alone."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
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


def load_hog_detector(path: Path) -> HOGVehicleDetector:
    """A HOG vehicle detector model (npz), e.g. the shipped ``config.HOG_MODEL``."""
    return HOGVehicleDetector.load(check_regular_file(path, "HOG model file"))


def associate_boxes(method: str, ranges: np.ndarray, amplitudes: np.ndarray, boxes: np.ndarray, frame: CameraFrame,
                    radar_position_m, size_const: float, rcs_prior: RcsPrior | None = None,
                    amp_weight: float = GP_REFERENCE["amp_weight"]):
    """One frame's association by ``method``: ``ranges`` (m) and ``amplitudes`` of the returns, ``boxes`` (n, 4)
    px, the frame's camera (intrinsics, extrinsics camera optical -> rig), the radar's position (m, rig),
    ``size_const`` px^2 m^2; the extension takes ``GP_REFERENCE``, with the amplitude cue (``amp_weight``)
    only when an ``rcs_prior`` is given."""
    if method == "rank_constrained":
        return associate_rank_constrained(ranges, boxes, size_const)
    if method == "hungarian":
        return associate_hungarian(ranges, boxes, size_const)
    par = {**GP_REFERENCE, "amp_weight": amp_weight if rcs_prior is not None else 0.0}
    depth = ground_plane_depths(boxes, size_const, frame.intrinsics, frame.extrinsics, radar_position_m, par["cue"])
    return associate_rank_constrained(ranges, boxes, None, **extension_kwargs(
        par, depth, boxes, (ranges, amplitudes), frame.intrinsics, frame.extrinsics, rcs_prior))


def truth_targets(boxes: np.ndarray, truths, ranges: np.ndarray, *, square_windows: bool = False):
    """``(ids, want)``: each detection's vehicle (``None``: a false detection) and the index of the return it
    should get -- its vehicle's own, -1 when its vehicle gave none, -2 for a false detection. ``boxes`` are
    matched to the true image boxes (to square truth boxes when they are a sliding window's squares)."""
    ids = match_detections(boxes, truths, truth_box=square_box if square_windows else None)
    returning = [g for g in truths if g.radar is not None and g.radar.returns and g.radar.range_m is not None]
    owners = return_owners(ranges, np.array([g.radar.range_m for g in returning]), [g.object_id for g in returning])
    owner_of = {o: k for k, o in enumerate(owners) if o is not None}
    return ids, [(-2 if i is None else owner_of.get(i, -1)) for i in ids]


def _check_options(method: str, size_const, amp_weight: float, rcs_prior) -> None:
    if method not in METHODS:
        raise InputError("--method", None, f"expected one of {', '.join(METHODS)}, got {method!r}")
    if size_const is not None and not (math.isfinite(size_const) and size_const > 0):
        raise InputError("--size-const", None, f"expected a number > 0 (px^2 m^2), got {size_const}")
    if not (math.isfinite(amp_weight) and amp_weight >= 0):
        raise InputError("--amp-weight", None, f"expected a number >= 0, got {amp_weight}")
    if rcs_prior is not None and method != EXTENSION:
        raise InputError("--rcs-prior", None, f"the amplitude cue is used by --method {EXTENSION} only")


def _streams(ds: Dataset, path: Path, camera: str | None, radar: str | None):
    """``(camera stream name, radar spec, radar scans)`` of the dataset."""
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
    return cam_name, radar_spec, scans


def _detect(f: CameraFrame, detector: HOGVehicleDetector | None):
    """The frame with its detections (``detector``'s refined boxes when given) and the boxes truth is matched by."""
    if detector is None:
        return f, None
    win = np.array([d.box_xyxy for d in detector.detect(f.image)], dtype=float).reshape(-1, 4)
    f = dataclasses.replace(f, detections=tuple(Detection(tuple(float(v) for v in b), 1.0, "vehicle")
                                                for b in detector.refine(f.image, win)))
    return f, win


def associate_dataset(path: Path, method: str = "rank_constrained", *, size_const: float | None = None,
                      rcs_prior: RcsPrior | None = None, amp_weight: float = GP_REFERENCE["amp_weight"],
                      camera: str | None = None, radar: str | None = None,
                      detector: HOGVehicleDetector | None = None) -> dict:
    """Associate every camera frame of the dataset at ``path``; returns ``{"frames": [...], "summary": {...}}``.

    ``method``: one of ``METHODS``; ``size_const`` (px^2 m^2) defaults to ``fx * fy * AVERAGE_CAR_REAR_M2``;
    ``rcs_prior`` / ``amp_weight``: the extension's amplitude cue; ``detector``: a fitted
    ``HOGVehicleDetector`` run on each image (its boxes refined by its box regression, matched to the truth
    by its windows) instead of the stream's detections.
    """
    _check_options(method, size_const, amp_weight, rcs_prior)
    path = Path(path)
    ds = Dataset(path)
    cam_name, radar_spec, scans = _streams(ds, path, camera, radar)
    scan_t = np.array([s.t for s in scans])
    truth_by_t: dict[float, list] = {}
    for g in ds.ground_truth():
        truth_by_t.setdefault(g.t, []).append(g)
    radar_pos = np.asarray(radar_spec.position_m, dtype=float)
    frames = []
    for f in ds.camera_frames(cam_name):
        f, windows = _detect(f, detector)
        if f.detections is None:
            raise InputError(str(path / "manifest.json"), f"streams.camera.{cam_name}",
                             "the camera stream has no detections (detections.csv): run a detector first, "
                             "or pass --hog")
        scan = scans[int(np.argmin(np.abs(scan_t - f.t)))]
        boxes = np.array([d.box_xyxy for d in f.detections], dtype=float).reshape(-1, 4)
        ranges = np.array([d.range_m for d in scan.detections], dtype=float)
        amps = np.array([d.amplitude for d in scan.detections], dtype=float)
        const = size_const if size_const is not None else f.intrinsics.fx * f.intrinsics.fy * AVERAGE_CAR_REAR_M2
        a = associate_boxes(method, ranges, amps, boxes, f, radar_pos, const, rcs_prior, amp_weight)
        frames.append(_frame_rows(f, scan, boxes, windows, ranges, a, radar_pos, truth_by_t.get(f.t, [])))
    scored = [r for x in frames for r in x["detections"] if "correct" in r]
    summary = {"dataset": str(path), "method": method, "frames": len(frames),
               "detections": sum(len(x["detections"]) for x in frames),
               "assigned": sum(r["range_m"] is not None for x in frames for r in x["detections"]),
               "scored_vehicles": len(scored),
               "accuracy": (sum(r["correct"] for r in scored) / len(scored)) if scored else None}
    return {"frames": frames, "summary": summary}


def _frame_rows(f: CameraFrame, scan, boxes, windows, ranges, a, radar_pos, truths) -> dict:
    """One frame's output: per detection its range (m), 3-D position (rig, m) and, with truth, its score."""
    d2r = np.asarray(a.detection_to_return, dtype=int).reshape(-1)
    sel = np.flatnonzero(d2r >= 0)
    pos = np.full((len(boxes), 3), np.nan)
    if sel.size:
        pos[sel] = positions_3d(boxes[sel], ranges[d2r[sel]], f.intrinsics, f.extrinsics, radar_position_m=radar_pos)
    if truths:
        ids, want = truth_targets(boxes if windows is None else windows, truths, ranges,
                                  square_windows=windows is not None)
    else:
        ids, want = [None] * len(boxes), [-2] * len(boxes)
    dets = []
    for i, d in enumerate(f.detections):
        row = {"index": i, "label": d.label, "box_xyxy": [float(x) for x in d.box_xyxy],
               "range_m": float(ranges[d2r[i]]) if d2r[i] >= 0 else None,
               "position_rig_m": pos[i].tolist() if d2r[i] >= 0 else None}
        if truths and want[i] != -2:
            row["vehicle"] = ids[i]
            row["correct"] = bool(d2r[i] == want[i])
        dets.append(row)
    return {"t": f.t, "radar_scan_t": scan.t, "returns": len(ranges), "detections": dets}
