"""How big a dataset a scenario asks for, checked before anything is simulated.

:func:`estimate_indoor` / :func:`estimate_highway` add up, per stream, ``duration x rate x record size``:

* IR: ``ceil(duration_s x sample_rate_hz)`` ticks x sensors x :data:`IR_READING_BYTES`, plus one ground-truth
  row (:data:`TRUTH_ROW_BYTES`) per person (and the platform) per tick;
* a camera: ``ceil(duration_s x fps)`` frames x ``width x height`` x bytes per pixel (3 for colour, 5 for
  RGB-D: colour plus 16-bit depth), uncompressed, plus a ground-truth row per person and occluder per frame;
* highway: ``frames`` x the camera's pixels x 3, plus the radar's range profiles.

The sizes are upper bounds of what the run holds and writes (PNG compresses below the raw figure).
:func:`check_budget` turns an estimate above the limit (:data:`MAX_DATASET_GIB` by default, the ``generate
--max-gib`` flag) into one :class:`sensors.InputError` naming the file and the field of the largest stream,
so a typo such as ``fps = 1e6`` or ``duration_s = 3600`` with a 4K camera fails at once instead of filling
the memory or the disk hours later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sensors.errors import InputError

MAX_DATASET_GIB = 4.0
"""Default limit (GiB) of a dataset's estimated size."""
IR_READING_BYTES = 320
"""Bytes one IR reading takes while a run collects it (the Python record) and in ``ir.csv``."""
TRUTH_ROW_BYTES = 1200
"""Bytes one ground-truth record takes while a run collects it and in ``groundtruth.csv`` (with image truth)."""
GIB = 1024**3


@dataclass(frozen=True)
class Stream:
    """One stream's share of the estimate: the field that sets its size, a description, bytes."""

    field: str
    what: str
    bytes: float


def _fps(spec, defaults: dict) -> float:
    v = {**defaults, **spec.params}.get("fps", 30.0)
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) and v > 0 else 0.0


def estimate_indoor(scenario, rig) -> list[Stream]:
    """The streams of an indoor scenario (:class:`sim.indoor.config.IndoorScenario`) with ``rig``."""
    from sim.indoor.color_camera import DEFAULT_PARAMS as RGB_DEFAULTS
    from sim.indoor.kinect import DEFAULT_PARAMS as RGBD_DEFAULTS

    duration = scenario.scenario.duration_s
    bodies = len(scenario.person) + (scenario.platform is not None)
    out = []
    rate = rig.ir_model.sample_rate_hz
    ticks = math.ceil(duration * rate)
    if rig.ir_sensor or not rig.camera:
        n = len(rig.ir_sensor)
        out.append(Stream("rig.ir_model.sample_rate_hz",
                          f"IR: {ticks} ticks ({duration} s x {rate} Hz) x {n} sensors",
                          ticks * (n * IR_READING_BYTES + bodies * TRUTH_ROW_BYTES)))
    for i, cam in enumerate(rig.camera):
        fps = _fps(cam, RGBD_DEFAULTS if cam.kind == "rgbd" else RGB_DEFAULTS)
        frames = math.ceil(duration * fps)
        per_px = 5 if cam.kind == "rgbd" else 3
        annotated = len(scenario.person) + len(scenario.occluder) + (scenario.platform is not None)
        out.append(Stream(f"rig.camera[{i}].params.fps",
                          f"camera {cam.name!r}: {frames} frames ({duration} s x {fps} Hz) x "
                          f"{cam.width}x{cam.height} px x {per_px} B",
                          frames * (cam.width * cam.height * per_px + annotated * TRUTH_ROW_BYTES)))
    return out


def estimate_highway(scenario) -> list[Stream]:
    """The streams of a highway scenario (:class:`sim.highway.config.HighwayScenario`)."""
    rig = scenario.sensor_rig
    frames = scenario.traffic.frames
    out = []
    for i, cam in enumerate(rig.camera):
        out.append(Stream("traffic.frames", f"camera {cam.name!r}: {frames} frames x {cam.width}x{cam.height} px "
                                            f"x 3 B", frames * cam.width * cam.height * 3.0))
    for i, radar in enumerate(rig.radar):
        max_range = float(radar.params.get("max_range_m", 150.0))
        bins = 4 * max_range / 0.15  # oversampled range bins of the 0.15 m resolution, complex float64 at most
        out.append(Stream("traffic.frames", f"radar {radar.name!r}: {frames} profiles", frames * bins * 16.0))
    return out


def check_budget(streams: list[Stream], where: str, max_gib: float = MAX_DATASET_GIB) -> float:
    """The estimated size (GiB) of ``streams``; an :class:`InputError` naming the largest stream's field when
    it is above ``max_gib``."""
    total = sum(s.bytes for s in streams) / GIB
    if total > max_gib:
        big = max(streams, key=lambda s: s.bytes)
        raise InputError(where, big.field,
                         f"the dataset would take about {total:.3g} GiB, above the limit of {max_gib:g} GiB "
                         f"(largest stream: {big.what}); shorten scenario.duration_s, lower the rate or the "
                         f"resolution, or raise the limit with --max-gib")
    return total
