"""The experiment's data: the shipped section 2.5 scenarios, their rendered datasets (cached), sequences read back.

Every scenario of ``scenarios/ir_camera/`` is rendered once per seed into ``<root>/<name>-seed<N>/`` and reused
while its manifest still matches (same scenario text, seed and simulator source). A :class:`Sequence` holds
what the trackers may see -- the colour frames, the IR readings, the rig -- and, apart, the target's truth
used to start them (the "user input" of the dissertation: an initial box and point) and to score them.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenarios import shipped
from scenarios.experiments.ir_camera_fusion.config import CAMERA, DEFAULT_ROOT, START_VISIBLE_FRACTION, TARGET_ID
from sensors.errors import InputError


def scenario_paths(wanted=None) -> list[Path]:
    """The shipped scenario files, or those named in ``wanted`` (in that order)."""
    paths = shipped("ir_camera")
    if not wanted:
        return paths
    names = {p.stem: p for p in paths}
    unknown = [w for w in wanted if w not in names]
    if unknown:
        raise InputError("--scenarios", unknown[0], f"unknown scenario; have: {', '.join(sorted(names))}")
    return [names[w] for w in wanted]


def _manifest_matches(ds_dir: Path, text: str, seed: int) -> bool:
    """Whether the cached dataset in ``ds_dir`` is this scenario text's at ``seed``, by this simulator."""
    from scenarios.datasets.loader import cached_dataset_matches

    return cached_dataset_matches(ds_dir, text, seed, "camera")


def dataset_for(path: Path, seed: int, root: Path = DEFAULT_ROOT, workers: int = 2, progress: bool = False) -> Path:
    """The cached dataset of scenario file ``path`` at ``seed``, rendered if missing or stale."""
    from scenarios.datasets.generate import generate

    out = Path(root) / f"{Path(path).stem}-seed{seed}"
    if out.exists() and _manifest_matches(out, Path(path).read_text(encoding="utf-8"), seed):
        return out
    generate(path, out, seed, overwrite=True, progress=progress, workers=workers)
    return out


@dataclass
class Sequence:
    """One sequence: ``frames`` (CameraFrame of ``camera``), ``ir`` (IRReading, time order), ``rig``; per frame
    the target's ``images`` (ImageTruth or None) and ``points`` (its rig-frame (x, y), m, or None); ``fps`` (Hz)."""

    name: str
    frames: list
    ir: list
    rig: object
    images: list
    points: list
    fps: float
    camera: str = CAMERA

    def ir_between(self, t0: float, t1: float) -> list:
        """The IR readings with ``t0 < t <= t1`` (s)."""
        times = [r.t for r in self.ir]
        return self.ir[bisect.bisect_right(times, t0):bisect.bisect_right(times, t1)]

    def start(self) -> int:
        """First frame where the target is in full view (visible fraction >= ``START_VISIBLE_FRACTION``) with
        a rig-frame point in front of the camera; else the most visible frame."""
        vf = np.array([0.0 if g is None else g.visible(0.0) for g in self.images])
        ok = np.array([p is not None and p[1] > 0 for p in self.points])
        full = np.flatnonzero((vf >= START_VISIBLE_FRACTION) & ok)
        if full.size:
            return int(full[0])
        if not (ok & (vf > 0)).any():
            raise InputError(self.name, "groundtruth.csv", "the target is never visible: no frame to start on")
        return int(np.argmax(np.where(ok, vf, -1.0)))


def load_sequence(ds_dir: Path, name: str | None = None, camera: str | None = None,
                  max_frames: int | None = None) -> Sequence:
    """A dataset (rendered, or a user's recording in the same format) as a :class:`Sequence`: the frames of
    ``camera`` (default: the section 2.5 camera, else the dataset's first colour camera; at most ``max_frames``)
    are read into memory."""
    from sensors.formats.dataset import Dataset

    ds = Dataset(ds_dir)
    names = ds.camera_sensors()
    camera = camera or (CAMERA if CAMERA in names else (names or [None])[0])
    if camera is None:
        raise InputError(str(Path(ds_dir) / "manifest.json"), "streams.camera", "the dataset has no colour-camera stream")
    frames = []
    for f in ds.camera_frames(camera):
        frames.append(f)
        if max_frames is not None and len(frames) >= max_frames:
            break
    if len(frames) < 2:
        raise InputError(str(ds_dir), f"streams.camera.{camera}", f"expected at least 2 frames, got {len(frames)}")
    by_t = {round(g.t, 6): g for g in ds.ground_truth() if g.object_id == TARGET_ID}
    images, points = [], []
    for f in frames:
        g = by_t.get(round(f.t, 6))
        images.append(None if g is None else g.image)
        points.append(None if g is None or g.position_rig_m is None else (g.position_rig_m[0], g.position_rig_m[1]))
    ir = sorted(ds.ir_readings(), key=lambda r: r.t)
    dt = np.diff([f.t for f in frames])
    fps = float(1.0 / np.median(dt)) if dt.size else 30.0
    return Sequence(name or Path(ds_dir).name, frames, ir, ds.rig, images, points, fps, camera)
