"""Turning pydantic validation failures into one-line :class:`InputError`s."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, TypeVar

import pydantic

from sensors.errors import InputError

M = TypeVar("M", bound=pydantic.BaseModel)


class StrictModel(pydantic.BaseModel):
    """Base for every file schema: unknown keys are errors, values are frozen."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, strict=False)


def _loc_to_field(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _describe(err: dict) -> str:
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        loc = err.get("loc", ())
        if loc and isinstance(loc[-1], int):
            return f"too few items (item {loc[-1]} is missing)"
        return "required key is missing"
    got = err.get("input")
    msg = err.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if isinstance(got, (dict, list)) and len(repr(got)) > 60:
        return f"{msg}"
    return f"{msg}, got {got!r}"


def validate(model: type[M], data: Any, where: str | Path, prefix: str = "") -> M:
    """Validate ``data`` against ``model``; raise a one-line :class:`InputError`."""
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        first = exc.errors()[0]
        field = _loc_to_field(tuple(first["loc"]))
        if prefix:
            field = f"{prefix}.{field}" if field != "(top level)" else prefix
        raise InputError(str(where), field, _describe(first)) from None


def read_text(path: str | Path, what: str = "file") -> str:
    """A file's UTF-8 text; a missing, unreadable or non-UTF-8 file is an :class:`InputError` naming the file
    and, for bad bytes, the line and column (1-based) of the first one."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(str(path), None, f"{what} not found") from None
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the {what} ({type(exc).__name__})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputError(str(path), f"line {line}, column {col}",
                         f"not UTF-8 text (byte 0x{data[exc.start]:02x})") from None


def read_json(path: str | Path, what: str = "JSON file", expect: type = dict):
    """A UTF-8 JSON file's document, which must be a ``expect`` (an object by default); bad text, a syntax
    error (with its line and column) or another top-level type is an :class:`InputError`. NaN and infinity
    are not JSON and are rejected."""
    import json

    text = read_text(path, what)

    def constant(name):
        raise ValueError(name)
    try:
        doc = json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise InputError(str(path), f"line {exc.lineno}, column {exc.colno}", f"not valid JSON: {exc.msg}") from None
    except ValueError as exc:
        raise InputError(str(path), None, f"not valid JSON: {exc} is not a JSON number") from None
    if not isinstance(doc, expect):
        raise InputError(str(path), "(top level)", f"expected a JSON {'object' if expect is dict else expect.__name__}, "
                                                   f"got {type(doc).__name__}")
    return doc


def dataset_path(root: str | Path, name, where: str, field: str) -> Path:
    """The file ``name`` (a relative path from a manifest or an index) inside the dataset ``root``; a name that
    is not a string, is absolute or leaves the directory (``..``) is an :class:`InputError`."""
    if not isinstance(name, str) or not name.strip():
        raise InputError(where, field, f"expected a file name relative to the dataset, got {name!r}")
    rel = Path(name)
    if rel.is_absolute() or ".." in rel.parts or len(name) > 1024:
        raise InputError(where, field, f"expected a file name inside the dataset directory, got {name[:80]!r}")
    return Path(root) / rel


def finite(value, where: str, field: str, *, low: float | None = None, what: str = "a finite number") -> float:
    """``value`` as a float that is finite (and ``> low`` when given); else an :class:`InputError`."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(where, field, f"expected {what}, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(v) or (low is not None and not v > low):
        raise InputError(where, field, f"expected {what}, got {value!r}")
    return v


def open_csv(path: str | Path):
    """Open a CSV file for reading; a missing or unreadable file is an :class:`InputError`."""
    path = Path(path)
    try:
        return path.open(newline="", encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), None, "file not found") from None
    except (IsADirectoryError, PermissionError) as exc:
        raise InputError(str(path), None, f"cannot read ({type(exc).__name__})") from None


def csv_table(columns):
    """``(buffer, writer)``: an in-memory CSV (``\\n`` line ends) with its header row ``columns`` written;
    ``buffer.getvalue()`` is the file's text."""
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    return buf, w


def csv_rows(path: str | Path, columns, what: str = "CSV"):
    """``(line number, row dict)`` pairs of a CSV file whose header must hold ``columns``; a missing or
    unreadable file or a missing column is an :class:`InputError` naming the file (``what`` names the file
    in the message, e.g. "radar detections")."""
    import csv
    import io

    path = Path(path)
    text = read_text(path, f"{what} file")
    reader = csv.DictReader(io.StringIO(text))
    try:
        fields = reader.fieldnames or ()
    except csv.Error as exc:
        raise InputError(str(path), "line 1", f"not a CSV header ({exc})") from None
    missing = [c for c in columns if c not in fields]
    if missing:
        raise InputError(str(path), "header", f"missing column {missing[0]!r}")
    return _checked_rows(reader, path, len(fields))


def _checked_rows(reader, path: Path, n_columns: int):
    """``(line number, row)`` of a ``csv.DictReader``; a row with too few or too many cells, or text the csv
    module rejects (a NUL byte, a field over its size limit), is an :class:`InputError` naming the line."""
    import csv

    line = 1
    try:
        for line, row in enumerate(reader, start=2):
            if None in row or any(v is None for v in row.values()):
                raise InputError(str(path), f"line {line}", f"expected {n_columns} columns")
            yield line, row
    except csv.Error as exc:
        raise InputError(str(path), f"line {line + 1}", f"not valid CSV ({exc})") from None


def read_toml(path: str | Path) -> dict:
    """Read a TOML file, mapping a missing file or a syntax error to :class:`InputError`."""
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), None, f"not valid TOML: {exc}") from None
