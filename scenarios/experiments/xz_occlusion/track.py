"""``depthfusion track`` with the section 3 trackers: on an RGB-D dataset directory or a Princeton sequence.

Both go through the experiment's :func:`~.scoring.run_tracker` and so are scored by the one function the
``xz-occlusion`` experiment uses (:func:`algorithms.metrics.tracking.evaluate`): success (Princeton overlap >
0.5, a box-less answer right on a hidden frame), its AUC, precision at 20 px, hidden frames answered correctly,
switches to an occluder, RMSE in px and in x-z (m).

**Where truth enters.** The first box is the target's ground-truth box (the box a user would draw) unless
``init_box`` is given. On a dataset the tracker starts on the first frame where the target is at least
:data:`INIT_VISIBLE_SHARE` visible (:func:`algorithms.metrics.tracking.visible_share`; a target that walks in
later starts there), or on ``init_frame``; on a Princeton sequence on frame 0 with ``init.txt`` (the benchmark's
rule), or on ``init_frame`` with its ground-truth box. It is scored on every frame after the start: against the
target's full (amodal) or visible box, whichever the tracker's box overlaps more (a dataset), or the
benchmark's box, i.e. the visible part (a Princeton sequence); a target less than
:data:`~.config.FULL_OCCLUSION_FRACTION` visible (or with a NaN box) is hidden and must get no box.
"""

from __future__ import annotations

from pathlib import Path

from algorithms.metrics.tracking import first_visible_frame, visible_share
from scenarios.experiments.xz_occlusion.config import TARGET_ID
from scenarios.experiments.xz_occlusion.scoring import run_tracker
from sensors.errors import InputError
from sensors.records import ImageTruth

INIT_VISIBLE_SHARE = 0.5
"""``track`` starts on the first frame where at least this share of the target is visible (0..1)."""
PER_FRAME = ("boxes", "status", "overlap", "centre_error_px", "xz_error_m")
METRICS = ("success", "auc", "precision", "hidden_frames", "hidden_frames_correct", "switches",
           "frames_on_occluder", "rmse_m", "rmse_px")


def open_rgbd(path: Path, camera: str | None = None, max_frames: int | None = None):
    """``(dataset, camera, index rows, per-frame {object_id: ImageTruth})`` of an RGB-D dataset (the first
    ``max_frames`` frames); ground truth of other cameras is left out."""
    from sensors.formats.dataset import Dataset

    ds = Dataset(path)
    if not ds.rgbd_sensors():
        raise InputError(str(path), None, "the dataset has no RGB-D stream (rgbd/<camera>/ in manifest.json): "
                                          "the section 3 trackers need colour and depth")
    camera = camera or ds.rgbd_sensors()[0]
    rows = ds.rgbd_index(camera)[:max_frames]
    by_t: dict[float, dict] = {}
    for g in ds.ground_truth():
        if g.image is not None and (g.image.camera or camera) == camera:
            by_t.setdefault(round(g.t, 6), {})[g.object_id] = g.image
    return ds, camera, rows, [by_t.get(round(t, 6), {}) for _, t, _, _ in rows]


def _frames(ds, camera: str, rows, skip: int):
    """The stream's frames lazily, ``None`` for the first ``skip`` (not decoded: the tracker never sees them)."""
    from sensors.formats.rgbd import intrinsics_from_dict, pose_from_dict, read_color_png, read_depth_png
    from sensors.records import RGBDFrame

    entry = ds.manifest["streams"]["rgbd"][camera]
    where = f"{ds.path / 'manifest.json'}: streams.rgbd.{camera}"
    intr = intrinsics_from_dict(entry.get("intrinsics") or {}, where)
    extr = pose_from_dict(entry.get("extrinsics") or {}, where)
    size = (intr.width, intr.height)
    for k, (_, t, c, d) in enumerate(rows):
        if k < skip:
            yield None
            continue
        yield RGBDFrame(t=t, sensor=camera, color=read_color_png(ds.path / c, size),
                        depth_m=read_depth_png(ds.path / d, size), intrinsics=intr, extrinsics=extr)


def choose_start(truth, target: str, init_frame: int | None, where: str, has_box: bool = False,
                 hint: str = "give --init-box or another --init-frame") -> int:
    """The start frame: ``init_frame`` (checked) or the first at least :data:`INIT_VISIBLE_SHARE` visible."""
    n = len(truth)
    if n < 2:
        raise InputError(where, None, f"{n} frame(s): tracking needs at least 2")
    if init_frame is not None:
        if not 0 <= init_frame <= n - 2:
            raise InputError("--init-frame", None, f"expected a frame 0..{n - 2} (the sequence has {n} frames and "
                                                   f"the tracker needs one after the start), got {init_frame}")
        if not has_box and (truth[init_frame].get(target) is None or truth[init_frame][target].box_xyxy is None):
            raise InputError(where, f"frame {init_frame}", f"no ground-truth box of {target!r} to start from "
                                                           f"({hint})")
        return init_frame
    k0 = first_visible_frame([t.get(target) for t in truth[:n - 1]], INIT_VISIBLE_SHARE)
    if k0 is None:
        raise InputError(where, target, f"the target is never at least {INIT_VISIBLE_SHARE:.0%} visible in frames "
                                         f"0..{n - 2}: choose a start with --init-frame N (and --init-box)")
    return k0


def _check_box(box, intrinsics: dict) -> None:
    """``--init-box``: finite, x1 > x0, y1 > y0, and overlapping the image (px)."""
    import math

    w, h = intrinsics.get("width"), intrinsics.get("height")
    if len(box) != 4 or not all(math.isfinite(v) for v in box) or box[2] <= box[0] or box[3] <= box[1]:
        raise InputError("--init-box", None, f"expected x0,y0,x1,y1 with x1 > x0 and y1 > y0 (px), got {box}")
    if w and h and (box[2] <= 0 or box[3] <= 0 or box[0] >= w or box[1] >= h):
        raise InputError("--init-box", None, f"{box} lies outside the {w}x{h} image")


def _check_target(truth, target: str, where: str) -> None:
    ids = sorted({oid for t in truth for oid in t})
    if not ids:
        raise InputError(where, "groundtruth.csv", "no ground truth of any object in the camera's frames: give "
                                                   "--init-box and --init-frame to track without scoring")
    if target not in ids:
        raise InputError(where, "--target", f"no object {target!r} in the ground truth; have: {', '.join(ids)}")


def _result(ev: dict, **start) -> dict:
    """The start, the metrics (NaN -- e.g. no x-z from an RGB tracker -- as ``None``) and the per-frame outputs."""
    nan_none = lambda v: None if isinstance(v, float) and v != v else v
    return {**start, "frames": ev["frames"], **{k: nan_none(ev[k]) for k in METRICS},
            **{k: ev[k] for k in PER_FRAME}}


def track_rgbd_dataset(path: Path, tracker: str = "xz", seed: int = 0, *, target: str = TARGET_ID,
                       camera: str | None = None, init_frame: int | None = None, init_box=None,
                       max_frames: int | None = None) -> dict:
    """Run a section 3 tracker on the RGB-D dataset at ``path`` directly (no export). The start is
    ``init_frame``/``init_box`` or as the module docstring says; box ``i`` of ``boxes`` is frame
    ``init_frame + 1 + i``. Without ground truth (``init_box`` given) the metrics are ``None``."""
    ds, camera, rows, truth = open_rgbd(Path(path), camera, max_frames)
    if init_box is not None:
        _check_box(init_box, ds.manifest["streams"]["rgbd"][camera].get("intrinsics") or {})
    where = str(path)
    scored = any(truth)
    if init_box is None or scored:
        _check_target(truth, target, where)
    if not scored and init_frame is None:
        init_frame = 0
    k0 = choose_start(truth, target, init_frame, where, has_box=init_box is not None)
    ev = run_tracker(tracker, _frames(ds, camera, rows, k0), truth, seed, target, start=k0, init_box=init_box)
    img0 = truth[k0].get(target)
    start = {"dataset": where, "tracker": tracker, "camera": camera, "target": target, "init_frame": k0,
             "init_box": [float(v) for v in (init_box or img0.box_xyxy)],
             "init_box_source": "--init-box" if init_box is not None else "ground truth",
             "init_visible_fraction": None if img0 is None else round(visible_share(img0), 4),
             "scored_against": "the target's full or visible box, whichever overlaps the tracker's more",
             "scored": scored}
    res = _result(ev, **start)
    if not scored:
        res.update({k: None for k in METRICS})
    return res


def track_ptb(seq_dir, tracker: str = "xz", seed: int = 0, max_frames: int | None = None,
              init_frame: int | None = None) -> dict:
    """Run a section 3 tracker on a Princeton RGB-D benchmark sequence (``sensors.formats.ptb`` layout: ours
    from ``depthfusion export ptb`` or a real one), from ``init.txt`` on frame 0 or from the ground truth's box
    on ``init_frame``. With ground truth it is scored against the benchmark's boxes (switches: ``None``, the
    sequence does not say where the other objects are; ``rmse_m``: ``None``, it has no x-z truth)."""
    from sensors.formats.ptb import read_ptb

    frames, init_box, gt = read_ptb(seq_dir, max_frames=max_frames)
    where = str(seq_dir)
    boxes = gt if gt is not None else [None] * len(frames)
    truth = [{} if b is None else {TARGET_ID: ImageTruth(box_xyxy=tuple(b), visible_box_xyxy=tuple(b))}
             for b in boxes]
    if init_frame is not None and gt is None:
        raise InputError(where, "--init-frame", "the sequence has no ground truth to take that frame's box from")
    k0 = choose_start(truth, TARGET_ID, 0 if init_frame is None else init_frame, where, has_box=init_frame is None,
                      hint="choose another --init-frame")
    box0 = init_box if init_frame is None else truth[k0][TARGET_ID].box_xyxy
    ev = run_tracker(tracker, frames, truth, seed, TARGET_ID, start=k0, init_box=box0, occluders=None)
    start = {"sequence": where, "tracker": tracker, "init_frame": k0, "init_box": [float(v) for v in box0],
             "init_box_source": "init.txt" if init_frame is None else "ground truth",
             "init_visible_fraction": None, "scored_against": "the benchmark's box (the target's visible part)",
             "scored": gt is not None}
    res = _result(ev, **start)
    if gt is None:
        res.update({k: None for k in METRICS})
    return res
