"""What every experiment is: a typed config, ``run``, ``report``, ``summary``.

Each experiment is a package of :mod:`scenarios.experiments` whose
``__init__`` defines

* ``NAME`` (str, e.g. ``"ir-direction"``), ``HELP`` (one line), ``ORDER``
  (its place in the report);
* ``Config`` -- a subclass of :class:`ExperimentConfig`: every option with
  its type, default, bounds and meaning, written once. The CLI flags
  (``depthfusion experiment NAME --help``), the sweep files' ``[fixed]`` and
  ``[grid]`` tables and the report all read it;
* ``run(config, progress=True) -> dict`` -- simulate, run the methods, score;
  JSON-able metrics;
* ``report(result, outdir) -> str`` -- its plots into ``outdir`` and its
  Markdown section of ``results/REPORT.md``;
* ``summary(result) -> str`` -- the console text.

A ``run`` wraps the part of its work that evaluates on held-out *generated*
scenarios (many seeded scenarios, with their own selection) in
``with heldout_stage():`` -- :func:`heldout_stage`: ``depthfusion reproduce``
times that part as a stage of its own, beside the core reproduction. An
experiment with such an evaluation also defines ``HELDOUT_OFF``: the config
options that leave it out (``reproduce --no-heldout``), or ``"all"`` when the
whole experiment is one.

Experiments import :mod:`sim`, :mod:`algorithms`, :mod:`sensors` and this
module, never each other and never :mod:`scenarios.cli`.
"""

from __future__ import annotations

import argparse
import contextlib
import contextvars
import types
import typing
from pathlib import Path
from typing import Any, Literal, Mapping

import pydantic

from sensors.errors import InputError
from sensors.validation import validate


_STAGE_OBSERVER: contextvars.ContextVar = contextvars.ContextVar("heldout_stage_observer", default=None)


@contextlib.contextmanager
def heldout_stage():
    """Mark a block of an experiment's ``run`` as its held-out evaluation over generated scenarios.

    Outside :func:`observe_heldout_stage` (``experiment``, ``sweep``, tests) this does nothing; under it the
    observer's context manager wraps the block (``reproduce`` times it as its own stage).
    """
    observer = _STAGE_OBSERVER.get()
    if observer is None:
        yield
        return
    with observer():
        yield


@contextlib.contextmanager
def observe_heldout_stage(observer):
    """Within this block, every :func:`heldout_stage` block runs inside ``observer()`` (a context manager)."""
    token = _STAGE_OBSERVER.set(observer)
    try:
        yield
    finally:
        _STAGE_OBSERVER.reset(token)


class ExperimentConfig(pydantic.BaseModel):
    """Base of every experiment's options; subclasses add fields with ``Field(default, description=...)``.

    ``seed`` seeds the run's one random generator; a config is frozen and
    unknown options are errors.
    """

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)

    seed: int = pydantic.Field(0, ge=0, description="seed of the run's random generator")

    @pydantic.model_validator(mode="before")
    @classmethod
    def _scalars_to_lists(cls, data):
        """A list option also takes one value, or a comma-separated string (``"0.3,0.6"``), as on the CLI."""
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for name, field in cls.model_fields.items():
            v = out.get(name)
            if v is None or _sequence_item(_unwrap(field.annotation)[0]) is None:
                continue
            if isinstance(v, str):
                out[name] = [p.strip() for p in v.split(",") if p.strip()]
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                out[name] = [v]
        return out

    @classmethod
    def from_options(cls, options: Mapping[str, Any], where: str = "options", prefix: str = ""):
        """Validate ``options`` (names as the fields); a bad value is a one-line ``InputError``."""
        return validate(cls, dict(options), where, prefix)

    @classmethod
    def option_names(cls) -> list[str]:
        return list(cls.model_fields)

    def options(self) -> dict[str, Any]:
        """The resolved options as JSON values (what a report or sweep records)."""
        return self.model_dump(mode="json")


# --- the CLI bridge: one flag per field ---------------------------------------------------------

def _unwrap(annotation) -> tuple[Any, bool]:
    """``(inner type, optional)`` of ``X | None`` / ``Optional[X]``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return annotation, False


def _sequence_item(annotation):
    """The item type of ``tuple[X, ...]`` / ``list[X]``, else ``None``."""
    origin = typing.get_origin(annotation)
    if origin in (tuple, list):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        return args[0] if args else str
    return None


def _choices(annotation):
    if typing.get_origin(annotation) is Literal:
        return [str(a) for a in typing.get_args(annotation)]
    return None


def _default_text(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, (tuple, list)):
        return ",".join(str(v) for v in value) or "(none)"
    if isinstance(value, bool):
        return "on" if value else "off"
    return str(value)


class _SplitCommas(argparse.Action):
    """A list option: ``--x a b`` and ``--x a,b`` both give ``["a", "b"]``."""

    def __call__(self, parser, namespace, values, option_string=None):
        out = []
        for v in values:
            out += [p for p in str(v).split(",") if p != ""]
        setattr(namespace, self.dest, out)


def add_config_arguments(parser: argparse.ArgumentParser, config: type[ExperimentConfig]) -> None:
    """One flag per field of ``config`` (``per_class`` -> ``--per-class``), help with its default.

    Values reach :meth:`ExperimentConfig.from_options` as given (strings), so the
    config's own validation -- not argparse -- decides what is valid; flags not
    given are absent from the namespace and take the config's default.
    """
    for name, field in config.model_fields.items():
        flag = "--" + name.replace("_", "-")
        inner, optional = _unwrap(field.annotation)
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        help_text = (field.description or name.replace("_", " "))
        help_text = f"{help_text} (default: {extra.get('default_text') or _default_text(field.default)})"
        kw: dict[str, Any] = {"dest": name, "default": argparse.SUPPRESS, "help": help_text.replace("%", "%%")}
        if inner is bool:
            kw["action"] = argparse.BooleanOptionalAction
        elif (item := _sequence_item(inner)) is not None:
            kw.update(nargs="+", action=_SplitCommas, metavar=extra.get("metavar") or _metavar(item))
        else:
            choices = _choices(inner)
            if choices is not None:
                kw["choices"] = choices
            else:
                kw["metavar"] = extra.get("metavar") or _metavar(inner)
        parser.add_argument(flag, **kw)


def _metavar(t) -> str:
    if _choices(t):
        return "{" + ",".join(_choices(t)) + "}"
    return {int: "N", float: "X", str: "TEXT", Path: "PATH"}.get(t, "VALUE")


def config_from_args(config: type[ExperimentConfig], args: argparse.Namespace) -> ExperimentConfig:
    """The config of the flags given in ``args`` (others default); bad values name the flag."""
    given = {k: getattr(args, k) for k in config.model_fields if hasattr(args, k)}
    try:
        return config.model_validate(given)
    except pydantic.ValidationError as exc:
        first = exc.errors()[0]
        name = str(first["loc"][0]) if first["loc"] else ""
        flag = "--" + name.replace("_", "-") if name else "options"
        from sensors.validation import _describe

        raise InputError(flag, None, _describe(first)) from None
