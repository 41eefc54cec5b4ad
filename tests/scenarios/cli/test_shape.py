"""One CLI shape: the same flag names for the same things in every command."""

from __future__ import annotations

import argparse

import pytest

from scenarios.cli import build_parser


def _commands(parser, prefix=()):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, (*prefix, name))
    if prefix:
        yield " ".join(prefix), parser


COMMANDS = dict(_commands(build_parser()))
FILE_OUT = {"preview", "view"}


def test_every_command_is_reachable():
    for name in ("generate", "experiment radar-vision", "reproduce", "sweep", "bench", "ir classify", "ir train",
                 "associate", "track", "export ptb", "preview", "view"):
        assert name in COMMANDS


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_shared_flags_are_spelled_the_same(name):
    opts = {s: a for a in COMMANDS[name]._actions for s in a.option_strings}
    assert "--no-progress" not in opts, f"{name}: use --quiet"
    if "--out" in opts:
        # a directory, except for the commands whose whole output is one picture or video
        want = {"preview": "PNG", "view": "FILE.mp4"}.get(name, "DIR")
        assert opts["--out"].metavar == want, f"{name}: --out is a directory (or the one file of {sorted(FILE_OUT)})"
    if "--seed" in opts:
        assert "default" in (opts["--seed"].help or ""), f"{name}: --seed must show its default"
    if "--json" in opts:
        assert opts["--json"].nargs == 0


def test_help_of_every_command_renders():
    for name, parser in COMMANDS.items():
        assert parser.format_help().strip(), name
