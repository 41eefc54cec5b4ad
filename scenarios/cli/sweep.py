"""``depthfusion sweep FILE``: an ablation over an experiment's options and seeds (see :mod:`scenarios.sweep`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.cli.common import add_out, add_overwrite, add_quiet, add_workers

ORDER = 25

_DESCRIPTION = """\
Run one experiment over the cartesian product of the option values in a sweep file's [grid],
for every seed in [sweep].seeds, and collect the metrics named in [sweep].metrics (dotted paths
into the experiment's result JSON; list items by index). Every (grid point, seed) is an
independent task: run here (--workers 1), in a local process pool (--workers N, default: one per
core), or on a Dask cluster (--scheduler ADDRESS, or --scheduler local for a LocalCluster on this
machine). The metrics of a task do not depend on where it ran.

With --out DIR every finished task is saved at once in a hidden journal beside DIR
(.DIR.sweep-journal/): a sweep that is interrupted or killed and run again with the same
file and --out runs only the tasks that had not finished, and says how many it skipped
(a changed sweep file or changed code starts afresh). A local worker process that dies has
its task run again (twice at most). When everything is done it writes, atomically:
  results.csv   one row per task: grid values, seed, each metric
  summary.csv   per grid point: mean, std (over seeds, ddof 1), min, max of each metric
  sweep.json    the sweep file text, the resolved options, the package version, the executor
  METRIC.png    each metric against the first grid axis (error bars: std over seeds)

Example sweep files: scenarios/sweeps/*.toml. Option names are the fields of the experiment's
config, e.g. box_noise_px for --box-noise-px ('depthfusion experiment NAME --help' lists them
with their defaults), validated by the same rules as on the command line.
"""


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="run an ablation: an experiment over a grid of its options and several seeds (local or Dask)",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", type=Path, help="sweep file (TOML), e.g. scenarios/sweeps/feedback_pf_coefficient.toml")
    add_out(p, what="write results.csv, summary.csv, sweep.json and the plots here")
    add_overwrite(p)
    add_workers(p, default=None, what="local worker processes (1 = run in this process); with --scheduler "
                                      "local, the number of Dask workers")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the tasks on a Dask distributed cluster at ADDRESS (e.g. tcp://host:8786; its "
                        "workers need depthfusion installed), or 'local' to start a LocalCluster here; start your "
                        "own workers with MALLOC_TRIM_THRESHOLD_ unset (Dask's default 65536 slows the "
                        "simulations that allocate images, frame generation about 2.5x; the local cluster leaves "
                        "it out)")
    p.add_argument("--dry-run", action="store_true", help="validate the file, list the tasks and exit")
    add_quiet(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    from scenarios import sweep as sw
    from sensors.errors import InputError

    spec = sw.load_sweep(args.file)
    tasks = spec.tasks()
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", None, f"expected at least 1 worker, got {args.workers}")
    if args.dry_run:
        print(f"{spec.path}: experiment {spec.experiment}, {len(spec.points)} grid point(s) x "
              f"{len(spec.seeds)} seed(s) = {len(tasks)} task(s); metrics: {', '.join(spec.metrics)}")
        for i, point in enumerate(spec.points):
            opts = ", ".join(f"{k}={v!r}" for k, v in spec.options(i).items()) or "(defaults)"
            print(f"  point {i}: {opts}")
        return 0
    if args.out is not None and args.out.exists() and not args.overwrite:
        raise FileExistsError(str(args.out))  # before hours of work, not after
    journal = None
    if args.out is not None:
        from scenarios.sweep.journal import Journal

        journal = Journal(spec, args.out)
    result = sw.run_sweep(spec, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet,
                          journal=journal)
    if journal is not None and journal.discarded:
        print(f"an earlier run's journal of another sweep file or other code ({journal.discarded} task(s)) "
              "was discarded")
    if result.skipped:
        print(f"resumed: {result.skipped} of {len(tasks)} task(s) were done already (from {journal.path}) "
              "and were skipped")
    print(sw.summary_text(spec, sw.summarise(spec, result)))
    ex = result.executor
    n = ex.get("workers")
    where = ex["kind"] + (f" ({n} worker{'s' if n != 1 else ''})" if n else "")
    print(f"{len(tasks)} tasks in {result.wall_seconds:.1f} s wall ({sum(result.task_seconds):.1f} s of task time), {where}")
    if args.out is not None:
        sw.write_outputs(spec, result, args.out, overwrite=args.overwrite)
        journal.remove()
        print(f"wrote {args.out}/ (results.csv, summary.csv, sweep.json, {len(spec.metrics)} plot(s))")
    return 0
