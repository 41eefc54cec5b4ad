"""Speed benchmarks (``depthfusion bench``): each module defines ``BENCHMARKS = {name: fn() -> dict}``.

A benchmark returns ``value``, ``unit``, ``target``, ``meets_target`` and, where
it makes sense, a ``ratio`` measured in the same run (against real time or a
reference implementation) -- these machines are shared and noisy, so absolute
timings alone mean little. A module may also define ``PLOTS = {name: fn(result,
out_dir) -> file name}`` for a figure of a result (see :func:`plots`).
"""

from __future__ import annotations

import importlib
import pkgutil


def _collect(attr: str) -> dict:
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        found.update(getattr(mod, attr, {}))
    return found


def benchmarks() -> dict:
    """Every ``BENCHMARKS`` entry of the modules of this package, by module name."""
    return _collect("BENCHMARKS")


def plots() -> dict:
    """Every ``PLOTS`` entry (benchmark name -> ``fn(result, out_dir) -> file name or None``): a figure of a
    benchmark's result, which ``reproduce`` puts in the report below the table."""
    return _collect("PLOTS")
