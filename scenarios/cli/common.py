"""The flags every command spells the same way, and the parser class of the CLI.

* ``--seed N`` -- the run's seed, its default shown;
* ``--out DIR`` -- a directory (created; a file inside it is named in the help); only a command whose whole
  output is one picture or video (``preview --out PNG``, ``view --out FILE.mp4``) takes a file;
* ``--json`` -- machine-readable output on stdout instead of text;
* ``--quiet`` -- no progress bar;
* ``--workers N`` -- worker processes (:mod:`scenarios.parallel`);
* ``--overwrite`` -- replace an existing ``--out`` directory once the new one is complete.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


class Parser(argparse.ArgumentParser):
    """Usage errors print the usage and exit with status 2, like every other bad input."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def seed(text: str) -> int:
    """A ``--seed`` value: a whole number >= 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def add_seed(p, default: int | None = 0, what: str = "seed of the run's random generator") -> None:
    shown = "the scenario's own" if default is None else str(default)
    p.add_argument("--seed", type=seed, default=default, metavar="N", help=f"{what} (default: {shown})")


def add_out(p, *, required: bool = False, default: Path | None = None, what: str = "write the results here") -> None:
    shown = f" (default: {default})" if default is not None else ""
    p.add_argument("--out", type=Path, required=required, default=default, metavar="DIR",
                   help=f"{what}; a directory{shown}")


def add_json(p, what: str = "print the result as JSON on stdout instead of text") -> None:
    p.add_argument("--json", action="store_true", help=what)


def add_quiet(p) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_workers(p, default: int | None = 1, what: str = "worker processes") -> None:
    shown = "one per core" if default is None else str(default)
    p.add_argument("--workers", type=int, default=default, metavar="N", help=f"{what} (default: {shown})")


def add_overwrite(p) -> None:
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out directory (only once the new one is complete)")
