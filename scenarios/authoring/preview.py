"""``depthfusion preview SCENARIO.toml``: see a scenario before rendering it (well under 2 s, no PyBullet render).

:func:`preview` reads an indoor or a highway scenario and writes one PNG:

* indoor -- the top-down plan and, per camera, the visibility timeline of every person
  (:mod:`scenarios.authoring.indoor_plan`, from the geometric pass of :mod:`scenarios.authoring.visibility`),
  for a rig with IR sensors what each beam's axis meets (:mod:`scenarios.authoring.ir_beams`), with the
  warnings of :mod:`scenarios.authoring.checks` printed under them;
* highway -- the first frame's plan of lanes, vehicles and radar/camera coverage and a sketch of the camera
  image with the detection rule applied (:mod:`scenarios.authoring.highway_plan`).

It returns a :class:`Preview`: the warnings, a JSON-ready ``summary`` (per camera and person the full and
partial occlusion and out-of-view intervals, s; per IR sensor the runs of what its axis meets; for highway
scenes, per frame every vehicle's fate) and
``plan_px``, the map from plan coordinates (world, m) to the PNG's pixels (x right, y down) that tests use.
"""

from __future__ import annotations

import os
import tempfile
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

DPI = 100
"""Dots per inch of the preview PNG."""
TRACK_HZ = 20.0
"""Sampling rate of the people's tracks for the plan and the checks (Hz)."""


@dataclass
class Preview:
    """What :func:`preview` made: ``kind`` ("indoor" or "highway"), the PNG path, the warnings, a JSON-ready
    ``summary`` and ``plan_px(x_m, y_m) -> (col, row)`` (PNG pixels of a plan point)."""

    kind: str
    scenario: str
    out: Path
    warnings: list[str] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    plan_px: Callable | None = None


def _figure(figsize: tuple[float, float]):
    """A matplotlib figure of ``figsize`` (inches) at :data:`DPI` drawn by Agg, without pyplot (faster to import,
    no global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def temporary_beside(out: Path, suffix: str) -> Path:
    """A new empty file beside ``out`` (same directory, so a rename onto ``out`` is atomic), readable as an
    ordinary new file would be (``mkstemp`` makes it private)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=suffix, prefix=f".{out.stem}-", dir=out.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return Path(tmp)


def save_png_atomically(fig, out: Path) -> None:
    """Save ``fig`` to ``out`` through a temporary file in the same directory and a rename."""
    tmp = temporary_beside(out, ".png")
    try:
        fig.savefig(tmp, dpi=DPI)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _pixel_map(fig, ax) -> Callable:
    """``(x, y) -> (col, row)`` pixels of the saved PNG for data coordinates of ``ax``."""
    height = fig.get_size_inches()[1] * DPI
    trans = ax.transData.frozen()

    def plan_px(x: float, y: float) -> tuple[int, int]:
        px, py = trans.transform((x, y))
        return int(round(px)), int(round(height - py))

    return plan_px


def _footer(fig, lines: list[str], top: float) -> None:
    text = "\n".join(textwrap.fill(f"WARNING: {w}", 170) for w in lines) if lines else "no warnings"
    fig.text(0.01, top, text, fontsize=7, va="top", color="#b00000" if lines else "#2a7a2a")


def indoor_preview(path: Path, out: Path, seed: int | None = None) -> Preview:
    """The indoor preview of ``path`` into ``out`` (see the module docstring)."""
    from scenarios.authoring.bodies import person_track
    from scenarios.authoring.checks import indoor_warnings, target_id
    from scenarios.authoring.ir_beams import beam_hits
    from scenarios.authoring.visibility import camera_times, visibility_timeline
    from scenarios.datasets.loader import load_scenario
    from sim.indoor.frames import frame_times
    from sim.indoor.platform import RigMotion

    loaded = load_scenario(path)
    sc, rig = loaded.scenario, loaded.rig
    seed = sc.scenario.seed if seed is None else int(seed)
    t_plan = frame_times(sc.scenario.duration_s, TRACK_HZ)
    plan_tracks = [person_track(p, t_plan, with_parts=False) for p in sc.person]
    timelines = [visibility_timeline(sc, rig, cam, [person_track(p, camera_times(sc, cam)) for p in sc.person], seed)
                 for cam in rig.camera]
    warnings = indoor_warnings(sc, plan_tracks, timelines)
    tid = target_id(sc)
    motion = RigMotion(rig, sc.platform, seed)
    rig_path = np.array([motion.state(float(tt))[0] for tt in t_plan]) if motion.moving else None
    hits = beam_hits(sc, rig, plan_tracks, seed, t_plan) if rig.ir_sensor else None
    plan_px = _indoor_figure(out, sc, rig, plan_tracks, timelines, hits, warnings, tid, rig_path,
                             motion.rig_pose(0.0))
    summary = {"kind": "indoor", "scenario": sc.scenario.name, "target": tid, "out": str(out), "warnings": warnings,
               "cameras": {tl.camera: {pid: {"full_s": _rounded(tl.intervals(pid, "full")),
                                             "partial_s": _rounded(tl.intervals(pid, "partial")),
                                             "out_of_view_s": _rounded(tl.intervals(pid, "out_of_view")),
                                             "first_frame_visible_fraction": round(float(tl.fraction[pid][0]), 3),
                                             "min_visible_fraction": round(float(np.min(tl.fraction[pid])), 3)}
                                       for pid in tl.fraction}
                           for tl in timelines}}
    if hits is not None:
        summary["ir"] = {name: _ir_summary(hits.t, hits.what[i]) for i, name in enumerate(hits.sensors)}
    return Preview("indoor", sc.scenario.name, out, warnings, summary, plan_px)


def _rounded(intervals) -> list[tuple[float, float]]:
    """Intervals (s) to the millisecond, for the JSON."""
    return [(round(a, 3), round(b, 3)) for a, b in intervals]


def _indoor_figure(out: Path, sc, rig, tracks, timelines, hits, warnings, tid, rig_path, rig_pose0) -> Callable:
    """Draw and save the indoor preview; returns the plan's pixel map."""
    from scenarios.authoring.indoor_plan import draw_ir, draw_plan, draw_timeline

    n = max(1, len(timelines) + (hits is not None))
    foot = 0.35 + 0.13 * len(warnings)
    fig = _figure((13, max(5.0, 2.3 * n + 1.0) + foot))
    bottom = foot / fig.get_size_inches()[1]
    gs = fig.add_gridspec(n, 2, width_ratios=[1.0, 1.5], left=0.06, right=0.98, top=0.85, bottom=bottom + 0.06,
                          hspace=0.45, wspace=0.15)
    ax_plan = fig.add_subplot(gs[:, 0])
    draw_plan(ax_plan, sc, rig, tracks, rig_path, rig_pose0)
    for i, (tl, cam) in enumerate(zip(timelines, rig.camera)):
        draw_timeline(fig.add_subplot(gs[i, 1]), tl, tracks, tid, cam.params.get("lighting"))
    if hits is not None:
        draw_ir(fig.add_subplot(gs[n - 1, 1]), hits, sc, tracks)
    if not timelines and hits is None:
        ax = fig.add_subplot(gs[0, 1])
        ax.text(0.5, 0.5, "no camera and no IR sensor in the rig", ha="center", va="center")
        ax.set_axis_off()
    fig.axes[-1].set_xlabel("t (s)")
    title = f"{sc.scenario.name} ({sc.scenario.duration_s:g} s, rig {rig.name!r})"
    fig.suptitle(title + ("\n" + textwrap.fill(sc.scenario.description, 160) if sc.scenario.description else ""),
                 fontsize=9)
    _footer(fig, warnings, bottom + 0.02)
    save_png_atomically(fig, out)  # draws the figure once, at DPI: the plan's transform is then the PNG's
    plan_px = _pixel_map(fig, ax_plan)
    return plan_px


def _ir_summary(t: np.ndarray, what: np.ndarray) -> list[dict]:
    """The runs of one beam axis: ``[{"what", "from_s", "to_s"}]`` ("" = nothing within range)."""
    out, start = [], 0
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    for k in range(1, len(t) + 1):
        if k == len(t) or what[k] != what[start]:
            out.append({"what": str(what[start]), "from_s": round(float(t[start]), 3),
                        "to_s": round(float(t[k]) if k < len(t) else float(t[-1]) + dt, 3)})
            start = k
    return out


def default_out(path: Path) -> Path:
    """``<scenario file stem>-preview.png`` in the current directory."""
    return Path(f"{Path(path).stem}-preview.png")


def preview(path: str | Path, out: str | Path | None = None, seed: int | None = None) -> Preview:
    """Preview the scenario file ``path`` into the PNG ``out`` (default :func:`default_out`); ``seed``: the
    platform jitter's (indoor) or the traffic's (highway), default the scenario's own."""
    from scenarios.datasets.highway import is_highway_scenario
    from sensors.errors import InputError

    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "scenario file not found")
    out = Path(out) if out is not None else default_out(path)
    if out.suffix.lower() != ".png":
        raise InputError(str(out), None, "the preview is a PNG: give --out a file name ending in .png")
    if is_highway_scenario(path):
        from scenarios.authoring.highway_plan import highway_preview

        return highway_preview(path, out, seed)
    return indoor_preview(path, out, seed)
