"""Turning pydantic validation failures into one-line :class:`InputError`s; reading input files safely.

* :class:`StrictModel` -- the base of every file schema: unknown keys are errors, values are frozen and no
  number may be NaN or infinite (TOML has ``nan`` and ``inf``; none of them is ever a valid input).
* :func:`validate` -- a pydantic model from parsed data, or one :class:`InputError` naming the field;
  :func:`reject_non_finite` finds a NaN/inf anywhere in parsed data (also inside free-form tables such as a
  camera's ``params``).
* :func:`check_regular_file` / :func:`read_toml` -- an input path must be a regular file of at most
  :data:`MAX_INPUT_BYTES` (so ``/dev/zero``, a FIFO or a directory is a clear error, not a read that never ends).
* :func:`dumps_strict` -- the one way the project writes JSON: strictly valid JSON (never ``NaN``/``Infinity``).
"""

from __future__ import annotations

import json
import math
import os
import stat
import tomllib
from pathlib import Path
from typing import Any, TypeVar

import pydantic

from sensors.errors import InputError

M = TypeVar("M", bound=pydantic.BaseModel)


class StrictModel(pydantic.BaseModel):
    """Base for every file schema: unknown keys are errors, values are frozen."""

    model_config = pydantic.ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)

    @pydantic.model_validator(mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, data):
        # pydantic's lax mode reads true as 1 and false as 0; a number field must never take a boolean
        if isinstance(data, dict):
            for name, value in data.items():
                field = cls.model_fields.get(name)
                ann = str(field.annotation) if field is not None else "bool"
                if "bool" not in ann and "Any" not in ann and _has_bool(value):
                    raise ValueError(f"{name}: expected a number, not a boolean, got {value!r}")
        return data


def _has_bool(value) -> bool:
    if isinstance(value, bool):
        return True
    return isinstance(value, (list, tuple)) and any(_has_bool(v) for v in value)


MAX_INPUT_BYTES = 16 * 1024 * 1024
"""Largest scenario, rig or model file read (bytes): far above any real one (the shipped ones are < 10 kB),
small enough that reading it is instant."""


def check_regular_file(path: str | Path, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> Path:
    """``path`` if it is an existing regular file of at most ``max_bytes`` bytes, else an :class:`InputError`
    (a device such as ``/dev/zero``, a FIFO or a directory would read forever or fail obscurely)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(str(path), None, f"{what} not found") from None
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the {what} ({type(exc).__name__})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, FIFO or socket)"
        raise InputError(str(path), None, f"the {what} is {kind}; expected a regular file")
    if st.st_size > max_bytes:
        raise InputError(str(path), None, f"the {what} is {st.st_size} bytes, above the limit of {max_bytes} bytes")
    return path


def _first_non_finite(data, field: str = ""):
    """``(field path, value)`` of the first NaN or infinite float in nested dicts/lists/tuples, or ``None``."""
    if isinstance(data, float) and not math.isfinite(data):
        return field or "(top level)", data
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, (list, tuple)) else ()
    for k, v in items:
        sub = f"{field}[{k}]" if isinstance(k, int) else (f"{field}.{k}" if field else str(k))
        found = _first_non_finite(v, sub)
        if found is not None:
            return found
    return None


def reject_non_finite(data, where: str | Path, field: str = "") -> None:
    """An ``InputError`` naming the first NaN or infinite number anywhere in parsed ``data``
    (nested dicts, lists and tuples)."""
    found = _first_non_finite(data, field)
    if found is not None:
        raise InputError(str(where), found[0], f"expected a finite number, got {found[1]}")


def finite_tree(value, name: str = "value"):
    """``value`` unchanged if no number in it (nested dicts/lists/tuples) is NaN or infinite, else a
    ``ValueError`` naming the first one -- for free-form ``dict[str, Any]`` schema fields, which pydantic's
    ``allow_inf_nan=False`` does not reach."""
    found = _first_non_finite(value, name)
    if found is not None:
        raise ValueError(f"{found[0]} must be a finite number, got {found[1]}")
    return value


def _finite_or_none(obj):
    """``obj`` with every NaN/infinite float (numpy scalars included) replaced by ``None``."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    if hasattr(obj, "dtype") and getattr(obj, "shape", None) == () and obj.dtype.kind == "f":
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def dumps_strict(obj, **kwargs) -> str:
    """``json.dumps(obj, **kwargs)`` that is always valid JSON: a NaN or infinite number (which JSON cannot
    hold; Python would write ``NaN``/``Infinity``) becomes ``null``, and ``allow_nan=False`` guards the rest."""
    return json.dumps(_finite_or_none(obj), allow_nan=False, **kwargs)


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
    if isinstance(got, dict) or (isinstance(got, list) and len(repr(got)) > 60):
        return f"{msg}"
    return f"{msg}, got {got!r}"


def validate(model: type[M], data: Any, where: str | Path, prefix: str = "") -> M:
    """Validate ``data`` against ``model``; raise a one-line :class:`InputError` (also for a NaN or infinite
    number anywhere in ``data``)."""
    try:
        reject_non_finite(data, where)
    except InputError as exc:
        if prefix:
            raise InputError(exc.where, f"{prefix}.{exc.field}", exc.message) from None
        raise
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
    """Read a TOML file, mapping a missing file, a path that is not a regular file (or is larger than
    :data:`MAX_INPUT_BYTES`), text that is not UTF-8 or a syntax error to :class:`InputError`."""
    text = read_text(check_regular_file(path))
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), None, f"not valid TOML: {exc}") from None
