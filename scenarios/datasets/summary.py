"""Generate the shipped indoor scenarios into datasets and summarise them for the report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from scenarios.datasets.generate import generate
from scenarios import shipped as shipped_scenarios
from sensors.formats.dataset import Dataset

GROUPS = ("ir", "ir_array")


def summarise_dataset(ds: Dataset) -> dict:
    """Per-dataset facts measured from its files: counts, duration, in-range share, range to people."""
    log = ds.ir_log()
    model = ds.rig.ir_model
    in_range = (log.range_m >= model.min_range_m) & (log.range_m <= model.max_range_m)
    truth = ds.ground_truth()
    rig_y = np.array([g.position_rig_m[1] for g in truth]) if truth else np.array([np.nan])
    return {
        "name": ds.manifest["scenario"]["scenario"]["name"],
        "label": ds.manifest["scenario"]["scenario"].get("label") or "",
        "rig": ds.rig.name,
        "sensors": len(ds.rig.ir_sensor),
        "readings": len(log),
        "duration_s": float(log.t.max() - log.t.min()) if len(log) else 0.0,
        "in_range_fraction": float(in_range.mean()) if len(log) else 0.0,
        "people": len({g.object_id for g in truth}),
        "nearest_person_m": float(np.nanmin(rig_y)),
        "farthest_person_m": float(np.nanmax(rig_y)),
    }


def _plot(datasets: list[Dataset], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(datasets)
    cols = 4
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax, ds in zip(axes.flat, datasets):
        log = ds.ir_log()
        for name in ds.rig.ir_names:
            m = log.sensor == name
            ax.plot(log.t[m], log.range_m[m], ".", ms=2.5, label=name)
        ax.set_ylim(0, 7)
        ax.set_title(ds.manifest["scenario"]["scenario"]["name"], fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("range (m)")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6, loc="upper right")
    fig.suptitle("Simulated IR ranges of the shipped scenarios (cf. dissertation Figs. 4 and 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def summarise_shipped_scenarios(out: Path, seed: int = 0, progress: bool = True) -> str:
    """Generate every shipped IR scenario into ``out/datasets/`` and return a Markdown section."""
    out = Path(out)
    paths = [p for g in GROUPS for p in shipped_scenarios(g)]
    datasets = []
    for p in tqdm(paths, desc="shipped scenarios", unit="scenario", disable=not progress, leave=False):
        target = out / "datasets" / p.parent.name / p.stem
        generate(p, target, seed, overwrite=True, progress=False)
        datasets.append(Dataset(target))
    rows = [summarise_dataset(ds) for ds in datasets]
    _plot(datasets, out / "ir_scenarios.png")
    lines = [
        "## Shipped IR scenarios",
        "",
        f"Each shipped scenario file of `scenarios/ir/` (one per §2.3 motion class) and "
        f"`scenarios/ir_array/` (§2.4 array walks) simulated with seed {seed} into "
        "`results/datasets/`. Ranges are in metres in the rig frame.",
        "",
        "| scenario | class | rig | sensors | readings | duration (s) | in-range share | people | nearest / farthest person (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['label']} | {r['rig']} | {r['sensors']} | {r['readings']} | {r['duration_s']:.1f} | "
            f"{r['in_range_fraction']:.2f} | {r['people']} | {r['nearest_person_m']:.2f} / {r['farthest_person_m']:.2f} |"
        )
    lines += ["", "![IR ranges of the shipped scenarios](ir_scenarios.png)", ""]
    return "\n".join(lines)
