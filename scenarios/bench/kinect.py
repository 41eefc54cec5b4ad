"""``kinect_generate``: RGB-D frames generated per second for a section 3 scenario at 512x424.

Measured in one run on this machine:

* the full pipeline of :func:`scenarios.datasets.rgbd.generate_xz_dataset`
  (pose the scene, ray-cast 512x424 render, depth/colour noise, the ground
  truth with its full-silhouette passes, both PNGs written) over the
  crossing scenario of Fig. 20 (two people, a partial occlusion) with 2
  worker processes -- the benchmark's value;
* the same in a single process, for the parallel speed-up;
* the render alone (one process), with the ray caster and with TinyRenderer
  (``renderer = "tiny"``, the reference), for the renderer's own speed-up;
* the CPU time per frame (this process and its workers, ``os.times``),
  which bounds what two idle cores could do whatever else runs.

``ratio`` is the value over the camera's 30 Hz (1.0 = real time).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

SCENARIO = "fig20_crossing_partial"
CAMERA_HZ = 30.0


def _render_only(n: int, renderer: str) -> float:
    from scenarios.datasets.rgbd import load_xz_scenario
    from sim.indoor.rgbd import RGBDRenderer

    sc, rig, _, _ = load_xz_scenario(SCENARIO)
    r = RGBDRenderer(sc, rig, None, {"renderer": renderer})
    try:
        r.scene.pose_at(0.0)
        r.cam.render(r.client)
        t0 = time.perf_counter()
        for i in range(n):
            r.scene.pose_at(i / CAMERA_HZ)
            r.cam.render(r.client)
        return n / (time.perf_counter() - t0)
    finally:
        r.close()


def _generate(n: int | None, workers: int) -> tuple[float, float]:
    """``(frames per wall-clock second, CPU seconds per frame over this process and its workers)`` of writing
    ``n`` frames (None: the whole scenario) as a dataset."""
    import os

    from scenarios.datasets.rgbd import generate_xz_dataset, load_xz_scenario
    from sim.indoor.rgbd import plan_frames

    sc, rig, _, _ = load_xz_scenario(SCENARIO)
    last = len(plan_frames(sc, rig, None, {}, None)) - 1
    n = last + 1 if n is None else n
    tmp = Path(tempfile.mkdtemp(prefix="kinect-bench-"))
    try:
        # frames spread over the scenario so the occlusion (and its silhouette passes) is included
        frames = [int(round(i * last / max(n - 1, 1))) for i in range(n)]
        t0, c0 = time.perf_counter(), os.times()
        generate_xz_dataset(SCENARIO, tmp / "ds", frames=frames, workers=workers, progress=False)
        wall, c1 = time.perf_counter() - t0, os.times()
        cpu = (c1.user - c0.user) + (c1.system - c0.system) + (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        return n / wall, cpu / n
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _generate_fresh(workers: int) -> tuple[float, float]:
    """:func:`_generate` of the whole scenario in a fresh interpreter, as a user's run starts: its worker pool
    forks from a process that has not loaded OpenCV yet (see :mod:`scenarios.parallel`), whatever other
    benchmarks this process ran before."""
    import json
    import os
    import subprocess
    import sys

    code = f"from scenarios.bench.kinect import _generate; import json; print(json.dumps(_generate(None, {workers})))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    fps, cpu = json.loads(out.stdout.strip().splitlines()[-1])
    return fps, cpu


def kinect_generate() -> dict:
    render_fps = _render_only(60, "raycast")
    tiny_fps = _render_only(20, "tiny")
    one, _ = _generate_fresh(workers=1)
    two, cpu = _generate_fresh(workers=2)
    return {
        "value": round(two, 2),
        "unit": "frames/s (512x424, 2 worker processes, whole dataset written)",
        "target": ">= 60",
        "meets_target": two >= 60.0,
        "ratio": round(two / CAMERA_HZ, 3),
        "note": (
            f"{SCENARIO}: 2 workers {two:.1f} frames/s, 1 process {one:.1f} frames/s "
            f"(speed-up {two / one:.2f}x); the render alone {render_fps:.1f} frames/s with the ray caster, "
            f"{tiny_fps:.1f} with TinyRenderer ({render_fps / tiny_fps:.1f}x); "
            f"{1000 * cpu:.0f} CPU-ms per frame, so two idle cores could reach at most {2 / cpu:.1f} frames/s "
            f"(the wall-clock figures depend on how busy the shared machine is); "
            f"ratio = 2-worker rate / {CAMERA_HZ:.0f} Hz real time"
        ),
        "cpu_ms_per_frame": round(1000 * cpu, 1),
        "single_process_fps": round(one, 2),
        "render_only_fps": round(render_fps, 2),
        "tinyrenderer_render_only_fps": round(tiny_fps, 2),
        "renderer_speedup": round(render_fps / tiny_fps, 2),
    }


BENCHMARKS = {"kinect_generate": kinect_generate}
