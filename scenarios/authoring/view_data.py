"""What ``depthfusion view`` draws, read from a dataset: image frames with their truth, IR series, radar scans, tracks.

:func:`load_view` opens any dataset (:class:`sensors.Dataset`): the first RGB-D stream, else the first colour
camera stream, gives the frames (read lazily, one at a time); the ground truth of that camera is grouped by
frame time; the IR log becomes one range series per sensor (m against s); radar scans are matched to frames
by time. A dataset with no image stream is viewed as its IR (or radar) timeline at :data:`TIMELINE_FPS`.

:func:`load_tracks` reads a tracker's boxes from ``track --json`` output (``boxes`` with ``init_frame`` or
``start_frame``: box ``i`` belongs to frame ``init_frame + 1 + i``) or from an experiment's JSON
(``per_frame.<sequence>.<tracker>`` entries of that shape; the sequence is the dataset's scenario name).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from sensors.errors import InputError

TIMELINE_FPS = 10.0
"""Frame rate of the video of a dataset without images (Hz)."""


@dataclass
class ViewFrame:
    """One frame to draw: ``t`` (s), ``color`` HxWx3 uint8 RGB or ``None``, ``depth_m`` HxW (m, 0 = invalid) or
    ``None``, ``truth`` [(object id, box_xyxy, visible box or None, visible fraction or None)] px,
    ``detections`` [(label, box_xyxy)] (the dataset's own), ``radar`` the scan nearest in time or ``None``."""

    index: int
    t: float
    color: np.ndarray | None = None
    depth_m: np.ndarray | None = None
    truth: list = field(default_factory=list)
    detections: list = field(default_factory=list)
    radar: object | None = None


@dataclass
class ViewData:
    """A dataset ready to draw: ``frames()`` iterates :class:`ViewFrame`; ``count`` frames at ``fps``;
    ``ir`` {sensor: (t (N,) s, range (N,) m)}; ``ir_max_m`` the plot's range limit; ``radar_truth`` {scan time:
    [(id, range m)]} of the vehicles returning; ``camera`` the image stream's name."""

    name: str
    camera: str | None
    count: int
    fps: float
    duration_s: float
    frames: Callable[[], Iterator[ViewFrame]]
    ir: dict = field(default_factory=dict)
    ir_max_m: float = 5.5
    radar_truth: dict = field(default_factory=dict)
    radar_max_m: float | None = None


def _truth_by_time(ds, camera: str | None) -> dict:
    by: dict = {}
    for g in ds.ground_truth():
        im = g.image
        if im is None or im.box_xyxy is None or (camera and im.camera and im.camera != camera):
            continue
        by.setdefault(round(g.t, 6), []).append((g.object_id, tuple(im.box_xyxy),
                                                 None if im.visible_box_xyxy is None else tuple(im.visible_box_xyxy),
                                                 im.visible_fraction))
    return by


def _radar_truth(ds) -> dict:
    by: dict = {}
    for g in ds.ground_truth():
        if g.radar is not None and g.radar.returns and g.radar.range_m is not None:
            by.setdefault(round(g.t, 6), []).append((g.object_id, float(g.radar.range_m)))
    return by


def _nearest(times: np.ndarray, t: float) -> int | None:
    if not len(times):
        return None
    return int(np.argmin(np.abs(times - t)))


def load_view(path: str | Path, max_frames: int | None = None, every: int = 1, camera: str | None = None) -> ViewData:
    """The dataset at ``path`` as :class:`ViewData` (every ``every``-th frame, at most ``max_frames``; the image
    stream ``camera``, default the first RGB-D one, else the first colour one)."""
    from sensors.formats.dataset import Dataset

    ds = Dataset(path)
    name = (ds.manifest.get("scenario") or {}).get("scenario", {}).get("name") or Path(path).name
    rgbd, cams = ds.rgbd_sensors(), ds.camera_sensors()
    if camera is not None and camera not in rgbd + cams:
        raise InputError(str(Path(path) / "manifest.json"), "streams",
                         f"no image stream {camera!r}; have: {', '.join(rgbd + cams) or '(none)'}")
    if camera is not None:
        rgbd = [camera] if camera in rgbd else []
    camera = camera or (rgbd[0] if rgbd else (cams[0] if cams else None))
    if camera is not None:
        index = [r[1] for r in ds.rgbd_index(camera)] if rgbd else None
        if index is None:
            from sensors.formats.camera import read_camera_index

            index = [float(r[1]) for r in read_camera_index(ds.path, camera, ds.manifest["streams"]["camera"][camera])]
        times = np.asarray(index, dtype=float)
    ir = {}
    for r in ds.ir_readings():
        ir.setdefault(r.sensor, []).append((r.t, r.range_m if r.range_m is not None else np.nan))
    ir = {s: (np.array([a for a, _ in v]), np.array([b for _, b in v], dtype=float)) for s, v in ir.items()}
    scans = ds.radar_scans() if ds.radar_sensors() else []
    scan_t = np.array([s.t for s in scans])
    if camera is None:
        ends = [v[0][-1] for v in ir.values() if len(v[0])] + ([float(scan_t[-1])] if len(scan_t) else [])
        if not ends:
            raise InputError(str(path), "streams", "nothing to view: the dataset has no image, IR or radar stream")
        times = np.arange(0.0, max(ends) + 1e-9, 1.0 / TIMELINE_FPS)
    keep = np.arange(len(times))[::max(1, int(every))]
    if max_frames is not None:
        keep = keep[:max_frames]
    fps = 1.0 / float(np.median(np.diff(times[keep]))) if len(keep) > 1 else 1.0
    truth = _truth_by_time(ds, camera)

    def frames() -> Iterator[ViewFrame]:
        wanted = set(int(k) for k in keep)
        src = (ds.rgbd_frames(camera) if rgbd else ds.camera_frames(camera)) if camera is not None else None
        for k, t in enumerate(times):
            rec = next(src) if src is not None else None
            if k not in wanted:
                continue
            j = _nearest(scan_t, float(t))
            f = ViewFrame(k, float(t), radar=scans[j] if j is not None else None,
                          truth=truth.get(round(float(t), 6), []))
            if rec is not None:
                f.color = rec.color if rgbd else rec.image
                f.depth_m = rec.depth_m if rgbd else None
                f.detections = [(d.label, tuple(d.box_xyxy)) for d in (getattr(rec, "detections", None) or ())]
            yield f

    ir_max = float(ds.rig.ir_model.max_range_m) if ds.rig.ir_sensor else 5.5
    radar_max = float(scans[0].range_bins_m[-1]) if scans else None
    return ViewData(name, camera, len(keep), fps, float(times[-1]) if len(times) else 0.0, frames, ir, ir_max,
                    _radar_truth(ds), radar_max)


def load_tracks(path: str | Path, sequence: str) -> dict:
    """``{tracker name: {frame index: box_xyxy}}`` from a ``track --json`` or experiment JSON file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(str(path), None, f"cannot read tracks: {exc}") from None

    def entry(d: dict, where: str) -> dict:
        k0 = d.get("init_frame", d.get("start_frame", 0))
        boxes = d.get("boxes")
        if not isinstance(boxes, list) or not isinstance(k0, int):
            raise InputError(str(path), where, "expected 'boxes' (a list) and an integer 'init_frame' or 'start_frame'")
        return {k0 + 1 + i: tuple(b) for i, b in enumerate(boxes) if b is not None}

    if isinstance(data, dict) and "boxes" in data:
        return {str(data.get("tracker", "tracker")): entry(data, "boxes")}
    per = (data.get("per_frame") or {}) if isinstance(data, dict) else {}
    if sequence not in per:
        have = ", ".join(sorted(per)) or "(none)"
        raise InputError(str(path), "per_frame", f"no tracks of sequence {sequence!r} (has: {have}); give the JSON "
                                                 "of 'depthfusion track --json' or of an experiment that ran it")
    return {name: entry(d, f"per_frame.{sequence}.{name}") for name, d in per[sequence].items()
            if isinstance(d, dict) and "boxes" in d}
