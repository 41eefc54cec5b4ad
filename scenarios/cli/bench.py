"""``depthfusion bench``: speed benchmarks, each a ratio measured in one run."""

from __future__ import annotations

import argparse

from scenarios.cli.common import add_json, add_out
from sensors.validation import dumps_strict

ORDER = 95


def register(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="run the speed benchmarks (throughput and ratios to real time)",
        description=(
            "Run the speed benchmarks. Each reports its figure and, where it makes sense, a ratio "
            "measured in the same run (against real time or a reference implementation), because "
            "these machines are shared and absolute timings are noisy."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("names", nargs="*", help="benchmarks to run (default: all); see --list")
    p.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    add_json(p, "print the results as JSON")
    add_out(p, what="also write the results as bench.json")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from sensors.atomic import atomic_write_text
    from sensors.errors import InputError

    from scenarios.bench import benchmarks

    table = benchmarks()
    if args.list:
        for name in table:
            print(name)
        return 0
    names = args.names or list(table)
    for n in names:
        if n not in table:
            raise InputError("bench", None, f"unknown benchmark {n!r}; known: {', '.join(table) or '(none)'}")
    results = {}
    for n in names:
        if not args.json:
            print(f"running {n} ...", flush=True)
        results[n] = table[n]()
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out / "bench.json", dumps_strict(results, indent=2, sort_keys=True) + "\n")
    if args.json:
        print(dumps_strict(results, indent=2, sort_keys=True))
    else:
        print(f"{'benchmark':32s} {'value':>14s} {'unit':18s} {'target':>12s}  met  ratio / note")
        for n, r in results.items():
            extra = r.get("ratio", "")
            extra = f"{extra:.3g}" if isinstance(extra, float) else str(extra)
            if r.get("note"):
                extra = f"{extra}  {r['note']}".strip()
            print(f"{n:32s} {r['value']:14.4g} {r['unit']:18s} {r['target']:>12s}  {'yes' if r['meets_target'] else 'NO ':3s}  {extra}")
    return 0
