"""``depthfusion ir ...``: the IR-array algorithms on recorded or simulated logs.

Sub-commands:

* ``ir classify LOG.csv --rig RIG.toml`` -- section 2.3 motion direction of
  every cluster in a log (``--events``: one row per motion event instead);
* ``ir train --out DIR`` -- train a motion-direction model from synthetic
  data into ``DIR/ir_direction_knn.json`` (or ``.npz``).

The group is extensible: append a ``register(subparsers)`` function to
:data:`SUBCOMMANDS`, or put a module ``scenarios/cli/ir_<name>.py`` that
defines ``register_ir(subparsers)`` (and no top-level ``register``); both
are picked up when the parser is built.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from pathlib import Path

from scenarios.cli.common import add_json, add_out, add_quiet, add_seed, add_workers
from sensors.errors import InputError
from sensors.validation import dumps_strict

ORDER = 30

CLASSIFY_DESCRIPTION = (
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
    "readings (--event-label refit) or by a vote of its windows weighted by readings "
    "(--event-label vote). --events --motion keeps only the recording's motion (the moving event with the "
    "most readings), the end-to-end answer 'depthfusion experiment ir-direction' scores."
)

CLASSIFY_EPILOG = (
    "The log is a CSV with columns t (s), sensor (names from the rig), range_m and/or voltage_v; "
    "see sensors/formats/irlog.py. Bad logs (text that is not UTF-8, a missing column, an unknown sensor, a NaN, "
    "infinite or negative value) are reported on one line naming the file, line and column, with exit status 2. "
    "Timing faults are repaired and reported as warning lines on stderr (and under 'faults' with --json): rows out "
    "of time order are sorted back, a row repeating an earlier row's time and sensor is dropped (the first kept; "
    "a repeat with other values is a conflict), and gaps (a sensor silent for more than 5x its sampling interval "
    "and 0.5 s) are listed. With --json the output is an object: log, readings, faults, and clusters (or events)."
)


# --- ir classify --------------------------------------------------------------------

def register_classify(isub) -> None:
    from algorithms.classification.ir_direction import DEFAULT_EVENT_LABEL, EVENT_LABEL_METHODS, PipelineParams
    from algorithms.classification.ir_direction.constants import DEFAULT_BACKGROUND_MARGIN_M, DEFAULT_THRESHOLD_M, FT

    p = isub.add_parser("classify", help="label the motion direction of every cluster in an IR log (section 2.3)",
                        description=CLASSIFY_DESCRIPTION, epilog=CLASSIFY_EPILOG)
    p.add_argument("log", type=Path, metavar="LOG.csv", help="IR log (CSV: t, sensor, range_m and/or voltage_v)")
    p.add_argument("--rig", type=Path, required=True, metavar="RIG.toml",
                   help="rig description naming the log's sensors and their positions (e.g. scenarios/rigs/sec2_3.toml)")
    p.add_argument("--model", type=Path, default=None, metavar="FILE",
                   help="kNN model (.json or .npz) from 'depthfusion ir train' (default: the testbed's shipped model)")
    p.add_argument("--window", type=float, default=None, metavar="S",
                   help=f"window length in seconds (default: the model's, {PipelineParams.window_s})")
    p.add_argument("--hop", type=float, default=None, metavar="S",
                   help=f"hop between window starts in seconds (default: the model's, {PipelineParams.hop_s})")
    p.add_argument("--learn-background", type=float, default=None, metavar="S",
                   help=("learn each sensor's background (e.g. a wall) from the log's first S seconds, which "
                         f"must show the empty scene, and drop readings within {DEFAULT_BACKGROUND_MARGIN_M:g} m "
                         f"of it -- instead of the fixed {DEFAULT_THRESHOLD_M / FT:g} ft threshold"))
    p.add_argument("--events", action="store_true",
                   help=("one row per motion event instead of one per window cluster (the default stays "
                         "per-cluster); with --json a list of objects with t_start, t_end, range_m (mean), "
                         "lateral_m, label, n_readings, n_clusters and the refitted slopes"))
    p.add_argument("--event-label", choices=EVENT_LABEL_METHODS, default=DEFAULT_EVENT_LABEL,
                   help=("with --events, how an event is labelled: 'refit' classifies the slopes refitted on "
                         "the union of its readings, 'vote' takes the window label with the most readings "
                         f"(default: {DEFAULT_EVENT_LABEL})"))
    p.add_argument("--motion", action="store_true",
                   help=("with --events, only the recording's motion: the event with the most readings among "
                         "those not labelled stationary, or the biggest event if none moves (for a recording of "
                         "one person making one move, e.g. standing, walking away, standing again; no event: "
                         "nothing printed, an empty list with --json)"))
    add_json(p, "print a JSON list of clusters (t_start, t_end, range_m, lateral_m, label, ...), "
                "or of events with --events")
    add_quiet(p)
    p.set_defaults(func=_classify)


MAX_WINDOWS = 1_000_000
"""Most windows one ``ir classify`` run cuts a log into (each costs a few ms and some memory)."""


def _check_positive(value, name: str):
    if value is not None and not (value > 0 and math.isfinite(value)):
        raise InputError(name, None, f"expected a finite, positive number of seconds, got {value!r}")


def _check_windows(log, params, where: str) -> None:
    """The run's window count is bounded: a tiny --hop over a long log would need unbounded memory."""
    if len(log) == 0:
        return
    span = float(log.t.max() - log.t.min())
    n = span / params.hop_s
    if n > MAX_WINDOWS:
        raise InputError("--hop", None, f"{params.hop_s:g} s over the {span:g} s of {where} gives {n:.3g} windows, "
                                        f"more than the limit of {MAX_WINDOWS:g}: use a larger --hop")


def _warn_faults(faults, where) -> None:
    import sys

    for msg in faults.messages():
        print(f"depthfusion: warning: {where}: {msg}", file=sys.stderr)


def _classify(args) -> int:
    from algorithms.classification.ir_direction import BackgroundFilter, DirectionPipeline, motion_event
    from scenarios.models import load_ir_direction_model
    from sensors.formats.irlog import read_ir_csv_checked
    from sensors.rig import Rig

    _check_positive(args.window, "--window")
    _check_positive(args.hop, "--hop")
    _check_positive(args.learn_background, "--learn-background")
    if args.motion and not args.events:
        raise InputError("--motion", None, "needs --events (the motion is one of the events)")
    rig = Rig.load(args.rig)
    if not rig.ir_sensor:
        raise InputError(str(args.rig), "ir_sensor", "the rig has no IR sensor")
    log, faults = read_ir_csv_checked(args.log, rig)
    _warn_faults(faults, args.log)
    clf = load_ir_direction_model(args.model, progress=not (args.json or args.quiet))
    background = None
    if args.learn_background is not None:
        background = BackgroundFilter.from_rig(rig, mode="learned", learn_s=args.learn_background).fit(log)
    pipe = DirectionPipeline.from_classifier(rig, clf, background, window_s=args.window, hop_s=args.hop)
    _check_windows(log, pipe.params, args.log)
    if args.events:
        events = pipe.events(log, label_method=args.event_label)
        if args.motion:
            m = motion_event(events)
            events = [] if m is None else [m]
        rows = [e.to_dict() for e in events]
    else:
        rows = [c.to_dict() for c in pipe.classify(log)]
    if args.json:
        key = "events" if args.events else "clusters"
        print(dumps_strict({"log": str(args.log), "readings": len(log), "faults": faults.to_dict(), key: rows},
                           indent=2))
        return 0
    windows = f"windows of {pipe.params.window_s:g} s every {pipe.params.hop_s:g} s"
    if args.events:
        what = ("the motion event" if rows else "no motion event") if args.motion else \
            f"{len(rows)} event{'' if len(rows) == 1 else 's'}"
        print(f"{args.log}: {len(log)} readings, {what} ({windows}, labelled by {args.event_label})")
        _print_events(rows)
    else:
        print(f"{args.log}: {len(log)} readings, {len(rows)} clusters ({windows})")
        _print_clusters(rows)
    return 0


def _print_events(rows: list[dict]) -> None:
    if not rows:
        return
    print(f"{'t_start':>8s} {'t_end':>7s} {'range_m':>8s} {'lateral_m':>9s} {'n':>4s} {'win':>3s} "
          f"{'x-t m/s':>8s} {'y-t m/s':>8s}  label")
    for r in rows:
        print(f"{r['t_start']:8.2f} {r['t_end']:7.2f} {r['range_m']:8.2f} {r['lateral_m']:9.3f} "
              f"{r['n_readings']:4d} {r['n_clusters']:3d} {r['x_slope_mps']:8.2f} {r['y_slope_mps']:8.2f}  "
              f"{r['label']}")


def _print_clusters(rows: list[dict]) -> None:
    if not rows:
        return
    print(f"{'t_start':>8s} {'t_end':>7s} {'range_m':>8s} {'lateral_m':>9s} {'n':>3s} "
          f"{'x-t m/s':>8s} {'y-t m/s':>8s}  label")
    for r in rows:
        print(f"{r['t_start']:8.2f} {r['t_end']:7.2f} {r['range_m']:8.2f} {r['lateral_m']:9.3f} {r['n_readings']:3d} "
              f"{r['x_slope_mps']:8.2f} {r['y_slope_mps']:8.2f}  {r['label']}")


# --- ir train -------------------------------------------------------------------------

def register_train(isub) -> None:
    from algorithms.classification.ir_direction import DEFAULT_K, DISSERTATION_KS
    from scenarios.models import IR_DIRECTION_NAME, IR_DIRECTION_PER_CLASS, IR_DIRECTION_SEED, MODEL_FORMATS

    p = isub.add_parser(
        "train",
        help="train a section 2.3 motion-direction kNN model from simulated walks",
        description=(
            "Simulate --per-class instances of each of the seven motion classes on the section 2.3 rig "
            "(PyBullet walkers, wall at 12.5 ft), extract the slope features of each motion's cluster and "
            f"fit a kNN classifier. The model is written as data into DIR/{IR_DIRECTION_NAME}.json (or .npz "
            "with --format npz), never pickle, replacing a model of that name there; use it with "
            f"'depthfusion ir classify --model DIR/{IR_DIRECTION_NAME}.json'. "
            "'--out scenarios/models' with the defaults retrains the shipped model."
        ),
    )
    add_out(p, required=True, what=f"write the model {IR_DIRECTION_NAME}.json (or .npz) here")
    p.add_argument("--format", choices=MODEL_FORMATS, default=MODEL_FORMATS[0],
                   help=f"model file format (default: {MODEL_FORMATS[0]})")
    add_seed(p, default=IR_DIRECTION_SEED, what="seed of the synthetic data")
    p.add_argument("--per-class", type=int, default=IR_DIRECTION_PER_CLASS, metavar="N",
                   help=f"instances per class (default: {IR_DIRECTION_PER_CLASS})")
    p.add_argument("--k", type=int, default=DEFAULT_K, choices=DISSERTATION_KS,
                   help=f"neighbours of the kNN (default: {DEFAULT_K})")
    add_workers(p, what="simulation processes (the model does not depend on it)")
    add_json(p, "print what was written as JSON (model, k, n_instances, n_missed, training_accuracy)")
    add_quiet(p)
    p.set_defaults(func=_train)


def _train(args) -> int:
    from scenarios.models import save_ir_direction_model, train_ir_direction_model

    if args.per_class < 1:
        raise InputError("--per-class", None, f"expected at least 1 instance per class, got {args.per_class}")
    if args.workers < 1:
        raise InputError("--workers", None, f"expected at least 1 process, got {args.workers}")
    if args.out.exists() and not args.out.is_dir():
        raise InputError(str(args.out), None, "expected a directory for the model, found a file")
    clf = train_ir_direction_model(seed=args.seed, per_class=args.per_class, k=args.k,
                                   progress=not (args.quiet or args.json), workers=args.workers)
    path = save_ir_direction_model(clf, args.out, args.format)
    info = {"model": str(path), "k": clf.k, "n_instances": int(len(clf.y_)), "n_missed": clf.meta["n_missed"],
            "training_accuracy": clf.score(clf.X_, clf.y_)}
    if args.json:
        print(dumps_strict(info, indent=2))
    else:
        print(f"wrote {path}: kNN k={clf.k} on {info['n_instances']} instances "
              f"({info['n_missed']} missed), training accuracy {100 * info['training_accuracy']:.1f} %")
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
