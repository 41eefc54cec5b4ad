"""simulate a scenario file into a dataset directory (``depthfusion generate``)."""

from __future__ import annotations

import datetime as _dt
import warnings
from pathlib import Path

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


def generate(scenario_path: str | Path, out: str | Path, seed: int | None = None, *,
             overwrite: bool = False, progress: bool = False, timestamp: bool = True) -> Path:
    """Simulate ``scenario_path`` with ``seed`` (default: the scenario's own) into ``out``.

    The dataset is written into a temporary directory beside ``out`` and
    renamed into place only when complete; on any failure ``out`` is left as
    it was. Returns ``out``.
    """
    if is_highway_scenario(scenario_path):
        return generate_highway_dataset(scenario_path, out, seed, overwrite=overwrite, progress=progress,
                                        timestamp=timestamp)
    loaded = load_scenario(scenario_path)
    seed = loaded.scenario.scenario.seed if seed is None else int(seed)
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(str(out))
    skipped = [c.name for c in loaded.rig.camera if c.kind != "rgbd"]
    if skipped:
        # say so rather than drop it silently: indoor colour-only cameras (the section 2.5 rig's) are not simulated
        warnings.warn(f"{scenario_path}: camera {', '.join(map(repr, skipped))} (kind 'rgb') is not simulated in "
                      "indoor scenes; the dataset has no stream for it", DatasetWarning, stacklevel=2)
    if any(c.kind == "rgbd" for c in loaded.rig.camera):
        # RGB-D scenes (section 3) render frames; their generator also writes atomically, and adds the
        # IR readings when the rig has IR sensors too.
        from scenarios.datasets.rgbd import generate_xz_dataset

        return generate_xz_dataset(loaded, out, seed, progress=progress, overwrite=overwrite)
    contents = simulate(loaded, seed, progress=progress)
    if timestamp:
        contents.created_utc = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    with atomic_dir(out, overwrite=overwrite) as tmp:
        write_dataset_files(tmp, contents)
    return out


# ---------------------------------------------------------------------------
# highway scenes (section 4): traffic truth, a rendered forward camera, radar scans

HIGHWAY_TABLES = ("road", "traffic", "radar")


def is_highway_scenario(path: str | Path) -> bool:
    """A highway scenario file has a ``[road]``, ``[traffic]`` or ``[radar]`` table (indoor ones never do)."""
    from sensors.validation import read_toml

    data = read_toml(Path(path))
    return any(k in data for k in HIGHWAY_TABLES)


def generate_highway_dataset(scenario_path: str | Path, out: str | Path, seed: int | None = None, *,
                             overwrite: bool = False, progress: bool = False, timestamp: bool = True) -> Path:
    """One highway-env episode of ``scenario_path`` into a dataset: ``groundtruth.csv`` (every vehicle, with its
    image box, visible fraction and true radar range in ``extra``), the forward camera's rendered frames with the
    ground-truth boxes as detections (``camera/<sensor>/``) and the radar's scans -- range profile plus OS-CFAR
    returns (``radar/<sensor>/``). Written atomically, like every dataset."""
    from tqdm import tqdm

    from algorithms.detection.cfar import CFARDetector
    from sim import source_fingerprint
    from sim.highway.config import load_scenario as load_highway
    from sim.highway.source import HighwaySource
    from sensors.records import CameraFrame, GroundTruth, RadarScan

    path = Path(scenario_path)
    scenario = load_highway(path)
    seed = scenario.scenario.seed if seed is None else int(seed)
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(str(out))
    src = HighwaySource(scenario, render=True)
    src.detector = CFARDetector(method="os", **src.radar.cfar_params())
    truth, camera, radar = [], [], []
    try:
        rig = src.reset(seed=seed)
        frames = scenario.traffic.frames
        bar = tqdm(total=frames, desc=f"generate {scenario.scenario.name}", unit="frame", disable=not progress,
                   leave=False)
        while (records := src.step()) is not None:
            for rec in records:
                if isinstance(rec, GroundTruth):
                    truth.append(rec)
                elif isinstance(rec, CameraFrame):
                    camera.append(rec)
                elif isinstance(rec, RadarScan):
                    radar.append(rec)
            bar.update(1)
        bar.close()
    finally:
        src.close()
    contents = DatasetContents(rig=rig, seed=seed, scenario_text=path.read_text(encoding="utf-8"),
                               scenario=scenario.model_dump(mode="json"), truth=truth, camera=camera, radar=radar,
                               generator={"sim_source_sha256": source_fingerprint(),
                                          "radar_detector": src.detector.get_params()})
    if timestamp:
        contents.created_utc = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    with atomic_dir(out, overwrite=overwrite) as tmp:
        write_dataset_files(tmp, contents)
    return out
