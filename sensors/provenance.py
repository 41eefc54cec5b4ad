"""Where data came from: the one package version string and the one code fingerprint.

Dataset manifests, sweep outputs and cached models record both, so a reader
can tell which release wrote a file and a cache can tell whether the code
that made it has changed since.
"""

from __future__ import annotations

import hashlib
import importlib.util
from functools import lru_cache
from pathlib import Path

UNKNOWN_VERSION = "0+unknown"
"""The version of a source tree that is not installed (PEP 440 local version)."""


@lru_cache(maxsize=1)
def package_version() -> str:
    """The installed distribution's version, or :data:`UNKNOWN_VERSION`."""
    try:
        from importlib.metadata import version

        return version("depthfusion")
    except Exception:  # running from a source tree that is not installed
        return UNKNOWN_VERSION


def _files(name: str) -> list[Path]:
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(name)
    origin = Path(spec.origin).resolve()
    if spec.submodule_search_locations:  # a package: every module below it
        return sorted(origin.parent.rglob("*.py"))
    return [origin]


@lru_cache(maxsize=32)
def code_fingerprint(*modules: str) -> str:
    """SHA-256 (hex) over the source of ``modules`` (dotted names; a package counts with
    every module below it), their relative paths included: two trees give the same
    fingerprint exactly when those files are the same."""
    h = hashlib.sha256()
    for name in modules:
        files = _files(name)
        root = files[0].parent if len(files) == 1 else Path(importlib.util.find_spec(name).origin).resolve().parent
        for path in files:
            h.update(f"{name}:{path.relative_to(root).as_posix()}".encode())
            h.update(b"\0")
            h.update(path.read_bytes())
    return h.hexdigest()
