"""Running a tracker on a sequence and scoring it: the experiment's runs and ``depthfusion track``
(:mod:`.track`, on a dataset directory or a Princeton sequence) both go through :func:`run_tracker`.

Both score with :func:`score` (:func:`algorithms.metrics.tracking.evaluate`:
Princeton overlap with the rule for fully occluded frames, OTB success at IoU
> 0.5 and its AUC, precision at 20 px, x-z RMSE in m, identity switches to an
occluder), so a CLI run and a report row cannot disagree.
"""

from __future__ import annotations

import time

from scenarios.experiments.xz_occlusion.config import FULL_OCCLUSION_FRACTION, TARGET_ID, make_tracker
from scenarios.experiments.xz_occlusion.data import occluder_boxes, start_frame


def score(outs, truth_images, occluders) -> dict:
    """All metrics of one run: ``outs`` the tracker's :class:`~algorithms.tracking.base.TrackState` per frame,
    ``truth_images`` the target's :class:`~sensors.records.ImageTruth` (or None) per frame, ``occluders`` per
    frame the list of the other objects' boxes (px)."""
    from algorithms.metrics.tracking import evaluate

    return evaluate([o.box_xyxy for o in outs], [o.xz_m for o in outs], truth_images, occluders,
                    full_occlusion_fraction=FULL_OCCLUSION_FRACTION)


def run_tracker(name: str, frames, truth, seed: int, target: str = TARGET_ID, *, start: int | None = None,
                init_box=None, occluders="truth") -> dict:
    """Run tracker ``name`` on one sequence and score it with :func:`score`; its metrics and per-frame outputs
    (rounded for the JSON), and ``_fps`` its speed (frames/s, machine-dependent).

    ``frames`` is any iterable of :class:`~sensors.records.RGBDFrame` (a list, or a dataset's lazy stream),
    ``truth`` per frame ``{object_id: ImageTruth}`` (``{}`` = none). The tracker starts on frame ``start``
    (default: :func:`start_frame`, the experiment's rule) with ``init_box`` (px; default the target's
    ground-truth full box there) and is scored on the frames after it; ``occluders=None`` when the data does
    not say where the other objects are (switches are then ``None``)."""
    k0 = start_frame(truth, target) if start is None else int(start)
    box0 = truth[k0][target].box_xyxy if init_box is None else tuple(init_box)
    it = iter(frames)
    for _ in range(k0):
        next(it)
    tr = make_tracker(name, seed)
    tr.init(next(it), box0)
    outs = []
    t0 = time.perf_counter()
    for f in it:
        outs.append(tr.update(f))
    elapsed = time.perf_counter() - t0
    rest = truth[k0 + 1:k0 + 1 + len(outs)]
    occ = occluder_boxes(rest, target) if occluders == "truth" else None
    ev = score(outs, [t.get(target) for t in rest], occ)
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
