"""``depthfusion generate SCENARIO.toml --out DIR [--seed N]``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from scenarios.cli.common import add_overwrite, add_quiet, add_seed, add_workers
from scenarios.datasets.budget import MAX_DATASET_GIB

ORDER = 10


def register(sub) -> None:
    p = sub.add_parser(
        "generate",
        help="simulate a scenario file into a ground-truthed dataset directory",
        description=(
            "Simulate SCENARIO.toml and write a dataset directory. An indoor scenario (scenarios/ir/, "
            "scenarios/ir_array/, scenarios/xz/, scenarios/ir_camera/: a PyBullet scene with walking people, "
            "optionally a robot platform driving the rig) gives manifest.json "
            "(scenario, seed, package version, rig), ir.csv (t, sensor, voltage_v, range_m) and/or the RGB-D "
            "stream (rgbd/<camera>/) or the colour camera's frames (camera/<camera>/), and groundtruth.csv "
            "(with every person's image box and visible fraction per frame, and the platform's pose). A highway scenario (scenarios/highway/: highway-env "
            "traffic, section 4) gives one episode: groundtruth.csv (every vehicle, with its image box, visible "
            "fraction and true radar range in 'extra'), the forward camera's rendered frames with the "
            "ground-truth boxes as detections (camera/<camera>/) and the radar's range profiles and OS-CFAR "
            "returns (radar/<radar>/) -- the input of 'depthfusion associate'. "
            "The same scenario and seed give byte-identical files (only manifest.json's "
            "created_utc differs). The directory appears only once it is complete. Every number of the "
            "scenario and rig is checked before anything runs (finite, physically sensible, people and occluders "
            "inside the room and apart, the dataset's estimated size below --max-gib); a bad one is one line "
            "naming the file and field, exit status 2."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="scenario file (see scenarios/ir/, scenarios/xz/ and scenarios/highway/ for examples)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="dataset directory to create")
    add_seed(p, default=None, what="random seed ([scenario] seed in the file)")
    add_overwrite(p)
    add_workers(p, default=1, what="worker processes rendering camera frames (the files are the same for any N)")
    p.add_argument("--max-gib", type=_positive_gib, default=MAX_DATASET_GIB, metavar="GIB",
                   help="refuse, before simulating, a dataset whose estimated size (duration x rate x frame size) "
                        f"is above GIB gibibytes (default: {MAX_DATASET_GIB:g})")
    add_quiet(p)
    p.set_defaults(func=_run)


def _positive_gib(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of GiB > 0, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite number of GiB > 0, got {text!r}")
    return value


def _run(args) -> int:
    import warnings

    from scenarios.datasets.generate import DatasetWarning, generate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DatasetWarning)
        out = generate(args.scenario, args.out, args.seed, overwrite=args.overwrite, progress=not args.quiet,
                       workers=args.workers, max_gib=args.max_gib)
    for w in caught:
        if issubclass(w.category, DatasetWarning):
            print(f"depthfusion: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    print(f"wrote {out}")
    return 0
