"""Running a tracker on a sequence and scoring it: the experiment's runs and ``depthfusion track``.

Both score with :func:`score` (:func:`algorithms.metrics.tracking.evaluate`:
Princeton overlap with the rule for fully occluded frames, OTB success at IoU
> 0.5 and its AUC, precision at 20 px, x-z RMSE in m, identity switches to an
occluder), so a CLI run and a report row cannot disagree.
"""

from __future__ import annotations

import time

from scenarios.experiments.xz_occlusion.config import FULL_OCCLUSION_FRACTION, TARGET_ID, make_tracker
from scenarios.experiments.xz_occlusion.data import occluder_boxes, start_frame
from sensors.records import ImageTruth


def score(outs, truth_images, occluders) -> dict:
    """All metrics of one run: ``outs`` the tracker's :class:`~algorithms.tracking.base.TrackState` per frame,
    ``truth_images`` the target's :class:`~sensors.records.ImageTruth` (or None) per frame, ``occluders`` per
    frame the list of the other objects' boxes (px)."""
    from algorithms.metrics.tracking import evaluate

    return evaluate([o.box_xyxy for o in outs], [o.xz_m for o in outs], truth_images, occluders,
                    full_occlusion_fraction=FULL_OCCLUSION_FRACTION)


def run_tracker(name: str, frames, truth, seed: int, target: str = TARGET_ID) -> dict:
    """Run tracker ``name`` on one sequence from its :func:`start_frame`; its metrics and per-frame outputs
    (rounded for the JSON), and ``_fps`` its speed (frames/s, machine-dependent)."""
    k0 = start_frame(truth, target)
    tr = make_tracker(name, seed)
    tr.init(frames[k0], truth[k0][target].box_xyxy)
    outs = []
    t0 = time.perf_counter()
    for f in frames[k0 + 1:]:
        outs.append(tr.update(f))
    elapsed = time.perf_counter() - t0
    ev = score(outs, [t.get(target) for t in truth[k0 + 1:]], occluder_boxes(truth[k0 + 1:], target))
    rnd = lambda v, d: None if v is None else round(float(v), d)
    ev["overlap"] = [rnd(v, 4) for v in ev["overlap"]]
    ev["centre_error_px"] = [rnd(v, 2) for v in ev["centre_error_px"]]
    ev["xz_error_m"] = [rnd(v, 4) for v in ev["xz_error_m"]]
    ev["start_frame"] = k0
    ev["boxes"] = [None if o.box_xyxy is None else [round(v, 2) for v in o.box_xyxy] for o in outs]
    ev["status"] = [o.status for o in outs]
    ev["occluder_boxes"] = [[[round(v, 1) for v in b] for b in o.occluder_boxes] for o in outs]
    ev["_fps"] = len(outs) / elapsed if elapsed > 0 else float("nan")
    return ev


def track_ptb(seq_dir, tracker: str = "xz", seed: int = 0, max_frames: int | None = None) -> dict:
    """Run a tracker on a Princeton RGB-D benchmark sequence (``sensors.formats.ptb`` layout: ours exported with
    ``depthfusion export ptb`` or a real one). Starts on ``init.txt``; returns the per-frame ``boxes`` (px,
    ``[x0, y0, x1, y1]`` or None; box ``i`` is frame ``i + 1``), ``status``, the start (``init_frame`` 0,
    ``init_box``, ``init_visible_fraction`` None), and, when the sequence has ground truth, the :func:`score`
    ``success``, ``auc`` and ``precision`` (a frame without a ground-truth box needs no tracker box)."""
    from sensors.formats.ptb import read_ptb

    frames, init_box, gt = read_ptb(seq_dir, max_frames=max_frames)
    tr = make_tracker(tracker, seed)
    tr.init(frames[0], init_box)
    outs = [tr.update(f) for f in frames[1:]]
    # the start, as 'track' reports it for every tracker; a Princeton sequence carries no visible fraction
    res = {"frames": len(outs), "init_frame": 0, "init_box": [float(v) for v in init_box],
           "init_visible_fraction": None, "boxes": [o.box_xyxy for o in outs], "status": [o.status for o in outs]}
    if gt is not None:
        truth = [None if b is None else ImageTruth(box_xyxy=tuple(b), visible_box_xyxy=tuple(b))
                 for b in gt[1:len(outs) + 1]]
        ev = score(outs, truth, [[] for _ in truth])
        res.update(success=ev["success"], auc=ev["auc"], precision=ev["precision"])
    return res
