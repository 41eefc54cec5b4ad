"""``depthfusion track DATASET --tracker ir_camera``: a section 2.5 tracker on any dataset with IR and colour.

The dataset may be one ``depthfusion generate`` wrote from ``scenarios/ir_camera/`` or a user's recording in
the same format (``ir.csv`` + ``camera/<name>/`` + the rig in ``manifest.json``). The tracker starts on the
box and point given (``init``), or, without them, on the target's ground truth in its first fully visible
frame, or on ``init_frame``; with ground truth it is scored exactly as the experiment scores it (``score``) and,
as ``depthfusion track`` scores RGB-D data, by :func:`algorithms.metrics.tracking.evaluate` (``metrics``:
success, AUC, precision, hidden frames answered correctly, switches to another person).
"""

from __future__ import annotations

import math
from pathlib import Path

from scenarios.experiments.ir_camera_fusion.config import START_VISIBLE_FRACTION
from scenarios.experiments.ir_camera_fusion.data import load_sequence
from scenarios.experiments.ir_camera_fusion.run import run_tracker
from sensors.errors import InputError

ALIASES = {"ir_camera": "fused"}
"""The command's name for the dissertation's fused tracker."""


def _check_init(box, point) -> None:
    if box is not None and (len(box) != 4 or not all(math.isfinite(v) for v in box) or box[2] <= box[0]
                            or box[3] <= box[1]):
        raise InputError("--init-box", None, f"expected x0,y0,x1,y1 with x1 > x0 and y1 > y0 (px), got {box}")
    if point is not None and (len(point) != 2 or not all(math.isfinite(v) for v in point)):
        raise InputError("--init-point", None, f"expected x,y (m, rig frame: right, forward), got {point}")


def _init_warnings(k0: int, visible: float | None, has_truth: bool) -> list[str]:
    if visible is not None and visible < START_VISIBLE_FRACTION:
        return [f"the tracker starts on frame {k0} where the target is only {visible:.0%} visible (fully visible: "
                f">= {START_VISIBLE_FRACTION:.0%}): its initial box covers part of it"]
    if visible is None and has_truth:
        return [f"no ground truth of the target at the start frame {k0}: its visibility there is unknown"]
    return []


def _start(seq, path, init_box, init_point, init_frame, has_truth) -> tuple:
    """``(frame, box px, point m)`` to start on: the given parts, the rest from the truth on ``init_frame`` (or
    on the experiment's start frame, ``seq.start()``); frame 0 when both are given without a frame."""
    n = len(seq.frames)
    if init_frame is not None and not 0 <= init_frame <= n - 2:
        raise InputError("--init-frame", None, f"expected a frame 0..{n - 2} (the sequence has {n} frames and the "
                                               f"tracker needs one after the start), got {init_frame}")
    if init_box is not None and init_point is not None:
        return (init_frame or 0, tuple(init_box), tuple(init_point))
    if not has_truth:
        raise InputError(str(path), "groundtruth.csv", "no ground truth of the target to start from: give "
                                                       "--init-box and --init-point")
    k0 = seq.start() if init_frame is None else init_frame
    box = tuple(init_box) if init_box else (seq.images[k0].box_xyxy if seq.images[k0] is not None else None)
    point = tuple(init_point) if init_point else seq.points[k0]
    if box is None or point is None:
        raise InputError(str(path), f"frame {k0}", "no ground truth of the target there to start from: give "
                                                   "--init-box and --init-point, or another --init-frame")
    return (k0, box, point)


def shared_metrics(path: Path, seq, k0: int, boxes) -> dict:
    """:func:`algorithms.metrics.tracking.evaluate` of ``boxes`` (frames ``k0 + 1`` on) against the target's
    truth, the other people's boxes in the same camera as the possible occluders; no x-z (``rmse_m`` None)."""
    from algorithms.metrics.tracking import evaluate
    from scenarios.experiments.ir_camera_fusion.config import TARGET_ID
    from scenarios.experiments.ir_camera_fusion.scoring import VISIBLE_FRACTION
    from sensors.formats.dataset import Dataset

    others: dict[float, list] = {}
    for g in Dataset(path).ground_truth():
        if g.object_id != TARGET_ID and g.image is not None and g.image.box_xyxy is not None \
                and (g.image.camera or seq.camera) == seq.camera:
            others.setdefault(round(g.t, 6), []).append(g.image.box_xyxy)
    frames = seq.frames[k0 + 1:k0 + 1 + len(boxes)]
    ev = evaluate(boxes, [None] * len(boxes), seq.images[k0 + 1:k0 + 1 + len(boxes)],
                  [others.get(round(f.t, 6), []) for f in frames], full_occlusion_fraction=VISIBLE_FRACTION)
    keep = ("success", "auc", "precision", "hidden_frames", "hidden_frames_correct", "switches",
            "frames_on_occluder", "rmse_m", "rmse_px")
    return {k: ev[k] for k in keep}


def track_dataset(path: Path, tracker: str = "ir_camera", seed: int = 0, *, init_box=None, init_point=None,
                  camera: str | None = None, max_frames: int | None = None, params=None,
                  init_frame: int | None = None) -> dict:
    """Run ``tracker`` on the dataset at ``path``: per-frame ``boxes`` (box ``i`` is frame ``init_frame + 1 + i``),
    ``modes``, ``status`` and, when the dataset has the target's ground truth, the experiment's scores. ``init_box``
    (px) and ``init_point`` (rig frame, m) start it on frame 0; either missing is taken from the ground truth's
    first fully visible frame. The start is reported: ``init_frame``, ``init_box``, ``init_visible_fraction``
    (the target's visible share there by the ground truth, ``None`` without it) and ``warnings`` (a start on a
    target less than :data:`START_VISIBLE_FRACTION` visible: its box is partial)."""
    name = ALIASES.get(tracker, tracker)
    _check_init(init_box, init_point)
    seq = load_sequence(Path(path), camera=camera, max_frames=max_frames)
    has_truth = any(g is not None for g in seq.images)
    init = _start(seq, path, init_box, init_point, init_frame, has_truth)
    out = run_tracker(name, seq, params, seed, init=init)
    keep = ("start_frame", "boxes", "modes", "status", "ir_point_px")
    truth0 = seq.images[init[0]] if init[0] < len(seq.images) else None
    vis0 = None if truth0 is None or truth0.visible_fraction is None else round(float(truth0.visible_fraction), 4)
    res = {"dataset": str(path), "tracker": tracker, "camera": seq.camera, "frames": len(out["boxes"]),
           "init_frame": int(init[0]), "init_box": [float(v) for v in init[1]],
           "init_point_m": [float(v) for v in init[2]], "init_visible_fraction": vis0,
           "warnings": _init_warnings(init[0], vis0, has_truth),
           **{k: out[k] for k in keep}}
    if has_truth:
        res["score"] = {k: v for k, v in out.items() if k not in keep and k != "error_curve"}
        res["metrics"] = shared_metrics(Path(path), seq, init[0], out["boxes"])
    return res
