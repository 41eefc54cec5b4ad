"""The experiment's scenes: the four highway scene types with a CFAR on the radar, and the radar returns a
method sees of one scene.

:func:`make_simulator` builds :class:`sim.highway.scenes.SceneSimulator` on ``scenarios/highway/<type>.toml``
with the run's CFAR (:mod:`algorithms.detection.cfar`, matched to the radar's bins);
:func:`scene_returns` gives a scene's return ranges (m) and amplitudes, the amplitudes integrated over the
scene's earlier scans when it has them.
"""

from __future__ import annotations

import numpy as np

from algorithms.association.rcs_prior import integrate_amplitudes
from algorithms.detection.cfar import CFARDetector
from scenarios.experiments.radar_vision.config import SCENARIO_DIR, SCENE_TYPES
from sim.highway.config import load_scenario
from sim.highway.scenes import Scene, SceneSimulator


def make_simulator(rng: np.random.Generator, *, cfar: str = "os", render: bool = False,
                   swerling: int | None = None, radar_scans: int = 1) -> SceneSimulator:
    """Scenes of every type of ``SCENE_TYPES``; ``cfar``: "ca" or "os"; see :class:`SceneSimulator`."""
    scenarios = {k: load_scenario(SCENARIO_DIR / f"{k}.toml") for k in SCENE_TYPES}
    return SceneSimulator(scenarios, rng, make_detector=lambda radar: CFARDetector(method=cfar, **radar.cfar_params()),
                          render=render, swerling=swerling, radar_scans=radar_scans)


def make_scenario_simulator(scenario, rng: np.random.Generator, *, cfar: str = "os", swerling: int | None = None,
                            radar_scans: int = 1) -> SceneSimulator:
    """Scenes of one scenario (a :class:`sim.highway.config.HighwayScenario`, e.g. a generated one, with its
    own rig), its scene type named after ``scenario.scenario.name``."""
    return SceneSimulator({scenario.scenario.name: scenario}, rng,
                          make_detector=lambda radar: CFARDetector(method=cfar, **radar.cfar_params()),
                          swerling=swerling, radar_scans=radar_scans)


def scene_returns(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """``(ranges_m, amplitudes)`` of the latest scan's returns; with earlier scans the amplitudes are
    integrated over them (``integrate_amplitudes``), the ranges stay the latest scan's."""
    if scene.earlier_scans:
        r, a, _ = integrate_amplitudes([*scene.earlier_scans, scene.scan])
        return r, a
    return scene.scan_returns()


def scene_fingerprint(scene: Scene) -> tuple:
    """A scene's identity for the split check: type, time and every vehicle's class and position (cm). Two
    scenes of different traffic episodes share it only if their traffic is identical."""
    return (scene.scene_type, round(float(scene.t), 3),
            tuple(sorted((g.cls, round(float(g.position_m[0]), 2), round(float(g.position_m[1]), 2))
                         for g in scene.truths)))


def scene_type_cycle(n: int) -> list[str]:
    """``n`` scene types, ``SCENE_TYPES`` in turn."""
    return [SCENE_TYPES[i % len(SCENE_TYPES)] for i in range(n)]


def progress_bar(iterable, total: int, desc: str, enabled: bool):
    """``iterable`` with a progress bar of scenes when ``enabled``."""
    if not enabled:
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit="scene", leave=False)
