"""Reading scenario files: TOML -> validated :class:`IndoorScenario` + :class:`Rig`.

A scenario names its rig either inline (a ``[rig]`` table) or by path
(``scenario.rig``, relative to the scenario file). Every problem -- a missing
file, bad TOML, an unknown key, a wrong type, an impossible value, a NaN or
infinity anywhere (TOML has both), a platform path through a wall or an
occluder -- becomes a one-line :class:`sensors.InputError` naming the file and
the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from sensors.errors import InputError
from sensors.rig import Rig
from sensors.validation import read_toml, validate
from sim.indoor.config import IndoorScenario
from sim.indoor.platform import check_platform


@dataclass(frozen=True)
class LoadedScenario:
    path: Path
    text: str
    scenario: IndoorScenario
    rig: Rig

    @property
    def raw(self) -> dict:
        return self.scenario.model_dump(mode="json")


def reject_non_finite(data, where: str | Path, field: str = "") -> None:
    """An ``InputError`` naming the first NaN or infinite number anywhere in parsed TOML ``data``."""
    if isinstance(data, float) and not math.isfinite(data):
        raise InputError(str(where), field or "(top level)", f"expected a finite number, got {data}")
    if isinstance(data, dict):
        for k, v in data.items():
            reject_non_finite(v, where, f"{field}.{k}" if field else str(k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            reject_non_finite(v, where, f"{field}[{i}]")


def load_scenario(path: str | Path) -> LoadedScenario:
    """Read, validate and check a scenario file and its rig (see the module docstring)."""
    path = Path(path)
    data = read_toml(path)
    reject_non_finite(data, path)
    scenario = validate(IndoorScenario, data, path)
    if scenario.rig is not None:
        if scenario.scenario.rig is not None:
            raise InputError(str(path), "scenario.rig", "give the rig either inline ([rig]) or as a file path, not both")
        rig = scenario.rig
    elif scenario.scenario.rig is not None:
        rig_path = (path.parent / scenario.scenario.rig).resolve()
        if not rig_path.exists():
            raise InputError(str(path), "scenario.rig", f"rig file {scenario.scenario.rig!r} not found (looked at {rig_path})")
        reject_non_finite(read_toml(rig_path), rig_path)
        rig = Rig.load(rig_path)
    else:
        raise InputError(str(path), "scenario.rig", "no rig: name a rig file (scenario.rig) or add a [rig] table")
    check_platform(scenario, rig, str(path))
    return LoadedScenario(path, path.read_text(encoding="utf-8"), scenario, rig)
