""":class:`RecordDataset`: a wrapper that saves every episode as an ordinary depthfusion dataset.

``RecordDataset(env, "rollouts/")`` writes episode ``n`` (counted from 0 per wrapper) into
``rollouts/episode_NNNN/`` (:mod:`sensors.formats.dataset`: ``manifest.json``, ``ir.csv``,
``groundtruth.csv``, ``camera/<camera>/``, ``radar/<radar>/``) when the episode ends (terminated or
truncated), when ``reset`` starts another, or on ``close`` -- atomically (:func:`sensors.atomic.atomic_dir`),
so a crash leaves no directory that looks complete. ``sensors.Dataset(path)``, ``depthfusion track`` and the
experiments' loaders read it like any generated dataset.

What is recorded, per step (the reset's observation included):

* ``PersonFollowing-v0`` -- the IR readings, the colour frame when the env renders images
  (``image=True``; the manifest's rig has the camera at the rendered size), every person's
  :class:`sensors.GroundTruth` (the target with ``target = True`` and its image truth; ``frame`` = the
  step) and the robot's (``object_id = "platform"``);
* ``HighwayRadar-v0`` / the ``RadarCamera`` observation -- the radar scan (profile and detections), the
  colour frame when rendered (``image=True``; its ``detections`` are the camera boxes), every vehicle's
  ground truth with its camera truth.

Besides the streams: ``episode.csv`` (``step, t, action..., reward, terminated, truncated``), named in the
manifest's ``generator`` with the env id, the reset seed and the episode's return.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

from sensors.atomic import atomic_dir
from sensors.formats.dataset import DatasetContents, write_dataset_files


class RecordDataset(gym.Wrapper):
    """Save each episode of ``env`` as a dataset under ``directory`` (see the module docstring).

    ``overwrite`` replaces existing episode directories (else an existing one is a ``FileExistsError``
    before anything is simulated). :attr:`paths` lists the datasets written so far."""

    def __init__(self, env: gym.Env, directory: str | Path, *, prefix: str = "episode", overwrite: bool = False):
        super().__init__(env)
        self.directory = Path(directory)
        self.prefix, self.overwrite = prefix, overwrite
        self.paths: list[Path] = []
        self._episode = 0
        self._buf: dict | None = None

    def _next_path(self) -> Path:
        return self.directory / f"{self.prefix}_{self._episode:04d}"

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._flush()
        if self._next_path().exists() and not self.overwrite:
            raise FileExistsError(f"{self._next_path()}: already exists (pass overwrite=True to replace it)")
        obs, info = self.env.reset(seed=seed, options=options)
        self._buf = {"seed": seed, "ir": [], "truth": [], "camera": [], "radar": [], "steps": [], "return": 0.0}
        self._collect(0)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._buf is not None:
            k = len(self._buf["steps"]) + 1
            self._collect(k)
            a = np.atleast_1d(np.asarray(action, dtype=float)).tolist()
            self._buf["steps"].append((k, self._time(), a, float(reward), bool(terminated), bool(truncated)))
            self._buf["return"] += float(reward)
            if terminated or truncated:
                self._flush()
        return obs, reward, terminated, truncated, info

    def close(self):
        try:
            self._flush()
        finally:
            super().close()

    # --- collecting -------------------------------------------------------------------------------------
    def _time(self) -> float:
        u = self.env.unwrapped
        rec = getattr(u, "records", None)
        if rec:
            return float(rec["t"])
        return float(getattr(u, "time", 0.0))

    def _collect(self, k: int) -> None:
        u, b = self.env.unwrapped, self._buf
        rec = getattr(u, "records", None)
        if rec is not None:                                    # PersonFollowing-v0
            b["ir"] += rec["ir"]
            b["truth"] += rec["truth"]
            if rec["frame"] is not None:
                b["camera"].append(rec["frame"])
            return
        ot = getattr(u, "observation_type", None)
        if ot is None or not hasattr(ot, "last_scan"):
            raise TypeError(f"RecordDataset: {type(u).__name__} is neither PersonFollowing-v0 nor observed with "
                            "the RadarCamera observation type")
        b["truth"] += [dataclasses.replace(g, frame=k) for g in ot.last_truth]
        b["radar"].append(ot.last_scan)
        if ot.last_frame is not None:
            b["camera"].append(ot.last_frame)

    # --- writing -------------------------------------------------------------------------------------------
    def _rig_and_scenario(self):
        u = self.env.unwrapped
        if hasattr(u, "records"):
            rig = u.rig
            spec = u.cam.camera.spec
            cams = tuple(spec if c.name == spec.name else c for c in rig.camera)
            return rig.model_copy(update={"camera": cams}), u.scenario_text, u.sc.model_dump(mode="json")
        ot = u.observation_type
        return ot.rig, "", {"highway_env_config": _jsonable(u.config)}

    def _flush(self) -> None:
        b, self._buf = self._buf, None
        if b is None:
            return
        rig, text, scenario = self._rig_and_scenario()
        path = self._next_path()
        self._episode += 1
        spec = self.env.spec.id if self.env.spec is not None else type(self.env.unwrapped).__name__
        with atomic_dir(path, overwrite=self.overwrite) as tmp:
            (tmp / "episode.csv").write_text(_episode_csv(b["steps"]), encoding="utf-8")
            truth = sorted(b["truth"], key=lambda g: g.t)
            contents = DatasetContents(
                rig=rig, seed=b["seed"], scenario_text=text, scenario=scenario, ir=b["ir"], truth=truth,
                camera=b["camera"], radar=b["radar"],
                generator={"env": spec, "episode_file": "episode.csv", "steps": len(b["steps"]),
                           "return": b["return"], "reset_seed": b["seed"],
                           "scenario_file": getattr(self.env.unwrapped, "scenario_path", None)})
            write_dataset_files(tmp, contents)
        self.paths.append(path)


def _episode_csv(steps) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    n = max((len(a) for _, _, a, *_ in steps), default=0)
    w.writerow(["step", "t", *(f"action_{i}" for i in range(n)), "reward", "terminated", "truncated"])
    for k, t, a, r, term, trunc in steps:
        w.writerow([k, repr(t), *(repr(float(v)) for v in a), repr(r), int(term), int(trunc)])
    return out.getvalue()


def _jsonable(value):
    """``value`` with what JSON cannot hold (objects, NaN) replaced by their text."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    return repr(value)
