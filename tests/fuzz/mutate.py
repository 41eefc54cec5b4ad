"""Hypothesis strategies that turn a valid file into a malformed one.

Each strategy draws a *mutation*: a function ``bytes -> bytes`` with a ``label`` (for failure messages)
and an ``invalid`` flag (True when the result is certainly bad input, so accepting it silently would be
a wrong result). Families: CSV cells (NaN, infinity, huge, negative, empty, garbage), rows and columns
(deleted, duplicated, swapped), JSON values and keys (deleted, duplicated, replaced, wrong types, a list
at the top level), truncation, wrong encodings (Latin-1, UTF-16, stray bytes), PNG images of the wrong
depth, channel count or size, corrupt images, and ``.npy`` arrays of the wrong dtype or shape.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from typing import Callable

import numpy as np
from hypothesis import strategies as st

BAD_NUMBERS = ("nan", "NaN", "inf", "-inf", "1e300", "-1e300", "-1", "0", "1e-300", "", "abc", "0x10", "1,5",
               "9" * 400)
NONFINITE = {"nan", "NaN", "inf", "-inf", "1e300", "-1e300", "9" * 400}
JSON_VALUES = (float("nan"), float("inf"), -float("inf"), 1e300, -1, 0, -1e300, "x", None, [], {}, True, [1, 2],
               2 ** 70)


@dataclass(frozen=True)
class Mutation:
    label: str
    apply: Callable[[bytes], bytes]
    invalid: bool = False

    def __repr__(self):
        return self.label


def _csv_rows(data: bytes) -> list[list[str]]:
    return list(csv.reader(io.StringIO(data.decode("utf-8"))))


def _csv_bytes(rows) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue().encode("utf-8")


@st.composite
def encoding_mutation(draw, size: int) -> Mutation:
    """Wrong encodings and truncation of any text file of ``size`` bytes."""
    kind = draw(st.sampled_from(["truncate", "stray", "latin1", "utf16", "bom", "crlf", "empty", "nul"]))
    at = draw(st.integers(0, max(size - 1, 0)))
    if kind == "truncate":
        return Mutation(f"truncate at {at}", lambda b: b[:at])
    if kind == "stray":
        return Mutation(f"byte 0xff at {at}", lambda b: b[:at] + b"\xff\xfe" + b[at:], invalid=True)
    if kind == "latin1":
        return Mutation(f"latin-1 e-acute at {at}", lambda b: b[:at] + "é".encode("latin-1") + b[at:], invalid=True)
    if kind == "utf16":
        return Mutation("utf-16", lambda b: b.decode("utf-8", "replace").encode("utf-16"), invalid=True)
    if kind == "bom":
        return Mutation("utf-8 BOM", lambda b: b"\xef\xbb\xbf" + b)
    if kind == "crlf":
        return Mutation("CRLF line ends", lambda b: b.replace(b"\n", b"\r\n"))
    if kind == "nul":
        return Mutation(f"NUL at {at}", lambda b: b[:at] + b"\x00" + b[at:])
    return Mutation("empty file", lambda b: b"", invalid=True)


@st.composite
def csv_mutation(draw, rows: list[list[str]], strict_columns: tuple[str, ...] = ()) -> Mutation:
    """A cell, row or column change of a CSV whose parsed rows (header first) are ``rows``.
    A non-finite value written into one of ``strict_columns`` is certainly invalid."""
    header, body = rows[0], rows[1:]
    kind = draw(st.sampled_from(["cell", "cell", "cell", "del_row", "dup_row", "swap_rows", "del_col", "dup_col",
                                 "extra_col", "short_row", "encoding"]))
    if kind == "encoding":
        return draw(encoding_mutation(sum(len(",".join(r)) + 1 for r in rows)))
    r = draw(st.integers(0, max(len(body) - 1, 0)))
    c = draw(st.integers(0, len(header) - 1))
    if kind == "cell" and body:
        v = draw(st.sampled_from(BAD_NUMBERS))

        def cell(b, r=r, c=c, v=v):
            rs = _csv_rows(b)
            rs[1 + r][c] = v
            return _csv_bytes(rs)
        return Mutation(f"row {r} {header[c]} = {v[:12]!r}", cell,
                        invalid=header[c] in strict_columns and v in NONFINITE)
    if kind == "del_row":
        return Mutation(f"delete row {r}", lambda b: _csv_bytes([x for i, x in enumerate(_csv_rows(b)) if i != 1 + r]))
    if kind == "dup_row":
        return Mutation(f"duplicate row {r}", lambda b: _csv_bytes(
            (rs := _csv_rows(b))[:2 + r] + [rs[min(1 + r, len(rs) - 1)]] + rs[2 + r:]))
    if kind == "swap_rows":
        s = draw(st.integers(0, max(len(body) - 1, 0)))

        def swap(b):
            rs = _csv_rows(b)
            if len(rs) > max(r, s) + 1:
                rs[1 + r], rs[1 + s] = rs[1 + s], rs[1 + r]
            return _csv_bytes(rs)
        return Mutation(f"swap rows {r} and {s}", swap)
    if kind == "del_col":
        return Mutation(f"delete column {header[c]}", lambda b: _csv_bytes([x[:c] + x[c + 1:] for x in _csv_rows(b)]))
    if kind == "dup_col":
        return Mutation(f"duplicate column {header[c]}", lambda b: _csv_bytes([x + x[c:c + 1] for x in _csv_rows(b)]))
    if kind == "extra_col":
        return Mutation("extra column", lambda b: _csv_bytes([x + (["junk"] if i == 0 else ["1"])
                                                              for i, x in enumerate(_csv_rows(b))]))
    return Mutation(f"row {r} cut short", lambda b: _csv_bytes([x[:c] if i == 1 + r else x
                                                                for i, x in enumerate(_csv_rows(b))]))


def json_paths(obj, prefix=()) -> list[tuple]:
    """Every key path of a JSON document (dict keys and list indices)."""
    out = [prefix]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += json_paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:4]):
            out += json_paths(v, prefix + (i,))
    return out


def _set(obj, path, value, delete=False):
    if not path:
        return value
    parent = obj
    for p in path[:-1]:
        parent = parent[p]
    if delete:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return obj


@st.composite
def json_mutation(draw, doc) -> Mutation:
    """A key deleted, a value replaced (NaN, infinity, huge, negative, wrong type), a key duplicated, a list at
    the top level, or an encoding change of the JSON document ``doc``."""
    kind = draw(st.sampled_from(["value", "value", "value", "delete", "dup_key", "top_list", "encoding"]))
    if kind == "encoding":
        return draw(encoding_mutation(len(json.dumps(doc))))
    if kind == "top_list":
        return Mutation("top-level list", lambda b: b"[" + b + b"]", invalid=True)
    paths = [p for p in json_paths(doc) if p]
    path = draw(st.sampled_from(paths))
    if kind == "delete":
        return Mutation(f"delete {path}", lambda b: json.dumps(_set(json.loads(b), path, None, True)).encode())
    if kind == "dup_key":
        key = str(path[0])
        return Mutation(f"duplicate key {key!r}", lambda b: b.replace(b"{", b'{"%s": 0, ' % key.encode(), 1))
    value = draw(st.sampled_from(JSON_VALUES))
    return Mutation(f"{path} = {value!r}", lambda b: json.dumps(_set(json.loads(b), path, value)).encode())


def _png(img: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


@st.composite
def png_mutation(draw, shape: tuple[int, ...], dtype) -> Mutation:
    """A PNG of the wrong depth, channel count or size, all zero, corrupt or truncated, in place of one whose
    array is ``shape`` / ``dtype``."""
    h, w = shape[:2]
    kind = draw(st.sampled_from(["gray8", "gray16", "rgb8", "rgb16", "rgba8", "size", "tiny", "zeros", "max",
                                 "truncate", "garbage", "empty", "jpeg"]))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 16)))
    imgs = {
        "gray8": lambda: rng.integers(0, 256, (h, w), dtype=np.uint8),
        "gray16": lambda: rng.integers(0, 65536, (h, w), dtype=np.uint16),
        "rgb8": lambda: rng.integers(0, 256, (h, w, 3), dtype=np.uint8),
        "rgb16": lambda: rng.integers(0, 65536, (h, w, 3), dtype=np.uint16),
        "rgba8": lambda: rng.integers(0, 256, (h, w, 4), dtype=np.uint8),
        "size": lambda: np.zeros((h + 1, w, *shape[2:]), dtype=dtype),
        "tiny": lambda: np.zeros((1, 1, *shape[2:]), dtype=dtype),
        "zeros": lambda: np.zeros(shape, dtype=dtype),
        "max": lambda: np.full(shape, np.iinfo(dtype).max, dtype=dtype),
    }
    if kind in imgs:
        data = _png(imgs[kind]())
        # colour readers accept grey and RGBA (documented); 16-bit colour, 8-bit or multi-channel depth and
        # another size are wrong
        bad = {"gray16", "rgb16", "size", "tiny"} if len(shape) == 3 else {"gray8", "rgb8", "rgb16", "rgba8", "size",
                                                                            "tiny"}
        wrong = kind in bad
        return Mutation(f"png {kind}", lambda b: data, invalid=wrong)
    if kind == "truncate":
        at = draw(st.integers(0, 200))
        return Mutation(f"png truncated at {at}", lambda b: b[:at], invalid=True)
    if kind == "jpeg":
        import cv2

        data = cv2.imencode(".jpg", np.zeros((h, w, 3), np.uint8))[1].tobytes()
        return Mutation("jpeg instead of png", lambda b: data, invalid=len(shape) == 2)
    if kind == "empty":
        return Mutation("empty png", lambda b: b"", invalid=True)
    return Mutation("garbage png", lambda b: bytes(rng.integers(0, 256, 300, dtype=np.uint8)), invalid=True)


def _npy(arr, allow_pickle=False) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=allow_pickle)
    return buf.getvalue()


@st.composite
def npy_mutation(draw, arr: np.ndarray) -> Mutation:
    """An ``.npy`` of the wrong dtype or shape, with NaN or infinity, truncated, or a pickled object array."""
    a = np.asarray(arr)
    numeric = a.dtype.kind in "biuf"
    kind = draw(st.sampled_from(["int", "complex", "str", "object", "shape", "flat", "scalar", "nan", "inf",
                                 "truncate", "fortran", "empty", "bool"] if numeric else
                                ["object", "shape", "flat", "scalar", "truncate", "empty"]))
    alt = {
        "int": lambda: a.astype(np.int64),
        "complex": lambda: a.astype(np.complex128),
        "str": lambda: a.astype(str),
        "shape": lambda: np.concatenate([a, a[-1:]]) if a.ndim else a.reshape(1).repeat(2),
        "flat": lambda: a.reshape(-1)[:-1],
        "scalar": lambda: np.float64(1.0),
        "nan": lambda: np.where(np.arange(a.size).reshape(a.shape) == a.size // 2, np.nan, a),
        "inf": lambda: np.where(np.arange(a.size).reshape(a.shape) == 0, np.inf, a),
        "fortran": lambda: np.asfortranarray(a),
        "empty": lambda: a.reshape(-1)[:0],
        "bool": lambda: a > a.mean(),
    }
    if kind == "object":
        data = _npy(np.array([{"x": 1}, None], dtype=object), allow_pickle=True)
        return Mutation("pickled object array", lambda b: data, invalid=True)
    if kind == "truncate":
        at = draw(st.integers(0, 400))
        return Mutation(f"npy truncated at {at}", lambda b: b[:at], invalid=True)
    data = _npy(alt[kind]())
    return Mutation(f"npy {kind}", lambda b: data, invalid=kind in ("complex", "str", "nan", "inf", "scalar"))
