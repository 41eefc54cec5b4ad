"""The section 3 occlusion scenarios (Figs. 19-25): loading, rendering, datasets.

Scenario files live in ``scenarios/xz/*.toml`` (schema
:mod:`sim.indoor.config`, with an inline ``[rig]`` holding one
``[[rig.camera]]`` of ``kind = "rgbd"``). The person with id ``"target"`` is
the one to track; every other person (and every static occluder) is a
potential occluder. Lighting changes are part of the camera's
``params.lighting`` (see :mod:`sim.lighting`).

:func:`run_xz_scenario` renders a scenario into RGB-D frames and ground
truth in memory (in ``workers`` processes), :func:`iter_xz_scenario` frame by
frame; :func:`generate_xz_dataset` writes it as a dataset
directory (``rgbd/<camera>/`` + ``groundtruth.csv``). Frames are at
``t_k = k / fps`` (s) for ``t_k < duration_s``. Ground truth: one
:class:`sensors.GroundTruth` per person and static occluder per frame, at the
frame's ``t``, with the camera's image truth in ``extra`` (``camera``,
``box_xyxy``, ``visible_box_xyxy``, ``visible_fraction``, ``xz_m``,
``camera_xyz_m``, ``visible_pixels``, ``full_pixels``, ``in_view``; see
:mod:`sim.kinect`) and ``extra["target"] = True`` on the target.

Determinism: frame ``k``'s noise comes from
``numpy.random.default_rng(SeedSequence([seed, k]))``, so the output is the
same bit for bit whatever the number of worker processes.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from sensors.errors import InputError
from sensors.records import GroundTruth, RGBDFrame
from sensors.rig import CameraSpec, Rig
from sim.indoor.config import IndoorScenario

XZ_DIR = Path(__file__).resolve().parent / "xz"
TARGET_ID = "target"


def shipped_xz_scenarios() -> list[Path]:
    """The scenario files of ``scenarios/xz/``, sorted by name."""
    return sorted(XZ_DIR.glob("*.toml"))


def load_xz_scenario(scenario) -> tuple[IndoorScenario, Rig, str, str]:
    """``(scenario, rig, source text, where)`` from a path, a name in ``scenarios/xz``,
    a :class:`scenarios.loader.LoadedScenario` or an :class:`IndoorScenario` with an inline rig."""
    from scenarios.loader import LoadedScenario, load_scenario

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
    if not any(c.kind == "rgbd" for c in rig.camera):
        raise InputError(where, "rig.camera", "the rig has no camera of kind 'rgbd'")
    if TARGET_ID not in {p.id for p in sc.person}:
        raise InputError(where, "person", f"no person with id {TARGET_ID!r} (the target to track)")
    from sim.kinect import KinectCamera

    for i, spec in enumerate(rig.camera):
        if spec.kind == "rgbd":
            try:  # validates params (names, fps, lighting) without rendering anything
                KinectCamera(spec, rig.pose)
            except InputError as exc:
                raise InputError(where, f"rig.camera[{i}].{exc.field or 'params'}", exc.message) from None
    return sc, rig, text, where


def rgbd_camera(rig: Rig, name: str | None = None) -> CameraSpec:
    for c in rig.camera:
        if c.kind == "rgbd" and (name is None or c.name == name):
            return c
    raise InputError(rig.name, "camera", f"no rgbd camera{' ' + repr(name) if name else ''} in the rig")


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Frame times (s): ``k / fps`` for every ``k`` with ``k / fps < duration_s``."""
    n = int(np.ceil(duration_s * fps - 1e-9))
    return np.arange(n) / fps


def frame_rng(seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))


class _Renderer:
    """A private PyBullet client with the scenario's scene and the camera, in one process."""

    def __init__(self, scenario: IndoorScenario, rig: Rig, camera: str | None, camera_params: dict):
        from sim._pybullet import p
        from sim.indoor.scene import Scene
        from sim.kinect import KinectCamera

        self.p = p
        self.client = p.connect(p.DIRECT)
        try:
            self.scene = Scene(scenario, self.client)
            self.cam = KinectCamera(rgbd_camera(rig, camera), rig.pose, **camera_params)
            self.cam.annotate_scene(self.scene)
        except BaseException:
            p.disconnect(physicsClientId=self.client)
            raise
        self.objects = [(h.id, h.body, "person", h) for h in self.scene.humans]
        names = self.scene.body_names
        self.objects += [(names[b], b, "occluder", None) for _, b in self.scene.occluders]

    def plan(self, times) -> None:
        if hasattr(self.scene, "plan"):
            self.scene.plan(np.asarray(times, dtype=float))

    def close(self):
        try:
            self.p.disconnect(physicsClientId=self.client)
        except Exception:
            pass

    def frame(self, index: int, t: float, seed: int) -> tuple[RGBDFrame, list[GroundTruth]]:
        self.scene.pose_at(t)
        r = self.cam.render(self.client)
        frame = self.cam.frame(t, r, frame_rng(seed, index))
        truth = []
        for oid, body, cls, human in self.objects:
            kw = {}
            if human is not None and human.state is not None:
                _, vel, hdg, _ = human.state
                kw = {"velocity_mps": (float(vel[0]), float(vel[1]), 0.0), "heading_rad": hdg}
            elif human is None:
                kw = {"velocity_mps": (0.0, 0.0, 0.0)}
            g = self.cam.ground_truth(self.client, t, oid, body, r, cls, **kw)
            g.extra["target"] = oid == TARGET_ID
            g.extra["frame"] = int(index)
            truth.append(g)
        return frame, truth


# --- worker-process entry points (module level, so they can be pickled) -----------------------------
_WORKER_RENDERER: dict = {}
"""In a worker process: the one renderer it keeps between chunks of the same job."""


class _renderer_for:
    """Context: a fresh renderer here (``cache=False``), or the worker's cached one."""

    def __init__(self, scenario, rig, camera, camera_params, items, cache: bool):
        self.args, self.items, self.cache = (scenario, rig, camera, camera_params), items, cache

    def __enter__(self) -> _Renderer:
        import json

        if not self.cache:
            self.r = _Renderer(*self.args)
        else:
            sc, rig, camera, params = self.args
            key = (sc.model_dump_json(), rig.model_dump_json(), camera, json.dumps(params, sort_keys=True, default=str))
            if _WORKER_RENDERER.get("key") != key:
                if "r" in _WORKER_RENDERER:
                    _WORKER_RENDERER["r"].close()
                _WORKER_RENDERER.update(key=key, r=_Renderer(*self.args))
            self.r = _WORKER_RENDERER["r"]
        self.r.plan([t for _, t in self.items])
        return self.r

    def __exit__(self, *exc):
        if not self.cache:
            self.r.close()


def _render_chunk(scenario, rig, camera, camera_params, seed, items, cache=False):
    with _renderer_for(scenario, rig, camera, camera_params, items, cache) as r:
        return [(i, *r.frame(i, t, seed)) for i, t in items]


def _write_chunk(scenario, rig, camera, camera_params, seed, items, out_dir, sensor, cache=False):
    from sensors.rgbd_io import RGBDStreamWriter

    w = RGBDStreamWriter(out_dir, sensor)
    out = []
    with _renderer_for(scenario, rig, camera, camera_params, items, cache) as r:
        for i, t in items:
            f, truth = r.frame(i, t, seed)
            w.write_at(i, f)
            out.append((i, f.t, truth))
        return out, r.cam.intrinsics, r.cam.extrinsics


def _plan(scenario: IndoorScenario, rig: Rig, camera, camera_params, frames) -> list[tuple[int, float]]:
    spec = rgbd_camera(rig, camera)
    fps = float({**spec.params, **camera_params}.get("fps", 30.0))
    times = frame_times(scenario.scenario.duration_s, fps)
    if frames is None:
        idx = range(len(times))
    elif isinstance(frames, int):
        idx = range(min(frames, len(times)))
    else:
        idx = [int(i) for i in frames if 0 <= int(i) < len(times)]
    return [(i, float(times[i])) for i in idx]


def _map(fn, chunks, workers: int, progress: bool, total: int, desc: str):
    """Run ``fn(*chunk)`` for every chunk, in ``workers`` processes (1 = here)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="frame", disable=not progress, leave=False)
    results = []
    try:
        if workers <= 1:
            for ch in chunks:
                results.append(fn(*ch))
                bar.update(len(ch[5]))
        else:
            with cf.ProcessPoolExecutor(max_workers=workers, mp_context=_mp_context()) as ex:
                futs = [ex.submit(fn, *ch) for ch in chunks]
                sizes = {fu: len(ch[5]) for fu, ch in zip(futs, chunks)}
                for fu in cf.as_completed(futs):
                    fu.result()
                    bar.update(sizes[fu])
                results = [fu.result() for fu in futs]
    finally:
        bar.close()
    return results


def _mp_context():
    """``fork`` where available: each worker opens its own PyBullet client, so nothing
    of the parent's is shared, and scripts need no ``__main__`` guard; else ``spawn``."""
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


def _chunks(items, workers: int, size: int = 8):
    """Contiguous chunks of about ``size`` frames (a worker builds its scene once per chunk;
    in one process, chunks of 30 frames keep the progress bar moving for little cost)."""
    if workers <= 1:
        return [items[i:i + 30] for i in range(0, len(items), 30)] or [items]
    size = max(1, min(size, -(-len(items) // workers)))
    return [items[i:i + size] for i in range(0, len(items), size)]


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
    items = _plan(sc, rig, camera, camera_params, frames)
    chunks = [(sc, rig, camera, camera_params, seed, ch, workers > 1) for ch in _chunks(items, workers)]
    results = _map(_render_chunk, chunks, workers, progress, len(items), f"render {sc.scenario.name}")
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
    items = _plan(sc, rig, camera, camera_params, frames)
    with _renderer_for(sc, rig, camera, camera_params, items, cache=False) as r:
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
    from sensors.dataset import DatasetContents, write_dataset_files
    from sim import source_fingerprint
    from sensors.rgbd_io import RGBDStreamWriter

    sc, rig, text, _ = load_xz_scenario(scenario)
    seed = sc.scenario.seed if seed is None else int(seed)
    spec = rgbd_camera(rig, camera)
    items = _plan(sc, rig, camera, camera_params, frames)
    out_dir = Path(out_dir)
    with atomic_dir(out_dir, overwrite=overwrite) as tmp:
        chunks = [(sc, rig, camera, camera_params, seed, ch, tmp, spec.name, workers > 1) for ch in _chunks(items, workers)]
        results = _map(_write_chunk, chunks, workers, progress, len(items), f"generate {sc.scenario.name}")
        w = RGBDStreamWriter(tmp, spec.name)
        truth: list[GroundTruth] = []
        for rows, intr, extr in results:
            for i, t, tr in rows:
                w.add(i, t, intr, extr)
                truth.extend(tr)
        truth.sort(key=lambda g: (g.t, g.object_id))
        entry = w.finish()
        ir = []
        if rig.ir_sensor:
            from sim.indoor.simulation import run_scenario

            t_last = max((t for _, t in items), default=0.0)
            ir = [r for r in run_scenario(sc, rig, seed)[0] if r.t <= t_last + 1e-9]
        contents = DatasetContents(
            rig=rig, seed=seed, scenario_text=text, scenario=sc.model_dump(mode="json"), truth=truth, ir=ir,
            created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            rgbd_streams={spec.name: {**entry, "camera_params": {k: v for k, v in camera_params.items()}, "target": TARGET_ID}},
            generator={"sim_source_sha256": source_fingerprint()},
        )
        write_dataset_files(tmp, contents)
    return out_dir


def target_truth(truth: Sequence[GroundTruth], object_id: str = TARGET_ID) -> list[GroundTruth]:
    """The target's ground-truth records, in time order."""
    return sorted((g for g in truth if g.object_id == object_id), key=lambda g: g.t)
