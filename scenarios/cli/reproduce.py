"""``depthfusion reproduce``: the main job -- every experiment into ``results/REPORT.md``."""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import os
import time
import traceback
from pathlib import Path

from scenarios.cli.common import add_out, add_quiet, add_seed
from sensors.validation import dumps_strict

ORDER = 90


def register(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="run every experiment of the dissertation and write results/REPORT.md",
        description=(
            "The main job: simulate the shipped scenarios into datasets, run every registered "
            "experiment (see 'depthfusion experiment --help') with its defaults, and write "
            "REPORT.md with the dissertation's figures beside the testbed's measured ones, plus "
            "plots (PNG) and metrics (JSON) beside it."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_out(p, default=Path("results"), what="write REPORT.md, the plots and the metrics JSON here")
    add_seed(p, what="seed of every experiment")
    add_quiet(p)
    p.add_argument("--only", default=None, metavar="NAMES", help="comma-separated experiment names to run (default: all)")
    p.add_argument("--no-datasets", action="store_true", help="skip generating the shipped scenario datasets")
    p.add_argument("--no-bench", action="store_true", help="skip the speed benchmarks section")
    p.set_defaults(func=_run)


def _bench_section(out: Path) -> str:
    """Run every benchmark once and render them as a Markdown table (also bench.json)."""
    from scenarios.bench import benchmarks, plots
    from sensors.atomic import atomic_write_text

    results = {}
    for name, fn in benchmarks().items():
        print(f"== bench {name}", flush=True)
        try:
            results[name] = fn()
        except Exception as exc:  # a benchmark that cannot run is reported, not hidden
            results[name] = {"value": float("nan"), "unit": "", "target": "", "meets_target": False,
                             "note": f"failed: {type(exc).__name__}: {exc}"}
    atomic_write_text(out / "bench.json", dumps_strict(results, indent=2, sort_keys=True) + "\n")
    lines = ["## Speed benchmarks", "",
             "Measured in this run by `depthfusion bench` (2-core shared machine; ratios are measured "
             "within one run, against real time or a reference implementation).", "",
             "| benchmark | value | unit | target | met | ratio | note |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, r in results.items():
        ratio = r.get("ratio", "")
        ratio = f"{ratio:.3g}" if isinstance(ratio, float) else str(ratio)
        lines.append(f"| `{name}` | {r['value']:.4g} | {r['unit']} | {r['target']} | "
                     f"{'yes' if r['meets_target'] else '**no**'} | {ratio} | {r.get('note', '')} |")
    for name, fn in plots().items():
        if name in results:
            fig = fn(results[name], out)
            if fig:
                lines += ["", f"![{name}]({fig})"]
    return "\n".join(lines) + "\n"


def _cpu_s() -> float:
    """CPU seconds of this process and of every process under it, live or finished: worker pools fork from a
    forkserver (a child that reaps them), Dask workers from their nannies, so ``os.times()``'s children -- only
    those this process waited for itself -- would miss them."""
    import psutil

    me = psutil.Process()
    total = 0.0
    for proc in (me, *me.children(recursive=True)):
        try:
            t = proc.cpu_times()        # its own, and its reaped children's (which no live process counts)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue                    # ended meanwhile: its parent's reaped-children time has it
        total += t.user + t.system + t.children_user + t.children_system
    return total


class _Clock:
    """Wall and CPU seconds of each section of the run, in order (the report's first table)."""

    def __init__(self):
        self.rows: dict[str, tuple[float, float]] = {}

    @contextlib.contextmanager
    def section(self, name: str):
        w0, c0 = time.perf_counter(), _cpu_s()
        try:
            yield
        finally:
            self.rows[name] = (time.perf_counter() - w0, _cpu_s() - c0)

    def table(self) -> list[str]:
        """Markdown rows: wall time, CPU time and their ratio -- how many of the cores a section kept busy."""
        wall = sum(w for w, _ in self.rows.values())
        cpu = sum(c for _, c in self.rows.values())
        busy = lambda w, c: f"{c / w:.2f}" if w > 0 else ""  # noqa: E731
        return ["| section | wall time (s) | CPU time (s) | cores busy |", "| --- | --- | --- | --- |",
                *(f"| {k} | {w:.1f} | {c:.1f} | {busy(w, c)} |" for k, (w, c) in self.rows.items()),
                f"| **total** | **{wall:.1f}** | **{cpu:.1f}** | **{busy(wall, cpu)}** |"]


def _run(args) -> int:
    from scenarios.experiments import experiments
    from scenarios.datasets.summary import summarise_shipped_scenarios
    from sensors.atomic import atomic_write_text

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    mods = experiments()
    if args.only:
        wanted = [n.strip() for n in args.only.split(",") if n.strip()]
        unknown = [n for n in wanted if n not in mods]
        if unknown:
            from sensors.errors import InputError

            raise InputError("--only", None, f"unknown experiment {unknown[0]!r}; known: {', '.join(mods)}")
        mods = {n: mods[n] for n in wanted}

    sections: list[str] = []
    failures: list[str] = []
    clock = _Clock()
    if not args.no_datasets:
        with clock.section("shipped scenarios"):
            sections.append(summarise_shipped_scenarios(out, seed=args.seed, progress=not args.quiet))
    for name, mod in mods.items():
        print(f"== {name}", flush=True)
        with clock.section(name):
            try:
                result = mod.run(mod.Config(seed=args.seed), progress=not args.quiet)
                atomic_write_text(out / f"{name}.json", dumps_strict(result, indent=2, sort_keys=True) + "\n")
                sections.append(mod.report(result, out))
            except Exception as exc:  # the report says so; the exit status too
                failures.append(name)
                sections.append(f"## {name}\n\n**This experiment failed**: `{type(exc).__name__}: {exc}`\n\n"
                                f"```\n{traceback.format_exc(limit=6)}```\n")
                traceback.print_exc()

    if not args.no_bench and not args.only:
        with clock.section("benchmarks"):
            sections.append(_bench_section(out))

    stamp = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    lines = [
        "# depthfusion — reproduction report",
        "",
        f"Written by `depthfusion reproduce --seed {args.seed}` at {stamp}. Every number below was "
        "measured by the code that wrote this report, in this run; the dissertation's figures are "
        "quoted beside them for comparison. Distances are metres (feet only where the dissertation "
        "used feet).",
        "",
        "How to read it: every headline rate or mean carries a 95 % interval -- Wilson for a proportion of "
        "independent trials, a percentile bootstrap over the independent units (walks, runs, scenes, "
        "sequences) where trials within a unit are correlated -- and figures over several seeds give their "
        "spread. Each verdict names the method it judges (the dissertation's method as written, our "
        "extension, a tuned baseline) and is computed on data never used to choose that method's "
        "settings; each section says where ground truth enters (training labels, a user's first box, "
        "scoring) and names the command that re-derives every selected setting. A verdict met only by "
        "its point estimate, with the interval reaching past the target, says so.",
        "",
        "Each section's wall time, and its CPU time over this process and the worker processes it started: "
        f"their ratio is how many of the machine's {os.cpu_count()} cores the section kept busy.",
        "",
        *clock.table(),
        "",
    ]
    if failures:
        lines += [f"**Failed experiments:** {', '.join(failures)}", ""]
    atomic_write_text(out / "REPORT.md", "\n".join(lines) + "\n" + "\n\n".join(s.strip() + "\n" for s in sections))
    print(f"wrote {out / 'REPORT.md'}")
    return 1 if failures else 0
