"""Reading scenario files: TOML -> validated :class:`IndoorScenario` + :class:`Rig`.

A scenario names its rig either inline (a ``[rig]`` table) or by path
(``scenario.rig``, relative to the scenario file). Every problem -- a missing
file, bad TOML, an unknown key, a wrong type, an impossible value, a NaN or
infinity anywhere (TOML has both), a platform path through a wall or an
occluder, a person standing inside an occluder, a wall or another person at
the start, a person or an occluder outside the room (:mod:`sim.indoor.layout`),
a rig path that is not a regular file -- becomes a one-line :class:`sensors.InputError` naming the file and
the field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sensors.errors import InputError
from sensors.rig import Rig
from sensors.validation import check_regular_file, read_toml, validate
from sim.indoor.config import IndoorScenario
from sim.indoor.layout import check_layout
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


def load_scenario(path: str | Path) -> LoadedScenario:
    """Read, validate and check a scenario file and its rig (see the module docstring)."""
    path = Path(path)
    scenario = validate(IndoorScenario, read_toml(path), path)
    if scenario.rig is not None:
        if scenario.scenario.rig is not None:
            raise InputError(str(path), "scenario.rig", "give the rig either inline ([rig]) or as a file path, not both")
        rig = scenario.rig
    elif scenario.scenario.rig is not None:
        rig_path = (path.parent / scenario.scenario.rig).resolve()
        if not rig_path.exists():
            raise InputError(str(path), "scenario.rig", f"rig file {scenario.scenario.rig!r} not found (looked at {rig_path})")
        try:
            check_regular_file(rig_path, "rig file")
        except InputError as exc:
            raise InputError(str(path), "scenario.rig", f"{scenario.scenario.rig!r}: {exc.message}") from None
        rig = Rig.load(rig_path)
    else:
        raise InputError(str(path), "scenario.rig", "no rig: name a rig file (scenario.rig) or add a [rig] table")
    check_layout(scenario, str(path), rig)
    check_platform(scenario, rig, str(path))
    return LoadedScenario(path, path.read_text(encoding="utf-8"), scenario, rig)


def cached_dataset_matches(ds_dir: Path, text: str, seed: int, stream: str | None = None) -> bool:
    """Whether the dataset in ``ds_dir`` was made from scenario text ``text`` at ``seed`` by this simulator
    (and, given ``stream``, has that stream: ``"rgbd"``, ``"camera"``): the experiments' dataset caches and
    ``generate --batch``'s resume check."""
    import json

    try:
        m = json.loads((Path(ds_dir) / "manifest.json").read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(m, dict):
        return False
    from sim import source_fingerprint

    return (m.get("scenario_text") == text and m.get("seed") == seed
            and (stream is None or bool(m.get("streams", {}).get(stream)))
            and m.get("generator", {}).get("sim_source_sha256") == source_fingerprint())
