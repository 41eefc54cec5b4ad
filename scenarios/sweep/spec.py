"""Sweep files: an experiment, seeds, metrics, and its options held fixed or varied on a grid.

A sweep file (TOML) names an experiment of :mod:`scenarios.experiments`, the
seeds, the metrics to collect (dotted paths into the experiment's result JSON,
list items by index, e.g. ``error_vs_coefficient.0.error_m``), the options
held constant (``[fixed]``) and the options varied (``[grid]``, the cartesian
product of its lists). Option names and values are the fields of the
experiment's typed ``Config`` (``box_noise_px`` for ``--box-noise-px``), and
the config validates them -- the same rules as on the command line::

    [sweep]
    experiment = "ir-feedback-pf"
    seeds = [0, 1, 2]                 # or seeds = {start = 0, count = 5}
    metrics = ["error_vs_coefficient.0.error_m", "fixed_model_error_m"]
    [fixed]
    runs = 10
    walks = 0
    [grid]
    coefficients = ["0.3", "0.6", "0.9"]
"""

from __future__ import annotations

import difflib
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pydantic

from sensors.errors import InputError
from sensors.validation import StrictModel, read_toml, validate

RESERVED = {"seed": "set the seeds in [sweep].seeds"}


def seeds_from(v) -> tuple[int, ...]:
    """Seeds from a list of distinct integers >= 0 or ``{start = S, count = N}`` (a pydantic "before"
    validator body: a bad value is a ``ValueError`` naming the expected form)."""
    bad = ValueError("expected a list of integer seeds or {start = S, count = N}")
    if isinstance(v, dict):
        if set(v) - {"start", "count"} or "count" not in v:
            raise bad
        start, count = v.get("start", 0), v["count"]
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in (start, count)) or count < 1 or start < 0:
            raise ValueError("expected {start = S, count = N} with integers S >= 0 and N >= 1")
        return tuple(range(start, start + count))
    if not isinstance(v, (list, tuple)) or not v:
        raise bad
    if not all(isinstance(x, int) and not isinstance(x, bool) for x in v):
        raise ValueError("expected integer seeds")
    if len(set(v)) != len(v):
        raise ValueError("expected distinct seeds")
    if any(x < 0 for x in v):
        raise ValueError("expected seeds >= 0")
    return tuple(v)


class _SweepSection(StrictModel):
    experiment: str
    seeds: tuple[int, ...]
    metrics: tuple[str, ...] = pydantic.Field(min_length=1)

    @pydantic.field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, v):
        return seeds_from(v)

    @pydantic.field_validator("metrics")
    @classmethod
    def _metrics(cls, v):
        if any(not m.strip() or any(not p for p in m.split(".")) for m in v):
            raise ValueError("expected non-empty dotted paths such as 'accuracy.rank_constrained'")
        if len(set(v)) != len(v):
            raise ValueError("expected distinct metric paths")
        return v


class _SweepFile(StrictModel):
    sweep: _SweepSection
    fixed: dict[str, Any] = {}
    grid: dict[str, list[Any]] = {}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. ``points`` are the grid points (raw option values, grid order)."""

    path: str
    text: str
    experiment: str
    seeds: tuple[int, ...]
    metrics: tuple[str, ...]
    fixed: dict
    grid: dict
    points: list[dict] = field(default_factory=list)

    @property
    def axes(self) -> list[str]:
        return list(self.grid)

    def tasks(self) -> list[tuple[int, int]]:
        """``(point index, seed)`` of every task, in report order."""
        return [(i, s) for i in range(len(self.points)) for s in self.seeds]

    def options(self, point: int) -> dict:
        """The raw option overrides of one task (fixed + grid point)."""
        return {**self.fixed, **self.points[point]}




def experiment_modules() -> dict:
    from scenarios.experiments import experiments

    return experiments()


def _check_name(name: str, config, where: str, fld: str, experiment: str) -> None:
    if name in RESERVED:
        raise InputError(where, fld, f"{name!r} cannot be swept here: {RESERVED[name]}")
    names = [n for n in config.option_names() if n not in RESERVED]
    if name not in names:
        hint = ""
        guess = difflib.get_close_matches(name.replace("-", "_").lstrip("_"), names, n=1)
        if guess:
            hint = f" (did you mean {guess[0]!r}?)"
        raise InputError(where, fld, f"experiment {experiment!r} has no option {name!r}{hint}; "
                                     f"its options: {', '.join(names) or '(none)'}")


def make_config(experiment: str, options: dict, seed: int, where: str = "sweep"):
    """The experiment's config with ``options`` (field names) and ``seed``; bad values are ``InputError``s."""
    cfg = experiment_modules()[experiment].Config
    return cfg.from_options({**options, "seed": int(seed)}, where=where)


def resolved_options(sweep: "Sweep", point: int) -> dict:
    """Every option of the experiment for one grid point (defaults + overrides), JSON values, seed left out."""
    opts = make_config(sweep.experiment, sweep.options(point), 0, sweep.path).options()
    opts.pop("seed", None)
    return opts


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every problem is a one-line :class:`InputError`."""
    path = Path(path)
    where = str(path)
    data = read_toml(path)
    text = path.read_text(encoding="utf-8")
    spec = validate(_SweepFile, data, where)
    mods = experiment_modules()
    name = spec.sweep.experiment
    if name not in mods:
        raise InputError(where, "sweep.experiment", f"unknown experiment {name!r}; known: {', '.join(mods)}")
    config = mods[name].Config
    for table in ("fixed", "grid"):
        for opt in getattr(spec, table):
            _check_name(opt, config, where, f"{table}.{opt}", name)
    both = sorted(set(spec.fixed) & set(spec.grid))
    if both:
        raise InputError(where, f"grid.{both[0]}", "is also in [fixed]; give each option in one table only")
    validate(config, dict(spec.fixed), where, prefix="fixed")
    for opt, values in spec.grid.items():
        if not values:
            raise InputError(where, f"grid.{opt}", "expected a non-empty list of values")
        for i, v in enumerate(values):
            try:
                config.model_validate({**spec.fixed, opt: v})
            except pydantic.ValidationError as exc:
                from sensors.validation import _describe

                raise InputError(where, f"grid.{opt}[{i}]", _describe(exc.errors()[0])) from None
    axes = list(spec.grid)
    points = [dict(zip(axes, combo)) for combo in itertools.product(*(spec.grid[a] for a in axes))]
    for point in points:  # options that are only wrong together (a cross-field check)
        validate(config, {**spec.fixed, **point}, where, prefix="grid point")
    return Sweep(path=where, text=text, experiment=name, seeds=spec.sweep.seeds, metrics=spec.sweep.metrics,
                 fixed=dict(spec.fixed), grid={a: list(spec.grid[a]) for a in axes}, points=points)
