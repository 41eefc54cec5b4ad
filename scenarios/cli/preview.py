"""``depthfusion preview SCENARIO.toml [--out PNG] [--json]``: a scenario's plan, visibility and warnings."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scenarios.cli.common import add_json, add_seed

ORDER = 12
LIGHT = True
"""Imports nothing heavy at registration: the CLI may register this command alone (it must start fast)."""


def register(sub) -> None:
    p = sub.add_parser(
        "preview",
        help="draw a scenario's plan and visibility timelines and warn about likely mistakes (no render, < 2 s)",
        description=(
            "Draw SCENARIO.toml without rendering it, into one PNG. Indoor scenarios: a top-down plan (room, "
            "occluders, every person's path with a tick every second, the rig or the platform's path, each IR "
            "beam and each camera's field of view) and, per camera, every person's visible fraction over time "
            "from a low-resolution geometric pass, the target's full occlusions shaded red and partial ones "
            "orange (full below 10 %, partial below 95 % visible, as the rendered ground truth). Highway "
            "scenarios: the first frame's plan of lanes, vehicles (which are detections, hidden, cut by the image "
            "border, too small, returning to the radar) and the radar and camera coverage, with a sketch of the "
            "camera image. Warnings (also on stderr): the description promises an occlusion the geometry does "
            "not give, the target is not fully visible in the first frame, a person leaves the room or walks "
            "through an occluder or another person."),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="an indoor or highway scenario file")
    p.add_argument("--out", type=Path, default=None, metavar="PNG",
                   help="the picture to write (default: <scenario name>-preview.png in the current directory)")
    add_seed(p, default=None, what="seed of the platform jitter (indoor) or the traffic (highway)")
    add_json(p, "print the warnings and the occlusion intervals (s) as JSON on stdout")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from scenarios.authoring.preview import preview

    res = preview(args.scenario, args.out, args.seed)
    for w in res.warnings:
        print(f"depthfusion: warning: {w}", file=sys.stderr)
    if args.json:
        print(json.dumps(res.summary, indent=2))
        return 0
    print(f"wrote {res.out}")
    for cam, people in res.summary.get("cameras", {}).items():
        for pid, s in people.items():
            full = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in s["full_s"]) or "never"
            part = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in s["partial_s"]) or "never"
            print(f"{cam:10s} {pid:12s} fully occluded: {full} s; partly: {part} s")
    for frame in res.summary.get("frames", []):
        print(f"frame {frame['frame']} (t = {frame['t']:.2f} s): {frame['detections']} detections, "
              f"{frame['radar_returns']} radar returns, {len(frame['vehicles'])} vehicles")
    return 0
