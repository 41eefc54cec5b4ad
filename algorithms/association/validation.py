"""Input checks shared by the association functions: each turns bad input into a one-line ``InputError``.

``where`` names the public function that was called, ``name`` its argument. Boxes are ``(x0, y0, x1, y1)``
in pixels (image y down), ranges and depths in metres.
"""

from __future__ import annotations

import numpy as np

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose

COSTS = ("squared", "log", "normalized")
"""Pair costs of the association (see :func:`algorithms.association.rank_constrained.cost_matrix`)."""


def as_1d(values, where: str, name: str, what: str) -> np.ndarray:
    """``values`` as a 1-D float array (a scalar becomes one element); ``what`` names the items."""
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, name, f"expected a sequence of {what}") from None
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise InputError(where, name, f"expected a 1-D sequence of {what}, got shape {a.shape}")
    return a


def per_box(values, n: int, where: str, name: str, one: str, many: str, per: str = "box") -> np.ndarray:
    """``values`` flattened to one float per box; ``one``/``many`` name a value ("depth (m)"/"depths")."""
    try:
        a = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(where, name, f"expected one {one} per {per}") from None
    if a.shape[0] != n:
        raise InputError(where, name, f"expected {n} {many} (one per box), got {a.shape[0]}")
    return a


def ranges(values, where: str, name: str = "radar_ranges_m") -> np.ndarray:
    """Radar ranges (m): finite and >= 0."""
    r = as_1d(values, where, name, "ranges (m)")
    if not np.isfinite(r).all():
        raise InputError(where, name, "expected finite ranges (m), got NaN or infinity")
    if (r < 0).any():
        raise InputError(where, name, f"expected ranges >= 0 m, got {float(r[r < 0][0])!r}")
    return r


def boxes(values, where: str, name: str = "boxes_xyxy") -> np.ndarray:
    """An ``(n, 4)`` float array of boxes (px) with ``x1 > x0`` and ``y1 > y0``; one box may be flat."""
    try:
        b = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, name, "expected an (n, 4) array of boxes (x0, y0, x1, y1) in pixels") from None
    if b.size == 0:
        return np.zeros((0, 4))
    if b.ndim == 1 and b.shape[0] == 4:
        b = b.reshape(1, 4)
    if b.ndim != 2 or b.shape[1] != 4:
        raise InputError(where, name, f"expected an (n, 4) array of boxes (x0, y0, x1, y1) in pixels, got shape {b.shape}")
    if not np.isfinite(b).all():
        raise InputError(where, name, "expected finite box coordinates (px), got NaN or infinity")
    if (b[:, 2] <= b[:, 0]).any() or (b[:, 3] <= b[:, 1]).any():
        bad = int(np.flatnonzero((b[:, 2] <= b[:, 0]) | (b[:, 3] <= b[:, 1]))[0])
        raise InputError(where, f"{name}[{bad}]", f"expected x1 > x0 and y1 > y0, got {tuple(b[bad].tolist())}")
    return b


def positive(values, where: str, name: str) -> np.ndarray:
    """A 1-D float array of finite values > 0."""
    a = as_1d(values, where, name, "numbers")
    if not np.isfinite(a).all() or (a <= 0).any():
        raise InputError(where, name, "expected finite values > 0")
    return a


def size_const(value, where: str) -> float:
    """The size constant of Eq. 28 (px^2 m^2): a finite number > 0."""
    try:
        c = float(value)
    except (TypeError, ValueError):
        raise InputError(where, "size_const", f"expected a number > 0 (px^2 m^2), got {value!r}") from None
    if not np.isfinite(c) or c <= 0:
        raise InputError(where, "size_const", f"expected a number > 0 (px^2 m^2), got {value!r}")
    return c


def tie(tie_px, where: str) -> float:
    """A near-tie width of box bottoms (px): a number >= 0."""
    try:
        t = float(tie_px)
    except (TypeError, ValueError):
        raise InputError(where, "tie_px", f"expected a number >= 0 (px), got {tie_px!r}") from None
    if not (np.isfinite(t) and t >= 0):
        raise InputError(where, "tie_px", f"expected a number >= 0 (px), got {tie_px!r}")
    return t


def skip(skip_cost, where: str) -> float | None:
    """``None`` (exactly min(n, m) pairs) or the cost of leaving a detection unassigned, >= 0."""
    if skip_cost is None:
        return None
    try:
        lam = float(skip_cost)
    except (TypeError, ValueError):
        raise InputError(where, "skip_cost", f"expected None or a number >= 0 (m^2), got {skip_cost!r}") from None
    if not (lam >= 0) or np.isnan(lam):
        raise InputError(where, "skip_cost", f"expected None or a number >= 0 (m^2), got {skip_cost!r}")
    return lam


def cost_kind(cost, where: str) -> str:
    """One of :data:`COSTS`."""
    if cost not in COSTS:
        raise InputError(where, "cost", f"expected one of {', '.join(map(repr, COSTS))}, got {cost!r}")
    return cost


def sigma(sigma_m, kind: str, n: int, where: str):
    """Per-detection st. devs (m) for ``cost="normalized"`` (``None`` for the other costs)."""
    if kind != "normalized":
        if sigma_m is not None:
            raise InputError(where, "sigma_m", "only used with cost='normalized'")
        return None
    if sigma_m is None:
        raise InputError(where, "sigma_m", "cost='normalized' needs one st. dev. (m) per detection")
    sg = per_box(sigma_m, n, where, "sigma_m", "st. dev. (m)", "st. devs", per="detection")
    if not np.isfinite(sg).all() or (sg <= 0).any():
        raise InputError(where, "sigma_m", "expected finite st. devs > 0 m")
    return sg


def pair_cost(values, n: int, m: int, where: str):
    """An extra ``(n, m)`` cost per (detection, return) pair, finite and >= 0 (``None`` passes)."""
    if values is None:
        return None
    try:
        pc = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, "pair_cost", f"expected an ({n}, {m}) array of costs") from None
    if pc.size == 0 and n * m == 0:
        return np.zeros((n, m))
    if pc.shape != (n, m):
        raise InputError(where, "pair_cost", f"expected shape ({n}, {m}) (detections x returns), got {pc.shape}")
    if not np.isfinite(pc).all() or (pc < 0).any():
        raise InputError(where, "pair_cost", "expected finite costs >= 0")
    return pc


def intrinsics(value, where: str) -> CameraIntrinsics:
    """A :class:`sensors.CameraIntrinsics`."""
    if not isinstance(value, CameraIntrinsics):
        raise InputError(where, "intrinsics", f"expected sensors.CameraIntrinsics, got {type(value).__name__}")
    return value


def extrinsics(value, where: str) -> Pose:
    """A :class:`sensors.Pose` (camera optical -> rig)."""
    if not isinstance(value, Pose):
        raise InputError(where, "extrinsics", f"expected sensors.Pose (camera optical -> rig), got {type(value).__name__}")
    return value


def point3(value, where: str, name: str = "radar_position_m") -> np.ndarray:
    """Three finite numbers (m, rig frame)."""
    try:
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        p = np.zeros(0)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InputError(where, name, f"expected 3 finite numbers (m, rig frame), got {value!r}")
    return p
