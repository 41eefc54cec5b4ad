"""``groundtruth.csv``: one row per object per tick, world frame unless ``rig_``.

Columns: ``t, object_id, class, x_m, y_m, z_m, heading_rad, vx_mps, vy_mps,
vz_mps, length_m, width_m, height_m, rig_x_m, rig_y_m, rig_z_m, min_x_m ...
max_z_m, extra``. ``extra`` is one JSON object holding the typed truth of
:class:`sensors.GroundTruth` under flat keys -- the :class:`sensors.ImageTruth`
fields under their own names (``camera``, ``box_xyxy``, ``visible_fraction``,
...), the :class:`sensors.RadarTruth` ones as ``radar_range_m``,
``radar_azimuth_rad``, ``radar_return``, and ``ir_share``, ``lane``,
``staged``, ``distance_walked_m``, ``target``, ``frame`` -- plus any other key
of ``GroundTruth.extra``. Unknown keys read back into ``extra``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path
from typing import Any, Iterable, Sequence

from sensors.errors import InputError
from sensors.records import GroundTruth, ImageTruth, RadarTruth
from sensors.validation import csv_rows

GT_COLUMNS = (
    "t", "object_id", "class",
    "x_m", "y_m", "z_m", "heading_rad", "vx_mps", "vy_mps", "vz_mps",
    "length_m", "width_m", "height_m",
    "rig_x_m", "rig_y_m", "rig_z_m",
    "min_x_m", "min_y_m", "min_z_m", "max_x_m", "max_y_m", "max_z_m",
    "extra",
)

IMAGE_KEYS = tuple(f.name for f in dataclasses.fields(ImageTruth))
RADAR_KEYS = {"radar_range_m": "range_m", "radar_azimuth_rad": "azimuth_rad", "radar_return": "returns"}
SCALAR_KEYS = ("ir_share", "lane", "staged", "distance_walked_m", "target", "frame")

_TUPLES = {"box_xyxy": 4, "visible_box_xyxy": 4, "xz_m": 2, "camera_xyz_m": 3}
_INTS = ("visible_pixels", "full_pixels", "lane", "frame")
_FLOATS = ("visible_fraction", "in_image_fraction", "depth_m", "radar_range_m", "radar_azimuth_rad",
           "distance_walked_m")
_BOOLS = ("in_view", "radar_return", "target")
_STRS = ("camera", "occlusion", "staged")


def extra_dict(g: GroundTruth) -> dict[str, Any]:
    """The flat ``extra`` object of ``g`` as written to the CSV (``None`` fields left out)."""
    out: dict[str, Any] = dict(g.extra)
    if g.image is not None:
        out.update({k: v for k, v in dataclasses.asdict(g.image).items() if v is not None})
    if g.radar is not None:
        out.update({k: getattr(g.radar, f) for k, f in RADAR_KEYS.items() if getattr(g.radar, f) is not None})
    for k in SCALAR_KEYS:
        v = getattr(g, k)
        if v is not None:
            out[k] = dict(v) if k == "ir_share" else v
    return out


def _value(key: str, v, where: str):
    """One flat key's JSON value as its typed field value; ``InputError`` when it has the wrong type."""
    if v is None:
        return None
    bad = InputError(where, f"extra.{key}", f"unexpected value {v!r}")
    if key in _TUPLES:
        if not isinstance(v, (list, tuple)) or len(v) != _TUPLES[key] or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise InputError(where, f"extra.{key}", f"expected {_TUPLES[key]} numbers, got {v!r}")
        return tuple(float(x) for x in v)
    if key in _INTS:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != int(v):
            raise bad
        return int(v)
    if key in _FLOATS:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad
        return float(v)
    if key in _BOOLS:
        if not isinstance(v, bool):
            raise bad
        return v
    if key in _STRS:
        if not isinstance(v, str):
            raise bad
        return v
    if key == "ir_share":
        if not isinstance(v, dict) or not all(isinstance(x, (int, float)) for x in v.values()):
            raise bad
        return {str(k): float(x) for k, x in v.items()}
    return v


def typed_fields(extra: dict, where: str = "extra") -> dict[str, Any]:
    """Keyword arguments of :class:`GroundTruth` (``image``, ``radar``, the scalars, ``extra``) from a flat
    ``extra`` object; the inverse of :func:`extra_dict`."""
    if not isinstance(extra, dict):
        raise InputError(where, "extra", f"expected a JSON object, got {type(extra).__name__}")
    rest = dict(extra)
    kw: dict[str, Any] = {}
    image = {k: _value(k, rest.pop(k), where) for k in IMAGE_KEYS if k in rest}
    if image:
        kw["image"] = ImageTruth(**image)
    radar = {f: _value(k, rest.pop(k), where) for k, f in RADAR_KEYS.items() if k in rest}
    if radar:
        if radar.get("returns") is None:
            radar.pop("returns", None)
        kw["radar"] = RadarTruth(**radar)
    for k in SCALAR_KEYS:
        if k in rest:
            kw[k] = _value(k, rest.pop(k), where)
    kw["extra"] = rest
    return kw


def _f(x) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else repr(float(x))


def _json_scalar(x):
    """numpy scalars and arrays in a record's ``extra`` as plain JSON values."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"Object of type {type(x).__name__} is not JSON serializable")


def _row(g: GroundTruth) -> list:
    rig = g.position_rig_m or (None, None, None)
    lo = g.bbox_min_m or (None, None, None)
    hi = g.bbox_max_m or (None, None, None)
    extra = extra_dict(g)
    return [
        repr(float(g.t)), g.object_id, g.cls,
        *(_f(v) for v in g.position_m), _f(g.heading_rad), *(_f(v) for v in g.velocity_mps),
        *(_f(v) for v in g.size_m), *(_f(v) for v in rig), *(_f(v) for v in lo), *(_f(v) for v in hi),
        json.dumps(extra, sort_keys=True, separators=(",", ":"), default=_json_scalar) if extra else "",
    ]


def format_groundtruth_csv(truth: Iterable[GroundTruth]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(GT_COLUMNS)
    for g in truth:
        w.writerow(_row(g))
    return buf.getvalue()


class GroundTruthCSVWriter:
    """``groundtruth.csv`` written as the records come (in the order given), so a long recording's truth
    never has to sit in memory whole; the same bytes as :func:`format_groundtruth_csv` of all of them.
    ``count`` is the number of records written; :meth:`close` (or the ``with`` block) finishes the file."""

    def __init__(self, path: str | Path):
        self._fh = open(path, "w", encoding="utf-8", newline="")
        self._w = csv.writer(self._fh, lineterminator="\n")
        self._w.writerow(GT_COLUMNS)
        self.count = 0

    def write(self, records: Iterable[GroundTruth]) -> None:
        for g in records:
            self._w.writerow(_row(g))
            self.count += 1

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _triple(row: dict, names: Sequence[str], where: str, line: int):
    vals = []
    for n in names:
        text = (row[n] or "").strip()
        if text == "":
            return None
        try:
            vals.append(float(text))
        except ValueError:
            raise InputError(where, f"line {line}: {n}", f"expected a number, got {text!r}") from None
    return tuple(vals)


def read_groundtruth_csv(path: str | Path) -> list[GroundTruth]:
    """Read ``groundtruth.csv``; bad text, a missing column, a short row, a non-numeric, NaN or infinite
    time or position, or an ``extra`` that is not a JSON object is an :class:`InputError` naming the line."""
    path = Path(path)
    where = str(path)
    out: list[GroundTruth] = []
    for line, row in csv_rows(path, GT_COLUMNS, "ground-truth"):
        t = _triple(row, ("t",), where, line)
        pos = _triple(row, ("x_m", "y_m", "z_m"), where, line)
        if t is None or pos is None:
            raise InputError(where, f"line {line}", "t, x_m, y_m and z_m are required")
        if not all(math.isfinite(v) for v in (*t, *pos)):
            raise InputError(where, f"line {line}", "t, x_m, y_m and z_m must be finite numbers")
        heading = _triple(row, ("heading_rad",), where, line)
        vel = _triple(row, ("vx_mps", "vy_mps", "vz_mps"), where, line) or (0.0, 0.0, 0.0)
        size = _triple(row, ("length_m", "width_m", "height_m"), where, line) or (0.0, 0.0, 0.0)
        text = (row["extra"] or "").strip()
        try:
            extra = json.loads(text) if text else {}
        except (json.JSONDecodeError, RecursionError) as exc:
            raise InputError(where, f"line {line}: extra", f"not valid JSON: {getattr(exc, 'msg', 'nested too deeply')}") from None
        out.append(GroundTruth(
            t=t[0], object_id=row["object_id"], cls=row["class"], position_m=pos,
            heading_rad=heading[0] if heading else math.nan, velocity_mps=vel, size_m=size,
            position_rig_m=_triple(row, ("rig_x_m", "rig_y_m", "rig_z_m"), where, line),
            bbox_min_m=_triple(row, ("min_x_m", "min_y_m", "min_z_m"), where, line),
            bbox_max_m=_triple(row, ("max_x_m", "max_y_m", "max_z_m"), where, line),
            **typed_fields(extra, f"{where}: line {line}"),
        ))
    return out
