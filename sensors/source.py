"""The source interface: as small as gymnasium's ``reset`` / ``step`` / ``close``.

A *source* is anything that produces records -- a simulated scene, a dataset
on disk, a user's recorded log. ``reset(seed=...)`` starts it and returns the
rig; each ``step()`` returns the records of the next tick (all with the same
or nearly the same ``t``), or ``None`` when the source is exhausted;
``close()`` releases what it holds (a simulator client, open files) and may
be called more than once. Sources are context managers: ``with src: ...``
closes it on the way out.
"""

from __future__ import annotations

from typing import Iterator, Protocol, Sequence, runtime_checkable

from sensors.records import Record
from sensors.rig import Rig


@runtime_checkable
class Source(Protocol):
    def reset(self, *, seed: int | None = None) -> Rig: ...

    def step(self) -> Sequence[Record] | None: ...

    def close(self) -> None: ...

    def __enter__(self): ...

    def __exit__(self, *exc) -> None: ...


class SourceBase:
    """Mix-in for sources: a ``close`` that does nothing, and context-manager use."""

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def iter_records(source: Source, *, seed: int | None = None) -> Iterator[Record]:
    """Reset ``source`` and yield every record it produces, tick by tick (the caller closes it)."""
    source.reset(seed=seed)
    while (tick := source.step()) is not None:
        yield from tick
