"""Randomised highway scenarios for held-out evaluation: ordinary ``scenarios/highway``-style TOML files.

:func:`random_highway_scenario` draws one scenario -- lanes, traffic density, vehicle mix, staged pair,
missing radar return, camera height and pitch -- from a ``numpy`` generator; :func:`generate_split` draws
``n`` of them for a named split (``tuning`` or ``heldout``) and block (a "scene seed") from the random stream
``default_rng([seed, 41, split, block])``, so a split is a pure function of ``(seed, split, block, n)`` and the
two splits never share a stream. Every scenario is validated by the simulator's own schema
(:func:`sim.highway.config.scenario_from_dict`), and :func:`write_scenarios` writes them as TOML files that
``depthfusion generate`` / ``preview`` and :func:`sim.highway.config.load_scenario` read.

Each scenario's ``[scenario] seed`` is drawn from the same stream; the radar-vision experiment simulates a
scenario from that seed alone, so a written file reproduces its scenes.

Command line (writes ``DIR/<name>.toml``)::

    python -m scenarios.authoring.generate_highway --seed 0 --split heldout --block 0 -n 12 --out DIR
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from sim.highway.config import HighwayScenario, scenario_from_dict

SPLITS = ("tuning", "heldout")
"""Split names; their index is the third element of the random stream ``[seed, 41, split, block]``."""
GENERATOR_STREAM = 41
"""Second element of every generator stream (the radar-vision experiment's own streams use 40)."""

DENSITY_PER_KM_LANE = (10.0, 40.0)
"""Traffic density range (vehicles per km per lane), drawn uniformly (the shipped scenes: 18-22)."""
LANES = (2, 3, 4)
CAMERA_HEIGHT_M = (1.0, 2.0)
"""Camera height range (m) above the road (a saloon's roof line to a van's; shipped: 1.3 m)."""
CAMERA_PITCH_DEG = (-5.0, 2.0)
"""Camera pitch range (deg, positive = up; shipped: 0)."""
AHEAD_MAX_M = (50.0, 75.0)
"""Farthest placement of vehicles ahead (m), drawn uniformly (shipped: 60 m; 75 m is the calibration's end)."""
STAGED = (("none", 0.5), ("truck_behind_car", 0.25), ("car_behind_truck", 0.25))
"""Staged set-ups and their probabilities."""
MISSING_RETURN_P = 0.3
"""Probability that one camera-visible vehicle gives no radar return."""
CARS_ONLY_P = 0.25
"""Probability of a cars-only mix; otherwise van, truck and bus weights are drawn against car = 1."""
MIX_MAX = {"van": 0.4, "truck": 0.6, "bus": 0.3}
"""Upper bounds of the uniform van/truck/bus weights (car weight 1 before normalising)."""
RADAR_POSITION_M = (0.0, 1.5, 0.5)
"""The radar stays where the default rig has it (same longitudinal station as the camera)."""


def _class_mix(rng: np.random.Generator) -> dict[str, float]:
    if rng.random() < CARS_ONLY_P:
        return {"car": 1.0}
    w = {"car": 1.0, **{k: float(rng.uniform(0.0, hi)) for k, hi in MIX_MAX.items()}}
    total = sum(w.values())
    return {k: round(v / total, 3) for k, v in w.items() if round(v / total, 3) > 0}


def random_highway_scenario(rng: np.random.Generator, name: str) -> dict:
    """One random scenario as the dict a scenario TOML file holds (validated: raises on an invalid draw)."""
    staged_names, staged_p = zip(*STAGED)
    height = float(rng.uniform(*CAMERA_HEIGHT_M))
    pitch = float(rng.uniform(*CAMERA_PITCH_DEG))
    v_lo = float(rng.uniform(21.0, 25.0))
    data = {
        "scenario": {"name": name, "seed": int(rng.integers(1, 2**31 - 1)),
                     "description": "randomised highway scene (scenarios/authoring/generate_highway.py)"},
        "road": {"lanes": int(rng.choice(LANES)), "speed_limit_mps": 30.0},
        "traffic": {"density_per_km_lane": round(float(rng.uniform(*DENSITY_PER_KM_LANE)), 2),
                    "ahead_m": [8.0, round(float(rng.uniform(*AHEAD_MAX_M)), 1)],
                    "speed_mps": [round(v_lo, 2), round(v_lo + float(rng.uniform(2.0, 6.0)), 2)],
                    "warmup_steps": 3, "frames": 2, "frame_interval_s": 0.3, "min_gap_m": 4.0,
                    "min_range_separation_m": 3.0,
                    "staged": str(staged_names[int(rng.choice(len(STAGED), p=staged_p))]),
                    "class_mix": _class_mix(rng)},
        "radar": {"missing_returns": int(rng.random() < MISSING_RETURN_P)},
        "rig": {"name": "highway-ego-randomised",
                "camera": [{"name": "front", "kind": "rgb", "position_m": [0.0, 1.5, round(height, 3)],
                            "pitch_deg": round(pitch, 2), "width": 640, "height": 480, "hfov_deg": 60.0,
                            "min_range_m": 0.5, "max_range_m": 200.0}],
                "radar": [{"name": "radar", "position_m": list(RADAR_POSITION_M),
                           "params": {"azimuth_fov_deg": 60.0, "max_range_m": 150.0}}]},
    }
    scenario_from_dict(data, f"generated scenario {name}")  # the simulator's own schema
    return data


def split_stream(seed: int, split: str, block: int = 0) -> np.random.Generator:
    """The generator of split ``split`` (``SPLITS``), block ``block`` of run seed ``seed``."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    return np.random.default_rng([int(seed), GENERATOR_STREAM, SPLITS.index(split), int(block)])


def generate_split(seed: int, split: str, n: int, block: int = 0) -> list[dict]:
    """``n`` random scenarios (dicts) of ``split``/``block``, named ``gen_<split>_s<seed>_b<block>_<i>``."""
    rng = split_stream(seed, split, block)
    return [random_highway_scenario(rng, f"gen_{split}_s{seed}_b{block}_{i:03d}") for i in range(int(n))]


def as_scenario(data: dict) -> HighwayScenario:
    """The validated :class:`HighwayScenario` of a generated dict."""
    return scenario_from_dict(data, f"generated scenario {data['scenario']['name']}")


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"TOML scenario values must be finite, got {v}")
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(data: dict) -> str:
    """TOML text of a generated scenario dict (tables, sub-tables and arrays of tables of scalars)."""
    lines: list[str] = ["# Generated by scenarios/authoring/generate_highway.py -- do not edit by hand."]

    def table(path: str, d: dict, header: str):
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and isinstance(v[0], dict))}
        lines.append("")
        lines.append(header)
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in scalars.items())
        for k, v in d.items():
            if isinstance(v, dict):
                table(f"{path}.{k}", v, f"[{path}.{k}]")
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    table(f"{path}.{k}", item, f"[[{path}.{k}]]")

    for key, value in data.items():
        table(key, value, f"[{key}]")
    return "\n".join(lines) + "\n"


def write_scenarios(scenarios: list[dict], outdir: str | Path) -> list[Path]:
    """Write every scenario as ``outdir/<name>.toml``; returns the paths."""
    from sensors.atomic import atomic_write_text

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for data in scenarios:
        p = out / f"{data['scenario']['name']}.toml"
        atomic_write_text(p, to_toml(data))
        paths.append(p)
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m scenarios.authoring.generate_highway",
                                description="write randomised highway scenario files (TOML)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--split", choices=SPLITS, default="heldout")
    p.add_argument("--block", type=int, default=0, help="scene-seed block of the split")
    p.add_argument("-n", type=int, default=12, help="number of scenarios")
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    if a.n < 1 or a.seed < 0 or a.block < 0:
        p.error("-n must be >= 1, --seed and --block >= 0")
    for path in write_scenarios(generate_split(a.seed, a.split, a.n, a.block), a.out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
