"""``depthfusion ir ...``: the IR-array algorithms on recorded or simulated logs.

Sub-commands:

* ``ir classify LOG.csv --rig RIG.toml`` -- section 2.3 motion direction of
  every cluster in a log (``--events``: one row per motion event instead);
* ``ir train --out FILE`` -- train a motion-direction model from synthetic data.

The group is extensible: append a ``register(subparsers)`` function to
:data:`SUBCOMMANDS`, or put a module ``scenarios/commands/ir_<name>.py``
that defines ``register_ir(subparsers)`` (and no top-level ``register``);
both are picked up when the parser is built.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import sys
from pathlib import Path

from sensors.errors import InputError

ORDER = 30

DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "models" / "ir_direction_knn.json"
"""The model shipped with the testbed (trained by ``depthfusion ir train --seed 0``)."""


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "depthfusion"


# --- ir classify --------------------------------------------------------------------

def register_classify(isub) -> None:
    p = isub.add_parser(
        "classify",
        help="label the motion direction of every cluster in an IR log (section 2.3)",
        description=(
            "Run the section 2.3 pipeline over an IR log: out-of-range/background filtering "
            "(readings above 12 ft dropped), range histogram, iterative clustering (Eq. 2), time-domain "
            "merging (Eq. 3), x-t / y-t slope features and kNN, in windows of --window seconds every "
            "--hop seconds. By default prints every cluster of every window (the raw per-window output) with "
            "its time span, mean range, mean lateral position (rig frame, m) and label: away, towards, "
            "left_to_right, right_to_left, diagonal_left_to_right, diagonal_right_to_left or stationary. "
            "A motion is seen by several overlapping windows and the windows catching only its start or end "
            "(few readings) are often mislabelled; --events joins the clusters of one object into events "
            "(overlap or gap <= --hop, range and lateral change within a walker's reach by Eq. 3, cut where "
            "the object's motion changes for at least --window seconds, e.g. standing / walking away / "
            "standing) and gives one answer per event, by refitting the slopes on all of the event's "
            "readings (--event-label refit, default) or by a vote of its windows weighted by readings "
            "(--event-label vote)."
        ),
        epilog=(
            "The log is a CSV with columns t (s), sensor (names from the rig), range_m and/or voltage_v; "
            "see sensors/irlog.py. Bad logs (missing column, unknown sensor, NaN or negative range, time "
            "going backwards) are reported on one line with exit status 2."
        ),
    )
    p.add_argument("log", type=Path, metavar="LOG.csv", help="IR log (CSV: t, sensor, range_m and/or voltage_v)")
    p.add_argument("--rig", type=Path, required=True, metavar="RIG.toml",
                   help="rig description naming the log's sensors and their positions (e.g. scenarios/rigs/sec2_3.toml)")
    p.add_argument("--model", type=Path, default=None, metavar="FILE",
                   help="kNN model (.json or .npz) from 'depthfusion ir train' (default: the testbed's shipped model)")
    p.add_argument("--window", type=float, default=None, metavar="S",
                   help="window length in seconds (default: the model's, 1.0)")
    p.add_argument("--hop", type=float, default=None, metavar="S",
                   help="hop between window starts in seconds (default: the model's, 0.5)")
    p.add_argument("--learn-background", type=float, default=None, metavar="S",
                   help=("learn each sensor's background (e.g. a wall) from the log's first S seconds, which "
                         "must show the empty scene, and drop readings within 0.3 m of it -- instead of the "
                         "fixed 12 ft threshold"))
    p.add_argument("--events", action="store_true",
                   help=("one row per motion event instead of one per window cluster (the default stays "
                         "per-cluster); with --json a list of objects with t_start, t_end, range_m (mean), "
                         "lateral_m, label, n_readings, n_clusters and the refitted slopes"))
    p.add_argument("--event-label", choices=("refit", "vote"), default="refit",
                   help=("with --events, how an event is labelled: 'refit' (default) classifies the slopes "
                         "refitted on the union of its readings, 'vote' takes the window label with the most "
                         "readings"))
    p.add_argument("--json", action="store_true",
                   help="print a JSON list of clusters (t_start, t_end, range_m, lateral_m, label, ...), or of events with --events")
    p.set_defaults(func=_classify)


def load_default_model(progress: bool = False):
    """The shipped model, else one trained on first use and cached under ``~/.cache/depthfusion``."""
    from algorithms.classification.ir_direction import MotionDirectionClassifier

    if DEFAULT_MODEL.is_file():
        return MotionDirectionClassifier.load(DEFAULT_MODEL)
    cached = _cache_dir() / f"ir_direction_knn-{_code_key()}.json"
    if cached.is_file():
        return MotionDirectionClassifier.load(cached)
    print(f"depthfusion: no shipped model; training one from synthetic data (cached in {cached}) ...", file=sys.stderr)
    clf = train_model(seed=0, per_class=40, progress=progress)
    clf.save(cached)
    return clf


def _code_key() -> str:
    """A key that changes when the algorithm or the data generator changes."""
    from sensors.provenance import code_fingerprint

    return code_fingerprint("algorithms.classification.ir_direction", "scenarios.experiments.ir_direction.data")[:12]


def _check_positive(value, name: str):
    if value is not None and not value > 0:
        raise InputError(name, None, f"expected a positive number of seconds, got {value!r}")


def _classify(args) -> int:
    from algorithms.classification.ir_direction import BackgroundFilter, DirectionPipeline, MotionDirectionClassifier, PipelineParams
    from sensors.formats.irlog import read_ir_csv
    from sensors.rig import Rig

    _check_positive(args.window, "--window")
    _check_positive(args.hop, "--hop")
    _check_positive(args.learn_background, "--learn-background")
    rig = Rig.load(args.rig)
    if not rig.ir_sensor:
        raise InputError(str(args.rig), "ir_sensor", "the rig has no IR sensor")
    log = read_ir_csv(args.log, rig)
    clf = MotionDirectionClassifier.load(args.model) if args.model is not None else load_default_model(progress=not args.json)
    params = PipelineParams(**{k: v for k, v in (clf.meta.get("pipeline") or {}).items()
                               if k in PipelineParams.__dataclass_fields__})
    if args.window is not None:
        params.window_s = float(args.window)
    if args.hop is not None:
        params.hop_s = float(args.hop)
    background = None
    if args.learn_background is not None:
        background = BackgroundFilter.from_rig(rig, mode="learned", learn_s=float(args.learn_background)).fit(log)
    pipe = DirectionPipeline(rig, params, background=background, classifier=clf)
    if args.events:
        rows = [e.to_dict() for e in pipe.events(log, label_method=args.event_label)]
        if args.json:
            print(json.dumps(rows, indent=2))
            return 0
        print(f"{args.log}: {len(log)} readings, {len(rows)} event{'' if len(rows) == 1 else 's'} "
              f"(windows of {params.window_s:g} s every {params.hop_s:g} s, labelled by {args.event_label})")
        if rows:
            print(f"{'t_start':>8s} {'t_end':>7s} {'range_m':>8s} {'lateral_m':>9s} {'n':>4s} {'win':>3s} "
                  f"{'x-t m/s':>8s} {'y-t m/s':>8s}  label")
            for r in rows:
                print(f"{r['t_start']:8.2f} {r['t_end']:7.2f} {r['range_m']:8.2f} {r['lateral_m']:9.3f} "
                      f"{r['n_readings']:4d} {r['n_clusters']:3d} {r['x_slope_mps']:8.2f} {r['y_slope_mps']:8.2f}  "
                      f"{r['label']}")
        return 0
    clusters = pipe.classify(log)
    rows = [c.to_dict() for c in clusters]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{args.log}: {len(log)} readings, {len(rows)} clusters "
          f"(windows of {params.window_s:g} s every {params.hop_s:g} s)")
    if rows:
        print(f"{'t_start':>8s} {'t_end':>7s} {'range_m':>8s} {'lateral_m':>9s} {'n':>3s} "
              f"{'x-t m/s':>8s} {'y-t m/s':>8s}  label")
        for r in rows:
            print(f"{r['t_start']:8.2f} {r['t_end']:7.2f} {r['range_m']:8.2f} {r['lateral_m']:9.3f} {r['n_readings']:3d} "
                  f"{r['x_slope_mps']:8.2f} {r['y_slope_mps']:8.2f}  {r['label']}")
    return 0


# --- ir train -------------------------------------------------------------------------

def register_train(isub) -> None:
    p = isub.add_parser(
        "train",
        help="train a section 2.3 motion-direction kNN model from simulated walks",
        description=(
            "Simulate --per-class instances of each of the seven motion classes on the section 2.3 rig "
            "(PyBullet walkers, wall at 12.5 ft), extract the slope features of each motion's cluster and "
            "fit a kNN classifier. The model is written as data (JSON, or npz if FILE ends in .npz), never "
            "pickle; use it with 'depthfusion ir classify --model FILE'."
        ),
    )
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="where to write the model (.json or .npz)")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic data (default 0)")
    p.add_argument("--per-class", type=int, default=40, metavar="N", help="instances per class (default 40)")
    p.add_argument("--k", type=int, default=5, choices=(1, 3, 5), help="neighbours of the kNN (default 5)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="simulate in N processes (default 1)")
    p.set_defaults(func=_train)


def train_model(seed: int = 0, per_class: int = 40, k: int = 5, progress: bool = False, workers: int = 1):
    """Simulate, featurise and fit; the fitted :class:`MotionDirectionClassifier`."""
    import numpy as np

    from algorithms.classification.ir_direction import MotionDirectionClassifier, PipelineParams
    from scenarios.experiments.ir_direction.data import make_dataset

    params = PipelineParams()
    X, y, _ = make_dataset(per_class, seed=seed, params=params, progress=progress, workers=workers)
    ok = np.all(np.isfinite(X), axis=1)
    meta = {"pipeline": params.to_dict(), "seed": seed, "per_class": per_class,
            "n_missed": int((~ok).sum()), "trained_by": "depthfusion ir train"}
    return MotionDirectionClassifier(k=k, meta=meta).fit(X[ok], y[ok])


def _train(args) -> int:
    if args.per_class < 1:
        raise InputError("--per-class", None, f"expected at least 1 instance per class, got {args.per_class}")
    if args.per_class * 7 < args.k:
        raise InputError("--per-class", None, f"too few instances for k={args.k}")
    if args.out.suffix not in (".json", ".npz"):
        raise InputError(str(args.out), None, "expected a .json or .npz model file name")
    clf = train_model(seed=args.seed, per_class=args.per_class, k=args.k, progress=True, workers=args.workers)
    clf.save(args.out)
    n = len(clf.y_)
    print(f"wrote {args.out}: kNN k={clf.k} on {n} instances "
          f"({clf.meta['n_missed']} missed), training accuracy {100 * clf.score(clf.X_, clf.y_):.1f} %")
    return 0


# --- the group ------------------------------------------------------------------------

SUBCOMMANDS = [register_classify, register_train]
"""Registrars of the ``ir`` sub-commands; other modules may append theirs."""


def _discovered() -> list:
    import scenarios.cli as pkg

    out = []
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith("ir_"):
            mod = importlib.import_module(f"{pkg.__name__}.{info.name}")
            if hasattr(mod, "register_ir"):
                out.append(mod.register_ir)
    return out


def register(sub) -> None:
    p = sub.add_parser(
        "ir",
        help="IR-array algorithms on a log: motion-direction classification (section 2.3), ...",
        description="The IR-array algorithms of chapter 2 applied to recorded or simulated IR logs.",
    )
    isub = p.add_subparsers(dest="ir_command", metavar="COMMAND", parser_class=type(p))
    isub.required = True
    for reg in [*SUBCOMMANDS, *_discovered()]:
        reg(isub)
