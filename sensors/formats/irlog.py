"""IR range logs: the CSV format users bring their recordings in.

One row per reading; columns

* ``t`` -- seconds (finite, ``|t| <= 1e11``: Unix times fit),
* ``sensor`` -- a sensor name from the rig,
* ``range_m`` (m, 0 to :data:`MAX_RANGE_M`) and/or ``voltage_v`` -- a voltage-only log is converted with
  Eq. (1) (:func:`sensors.sharp.voltage_to_range_m`).

Extra columns are ignored. Faults of a recording are repaired deterministically and
reported (:class:`IRFaults`, from :func:`read_ir_csv_checked`): rows out of time order are
sorted back (stable, by time); rows repeating a ``(t, sensor)`` pair keep the first row
(a repeat with other values is a *conflict*); a sensor silent for more than
:data:`GAP_FACTOR` times its median sampling interval (and at least :data:`MIN_GAP_S`)
is a *gap* (left as it is: no readings are invented). Datasets store their IR stream in this format too
(``ir.csv``, with both ``range_m`` and ``voltage_v``).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from sensors.errors import InputError
from sensors.records import IRReading
from sensors.rig import Rig
from sensors.sharp import voltage_to_range_m
from sensors.validation import read_text

IR_COLUMNS = ("t", "sensor", "voltage_v", "range_m")
MAX_ABS_T_S = 1e11
"""Largest accepted ``|t|`` (s): Unix times for the next 3000 years; beyond it a time is a corrupt value."""
MAX_RANGE_M = 1000.0
"""Largest accepted range (m): far beyond any IR sensor's reach, so a larger one is a corrupt value."""
GAP_FACTOR = 5.0
"""A pause longer than this many times a sensor's median sampling interval is a gap ..."""
MIN_GAP_S = 0.5
"""... if it is also at least this long (s)."""


@dataclass(frozen=True)
class IRLog:
    """An IR stream as columns: ``t`` (s), ``sensor`` (names), ``range_m`` (m), ``voltage_v`` (V).

    This is the array view of a sequence of :class:`IRReading`; algorithms that
    work on windows of readings use it.
    """

    t: np.ndarray
    sensor: np.ndarray
    range_m: np.ndarray
    voltage_v: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def from_readings(cls, readings: Iterable[IRReading]) -> "IRLog":
        rs = [r for r in readings if isinstance(r, IRReading)]
        return cls(
            np.array([r.t for r in rs], dtype=float),
            np.array([r.sensor for r in rs], dtype=object),
            np.array([r.range_m for r in rs], dtype=float),
            np.array([r.voltage_v for r in rs], dtype=float),
        )

    def readings(self) -> Iterator[IRReading]:
        for t, s, r, v in zip(self.t, self.sensor, self.range_m, self.voltage_v):
            yield IRReading(float(t), str(s), float(r), float(v))

    def select(self, mask) -> "IRLog":
        return IRLog(self.t[mask], self.sensor[mask], self.range_m[mask], self.voltage_v[mask])

    def sensor_index(self, rig: Rig) -> np.ndarray:
        """Index of each reading's sensor in ``rig.ir_sensor``."""
        lookup = {n: i for i, n in enumerate(rig.ir_names)}
        return np.array([lookup[s] for s in self.sensor], dtype=int)


@dataclass
class IRFaults:
    """What was wrong with a log's timing and how it was repaired (times in s, as in the log).

    ``out_of_order``: times of the rows found earlier than a row above them (sorted back into place);
    ``duplicates``: ``(t, sensor)`` of rows repeating an earlier row exactly (dropped); ``conflicts``:
    ``(t, sensor)`` of rows repeating an earlier row's time and sensor with other values (dropped, the
    first row kept); ``gaps``: ``(t_start, t_end, sensors)`` of pauses (nothing changed).
    """

    out_of_order: list[float] = field(default_factory=list)
    duplicates: list[tuple[float, str]] = field(default_factory=list)
    conflicts: list[tuple[float, str]] = field(default_factory=list)
    gaps: list[tuple[float, float, tuple[str, ...]]] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.out_of_order or self.duplicates or self.conflicts or self.gaps)

    def to_dict(self) -> dict:
        """JSON-ready: counts and the times of each kind."""
        return {
            "out_of_order": {"count": len(self.out_of_order), "t": self.out_of_order},
            "duplicates": {"count": len(self.duplicates), "t": [t for t, _ in self.duplicates]},
            "conflicts": {"count": len(self.conflicts), "rows": [{"t": t, "sensor": s} for t, s in self.conflicts]},
            "gaps": {"count": len(self.gaps), "spans": [{"t_start": a, "t_end": b, "duration_s": b - a,
                                                         "sensors": list(ss)} for a, b, ss in self.gaps]},
        }

    def messages(self, limit: int = 4) -> list[str]:
        """One line per kind of fault, giving the first ``limit`` times."""
        def times(ts):
            more = f" and {len(ts) - limit} more" if len(ts) > limit else ""
            return ", ".join(f"{t:g}" for t in ts[:limit]) + more
        out = []
        if self.out_of_order:
            out.append(f"{len(self.out_of_order)} row(s) out of time order (sorted back into place) at t = "
                       f"{times(self.out_of_order)} s")
        if self.conflicts:
            out.append(f"{len(self.conflicts)} row(s) repeat an earlier row's time and sensor with other values "
                       f"(the first row kept) at t = {times([t for t, _ in self.conflicts])} s")
        if self.duplicates:
            out.append(f"{len(self.duplicates)} duplicated row(s) dropped at t = "
                       f"{times([t for t, _ in self.duplicates])} s")
        if self.gaps:
            spans = ", ".join(f"{a:g}-{b:g} s ({'/'.join(ss)})" for a, b, ss in self.gaps[:limit])
            more = f" and {len(self.gaps) - limit} more" if len(self.gaps) > limit else ""
            out.append(f"{len(self.gaps)} gap(s) without readings: {spans}{more}")
        return out


def _fmt(x: float) -> str:
    return "" if math.isnan(x) else repr(float(x))


def format_ir_csv(readings: Iterable[IRReading]) -> str:
    """The CSV text of ``readings`` (deterministic formatting)."""
    buf = io.StringIO()
    buf.write(",".join(IR_COLUMNS) + "\n")
    for r in readings:
        buf.write(f"{r.t!r},{r.sensor},{_fmt(r.voltage_v)},{_fmt(r.range_m)}\n")
    return buf.getvalue()


def _number(text: str, where: str, line: int, column: str, *, allow_empty: bool) -> float:
    text = text.strip()
    if text == "" and allow_empty:
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise InputError(where, f"line {line}: {column}", f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(where, f"line {line}: {column}", f"expected a finite number, got {text!r}")
    return value


def read_ir_csv(path: str | Path, rig: Rig | None = None) -> IRLog:
    """Read and validate an IR log, repairing its timing faults (see :func:`read_ir_csv_checked`)."""
    return read_ir_csv_checked(path, rig)[0]


def read_ir_csv_checked(path: str | Path, rig: Rig | None = None) -> tuple[IRLog, IRFaults]:
    """Read and validate an IR log: ``(log, faults)``.

    Raises :class:`InputError` naming the file, line and column for bytes that are not UTF-8, a missing
    column, an unknown sensor (when ``rig`` is given), a NaN, infinite or negative range, a non-numeric value
    or a time beyond :data:`MAX_ABS_T_S`. Rows out of order, repeated and gaps are repaired as the module
    docstring says and listed in ``faults``.
    """
    path = Path(path)
    where = str(path)
    reader = csv.reader(io.StringIO(read_text(path, "IR log")))
    try:
        header = [h.strip().lstrip("\ufeff") for h in next(reader)]
    except StopIteration:
        raise InputError(where, None, "empty file; expected a header with columns t, sensor, range_m and/or voltage_v") from None
    except csv.Error as exc:
        raise InputError(where, "line 1", f"not a CSV header ({exc})") from None
    for col in ("t", "sensor"):
        if col not in header:
            raise InputError(where, "header", f"missing column {col!r} (columns are {', '.join(header)})")
    if "range_m" not in header and "voltage_v" not in header:
        raise InputError(where, "header", "needs a 'range_m' or a 'voltage_v' column")
    ci = {c: header.index(c) for c in IR_COLUMNS if c in header}
    known = set(rig.ir_names) if rig is not None else None
    rows: list[tuple[float, str, float, float]] = []
    lineno = 1
    try:
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            rows.append(_row(row, header, ci, known, where, lineno))
    except csv.Error as exc:
        raise InputError(where, f"line {lineno + 1}", f"not valid CSV ({exc})") from None
    rows, faults = _repair(rows)
    ts, names, ranges, volts = (list(c) for c in zip(*rows)) if rows else ([], [], [], [])
    log = IRLog(np.array(ts, dtype=float), np.array(names, dtype=object), np.array(ranges, dtype=float),
                np.array(volts, dtype=float))
    faults.gaps = find_gaps(log)
    return log, faults


def _row(row, header, ci, known, where: str, lineno: int) -> tuple[float, str, float, float]:
    if len(row) < len(header):
        raise InputError(where, f"line {lineno}", f"expected {len(header)} columns, got {len(row)}")
    t = _number(row[ci["t"]], where, lineno, "t", allow_empty=False)
    if abs(t) > MAX_ABS_T_S:
        raise InputError(where, f"line {lineno}: t", f"expected a time of at most {MAX_ABS_T_S:g} s, got {t!r}")
    name = row[ci["sensor"]].strip()
    if known is not None and name not in known:
        raise InputError(where, f"line {lineno}: sensor", f"unknown sensor {name!r}; the rig has {', '.join(sorted(known))}")
    v = _number(row[ci["voltage_v"]], where, lineno, "voltage_v", allow_empty="range_m" in ci) if "voltage_v" in ci else math.nan
    if "range_m" in ci:
        r = _number(row[ci["range_m"]], where, lineno, "range_m", allow_empty="voltage_v" in ci and not math.isnan(v))
        if math.isnan(r):
            r = float(voltage_to_range_m(v))
    else:
        r = float(voltage_to_range_m(v))
    if not 0 <= r <= MAX_RANGE_M:
        raise InputError(where, f"line {lineno}: range_m", f"expected a range >= 0 (and at most {MAX_RANGE_M:g} m), "
                                                            f"got {r!r}")
    return t, name, r, v


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def _repair(rows):
    """Rows sorted by time (stable) with repeats of a ``(t, sensor)`` pair dropped; and what was done."""
    faults = IRFaults()
    latest = -math.inf
    for t, *_ in rows:
        if t < latest:
            faults.out_of_order.append(t)
        latest = max(latest, t)
    ordered = sorted(rows, key=lambda r: r[0]) if faults.out_of_order else rows
    first: dict[tuple[float, str], tuple] = {}
    kept = []
    for r in ordered:
        key = (r[0], r[1])
        if key not in first:
            first[key] = r
            kept.append(r)
        elif _same(first[key][2], r[2]) and _same(first[key][3], r[3]):
            faults.duplicates.append(key)
        else:
            faults.conflicts.append(key)
    return kept, faults


def find_gaps(log: IRLog) -> list[tuple[float, float, tuple[str, ...]]]:
    """Pauses of each sensor longer than :data:`GAP_FACTOR` times its median sampling interval and at least
    :data:`MIN_GAP_S`: ``(t_start, t_end, sensors)``, sensors sharing the same pause listed together."""
    spans: dict[tuple[float, float], list[str]] = {}
    for name in dict.fromkeys(log.sensor.tolist()):
        t = log.t[log.sensor == name]
        if len(t) < 3:
            continue
        dt = np.diff(t)
        limit = max(GAP_FACTOR * float(np.median(dt)), MIN_GAP_S)
        for i in np.flatnonzero(dt > limit):
            spans.setdefault((float(t[i]), float(t[i + 1])), []).append(str(name))
    return [(a, b, tuple(s)) for (a, b), s in sorted(spans.items())]
