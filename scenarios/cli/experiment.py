"""``depthfusion experiment NAME``: run one experiment, print or write its metrics."""

from __future__ import annotations

from scenarios.cli.common import add_json, add_out, add_quiet
from scenarios.experiments import experiments
from scenarios.experiments.base import add_config_arguments, config_from_args
from sensors.atomic import atomic_write_text
from sensors.validation import dumps_strict

ORDER = 20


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
        add_config_arguments(ep, mod.Config)
        add_json(ep, "print the metrics as JSON on stdout")
        add_out(ep, what=f"also write {name}.json (metrics), {name}.md (report section) and the plots")
        add_quiet(ep)
        ep.set_defaults(func=_run, module=mod)


def _run(args) -> int:
    mod = args.module
    config = config_from_args(mod.Config, args)
    result = mod.run(config, progress=not (args.json or args.quiet))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out / f"{mod.NAME}.json", dumps_strict(result, indent=2, sort_keys=True) + "\n")
        atomic_write_text(args.out / f"{mod.NAME}.md", mod.report(result, args.out))
    if args.json:
        print(dumps_strict(result, indent=2, sort_keys=True))
    else:
        print(mod.summary(result))
    return 0
