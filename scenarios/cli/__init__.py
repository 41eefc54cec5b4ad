"""The ``depthfusion`` command line: thin commands that parse, call and print.

Each sub-command is a module of this package exposing ``register(subparsers)``
(and ``ORDER``, its place in ``--help``); the flags every command shares are
in :mod:`scenarios.cli.common`. Bad input anywhere surfaces as
:class:`sensors.InputError`: one line on stderr, exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from scenarios.cli.common import Parser
from sensors.errors import InputError


def _command_modules() -> list:
    """Every module of this package with a ``register`` function, in ``ORDER``."""
    mods = [importlib.import_module(f"{__name__}.{i.name}") for i in pkgutil.iter_modules(__path__)]
    return sorted((m for m in mods if hasattr(m, "register")), key=lambda m: getattr(m, "ORDER", 100))


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="depthfusion",
        description=(
            "Simulation-first testbed for depth-based sensor fusion: generate ground-truthed "
            "datasets from simulated IR, RGB-D, camera and radar sensors, run the dissertation's "
            "algorithms and baselines on them (or on recorded logs), score them and reproduce "
            "the dissertation's results."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for mod in _command_modules():
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"depthfusion: error: {exc}", file=sys.stderr)
        return 2
    except FileExistsError as exc:
        print(f"depthfusion: error: {exc}: already exists (pass --overwrite to replace it)", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader of stdout went away (e.g. `| head`): stop quietly, as Unix tools do
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        print("depthfusion: interrupted; nothing incomplete was left behind", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
