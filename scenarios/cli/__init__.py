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
import signal
import sys
import threading

from scenarios.cli.common import Parser
from sensors.errors import InputError


def _command_modules(only: str | None = None) -> list:
    """Every module of this package with a ``register`` function, in ``ORDER``; ``only``: just that one."""
    names = [i.name for i in pkgutil.iter_modules(__path__)]
    if only is not None:
        names = [n for n in names if n == only]
    mods = [importlib.import_module(f"{__name__}.{n}") for n in names]
    return sorted((m for m in mods if hasattr(m, "register")), key=lambda m: getattr(m, "ORDER", 100))


def _light_command(argv: list[str] | None) -> str | None:
    """The command of ``argv`` when its module is marked ``LIGHT`` (it starts fast on its own: the others'
    registration imports the experiments, which takes seconds), else ``None``."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0].startswith("-"):
        return None
    try:
        mod = importlib.import_module(f"{__name__}.{argv[0]}")
    except (ImportError, ValueError):
        return None
    return argv[0] if getattr(mod, "LIGHT", False) and hasattr(mod, "register") else None


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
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
    for mod in _command_modules(only):
        mod.register(sub)
    return parser


def _terminate(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(_light_command(argv))
    args = parser.parse_args(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)    # a SIGTERM cleans up like Ctrl-C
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
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
