"""RGB-D scenario files (``scenarios/xz/``) -> frames in memory or dataset directories.

:func:`load_xz_scenario` accepts a path, a shipped name (``"fig24_static_occluder"``),
a :class:`scenarios.datasets.loader.LoadedScenario` or an in-memory
:class:`sim.indoor.config.IndoorScenario` with an inline rig;
:func:`run_xz_scenario` renders it into RGB-D frames and ground truth in
memory, :func:`iter_xz_scenario` frame by frame, and :func:`generate_xz_dataset`
writes it as a dataset directory (``rgbd/<camera>/`` + ``groundtruth.csv``,
plus ``ir.csv`` when the rig has IR sensors). Rendering is
:mod:`sim.indoor.rgbd`'s; chunks of frames go to worker processes through
:func:`scenarios.parallel.parallel_map`. :func:`export_ptb` writes a dataset's
RGB-D stream and its target's visible boxes as a Princeton RGB-D Tracking
Benchmark sequence (:mod:`sensors.formats.ptb`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator, Sequence

from scenarios import DATA_DIR
from scenarios.datasets.loader import LoadedScenario, load_scenario
from scenarios.parallel import parallel_map
from sensors.errors import InputError
from sensors.records import GroundTruth, RGBDFrame
from sensors.rig import Rig
from sim.indoor.config import IndoorScenario
from sim.indoor.rgbd import (
    TARGET_ID,
    check_rgbd_scenario,
    plan_frames,
    render_chunk,
    renderer_for,
    rgbd_camera,
    write_chunk,
)

XZ_DIR = DATA_DIR / "xz"


def shipped_xz_scenarios() -> list[Path]:
    """The scenario files of ``scenarios/xz/``, sorted by name."""
    return sorted(XZ_DIR.glob("*.toml"))


def load_xz_scenario(scenario) -> tuple[IndoorScenario, Rig, str, str]:
    """``(scenario, rig, source text, where)`` from a path, a name in ``scenarios/xz``,
    a :class:`LoadedScenario` or an :class:`IndoorScenario` with an inline rig."""
    if isinstance(scenario, (str, Path)):
        path = Path(scenario)
        if not path.exists() and (XZ_DIR / f"{path.name}.toml").exists() and path.suffix != ".toml":
            path = XZ_DIR / f"{path.name}.toml"
        ls = load_scenario(path)
        sc, rig, text, where = ls.scenario, ls.rig, ls.text, str(path)
    elif isinstance(scenario, LoadedScenario):
        sc, rig, text, where = scenario.scenario, scenario.rig, scenario.text, str(scenario.path)
    elif isinstance(scenario, IndoorScenario):
        if scenario.rig is None:
            raise InputError(scenario.scenario.name, "rig", "an in-memory scenario needs an inline [rig]")
        sc, rig, text, where = scenario, scenario.rig, "", scenario.scenario.name
    else:
        raise TypeError(f"not a scenario: {type(scenario).__name__}")
    check_rgbd_scenario(sc, rig, where)
    return sc, rig, text, where


def frame_chunks(items, workers: int, size: int = 8):
    """Contiguous chunks of about ``size`` frames (a worker builds its scene once per chunk;
    in one process, chunks of 30 frames keep the progress bar moving for little cost)."""
    if workers <= 1:
        return [items[i:i + 30] for i in range(0, len(items), 30)] or [items]
    size = max(1, min(size, -(-len(items) // workers)))
    return [items[i:i + size] for i in range(0, len(items), size)]


class ChunkSink:
    """Takes the chunk results of a stream's ``write_chunk`` as they finish (a ``parallel_map`` ``on_result``)
    and, in chunk order, adds their frames to the stream's index writer ``stream`` and their ground truth to
    ``groundtruth.csv`` (sorted by time, then object id) -- then drops them, so memory does not grow with
    the recording's length. ``truth.count`` is the number of records written."""

    def __init__(self, stream, directory: Path):
        from sensors.formats.groundtruth import GroundTruthCSVWriter

        self.stream = stream
        self.truth = GroundTruthCSVWriter(Path(directory) / "groundtruth.csv")
        self._pending: dict = {}
        self._next = 0

    def __call__(self, k: int, result) -> None:
        self._pending[k] = result
        while self._next in self._pending:
            rows, intr, extr = self._pending.pop(self._next)
            self._next += 1
            for i, t, tr in rows:
                self.stream.add(i, t, intr, extr)
                self.truth.write(sorted(tr, key=lambda g: g.object_id))
            rows.clear()  # parallel_map keeps the result object: empty it so its records can go

    def close(self) -> None:
        self.truth.close()


def write_chunks(write_chunk, chunks: list, stream, directory: Path, *, workers: int, progress: bool,
                 desc: str) -> int:
    """Run a stream's ``write_chunk`` over ``chunks`` (argument tuples whose 6th item is the chunk's frames) in
    ``workers`` processes, streaming the index rows into ``stream`` and the truth into ``directory``'s
    ``groundtruth.csv`` as they finish (:class:`ChunkSink`); returns the number of truth records written."""
    sink = ChunkSink(stream, directory)
    try:
        parallel_map(write_chunk, chunks, workers=workers, progress=progress, unit="frame",
                     weights=[len(c[5]) for c in chunks], desc=desc, on_result=sink)
    finally:
        sink.close()
    return sink.truth.count


def run_xz_scenario(
    scenario,
    seed: int | None = None,
    *,
    frames: int | Sequence[int] | None = None,
    camera: str | None = None,
    workers: int = 1,
    progress: bool = False,
    **camera_params,
) -> tuple[list[RGBDFrame], list[GroundTruth]]:
    """Render a scenario: ``(frames, truth)`` sorted by time.

    ``frames``: all (default), the first N, or explicit frame indices;
    ``seed`` defaults to the scenario's; ``workers`` > 1 renders in that many
    processes; ``camera_params`` override the camera's ``params`` (e.g.
    ``noise=False``, ``fps=15``, a smaller resolution is set in the rig).
    """
    sc, rig, _, _ = load_xz_scenario(scenario)
    seed = sc.scenario.seed if seed is None else int(seed)
    items = plan_frames(sc, rig, camera, camera_params, frames)
    chunks = [(sc, rig, camera, camera_params, seed, ch, workers > 1) for ch in frame_chunks(items, workers)]
    results = parallel_map(render_chunk, chunks, workers=workers, progress=progress, unit="frame",
                           weights=[len(c[5]) for c in chunks], desc=f"render {sc.scenario.name}")
    rows = sorted((row for res in results for row in res), key=lambda r: r[0])
    return [r[1] for r in rows], [g for r in rows for g in r[2]]


def iter_xz_scenario(
    scenario,
    seed: int | None = None,
    *,
    frames: int | Sequence[int] | None = None,
    camera: str | None = None,
    **camera_params,
) -> Iterator[tuple[RGBDFrame, list[GroundTruth]]]:
    """Render a scenario frame by frame in this process: yields ``(frame, truth of that frame)``.

    The same frames and truth as :func:`run_xz_scenario`, without holding them all in memory.
    """
    sc, rig, _, _ = load_xz_scenario(scenario)
    seed = sc.scenario.seed if seed is None else int(seed)
    items = plan_frames(sc, rig, camera, camera_params, frames)
    with renderer_for(sc, rig, camera, camera_params, items, cache=False) as r:
        for i, t in items:
            yield r.frame(i, t, seed)


def generate_xz_dataset(
    scenario,
    out_dir: str | Path,
    seed: int | None = None,
    progress: bool = True,
    *,
    workers: int = 1,
    frames: int | Sequence[int] | None = None,
    camera: str | None = None,
    overwrite: bool = False,
    **camera_params,
) -> Path:
    """Write a scenario's RGB-D stream and ground truth as a dataset in ``out_dir`` (atomic). A rig that also
    has IR sensors gets their readings too (``ir.csv``, simulated in a separate pass with the same seed, up to
    the last frame written; the ground truth is the camera frames')."""
    from datetime import datetime, timezone

    from sensors.atomic import atomic_dir
    from sensors.formats.dataset import DatasetContents, write_dataset_files
    from sim import source_fingerprint
    from sensors.formats.rgbd import RGBDStreamWriter

    sc, rig, text, _ = load_xz_scenario(scenario)
    seed = sc.scenario.seed if seed is None else int(seed)
    spec = rgbd_camera(rig, camera)
    items = plan_frames(sc, rig, camera, camera_params, frames)
    out_dir = Path(out_dir)
    with atomic_dir(out_dir, overwrite=overwrite) as tmp:
        chunks = [(sc, rig, camera, camera_params, seed, ch, tmp, spec.name, workers > 1) for ch in frame_chunks(items, workers)]
        w = RGBDStreamWriter(tmp, spec.name)
        n_truth = write_chunks(write_chunk, chunks, w, tmp, workers=workers, progress=progress,
                               desc=f"generate {sc.scenario.name}")
        entry = w.finish()
        ir = []
        if rig.ir_sensor:
            from sim.indoor.simulation import run_scenario

            t_last = max((t for _, t in items), default=0.0)
            ir = [r for r in run_scenario(sc, rig, seed)[0] if r.t <= t_last + 1e-9]
        contents = DatasetContents(
            rig=rig, seed=seed, scenario_text=text, scenario=sc.model_dump(mode="json"), truth_written=n_truth,
            ir=ir, created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            rgbd_streams={spec.name: {**entry, "camera_params": {k: v for k, v in camera_params.items()}, "target": TARGET_ID}},
            generator={"sim_source_sha256": source_fingerprint()},
        )
        write_dataset_files(tmp, contents)
    return out_dir


def target_truth(truth: Sequence[GroundTruth], object_id: str = TARGET_ID) -> list[GroundTruth]:
    """The target's ground-truth records, in time order."""
    return sorted((g for g in truth if g.object_id == object_id), key=lambda g: g.t)


def ptb_truth_boxes(truth: Sequence[GroundTruth], times, target: str, camera: str, where: str) -> list:
    """The target's visible box (px) at every frame time ``times`` (s) as the Princeton benchmark annotates it:
    ``None`` when it is fully occluded or out of view (see :func:`_hidden`). A frame without ground truth
    for the target is an ``InputError``."""
    by_t = {}
    for g in truth:
        if g.object_id == target and (g.image is None or (g.image.camera or camera) == camera):
            by_t[round(g.t, 6)] = g
    if not by_t:
        raise InputError(where, "groundtruth.csv", f"no ground truth for target {target!r} seen by camera {camera!r}")
    boxes = []
    for t in times:
        g = by_t.get(round(t, 6))
        if g is None:
            raise InputError(where, "groundtruth.csv", f"no ground truth for {target!r} at the frame time t={t}")
        boxes.append(None if g.image is None or _hidden(g.image) else g.image.visible_box_xyxy)
    return boxes


def _hidden(image) -> bool:
    """The benchmark marks a frame NaN when the target cannot be seen: nothing visible, or ``occlusion`` is
    ``"full"`` (visible fraction below ``sim.indoor.kinect.FULL_OCCLUSION_BELOW``) or ``"out_of_view"``;
    without an occlusion label, a visible fraction of 0."""
    if image.visible_box_xyxy is None:
        return True
    if image.occlusion is not None:
        return image.occlusion in ("full", "out_of_view")
    vf = image.visible_fraction
    return vf is not None and not math.isnan(float(vf)) and float(vf) <= 0.0


def export_ptb(dataset: str | Path, out: str | Path, *, camera: str | None = None, target: str = TARGET_ID,
               overwrite: bool = False) -> tuple[int, int]:
    """Write the RGB-D stream ``camera`` (default: the first) of ``dataset`` and ``target``'s boxes as the PTB
    sequence directory ``out`` (atomic); ``(frames written, frames without a visible target)``."""
    from sensors.formats.dataset import Dataset
    from sensors.formats.ptb import write_ptb

    ds = Dataset(dataset)
    camera = camera or (ds.rgbd_sensors() or [None])[0]
    # frame times from the index (cheap); the images are streamed one at a time by write_ptb
    times = [t for _, t, _, _ in ds.rgbd_index(camera)]
    boxes = ptb_truth_boxes(ds.ground_truth(), times, target, camera, str(dataset))
    if boxes[0] is None:
        raise InputError(str(dataset), target, "the target is not visible in the first frame, so PTB's init.txt "
                                               "cannot be written")
    write_ptb(out, ds.rgbd_frames(camera), boxes, boxes[0], overwrite=overwrite)
    return len(boxes), sum(b is None for b in boxes)
