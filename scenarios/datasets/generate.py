"""simulate a scenario file into a dataset directory (``depthfusion generate``)."""

from __future__ import annotations

import datetime as _dt
import warnings
from pathlib import Path

from scenarios.datasets.budget import MAX_DATASET_GIB, check_budget, estimate_indoor
from scenarios.datasets.highway import generate_highway_dataset, is_highway_scenario
from scenarios.datasets.loader import LoadedScenario, load_scenario
from sensors.atomic import atomic_dir
from sensors.formats.dataset import DatasetContents, write_dataset_files


class DatasetWarning(UserWarning):
    """Something the scenario asks for that the dataset will not contain (the CLI prints it on stderr)."""


def simulate(loaded: LoadedScenario, seed: int, progress: bool = False) -> DatasetContents:
    """Run the indoor simulator over ``loaded`` and gather its records."""
    from sim import source_fingerprint
    from sim.indoor.simulation import run_scenario

    ir, truth = run_scenario(loaded.scenario, loaded.rig, seed, progress=progress)
    return DatasetContents(
        rig=loaded.rig,
        seed=seed,
        scenario_text=loaded.text,
        scenario=loaded.raw,
        ir=ir,
        truth=truth,
        generator={"sim_source_sha256": source_fingerprint()},
    )


def _check_cameras(loaded: LoadedScenario, kinds: list[str], where: str) -> None:
    """The camera checks of the generator that will run (its ``params``: fps, near/far, lighting), before the
    size estimate reads the frame rate."""
    if "rgbd" in kinds:
        from sim.indoor.rgbd import check_rgbd_scenario

        check_rgbd_scenario(loaded.scenario, loaded.rig, where)
    elif "rgb" in kinds:
        from sim.indoor.rgb import check_rgb_scenario

        check_rgb_scenario(loaded.scenario, loaded.rig, where)


def generate(scenario_path: str | Path, out: str | Path, seed: int | None = None, *,
             overwrite: bool = False, progress: bool = False, timestamp: bool = True, workers: int = 1,
             max_gib: float = MAX_DATASET_GIB) -> Path:
    """Simulate ``scenario_path`` with ``seed`` (default: the scenario's own) into ``out``.

    A rig with an RGB-D camera renders it (:mod:`scenarios.datasets.rgbd`), else a rig with a colour
    camera renders that (:mod:`scenarios.datasets.ir_camera`), in ``workers`` processes; both add the
    IR readings when the rig has IR sensors. The dataset is written into a temporary directory beside
    ``out`` and renamed into place only when complete; on any failure ``out`` is left as it was. A dataset
    whose estimated size (:mod:`scenarios.datasets.budget`) is above ``max_gib`` GiB is an ``InputError``
    before anything runs. Returns ``out``.
    """
    if is_highway_scenario(scenario_path):
        return generate_highway_dataset(scenario_path, out, seed, overwrite=overwrite, progress=progress,
                                        timestamp=timestamp, max_gib=max_gib)
    loaded = load_scenario(scenario_path)
    kinds = [c.kind for c in loaded.rig.camera]
    _check_cameras(loaded, kinds, str(scenario_path))
    check_budget(estimate_indoor(loaded.scenario, loaded.rig), str(scenario_path), max_gib)
    seed = loaded.scenario.scenario.seed if seed is None else int(seed)
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(str(out))
    if "rgbd" in kinds:
        skipped = [c.name for c in loaded.rig.camera if c.kind != "rgbd"]
        if skipped:
            # say so rather than drop it silently: one scene renders one kind of camera
            warnings.warn(f"{scenario_path}: camera {', '.join(map(repr, skipped))} (kind 'rgb') is not rendered "
                          "beside an RGB-D camera; the dataset has no stream for it", DatasetWarning, stacklevel=2)
        # RGB-D scenes (section 3) render frames; their generator also writes atomically, and adds the
        # IR readings when the rig has IR sensors too.
        from scenarios.datasets.rgbd import generate_xz_dataset

        return generate_xz_dataset(loaded, out, seed, progress=progress, overwrite=overwrite, workers=workers)
    if "rgb" in kinds:
        # colour-camera scenes (section 2.5), likewise
        from scenarios.datasets.ir_camera import generate_ir_camera_dataset

        return generate_ir_camera_dataset(loaded, out, seed, progress=progress, overwrite=overwrite,
                                          workers=workers)
    contents = simulate(loaded, seed, progress=progress)
    if timestamp:
        contents.created_utc = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    with atomic_dir(out, overwrite=overwrite) as tmp:
        write_dataset_files(tmp, contents)
    return out
