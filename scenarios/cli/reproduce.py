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
            "plots (PNG) and metrics (JSON) beside it.\n\n"
            "The report's first table gives each section's wall and CPU time in two stages: the core "
            "reproduction, judged against the main job's target of 180 s from empty dataset caches, and the "
            "held-out stage -- the evaluations over generated scenarios that experiments mark "
            "(xz-occlusion's generated scenarios, person-following's episodes), not counted against it. "
            "--no-heldout runs the core alone (radar-vision's held-out scenes, which run in its core, are left out "
            "too)."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_out(p, default=Path("results"), what="write REPORT.md, the plots and the metrics JSON here")
    add_seed(p, what="seed of every experiment")
    add_quiet(p)
    p.add_argument("--only", default=None, metavar="NAMES", help="comma-separated experiment names to run (default: all)")
    p.add_argument("--no-datasets", action="store_true", help="skip generating the shipped scenario datasets")
    p.add_argument("--no-bench", action="store_true", help="skip the speed benchmarks section")
    p.add_argument("--no-heldout", action="store_true", help=(
        "skip the held-out evaluations over generated scenarios (each experiment's HELDOUT_OFF options; "
        "person-following altogether): the core reproduction alone"))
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


TARGET_CORE_S = 180.0
"""The main job's target on the 2-core machine, from empty caches: the core stage's wall time (s); the held-out
evaluations over generated scenarios are a stage of their own, not counted."""


class _Clock:
    """Wall and CPU seconds of each section of the run, in order (the report's first table), split into the core
    reproduction and the blocks the experiments mark as held-out evaluations
    (:func:`scenarios.experiments.base.heldout_stage`)."""

    def __init__(self):
        self.rows: dict[str, tuple[float, float]] = {}
        self.heldout: dict[str, tuple[float, float]] = {}
        self._current: str | None = None

    @staticmethod
    def _now() -> tuple[float, float]:
        return time.perf_counter(), _cpu_s()

    @contextlib.contextmanager
    def section(self, name: str):
        self._current = name
        w0, c0 = self._now()
        try:
            yield
        finally:
            w1, c1 = self._now()
            hw, hc = self.heldout.get(name, (0.0, 0.0))
            self.rows[name] = (max(0.0, w1 - w0 - hw), max(0.0, c1 - c0 - hc))
            self._current = None

    @contextlib.contextmanager
    def heldout_block(self):
        """Time a held-out block of the current section apart from the section's core time."""
        w0, c0 = self._now()
        try:
            yield
        finally:
            w1, c1 = self._now()
            name = self._current or "(outside any section)"
            hw, hc = self.heldout.get(name, (0.0, 0.0))
            self.heldout[name] = (hw + w1 - w0, hc + c1 - c0)

    def totals(self) -> dict[str, tuple[float, float]]:
        """``{"core": (wall, cpu), "held-out": (wall, cpu)}`` in seconds."""
        def total(rows):
            return sum(w for w, _ in rows.values()), sum(c for _, c in rows.values())
        return {"core": total(self.rows), "held-out": total(self.heldout)}

    def table(self) -> list[str]:
        """Markdown rows: wall time, CPU time and their ratio -- how many of the cores a section kept busy --
        the core sections, their total, the held-out blocks, theirs, and the run's."""
        busy = lambda w, c: f"{c / w:.2f}" if w > 0 else ""  # noqa: E731
        row = lambda k, st, w, c: f"| {k} | {st} | {w:.1f} | {c:.1f} | {busy(w, c)} |"  # noqa: E731
        bold = lambda k, w, c: f"| **{k}** | | **{w:.1f}** | **{c:.1f}** | **{busy(w, c)}** |"  # noqa: E731
        tot = self.totals()
        lines = ["| section | stage | wall time (s) | CPU time (s) | cores busy |", "| --- | --- | --- | --- | --- |",
                 *(row(k, "core", w, c) for k, (w, c) in self.rows.items())]
        if self.heldout:
            lines += [bold("core stage", *tot["core"]),
                      *(row(k, "held-out", w, c) for k, (w, c) in self.heldout.items()),
                      bold("held-out stage", *tot["held-out"])]
        wall, cpu = (tot["core"][0] + tot["held-out"][0], tot["core"][1] + tot["held-out"][1])
        return lines + [bold("total", wall, cpu)]


def _cached_datasets(mods: dict) -> list[str]:
    """The experiments' default dataset caches (a ``datasets`` option) that already hold something."""
    found = []
    for mod in mods.values():
        field = mod.Config.model_fields.get("datasets")
        root = Path(field.default) if field is not None and field.default is not None else None
        if root is not None and root.is_dir() and any(root.iterdir()):
            found.append(str(root))
    return found


def _target_line(clock: _Clock, complete: bool, cached: list[str]) -> str:
    """The main job's verdict: the core stage's wall time against :data:`TARGET_CORE_S`."""
    core = clock.totals()["core"][0]
    if not complete or cached:
        why = (f"dataset caches were not empty at the start ({', '.join(cached)})" if cached else
               "a partial run (`--only`, `--no-datasets`, `--no-bench` or `--no-heldout`)")
        return f"Core stage: {core:.0f} s; no verdict on the {TARGET_CORE_S:.0f} s target: {why}."
    verdict = "**met**" if core <= TARGET_CORE_S else f"**missed** ({core / TARGET_CORE_S:.1f} times the target)"
    return (f"Target: the core stage from empty caches in at most {TARGET_CORE_S:.0f} s on this machine, the "
            f"held-out stage not counted: {core:.0f} s, {verdict}.")


def _run(args) -> int:
    from scenarios.experiments import experiments
    from scenarios.experiments.base import observe_heldout_stage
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

    cached = _cached_datasets(mods)
    sections: list[str] = []
    failures: list[str] = []
    clock = _Clock()
    if not args.no_datasets:
        with clock.section("shipped scenarios"):
            sections.append(summarise_shipped_scenarios(out, seed=args.seed, progress=not args.quiet))
    for name, mod in mods.items():
        off = getattr(mod, "HELDOUT_OFF", {}) if args.no_heldout else {}
        if off == "all":
            sections.append(f"## {name}\n\nNot run: `--no-heldout` (the whole experiment is an evaluation over "
                            "generated scenarios).\n")
            continue
        print(f"== {name}", flush=True)
        with clock.section(name), observe_heldout_stage(clock.heldout_block):
            try:
                result = mod.run(mod.Config(seed=args.seed, **off), progress=not args.quiet)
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
        f"their ratio is how many of the machine's {os.cpu_count()} cores the section kept busy. Stage "
        "*held-out* is the part of a section that an experiment marks as its evaluation over generated "
        "scenarios (`heldout_stage` in its `run`); the rest of the run is the *core* stage.",
        "",
        *clock.table(),
        "",
        _target_line(clock, not (args.only or args.no_datasets or args.no_bench or args.no_heldout), cached),
        "",
    ]
    if failures:
        lines += [f"**Failed experiments:** {', '.join(failures)}", ""]
    atomic_write_text(out / "REPORT.md", "\n".join(lines) + "\n" + "\n\n".join(s.strip() + "\n" for s in sections))
    print(f"wrote {out / 'REPORT.md'}")
    return 1 if failures else 0
