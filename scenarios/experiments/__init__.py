"""Registry of experiments: ``depthfusion experiment NAME``, ``depthfusion sweep`` and ``depthfusion reproduce``.

Every package of this package that defines ``NAME`` is an experiment; what it
must define (``Config``, ``run``, ``report``, ``summary``, ...) is
:mod:`scenarios.experiments.base`'s contract.
"""

from __future__ import annotations

import importlib
import pkgutil


def experiments() -> dict:
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "NAME"):
            found.append(mod)
    found.sort(key=lambda m: (getattr(m, "ORDER", 100), m.NAME))
    return {m.NAME: m for m in found}
