"""Speed benchmarks (``depthfusion bench``): each module defines ``BENCHMARKS = {name: fn() -> dict}``.

A benchmark returns ``value``, ``unit``, ``target``, ``meets_target`` and, where
it makes sense, a ``ratio`` measured in the same run (against real time or a
reference implementation) -- these machines are shared and noisy, so absolute
timings alone mean little.
"""

from __future__ import annotations

import importlib
import pkgutil


def benchmarks() -> dict:
    """Every ``BENCHMARKS`` entry of the modules of this package, by module name."""
    found = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        found.update(getattr(mod, "BENCHMARKS", {}))
    return found
