"""Highway scenario files (section 4) into datasets: traffic truth, a rendered forward camera, radar scans.

:func:`generate_highway_dataset` runs one highway-env episode of a ``scenarios/highway/`` file through
:class:`sim.highway.source.HighwaySource` with an OS-CFAR on the radar; :func:`is_highway_scenario` tells
such a file from an indoor one (``depthfusion generate`` dispatches on it).
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from scenarios.datasets.budget import MAX_DATASET_GIB, check_budget, estimate_highway
from sensors.atomic import atomic_dir
from sensors.formats.dataset import DatasetContents, write_dataset_files

HIGHWAY_TABLES = ("road", "traffic", "radar")


def is_highway_scenario(path: str | Path) -> bool:
    """A highway scenario file has a ``[road]``, ``[traffic]`` or ``[radar]`` table (indoor ones never do)."""
    from sensors.validation import read_toml

    data = read_toml(Path(path))
    return any(k in data for k in HIGHWAY_TABLES)


def generate_highway_dataset(scenario_path: str | Path, out: str | Path, seed: int | None = None, *,
                             overwrite: bool = False, progress: bool = False, timestamp: bool = True,
                             max_gib: float | None = None) -> Path:
    """One highway-env episode of ``scenario_path`` into a dataset: ``groundtruth.csv`` (every vehicle, with its
    image box, visible fraction and true radar range), the forward camera's rendered frames with the
    ground-truth boxes as detections (``camera/<sensor>/``) and the radar's scans -- range profile plus OS-CFAR
    returns (``radar/<sensor>/``). Written atomically, like every dataset; an estimated size above ``max_gib``
    GiB (default :data:`scenarios.datasets.budget.MAX_DATASET_GIB`) is an ``InputError`` before anything runs."""
    from tqdm import tqdm

    from algorithms.detection.cfar import CFARDetector
    from sim import source_fingerprint
    from sim.highway.config import load_scenario as load_highway
    from sim.highway.source import HighwaySource
    from sensors.records import CameraFrame, GroundTruth, RadarScan

    path = Path(scenario_path)
    scenario = load_highway(path)
    check_budget(estimate_highway(scenario), str(path), MAX_DATASET_GIB if max_gib is None else max_gib)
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
