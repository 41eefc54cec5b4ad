"""``generation_cost``: how RGB-D dataset generation time and peak memory grow with people, image size and duration.

Each point generates one dataset of a synthetic scene -- the shipped Kinect-on-a-table rig
(:data:`BASE`) with ``people`` people each on a random walk inside its own patch of the room --
with :func:`scenarios.datasets.rgbd.generate_xz_dataset` in one worker, in a fresh interpreter,
and reports that process's wall time per frame (ms) and its peak resident memory (MiB,
``VmHWM``). Two points run at a time, one per core of the 2-core machine (the dearest first), so the
benchmark keeps both cores busy; each point's process is single-threaded. Three curves, each varying one
factor from :data:`DEFAULTS`:

* people 1 to 10 (512x424, 5 s at 30 Hz);
* image size 256x212 to 1024x848 (3 people);
* duration 10 s to 10 min (3 people, 256x212 at 5 Hz, so the 10-minute point is 3,000 frames).

The value is the duration curve's memory ratio: peak memory of the 10-minute dataset over
the 10-second one (target <= 1.1: flat). Frames are written as they are made; the ground-truth
records are kept until ``groundtruth.csv`` is written at the end, so that is what grows.
:func:`plot` draws the three curves (``reproduce`` puts the figure in the report).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULTS = {"people": 3, "width": 512, "height": 424, "duration_s": 5.0, "fps": 30.0}
PEOPLE = (1, 4, 10)
SIZES = ((256, 212), (512, 424), (1024, 848))
DURATIONS_S = (10.0, 100.0, 600.0)
DURATION_FPS, DURATION_SIZE = 5.0, (256, 212)
TARGET_MEMORY_RATIO = 1.1

BASE = """[scenario]
name = "cost_curve"
description = "generation-cost benchmark scene"
duration_s = {duration_s}
seed = 5

[rig]
name = "kinect-table"
[[rig.camera]]
name = "kinect"
kind = "rgbd"
position_m = [0.0, 0.0, 1.0]
width = {width}
height = {height}
hfov_deg = 70.6
vfov_deg = 60.0
min_range_m = 0.5
max_range_m = 4.5
[rig.camera.params]
fps = {fps}

[room]
x_min_m = -3.5
x_max_m = 3.5
y_min_m = -1.0
y_max_m = 5.5
"""

PERSON = """
[[person]]
id = "{pid}"
height_m = {height}
shoulder_width_m = 0.45
shirt_color = [{shirt}]
[person.trajectory]
kind = "random_walk"
start_m = [{x}, {y}]
bounds_m = [[{x0}, {x1}], [{y0}, {y1}]]
duration_s = {duration_s}
seed = {seed}
"""


def scenario_text(people: int, width: int, height: int, duration_s: float, fps: float) -> str:
    """A scenario of ``people`` (1-10) walkers, each in its own 1.1 m x 1.0 m patch of a 5 x 2 grid 1.8-4.6 m
    in front of the camera, for ``duration_s`` (s) at ``fps`` (Hz); image ``width`` x ``height`` (px)."""
    if not 1 <= people <= 10:
        raise ValueError(f"people: expected 1..10, got {people}")
    text = BASE.format(duration_s=duration_s, width=width, height=height, fps=fps)
    for i in range(people):
        col, row = i % 5, i // 5
        x0, y0 = -3.0 + 1.25 * col, 1.8 + 1.8 * row
        shirt = ", ".join(f"{0.2 + 0.07 * ((i * k) % 10):.2f}" for k in (3, 5, 7))
        text += PERSON.format(pid="target" if i == 0 else f"p{i}", height=1.6 + 0.03 * i, shirt=shirt,
                              x=x0 + 0.55, y=y0 + 0.5, x0=x0, x1=x0 + 1.1, y0=y0, y1=y0 + 1.0,
                              duration_s=duration_s, seed=i + 1)
    return text


def measure(**point) -> dict:
    """Generate the dataset of one point here; ``{"ms_per_frame", "peak_mib", "frames"}``."""
    import time

    from scenarios.datasets.rgbd import generate_xz_dataset

    tmp = Path(tempfile.mkdtemp(prefix="df-cost-"))
    try:
        path = tmp / "scene.toml"
        path.write_text(scenario_text(**point), encoding="utf-8")
        t0 = time.perf_counter()
        out = generate_xz_dataset(path, tmp / "ds", progress=False)
        wall = time.perf_counter() - t0
        frames = len(list((out / "rgbd" / "kinect" / "color").iterdir()))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"ms_per_frame": 1000.0 * wall / max(frames, 1), "peak_mib": _peak_kib() / 1024.0, "frames": frames}


def _peak_kib() -> float:
    """This process's peak resident memory (KiB): ``VmHWM`` of its own address space. (``ru_maxrss`` would
    not do: Linux carries it over a fork and an exec, so a child started from a big parent reports the
    parent's size.)"""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1])
    except OSError:  # pragma: no cover - not Linux
        pass
    import resource

    return float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def _fresh(point: dict) -> dict:
    """:func:`measure` in a fresh interpreter (so each point's peak memory is its own)."""
    code = f"import json; from scenarios.bench.cost import measure; print(json.dumps(measure(**{point!r})))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    return {**point, **json.loads(out.stdout.strip().splitlines()[-1])}


def _cost(point: dict) -> float:
    """A point's frames times its pixels, a little more per person: its relative cost, to start the dearest first."""
    return point["duration_s"] * point["fps"] * point["width"] * point["height"] * (1 + point["people"] / 10)


def generation_cost(parallel: int = 2) -> dict:
    """The three curves; ``parallel`` points at a time, each in a fresh single-threaded interpreter (one core
    each on the 2-core machine), the dearest first."""
    from concurrent.futures import ThreadPoolExecutor

    dw, dh = DURATION_SIZE
    people = [{**DEFAULTS, "people": n} for n in PEOPLE]
    sizes = [{**DEFAULTS, "width": w, "height": h} for w, h in SIZES]
    durations = [{**DEFAULTS, "width": dw, "height": dh, "fps": DURATION_FPS, "duration_s": d} for d in DURATIONS_S]
    points = people + sizes + durations
    with ThreadPoolExecutor(max(1, parallel)) as pool:      # threads only wait for their subprocess
        dearest_first = sorted(range(len(points)), key=lambda i: -_cost(points[i]))
        futures = {i: pool.submit(_fresh, points[i]) for i in dearest_first}
        measured = [futures[i].result() for i in range(len(points))]
    people, sizes, durations = (measured[:len(people)], measured[len(people):len(people) + len(sizes)],
                                measured[len(people) + len(sizes):])
    ratio = durations[-1]["peak_mib"] / durations[0]["peak_mib"]
    return {
        "value": round(ratio, 3),
        "unit": "peak memory, 10-min / 10-s dataset",
        "target": f"<= {TARGET_MEMORY_RATIO}",
        "meets_target": ratio <= TARGET_MEMORY_RATIO,
        "ratio": round(durations[-1]["ms_per_frame"] / durations[0]["ms_per_frame"], 3),
        "note": (f"ms/frame {people[0]['ms_per_frame']:.0f} -> {people[-1]['ms_per_frame']:.0f} for 1 -> 10 people "
                 f"(512x424); {sizes[0]['ms_per_frame']:.0f} -> {sizes[-1]['ms_per_frame']:.0f} for 256x212 -> "
                 f"1024x848; peak {durations[0]['peak_mib']:.0f} -> {durations[-1]['peak_mib']:.0f} MiB for a "
                 f"10 s -> 10 min dataset ({durations[-1]['frames']} frames); ratio = ms/frame at 10 min over "
                 f"10 s; {parallel} points at a time, each in a fresh one-worker interpreter"),
        "curves": {"people": people, "image_size": sizes, "duration": durations},
    }


def plot(result: dict, out_dir: Path) -> str | None:
    """``bench_generation_cost.png`` in ``out_dir`` from a :func:`generation_cost` result; its file name."""
    curves = result.get("curves")
    if not curves:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    specs = [("people", [p["people"] for p in curves["people"]], "people in the scene"),
             ("image_size", [p["width"] * p["height"] / 1e6 for p in curves["image_size"]], "image size (Mpixel)"),
             ("duration", [p["duration_s"] / 60 for p in curves["duration"]], "duration (min; 256x212 at 5 Hz)")]
    for ax, (key, xs, label) in zip(axes, specs):
        pts = curves[key]
        ax.plot(xs, [p["ms_per_frame"] for p in pts], "o-", color="tab:blue")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per frame", color="tab:blue")
        ax2 = ax.twinx()
        ax2.plot(xs, [p["peak_mib"] for p in pts], "s--", color="tab:red")
        ax2.set_ylabel("peak memory (MiB)", color="tab:red")
        ax2.set_ylim(bottom=0)
        ax.set_ylim(bottom=0)
    fig.suptitle("RGB-D dataset generation cost (one worker)")
    fig.tight_layout()
    name = "bench_generation_cost.png"
    fig.savefig(out_dir / name, dpi=110)
    plt.close(fig)
    return name


BENCHMARKS = {"generation_cost": generation_cost}
PLOTS = {"generation_cost": plot}
