"""Scenario data and the application that runs it.

Data (files, not code): ``highway/``, ``ir/``, ``ir_array/``, ``xz/``,
``ir_camera/`` (TOML scenarios), ``rigs/`` (rig files), ``sweeps/`` (ablation files) and ``models/``
(trained models the experiments and commands read; JSON/npz, never pickle).

Application (code): ``datasets/`` (scenario files -> dataset directories),
``experiments/`` (one package per experiment of the dissertation), ``sweep/``
(ablations, local or on Dask), ``bench/`` (speed benchmarks), ``cli/`` (the
``depthfusion`` command) and :mod:`scenarios.parallel` (the one process pool).
"""

from __future__ import annotations

from pathlib import Path

import scenarios.parallel  # noqa: F401  (switches off tqdm's monitor thread before any bar opens)

DATA_DIR = Path(__file__).resolve().parent
"""The folder of the shipped scenario, rig, sweep and model files."""
RIGS_DIR = DATA_DIR / "rigs"
MODELS_DIR = DATA_DIR / "models"


def shipped(group: str) -> list[Path]:
    """The scenario files shipped in ``scenarios/<group>/`` (e.g. ``"xz"``), sorted by name."""
    return sorted((DATA_DIR / group).glob("*.toml"))


def rig_path(name: str) -> Path:
    """The shipped rig file ``scenarios/rigs/<name>.toml`` (e.g. ``"sec2_4"``)."""
    return RIGS_DIR / f"{name}.toml"


def load_rig(name: str):
    """The shipped rig ``name`` (e.g. ``"sec2_3"``) as a :class:`sensors.Rig`."""
    from sensors.rig import Rig

    return Rig.load(rig_path(name))
