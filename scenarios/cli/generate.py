"""``depthfusion generate SCENARIO.toml --out DIR [--seed N]`` and ``depthfusion generate --batch FILE --out DIR``."""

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
            "naming the file and field, exit status 2.\n\n"
            "With --batch FILE instead of a scenario, every (scenario file, seed) of a batch file becomes one "
            "dataset DIR/<name> (see scenarios/batches/ for an example and scenarios.datasets.batch for the "
            "format), made in --workers processes here or on a Dask cluster (--scheduler ADDRESS, or "
            "--scheduler local); datasets already made from the same scenario text, seed and simulator are "
            "kept, so rerunning an interrupted batch resumes it. DIR/batch.json indexes the datasets."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", type=Path, nargs="?", metavar="SCENARIO.toml",
                   help="scenario file (see scenarios/ir/, scenarios/xz/ and scenarios/highway/ for examples)")
    p.add_argument("--batch", type=Path, default=None, metavar="FILE",
                   help="a batch file (TOML: scenario files or glob patterns x seeds) instead of one scenario")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="dataset directory to create (with --batch: the directory the datasets go under)")
    add_seed(p, default=None, what="random seed ([scenario] seed in the file; not with --batch)")
    add_overwrite(p)
    add_workers(p, default=None, what="worker processes: rendering one scenario's camera frames (default 1), "
                                      "or a batch's datasets (default one per core; with --scheduler local, the "
                                      "number of Dask workers); the files are the same for any N")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --batch: make the datasets on a Dask cluster at ADDRESS (its workers need "
                        "depthfusion installed and must see --out), or 'local' for a LocalCluster here; start "
                        "your own workers with MALLOC_TRIM_THRESHOLD_ unset (Dask's default 65536 makes frame "
                        "generation about 2.5x slower; the local cluster leaves it out)")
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

    from sensors.errors import InputError

    if (args.scenario is None) == (args.batch is None):
        raise InputError("generate", None, "give either a SCENARIO.toml or --batch FILE")
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", None, f"expected at least 1 worker, got {args.workers}")
    if args.batch is not None:
        return _run_batch(args)
    if args.scheduler is not None:
        raise InputError("--scheduler", None, "only with --batch (one dataset runs here)")

    from scenarios.datasets.generate import DatasetWarning, generate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DatasetWarning)
        out = generate(args.scenario, args.out, args.seed, overwrite=args.overwrite, progress=not args.quiet,
                       workers=args.workers or 1, max_gib=args.max_gib)
    for w in caught:
        if issubclass(w.category, DatasetWarning):
            print(f"depthfusion: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    print(f"wrote {out}")
    return 0


def _run_batch(args) -> int:
    from scenarios.datasets.batch import check_scenarios, load_batch, run_batch
    from scenarios.parallel import default_workers
    from sensors.errors import InputError

    if args.seed is not None:
        raise InputError("--seed", None, "not with --batch: the batch file gives each scenario's seeds")
    tasks = load_batch(args.batch)
    check_scenarios(tasks)
    index = run_batch(tasks, args.out, workers=args.workers or default_workers(), scheduler=args.scheduler,
                      overwrite=args.overwrite, progress=not args.quiet, max_gib=args.max_gib)
    made = sum(d["status"] == "made" for d in index["datasets"])
    kept = len(index["datasets"]) - made
    print(f"wrote {args.out} ({made} datasets made, {kept} kept from an earlier run; "
          f"{index['wall_seconds']:.1f} s, {index['executor']['kind']} x {index['executor']['workers']})")
    return 0
