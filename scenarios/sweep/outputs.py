"""A sweep's outputs: per-task and per-point tables (CSV, text), one plot per metric, the output directory."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from scenarios.sweep.execute import SweepResult
from scenarios.sweep.spec import Sweep, resolved_options


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return " ".join(_cell(x) for x in v)
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _fmt(v: float) -> str:
    return repr(float(v))


def _csv(header: list[str], rows: list[list[str]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def summarise(sweep: Sweep, result: SweepResult) -> list[dict]:
    """Per grid point: ``{"point": {...}, "n": seeds, metric: {"mean","std","min","max"}}``.

    ``std`` is the sample standard deviation over seeds (ddof 1; NaN for a single seed).
    """
    import numpy as np

    out = []
    for i, point in enumerate(sweep.points):
        ks = [k for k, (pi, _) in enumerate(result.tasks) if pi == i]
        row = {"point": point, "n": len(ks)}
        for m in sweep.metrics:
            v = np.array([result.values[k][m] for k in ks], dtype=float)
            row[m] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else math.nan,
                      "min": float(v.min()), "max": float(v.max())}
        out.append(row)
    return out


def results_csv(sweep: Sweep, result: SweepResult) -> str:
    rows = [[_cell(sweep.points[i][a]) for a in sweep.axes] + [str(s)] + [_fmt(result.values[k][m]) for m in sweep.metrics]
            for k, (i, s) in enumerate(result.tasks)]
    return _csv([*sweep.axes, "seed", *sweep.metrics], rows)


def summary_csv(sweep: Sweep, summary: list[dict]) -> str:
    header = [*sweep.axes, "n_seeds"] + [f"{m}_{s}" for m in sweep.metrics for s in ("mean", "std", "min", "max")]
    rows = [[_cell(r["point"][a]) for a in sweep.axes] + [str(r["n"])]
            + [_fmt(r[m][s]) for m in sweep.metrics for s in ("mean", "std", "min", "max")] for r in summary]
    return _csv(header, rows)


def summary_text(sweep: Sweep, summary: list[dict]) -> str:
    """A plain-text table: one line per grid point, ``mean ± std [min, max]`` of every metric."""
    head = [*sweep.axes, "seeds", *sweep.metrics]
    rows = [[_cell(r["point"][a]) for a in sweep.axes] + [str(r["n"])]
            + [f"{r[m]['mean']:.4g} ± {r[m]['std']:.2g} [{r[m]['min']:.4g}, {r[m]['max']:.4g}]" for m in sweep.metrics]
            for r in summary]
    widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def _as_float(v):
    if isinstance(v, bool):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def plot_metric(sweep: Sweep, summary: list[dict], metric: str, path: Path) -> None:
    """``metric`` (mean, error bars = std over seeds) against the first grid axis; one line per
    combination of the other axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f, ax = plt.subplots(figsize=(6.4, 4.2))
    axes = sweep.axes
    if not axes:
        r = summary[0]
        ax.errorbar([0], [r[metric]["mean"]], yerr=[0 if math.isnan(r[metric]["std"]) else r[metric]["std"]],
                    fmt="o", capsize=4)
        ax.set_xticks([0], ["(no grid)"])
    else:
        first, rest = axes[0], axes[1:]
        xs_raw = list(dict.fromkeys(_cell(v) for v in sweep.grid[first]))
        nums = [_as_float(v) for v in sweep.grid[first]]
        numeric = all(n is not None for n in nums)
        groups: dict[tuple, list[dict]] = {}
        for r in summary:
            groups.setdefault(tuple(_cell(r["point"][a]) for a in rest), []).append(r)
        for key, rs in groups.items():
            if numeric:
                x = [float(_as_float(r["point"][first])) for r in rs]
            else:
                x = [xs_raw.index(_cell(r["point"][first])) for r in rs]
            order = sorted(range(len(rs)), key=lambda j: x[j])
            y = [rs[j][metric]["mean"] for j in order]
            e = [0.0 if math.isnan(rs[j][metric]["std"]) else rs[j][metric]["std"] for j in order]
            label = ", ".join(f"{a} = {v}" for a, v in zip(rest, key)) or None
            ax.errorbar([x[j] for j in order], y, yerr=e, marker="o", capsize=3, label=label)
        if not numeric:
            ax.set_xticks(range(len(xs_raw)), xs_raw)
        ax.set_xlabel(first)
        if rest:
            ax.legend(fontsize=7)
    ax.set_ylabel(metric)
    n = len(sweep.seeds)
    ax.set_title(f"{sweep.experiment}: mean ± std over {n} seed{'s' if n != 1 else ''}", fontsize=10)
    ax.grid(alpha=0.3)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def plot_name(metric: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in metric) + ".png"


def write_outputs(sweep: Sweep, result: SweepResult, out: str | Path, *, overwrite: bool = False) -> list[Path]:
    """Write results.csv, summary.csv, sweep.json and one plot per metric into ``out``, atomically."""
    from sensors.atomic import atomic_dir
    from sensors.provenance import package_version

    summary = summarise(sweep, result)
    meta = {
        "sweep_file": sweep.path,
        "sweep_text": sweep.text,
        "experiment": sweep.experiment,
        "seeds": list(sweep.seeds),
        "metrics": list(sweep.metrics),
        "fixed": sweep.fixed,
        "grid": sweep.grid,
        "options": [resolved_options(sweep, i) for i in range(len(sweep.points))],
        "package_version": package_version(),
        "tasks": len(result.tasks),
        "executor": result.executor,
        "wall_seconds": round(result.wall_seconds, 3),
        "task_seconds_total": round(sum(result.task_seconds), 3),
    }
    names = []
    with atomic_dir(out, overwrite=overwrite) as tmp:
        (tmp / "results.csv").write_text(results_csv(sweep, result), encoding="utf-8")
        (tmp / "summary.csv").write_text(summary_csv(sweep, summary), encoding="utf-8")
        (tmp / "sweep.json").write_text(json.dumps(meta, indent=2, default=str) + "\n", encoding="utf-8")
        for m in sweep.metrics:
            plot_metric(sweep, summary, m, tmp / plot_name(m))
        names = ["results.csv", "summary.csv", "sweep.json", *(plot_name(m) for m in sweep.metrics)]
    return [Path(out) / n for n in names]
