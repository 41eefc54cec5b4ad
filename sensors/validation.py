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
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), None, f"{what} file not found") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise InputError(str(path), None, f"cannot read the {what} file as UTF-8 text ({type(exc).__name__})") \
            from None
    reader = csv.DictReader(io.StringIO(text))
    missing = [c for c in columns if c not in (reader.fieldnames or ())]
    if missing:
        raise InputError(str(path), "header", f"missing column {missing[0]!r}")
    return enumerate(reader, start=2)


def read_toml(path: str | Path) -> dict:
    """Read a TOML file, mapping a missing file or a syntax error to :class:`InputError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), None, "file not found") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise InputError(str(path), None, f"cannot read as UTF-8 text ({type(exc).__name__})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), None, f"not valid TOML: {exc}") from None
