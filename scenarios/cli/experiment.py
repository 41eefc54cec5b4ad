"""``depthfusion experiment NAME``: run one experiment, print or write its metrics."""

from __future__ import annotations

import json
from pathlib import Path

from scenarios.experiments import experiments

ORDER = 20
from sensors.atomic import atomic_write_text


def register(sub) -> None:
    p = sub.add_parser(
        "experiment",
        help="run one of the dissertation's experiments and print its metrics",
        description="Run one experiment: simulate -> algorithm -> score. Prints a summary, or JSON with --json.",
    )
    esub = p.add_subparsers(dest="experiment", metavar="NAME", parser_class=type(p))
    esub.required = True
    for name, mod in experiments().items():
        ep = esub.add_parser(name, help=mod.HELP, description=mod.HELP)
        ep.add_argument("--seed", type=int, default=0, help="seed of the run's random generator (default 0)")
        ep.add_argument("--json", action="store_true", help="print the metrics as JSON on stdout")
        ep.add_argument("--out", type=Path, default=None, help="also write metrics JSON and plots into this directory")
        mod.add_arguments(ep)
        ep.set_defaults(func=_run, module=mod)


def _run(args) -> int:
    mod = args.module
    result = mod.run(args, progress=not args.json)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out / f"{mod.NAME}.json", json.dumps(result, indent=2, sort_keys=True) + "\n")
        atomic_write_text(args.out / f"{mod.NAME}.md", mod.report(result, args.out))
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
    else:
        print(mod.summary(result) if hasattr(mod, "summary") else json.dumps(result, indent=2, sort_keys=True))
    return 0
