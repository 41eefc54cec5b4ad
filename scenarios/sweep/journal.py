"""The journal of a sweep with an output directory: every finished task saved the moment it finishes.

A sweep writes its outputs (``results.csv``...) only when every task is done, atomically. Until then
each finished task's result is a small JSON file in a hidden directory beside the output,
``.<out name>.sweep-journal/``, written through a temporary file and a rename -- so a sweep that is
killed (SIGKILL, a power cut, a closed laptop) loses at most the tasks that were running. Run again with
the same sweep file and ``--out``, the sweep takes the journalled tasks as done and runs only the rest;
the outputs are those of an uninterrupted run (a task's metrics depend only on its experiment, options and
seed). The journal belongs to one sweep: its key is a SHA-256 over the sweep's experiment, resolved
options, seeds, metrics and the source of the package, so a changed sweep file or changed code starts
afresh (and says so) instead of mixing results. The journal is removed once the outputs are written.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from scenarios.sweep.spec import Sweep, resolved_options
from sensors.atomic import atomic_write_text

KEY_FILE = "sweep-key.json"


def journal_dir(out: str | Path) -> Path:
    """The journal directory of the output directory ``out``."""
    out = Path(out)
    return out.with_name(f".{out.name}.sweep-journal")


def sweep_key(sweep: Sweep) -> str:
    """What a journalled result must have been computed for (hex SHA-256)."""
    from sensors.provenance import code_fingerprint

    body = {"experiment": sweep.experiment, "seeds": list(sweep.seeds), "metrics": list(sweep.metrics),
            "options": [resolved_options(sweep, i) for i in range(len(sweep.points))],
            "code": code_fingerprint("sensors", "sim", "algorithms", "scenarios")}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


class Journal:
    """Finished tasks of ``sweep`` for the output directory ``out``.

    :meth:`open` reads what an earlier run left (``{(point, seed): task result}``) or starts an empty
    journal; :meth:`record` saves one result; :meth:`remove` deletes the journal.
    """

    def __init__(self, sweep: Sweep, out: str | Path):
        self.sweep, self.path = sweep, journal_dir(out)
        self.key = sweep_key(sweep)
        self.discarded = 0

    def open(self) -> dict[tuple[int, int], dict]:
        """The valid results of an earlier run of this very sweep; a journal of another sweep (or of
        other code) is cleared, and :attr:`discarded` says how many results it held."""
        done: dict[tuple[int, int], dict] = {}
        if self.path.is_dir():
            if self._stored_key() == self.key:
                done = self._read_tasks()
            else:
                self.discarded = len(list(self.path.glob("task-*.json")))
                shutil.rmtree(self.path, ignore_errors=True)
        self.path.mkdir(parents=True, exist_ok=True)
        if self._stored_key() != self.key:
            atomic_write_text(self.path / KEY_FILE, json.dumps({"key": self.key, "sweep": self.sweep.path}) + "\n")
        return done

    def record(self, task: tuple[int, int], result: dict) -> None:
        point, seed = task
        text = json.dumps({"point": point, "seed": seed, "result": result}, allow_nan=True)
        atomic_write_text(self.path / f"task-{point}-{seed}.json", text + "\n")

    def remove(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def _stored_key(self) -> str | None:
        try:
            return json.loads((self.path / KEY_FILE).read_text(encoding="utf-8"))["key"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def _read_tasks(self) -> dict[tuple[int, int], dict]:
        wanted = set(self.sweep.tasks())
        done = {}
        for f in self.path.glob("task-*.json"):
            try:
                rec = json.loads(f.read_text(encoding="utf-8"))
                task = (int(rec["point"]), int(rec["seed"]))
                result = rec["result"]
                ok = task in wanted and isinstance(result.get("values"), dict) and not result.get("missing")
            except (OSError, ValueError, KeyError, TypeError, AttributeError):
                ok = False
            if ok:
                done[task] = result
            else:                                   # not this sweep's, or unreadable: run that task again
                f.unlink(missing_ok=True)
        return done
