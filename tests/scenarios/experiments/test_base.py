"""One typed config per experiment: its fields become the CLI flags, with defaults shown and the config validating."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Literal

import pydantic
import pytest

from scenarios.experiments import experiments
from scenarios.experiments.base import ExperimentConfig, add_config_arguments, config_from_args
from sensors.errors import InputError


class Demo(ExperimentConfig):
    runs: int = pydantic.Field(30, ge=1, description="how many runs")
    rate: float = pydantic.Field(0.5, description="a rate (1/s)")
    mode: Literal["a", "b"] = pydantic.Field("a", description="the mode")
    fast: bool = pydantic.Field(False, description="go fast")
    gains: tuple[float, ...] = pydantic.Field((0.1, 0.2), description="gains")
    out: Path | None = pydantic.Field(None, description="somewhere")


def _parse(argv):
    p = argparse.ArgumentParser(exit_on_error=False)
    add_config_arguments(p, Demo)
    return config_from_args(Demo, p.parse_args(argv))


def test_flags_default_to_the_config():
    assert _parse([]) == Demo()


def test_flags_reach_the_config_with_its_types():
    c = _parse(["--runs", "4", "--rate", "2", "--mode", "b", "--fast", "--gains", "0.3,0.6", "--seed", "9"])
    assert (c.runs, c.rate, c.mode, c.fast, c.gains, c.seed) == (4, 2.0, "b", True, (0.3, 0.6), 9)
    assert _parse(["--gains", "1", "2"]).gains == (1.0, 2.0)
    assert _parse(["--no-fast"]).fast is False


def test_the_config_not_argparse_decides_and_the_error_names_the_flag():
    with pytest.raises(InputError, match=r"^--runs: .*greater than or equal to 1"):
        _parse(["--runs", "0"])
    with pytest.raises(InputError, match=r"^--rate: "):
        _parse(["--rate", "fast"])


def test_help_shows_every_default_once():
    p = argparse.ArgumentParser()
    add_config_arguments(p, Demo)
    text = p.format_help()
    for flag, default in (("--runs", "30"), ("--rate", "0.5"), ("--gains", "0.1,0.2"), ("--seed", "0"),
                          ("--fast", "off"), ("--out", "none")):
        assert flag in text and f"(default: {default})" in text


def test_a_list_option_takes_one_value_or_a_comma_string_anywhere():
    assert Demo(gains="0.4,0.8").gains == (0.4, 0.8) and Demo(gains=0.7).gains == (0.7,)


@pytest.mark.parametrize("name", sorted(experiments()))
def test_every_experiment_has_a_config_with_documented_options(name):
    mod = experiments()[name]
    assert issubclass(mod.Config, ExperimentConfig)
    cfg = mod.Config()
    assert cfg.seed == 0
    for field, info in mod.Config.model_fields.items():
        assert info.description, f"{name}: option {field!r} has no description"
    assert mod.Config.from_options(cfg.options()) == cfg  # the JSON form of the options reads back
