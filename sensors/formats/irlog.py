"""IR range logs: the CSV format users bring their recordings in.

One row per reading; columns

* ``t`` -- seconds (non-decreasing down the file),
* ``sensor`` -- a sensor name from the rig,
* ``range_m`` and/or ``voltage_v`` -- a voltage-only log is converted with
  Eq. (1) (:func:`sensors.sharp.voltage_to_range_m`).

Extra columns are ignored. Datasets store their IR stream in this format too
(``ir.csv``, with both ``range_m`` and ``voltage_v``).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from sensors.errors import InputError
from sensors.records import IRReading
from sensors.rig import Rig
from sensors.sharp import voltage_to_range_m
from sensors.validation import open_csv

IR_COLUMNS = ("t", "sensor", "voltage_v", "range_m")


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
    """Read and validate an IR log.

    Raises :class:`InputError` naming the file, line and column for a missing
    column, an unknown sensor (when ``rig`` is given), a NaN or negative
    range, a non-numeric value, or time going backwards.
    """
    path = Path(path)
    where = str(path)
    with open_csv(path) as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise InputError(where, None, "empty file; expected a header with columns t, sensor, range_m and/or voltage_v") from None
        for col in ("t", "sensor"):
            if col not in header:
                raise InputError(where, "header", f"missing column {col!r} (columns are {', '.join(header)})")
        if "range_m" not in header and "voltage_v" not in header:
            raise InputError(where, "header", "needs a 'range_m' or a 'voltage_v' column")
        ci = {c: header.index(c) for c in IR_COLUMNS if c in header}
        known = set(rig.ir_names) if rig is not None else None
        ts, names, ranges, volts = [], [], [], []
        last_t = -math.inf
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) < len(header):
                raise InputError(where, f"line {lineno}", f"expected {len(header)} columns, got {len(row)}")
            t = _number(row[ci["t"]], where, lineno, "t", allow_empty=False)
            if t < last_t:
                raise InputError(where, f"line {lineno}: t", f"time goes backwards ({t!r} after {last_t!r})")
            last_t = t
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
            if r < 0:
                raise InputError(where, f"line {lineno}: range_m", f"expected a range >= 0, got {r!r}")
            ts.append(t)
            names.append(name)
            ranges.append(r)
            volts.append(v)
    return IRLog(np.array(ts, dtype=float), np.array(names, dtype=object), np.array(ranges, dtype=float), np.array(volts, dtype=float))
