"""``depthfusion view DATASET``: an annotated video (mp4, OpenCV ``VideoWriter`` with the ``mp4v`` codec) and
a contact sheet (PNG) of any dataset.

Each video frame (:func:`compose`, all drawn with OpenCV) stacks

* the colour frame with every object's ground-truth box (thin: its whole silhouette; thick: its visible
  part) and ``id visible%``, the dataset's own detections (highway: cyan) and, with ``--tracks``, each
  tracker's box in its own colour; for RGB-D datasets the depth frame colour-mapped beside it (turbo,
  0 to the camera's far limit, black = invalid);
* under it, for datasets with IR readings, every IR sensor's range (m) against time, drawn up to the
  frame's time (a live plot; a cursor marks now);
* for datasets with a radar, the scan nearest in time: its range profile (dB), the CFAR returns
  (red dots) and the true ranges of the vehicles that return (ticks with ids).

The contact sheet tiles :data:`SHEET_TILES` evenly spaced video frames. Both files are written under
temporary names and renamed when complete.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from scenarios.authoring.preview import temporary_beside
from scenarios.authoring.view_data import ViewData, ViewFrame, load_tracks, load_view
from sensors.errors import InputError

PANEL_W = 640
"""Width of the image panel (px); frames are scaled to it."""
PLOT_H = 150
"""Height of the IR and radar plots (px)."""
SHEET_TILES = 12
"""Frames on the contact sheet."""
SHEET_COLS = 4
TRACK_COLORS = [(0, 220, 255), (255, 0, 255), (0, 255, 0), (255, 128, 0)]  # BGR
IR_COLORS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
             (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]  # RGB


def _text(img, s, org, color=(255, 255, 255), scale=0.4):
    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, s, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)


def _box(img, box, scale, color, thick):
    x0, y0, x1, y1 = (int(round(v * scale)) for v in box)
    cv2.rectangle(img, (x0, y0), (x1, y1), color, thick)
    return x0, y0


def _image_panel(f: ViewFrame, tracks: dict, max_depth_m: float) -> np.ndarray:
    """The colour frame (BGR, :data:`PANEL_W` wide) with boxes, and the depth beside it when there is one."""
    rgb = f.color if f.color is not None else np.zeros((PANEL_W * 3 // 4, PANEL_W, 3), np.uint8)
    s = PANEL_W / rgb.shape[1]
    img = cv2.resize(np.ascontiguousarray(rgb[:, :, ::-1]), (PANEL_W, int(round(rgb.shape[0] * s))),
                     interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_NEAREST)
    for label, box in f.detections:
        _box(img, box, s, (255, 255, 0), 1)
    for oid, box, vis, frac in f.truth:
        _box(img, box, s, (255, 255, 255), 1)
        if vis is not None:
            _box(img, vis, s, (0, 200, 0), 2)
        shown = f" {frac:.0%}" if frac is not None else ""
        _text(img, f"{oid}{shown}", (int(box[0] * s) + 2, max(12, int(box[1] * s) - 4)))
    for i, (name, boxes) in enumerate(tracks.items()):
        if f.index in boxes:
            x0, y0 = _box(img, boxes[f.index], s, TRACK_COLORS[i % len(TRACK_COLORS)], 2)
            _text(img, name, (x0 + 2, int(boxes[f.index][3] * s) + 12 * (i + 1)), TRACK_COLORS[i % len(TRACK_COLORS)])
    _text(img, f"t = {f.t:6.2f} s  frame {f.index}", (6, 16), scale=0.5)
    if f.depth_m is None:
        return img
    d = np.clip(f.depth_m / max_depth_m, 0, 1)
    dm = cv2.applyColorMap((d * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
    dm[f.depth_m <= 0] = 0
    dm = cv2.resize(dm, (img.shape[1], img.shape[0]), interpolation=cv2.INTER_NEAREST)
    _text(dm, f"depth 0-{max_depth_m:g} m", (6, 16), scale=0.5)
    return np.hstack([img, dm])


def _axes(width: int, title: str) -> np.ndarray:
    panel = np.full((PLOT_H, width, 3), 30, np.uint8)
    _text(panel, title, (6, 14), (220, 220, 220))
    return panel


def _ir_panel(view: ViewData, t: float, width: int) -> np.ndarray:
    """Every IR sensor's range against time, up to ``t`` (s)."""
    p = _axes(width, f"IR range (0-{view.ir_max_m:g} m) against time; cursor = now")
    x0, x1, y0, y1 = 40, width - 10, 22, PLOT_H - 8
    span = max(view.duration_s, 1e-6)
    for i, (name, (ts, rs)) in enumerate(sorted(view.ir.items())):
        col = IR_COLORS[i % len(IR_COLORS)][::-1]
        m = (ts <= t) & np.isfinite(rs)
        if m.any():
            px = x0 + (ts[m] / span) * (x1 - x0)
            py = y1 - np.clip(rs[m] / view.ir_max_m, 0, 1) * (y1 - y0)
            cv2.polylines(p, [np.round(np.c_[px, py]).astype(np.int32)], False, col, 1, cv2.LINE_AA)
        _text(p, name, (x1 - 90, y0 + 12 + 12 * i), col, 0.35)
    cx = int(x0 + min(t / span, 1.0) * (x1 - x0))
    cv2.line(p, (cx, y0), (cx, y1), (200, 200, 200), 1)
    return p


def _radar_panel(view: ViewData, f: ViewFrame, width: int) -> np.ndarray:
    """The nearest scan's profile (dB), its CFAR returns and the true ranges of returning vehicles."""
    scan = f.radar
    p = _axes(width, "radar profile (dB) against range; red = CFAR returns, ticks = true ranges")
    if scan is None:
        return p
    x0, x1, y0, y1 = 40, width - 10, 22, PLOT_H - 18
    rmax = float(scan.range_bins_m[-1])
    db = 20 * np.log10(np.maximum(np.asarray(scan.profile, dtype=float), 1e-12))
    lo, hi = float(np.percentile(db, 5)), float(db.max()) + 1.0
    px = x0 + scan.range_bins_m / rmax * (x1 - x0)
    py = y1 - np.clip((db - lo) / (hi - lo), 0, 1) * (y1 - y0)
    cv2.polylines(p, [np.round(np.c_[px, py]).astype(np.int32)], False, (200, 200, 200), 1, cv2.LINE_AA)
    for d in scan.detections:
        x = int(x0 + d.range_m / rmax * (x1 - x0))
        y = int(y1 - np.clip((20 * np.log10(max(d.amplitude, 1e-12)) - lo) / (hi - lo), 0, 1) * (y1 - y0))
        cv2.circle(p, (x, y), 3, (0, 0, 255), -1)
    for oid, r in view.radar_truth.get(round(scan.t, 6), []):
        x = int(x0 + r / rmax * (x1 - x0))
        cv2.line(p, (x, y1), (x, y1 + 6), (0, 255, 0), 1)
        _text(p, oid, (x - 6, PLOT_H - 2), (0, 255, 0), 0.3)
    for r in range(0, int(rmax) + 1, 25):
        _text(p, f"{r}", (int(x0 + r / rmax * (x1 - x0)) - 6, y0 + 10), (150, 150, 150), 0.3)
    return p


def compose(view: ViewData, f: ViewFrame, tracks: dict, max_depth_m: float) -> np.ndarray:
    """One video frame (BGR): the image panel, then the IR plot and the radar plot the dataset has."""
    top = _image_panel(f, tracks, max_depth_m) if view.camera is not None else None
    width = top.shape[1] if top is not None else PANEL_W
    rows = [top] if top is not None else []
    if view.ir:
        rows.append(_ir_panel(view, f.t, width))
    if f.radar is not None:
        rows.append(_radar_panel(view, f, width))
    if not rows:
        rows.append(_axes(width, f"t = {f.t:.2f} s"))
    return np.vstack(rows)


def view(dataset: str | Path, out: str | Path | None = None, *, sheet: str | Path | None = None,
         tracks: str | Path | None = None, max_frames: int | None = None, every: int = 1,
         camera: str | None = None, progress: bool = False) -> dict:
    """Write the video ``out`` (default ``<dataset dir name>-view.mp4``) and the contact sheet ``sheet``
    (default: ``out`` with ``.png``); returns ``{"video", "sheet", "frames", "fps"}``."""
    dataset = Path(dataset)
    out = Path(out) if out is not None else Path(f"{dataset.resolve().name}-view.mp4")
    if out.suffix.lower() != ".mp4":
        raise InputError(str(out), None, "the video is an mp4 file: give --out a name ending in .mp4")
    sheet = Path(sheet) if sheet is not None else out.with_suffix(".png")
    if every < 1:
        raise InputError("--every", None, f"expected a whole number >= 1, got {every}")
    data = load_view(dataset, max_frames=max_frames, every=every, camera=camera)
    track_boxes = load_tracks(tracks, data.name) if tracks is not None else {}
    from sensors.formats.dataset import Dataset

    rig = Dataset(dataset).rig
    max_depth = max((c.max_range_m for c in rig.camera if c.kind == "rgbd"), default=4.5)
    tiles_at = set(np.linspace(0, max(data.count - 1, 0), min(SHEET_TILES, data.count)).round().astype(int).tolist())
    tmp_video, writer, tiles = temporary_beside(out, ".mp4"), None, []
    try:
        from tqdm import tqdm

        for k, f in enumerate(tqdm(data.frames(), total=data.count, desc=f"view {data.name}", unit="frame",
                                   disable=not progress, leave=False)):
            img = compose(data, f, track_boxes, max_depth)
            if writer is None:
                writer = cv2.VideoWriter(str(tmp_video), cv2.VideoWriter_fourcc(*"mp4v"), data.fps,
                                         (img.shape[1], img.shape[0]))
                if not writer.isOpened():
                    raise InputError(str(out), None, "OpenCV cannot write mp4 (mp4v) video here")
            writer.write(img)
            if k in tiles_at:
                tiles.append(img)
        if writer is not None:
            writer.release()
            writer = None
        os.replace(tmp_video, out)
    finally:
        if writer is not None:
            writer.release()
        tmp_video.unlink(missing_ok=True)
    _write_sheet(tiles, sheet)
    return {"video": str(out), "sheet": str(sheet), "frames": data.count, "fps": round(data.fps, 3),
            "trackers": sorted(track_boxes)}


def _write_sheet(tiles: list[np.ndarray], sheet: Path) -> None:
    """Tile the frames :data:`SHEET_COLS` across, each at half its size."""
    if not tiles:
        return
    h, w = tiles[0].shape[:2]
    small = [cv2.resize(t, (w // 2, h // 2), interpolation=cv2.INTER_AREA) for t in tiles]
    cols = min(SHEET_COLS, len(small))
    blank = np.zeros_like(small[0])
    small += [blank] * (-len(small) % cols)
    grid = np.vstack([np.hstack(small[i:i + cols]) for i in range(0, len(small), cols)])
    tmp = temporary_beside(sheet, ".png")
    try:
        if not cv2.imwrite(str(tmp), grid):
            raise InputError(str(sheet), None, "could not write the contact sheet")
        os.replace(tmp, sheet)
    finally:
        tmp.unlink(missing_ok=True)
