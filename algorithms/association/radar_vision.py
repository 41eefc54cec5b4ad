"""Radar-vision data association (section 4.3): which radar range belongs to which box.

A single-element radar gives ranges without directions; a camera gives
directions without ranges. Section 4.3 links them in three steps:

1. **Size law (Eq. 28).** For a pinhole camera the projected *area* of a
   planar patch of fixed size at depth ``z`` is ``size = const / z^2`` with
   ``const = alpha beta (l h - h^2 cot theta) / sin theta``. The dissertation
   takes "the area of the bounding box surrounding each detected car" as its
   size, so here **size is the box area in px^2** and ``const`` is in
   ``px^2 m^2``. :func:`size_constant_from_calibration` fits ``const`` from a
   calibration (a fixed-size target at several known ranges, Figs. 27-28).
2. **Relative depth.** ``v = sqrt(const / size)`` (m). Calibrated on an
   average car, ``v`` is that car's depth; for other vehicles it is only
   relative (a truck's big box makes it look nearer than it is).
3. **Rank-constrained assignment (Eq. 29).** Minimise ``sum (r - v)^2`` over
   assignments of radar ranges ``r`` to detections, subject to the rank
   order from the boxes' bottom edges: a detection whose box bottom is lower
   in the image (larger ``y``) is nearer on a flat road, so it must receive a
   *smaller* range than any detection ranked behind it.

The exact solver (:func:`associate_rank_constrained`)
------------------------------------------------------
Sort the detections by rank (nearest first) and the returns by range. An
assignment that respects the rank order is then an order-preserving
matching between the two sorted lists, and the optimum is found exactly by
dynamic programming over ``D[i, j]`` = the least cost of matching the first
``i`` detections with the first ``j`` returns::

    D[i, j] = min( D[i, j-1]                     # return j discarded
                 , D[i-1, j] + skip_cost          # detection i left unassigned
                 , D[i-1, j-1] + (r_j - v_i)^2 )  # detection i <- return j

``O(n m)`` time, each DP row being a few numpy operations (the "discard"
recurrence is a running minimum). Cardinality follows the dissertation
("an optimal assignment for the two groups of min(n, m) objects"):

* ``skip_cost=None`` (default): exactly ``min(n, m)`` pairs. With more
  returns than detections every detection is assigned and the extra returns
  (occluded vehicles, clutter, false alarms) are discarded at no cost; with
  fewer returns every return is used and the DP chooses which detections stay
  unassigned (free), i.e. those whose removal lets the rest fit best.
* ``skip_cost=lambda`` (m^2): any number of pairs; leaving a detection
  unassigned costs ``lambda`` and discarding a return is free, so a pair whose
  squared depth difference exceeds ``lambda`` is not made (gating). Useful
  when the radar can miss a vehicle *and* report an unrelated return.

Near-ties (``tie_px``): two vehicles side by side have almost the same box
bottom and a pixel of box noise flips their rank; with ``tie_px > 0``
detections whose bottoms are that close are left unordered against each
other and ordered by size inside the group, which keeps the DP exact (see
:func:`associate_rank_constrained`). Default 0: the strict rank of Eq. 29.

Scale of ``v`` against ``r``: Eq. 29 compares ``v`` with ``r`` directly, which
needs ``const`` calibrated on a vehicle of average size (then ``v`` is in
metres). If ``const`` comes from another object (the dissertation's
chessboard) ``v`` is off by an unknown factor ``s``; ``scale="fit"`` then
minimises ``sum (r - s v)^2`` over ``s`` as well: the DP is solved for a
log-spaced set of candidate scales and refined by alternating the DP with the
closed-form ``s = sum r v / sum v^2`` (exact in the assignment for each
``s``; the outer search over ``s`` is a 1-D global search, not a proof of
optimality).

Extensions (off by default; the defaults are Eq. 29 as written)
--------------------------------------------------------------
* ``cost="log"``: ``(ln r - ln v)^2`` instead of ``(r - v)^2`` -- depth cues
  err in proportion to range, so relative errors are the fairer measure.
* ``depth_m=``: depths from another cue instead of the size law, e.g.
  :func:`ground_plane_depth` (where the box bottom meets a flat road). On
  the highway scenes this removes the size law's two biases -- big vehicles
  look near, side views of cars in other lanes look near -- which are what
  defeats Eq. 29 when the radar also reports hidden vehicles.
* :func:`ground_plane_range`: a predicted radar *range* per box -- the
  horizontal distance from the radar to the nearest point of the road segment
  under the box's bottom edge (a vehicle in another lane echoes from its inner
  rear corner) -- for ``depth_m``; ``rank_by="depth"`` then ranks the
  detections by it (range order, as the radar's returns) instead of by box
  bottoms (depth order).
* ``skip_cost=``: a gate, so a detection whose vehicle gave no radar return
  is left unassigned instead of being forced onto an unrelated return.
* ``cost="normalized"`` with ``sigma_m=``: ``((r - v) / sigma)^2``, each
  detection's residual over the expected st. dev. of its depth cue -- for the
  ground plane :func:`ground_plane_sigma`, ``sigma_px z^2 / (f h) + sigma_0``,
  since one pixel of box bottom is ``z^2 / (f h)`` metres -- with the gate in
  squared sigmas (a Mahalanobis-like gate that widens with range).
* ``pair_cost=``: an extra (n, m) cost per pair (e.g. a radar-amplitude cue),
  added before the exact DP.

Baseline: :func:`associate_hungarian` -- ``scipy.optimize.linear_sum_assignment``
on the same cost matrix, without the order constraint.

Boxes are ``(x0, y0, x1, y1)`` in pixels, image ``y`` pointing down.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import scipy.optimize

from sensors.errors import InputError
from sensors.records import CameraIntrinsics, Pose

# --------------------------------------------------------------------------- validation


def _as_1d(values, where: str, name: str, what: str) -> np.ndarray:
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


def _per_box(values, n: int, where: str, name: str, one: str, many: str, per: str = "box") -> np.ndarray:
    """``values`` flattened to one float per box; ``one``/``many`` name a value ("depth (m)"/"depths")."""
    try:
        a = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(where, name, f"expected one {one} per {per}") from None
    if a.shape[0] != n:
        raise InputError(where, name, f"expected {n} {many} (one per box), got {a.shape[0]}")
    return a


def _ranges(values, where: str, name: str = "radar_ranges_m") -> np.ndarray:
    r = _as_1d(values, where, name, "ranges (m)")
    if not np.all(np.isfinite(r)):
        raise InputError(where, name, "expected finite ranges (m), got NaN or infinity")
    if np.any(r < 0):
        raise InputError(where, name, f"expected ranges >= 0 m, got {float(r[r < 0][0])!r}")
    return r


def _boxes(values, where: str, name: str = "boxes_xyxy") -> np.ndarray:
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
    if not np.all(np.isfinite(b)):
        raise InputError(where, name, "expected finite box coordinates (px), got NaN or infinity")
    if np.any(b[:, 2] <= b[:, 0]) or np.any(b[:, 3] <= b[:, 1]):
        bad = int(np.flatnonzero((b[:, 2] <= b[:, 0]) | (b[:, 3] <= b[:, 1]))[0])
        raise InputError(where, f"{name}[{bad}]", f"expected x1 > x0 and y1 > y0, got {tuple(b[bad].tolist())}")
    return b


def _positive(values, where: str, name: str) -> np.ndarray:
    a = _as_1d(values, where, name, "numbers")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(where, name, "expected finite values > 0")
    return a


def _const(value, where: str) -> float:
    try:
        c = float(value)
    except (TypeError, ValueError):
        raise InputError(where, "size_const", f"expected a number > 0 (px^2 m^2), got {value!r}") from None
    if not np.isfinite(c) or c <= 0:
        raise InputError(where, "size_const", f"expected a number > 0 (px^2 m^2), got {value!r}")
    return c


# --------------------------------------------------------------------------- size law


def box_area_px2(boxes_xyxy) -> np.ndarray:
    """Area of each box (px^2): the 'size' of Eq. 28."""
    b = _boxes(boxes_xyxy, "box_area_px2")
    return (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])


def size_constant_from_calibration(sizes_px, ranges_m) -> float:
    """Fit ``const`` of Eq. 28, ``size = const / z^2``, from a calibration series.

    ``sizes_px`` are projected areas (px^2) of one fixed-size target,
    ``ranges_m`` its depths (m). The fit is least squares in log space,
    ``log size + 2 log z = log const``, i.e. ``const`` is the geometric mean
    of ``size * z^2`` (the quantity plotted in Fig. 28): every observation
    weighs the same relative error, near or far.
    """
    s = _positive(sizes_px, "size_constant_from_calibration", "sizes_px")
    z = _positive(ranges_m, "size_constant_from_calibration", "ranges_m")
    if s.shape != z.shape:
        raise InputError("size_constant_from_calibration", "ranges_m",
                         f"expected one range per size ({s.shape[0]}), got {z.shape[0]}")
    return float(np.exp(np.mean(np.log(s) + 2.0 * np.log(z))))


def fit_size_law(sizes_px, ranges_m) -> tuple[float, float]:
    """Free power-law fit ``size = const * z^-p`` (log-log least squares): ``(const, p)``.

    Eq. 28 predicts ``p = 2``; the calibration experiment checks it.
    """
    s = _positive(sizes_px, "fit_size_law", "sizes_px")
    z = _positive(ranges_m, "fit_size_law", "ranges_m")
    if s.shape != z.shape or s.size < 2:
        raise InputError("fit_size_law", "ranges_m", f"expected >= 2 (size, range) pairs of equal length, got {s.size} and {z.size}")
    slope, intercept = np.polyfit(np.log(z), np.log(s), 1)
    return float(np.exp(intercept)), float(-slope)


def relative_depth(sizes_px, const) -> np.ndarray:
    """``v = sqrt(const / size)`` (m when ``const`` was calibrated on an average vehicle)."""
    s = _positive(sizes_px, "relative_depth", "sizes_px")
    return np.sqrt(_const(const, "relative_depth") / s)


def rank_by_bottom(boxes_xyxy, tie_px: float = 0.0) -> np.ndarray:
    """Detection indices ordered nearest first: larger bottom ``y1`` = nearer.

    Bottoms within ``tie_px`` pixels of each other (chained: sorted bottoms
    whose successive gaps are all <= ``tie_px``) count as tied -- e.g. two
    vehicles side by side, whose order a pixel of box noise would flip. Tied
    detections are ordered by area, larger (nearer by Eq. 28) first; exact
    ties in ``y1`` are broken the same way at ``tie_px = 0``, then by index.
    """
    return _rank(_boxes(boxes_xyxy, "rank_by_bottom"), _tie(tie_px, "rank_by_bottom"))


def _tie(tie_px, where) -> float:
    try:
        t = float(tie_px)
    except (TypeError, ValueError):
        raise InputError(where, "tie_px", f"expected a number >= 0 (px), got {tie_px!r}") from None
    if not (np.isfinite(t) and t >= 0):
        raise InputError(where, "tie_px", f"expected a number >= 0 (px), got {tie_px!r}")
    return t


def _rank(b: np.ndarray, tie_px: float = 0.0) -> np.ndarray:
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    if tie_px <= 0:
        return np.lexsort((np.arange(b.shape[0]), -area, -b[:, 3]))
    by_bottom = np.argsort(-b[:, 3], kind="stable")
    gaps = -np.diff(b[by_bottom, 3])  # >= 0
    group = np.empty(b.shape[0], dtype=int)
    group[by_bottom] = np.concatenate([[0], np.cumsum(gaps > tie_px)])
    return np.lexsort((np.arange(b.shape[0]), -area, group))


# --------------------------------------------------------------------------- association


@dataclass
class Association:
    """Result of an association of ``n`` detections with ``m`` radar returns.

    ``detection_to_return`` (n,) index into the caller's return array, -1 if
    unassigned; ``ranges_m`` (n,) the assigned range (m), NaN if unassigned;
    ``cost`` the objective (m^2; includes skip costs); ``discarded_returns``
    indices of returns assigned to no detection; ``relative_depth_m`` (n,)
    the ``v`` used (after ``scale``); ``order`` detection indices nearest
    first; ``scale`` the factor applied to ``v``.
    """

    detection_to_return: np.ndarray
    ranges_m: np.ndarray
    cost: float
    discarded_returns: np.ndarray
    relative_depth_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    order: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    scale: float = 1.0

    @property
    def n_assigned(self) -> int:
        return int(np.sum(self.detection_to_return >= 0))


def _prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m=None):
    r = _ranges(radar_ranges_m, where)
    b = _boxes(boxes_xyxy, where)
    if depth_m is not None:
        v = _per_box(depth_m, b.shape[0], where, "depth_m", "depth (m)", "depths")
        if not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise InputError(where, "depth_m", "expected finite depths > 0 m")
        return r, b, v
    c = _const(size_const, where)
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    v = np.sqrt(c / area) if area.size else np.zeros(0)
    return r, b, v


_COSTS = ("squared", "log", "normalized")


def _cost_kind(cost, where) -> str:
    if cost not in _COSTS:
        raise InputError(where, "cost", f"expected one of {', '.join(map(repr, _COSTS))}, got {cost!r}")
    return cost


def cost_matrix(v, r, cost: str = "squared", sigma_m=None) -> np.ndarray:
    """Pairwise cost (n, m) of giving range ``r_j`` to a detection of depth ``v_i``.

    ``"squared"``: ``(r - v)^2`` (m^2), Eq. 29. ``"log"``: ``(ln r - ln v)^2``,
    the squared *relative* error -- the size and ground-plane cues both err in
    proportion to the range, so a far vehicle's depth is allowed to be off by
    as many metres more. Ranges below 1 mm are clipped to 1 mm for the log.
    ``"normalized"``: ``((r - v) / sigma_i)^2`` (dimensionless, a Mahalanobis
    distance), with ``sigma_m`` (n,) the expected st. dev. (m) of each
    detection's depth cue -- e.g. ``sigma_px * v^2 / (f h) + sigma_0`` for the
    ground-plane cue (:func:`ground_plane_sigma`); a gate ``skip_cost = k^2``
    then rejects pairs more than ``k`` sigmas apart.
    """
    v = np.asarray(v, dtype=float)
    r = np.asarray(r, dtype=float)
    if cost == "normalized":
        sig = np.asarray(sigma_m, dtype=float).reshape(-1)
        return ((v[:, None] - r[None, :]) / sig[:, None]) ** 2
    if cost == "log":
        return (np.log(np.maximum(v, 1e-3))[:, None] - np.log(np.maximum(r, 1e-3))[None, :]) ** 2
    return (v[:, None] - r[None, :]) ** 2


def _skip(skip_cost, where) -> float | None:
    if skip_cost is None:
        return None
    try:
        lam = float(skip_cost)
    except (TypeError, ValueError):
        raise InputError(where, "skip_cost", f"expected None or a number >= 0 (m^2), got {skip_cost!r}") from None
    if not (lam >= 0) or np.isnan(lam):
        raise InputError(where, "skip_cost", f"expected None or a number >= 0 (m^2), got {skip_cost!r}")
    return lam


def order_preserving_dp(v_sorted: np.ndarray, r_sorted: np.ndarray, skip_cost: float | None = None,
                        cost: str = "squared", sigma_sorted=None, pair_cost_sorted=None):
    """Exact order-preserving assignment of sorted ``v`` (n) to sorted ``r`` (m).

    Returns ``(match, cost)``: ``match[i]`` the index into ``r_sorted`` given
    to ``v_sorted[i]`` (strictly increasing over assigned ``i``) or -1.
    See the module docstring for the recurrence and ``skip_cost``.
    ``sigma_sorted`` (n,) for ``cost="normalized"``; ``pair_cost_sorted``
    (n, m) an extra cost added to every pair (rows and columns in the sorted
    orders). The DP is exact for any pairwise cost matrix.
    """
    n, m = v_sorted.size, r_sorted.size
    if n == 0 or m == 0:
        lam = 0.0 if skip_cost is None else skip_cost
        return np.full(n, -1, dtype=int), float(n * lam)
    if skip_cost is None:
        skip_det, skip_ret = (np.inf, 0.0) if n <= m else (0.0, np.inf)
    else:
        skip_det, skip_ret = float(skip_cost), 0.0
    cost = cost_matrix(v_sorted, r_sorted, cost, sigma_sorted)  # (n, m)
    if pair_cost_sorted is not None:
        cost = cost + pair_cost_sorted
    D = np.empty((n + 1, m + 1))
    D[0, 0] = 0.0
    D[0, 1:] = 0.0 if skip_ret == 0.0 else np.inf
    D[1:, 0] = skip_det * np.arange(1, n + 1) if np.isfinite(skip_det) else np.inf  # no return used yet
    for i in range(n):
        prev, row = D[i], D[i + 1]
        assign = prev[:-1] + cost[i]  # detection i <- return j (columns 1..m)
        if np.isfinite(skip_det):
            np.minimum(assign, prev[1:] + skip_det, out=assign)  # or leave detection i unassigned
        if skip_ret == 0.0:
            assign[0] = min(assign[0], row[0])
            np.minimum.accumulate(assign, out=row[1:])  # or discard returns (free)
        else:
            row[1:] = assign
    total = float(D[n, m])
    if not np.isfinite(total):  # cannot happen for the cardinality rules above
        raise RuntimeError("order_preserving_dp: no feasible assignment")
    # backtrack through the table; every equality re-evaluates the exact float expression of the forward pass
    Dl, cl = D.tolist(), cost.tolist()
    match = np.full(n, -1, dtype=int)
    i, j = n, m
    while i > 0:
        here = Dl[i][j]
        if j > 0 and skip_ret == 0.0 and here == Dl[i][j - 1]:
            j -= 1  # return j-1 discarded
        elif j > 0 and here == Dl[i - 1][j - 1] + cl[i - 1][j - 1]:
            match[i - 1] = j - 1
            i -= 1
            j -= 1
        else:
            i -= 1  # detection i-1 unassigned
    return match, total


def _finish(match_sorted, order, r_order, r, v_scaled, total, scale) -> Association:
    n = v_scaled.size
    det_to_ret = np.full(n, -1, dtype=int)
    ok = match_sorted >= 0
    det_to_ret[order[ok]] = r_order[match_sorted[ok]]
    ranges = np.full(n, np.nan)
    ranges[det_to_ret >= 0] = r[det_to_ret[det_to_ret >= 0]]
    used = np.zeros(r.size, dtype=bool)
    used[det_to_ret[det_to_ret >= 0]] = True
    return Association(det_to_ret, ranges, float(total), np.flatnonzero(~used), v_scaled, order, float(scale))


def associate_rank_constrained(radar_ranges_m, boxes_xyxy, size_const, *, skip_cost: float | None = None,
                               scale: str | float = 1.0, tie_px: float = 0.0, cost: str = "squared",
                               depth_m=None, rank_by: str = "bottom", sigma_m=None,
                               pair_cost=None) -> Association:
    """Eq. 29 solved exactly: least ``sum (r - v)^2`` among rank-order-respecting assignments.

    ``radar_ranges_m`` (m, >= 0), ``boxes_xyxy`` (n, 4) px, ``size_const``
    (px^2 m^2, from :func:`size_constant_from_calibration`). ``skip_cost``
    (m^2) and ``scale`` (a number multiplying ``v``, or ``"fit"``) as in the
    module docstring. ``tie_px`` (px): detections whose box bottoms lie
    within it are not ordered against each other (see :func:`rank_by_bottom`);
    the result is still exact, because within a tied group the cheapest
    matching to any set of returns pairs them sorted by ``v`` with the returns
    sorted by range (squared cost), which is the order the group is given.

    Extensions beyond the dissertation (defaults reproduce Eq. 29):
    ``cost="log"`` compares relative rather than absolute depth errors (see
    :func:`cost_matrix`); ``depth_m`` replaces the size-law depths
    ``sqrt(const / size)`` by depths from another cue, e.g.
    :func:`ground_plane_depth` or :func:`ground_plane_range` (then
    ``size_const`` may be ``None``). ``rank_by``: ``"bottom"`` (default, Eq.
    29) ranks by the box bottoms; ``"depth"`` ranks by the depths ``v``
    themselves (nearest first, ties by index) -- meant for ``depth_m`` from
    :func:`ground_plane_range`, whose order is the radar's range order,
    which for vehicles in other lanes can differ from the box-bottom order.
    ``cost="normalized"`` needs ``sigma_m`` (n,) > 0, the expected st. dev.
    (m) of each detection's depth (after ``scale``): the cost is
    ``((r - v) / sigma)^2`` and ``skip_cost`` is in squared sigmas (see
    :func:`cost_matrix`). ``pair_cost`` (n, m) (rows: detections in the
    caller's order, columns: returns in the caller's order) is added to every
    pair's cost -- e.g. an amplitude cue; the DP stays exact (the ``tie_px``
    exactness argument assumes no ``pair_cost``). ``scale="fit"`` is not
    offered with the normalized cost.
    """
    where = "associate_rank_constrained"
    r, b, v = _prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = _cost_kind(cost, where)
    sig = _sigma(sigma_m, kind, v.size, where)
    pc = _pair(pair_cost, v.size, r.size, where)
    lam = _skip(skip_cost, where)
    tie = _tie(tie_px, where)
    if rank_by == "bottom":
        order = _rank(b, tie) if b.shape[0] else np.zeros(0, dtype=int)
    elif rank_by == "depth":
        order = np.argsort(v, kind="stable")
    else:
        raise InputError(where, "rank_by", f"expected 'bottom' or 'depth', got {rank_by!r}")
    r_order = np.argsort(r, kind="stable")
    r_sorted = r[r_order]
    v_sorted = v[order]
    if isinstance(scale, str):
        if scale != "fit":
            raise InputError(where, "scale", f"expected a number > 0 or 'fit', got {scale!r}")
        if sig is not None or pc is not None:
            raise InputError(where, "scale", "scale='fit' is not offered with sigma_m or pair_cost; give a number")
        s, match, total = _fit_scale(v_sorted, r_sorted, lam, kind)
    else:
        try:
            s = float(scale)
        except (TypeError, ValueError):
            raise InputError(where, "scale", f"expected a number > 0 or 'fit', got {scale!r}") from None
        if not (np.isfinite(s) and s > 0):
            raise InputError(where, "scale", f"expected a number > 0 or 'fit', got {scale!r}")
        match, total = order_preserving_dp(s * v_sorted, r_sorted, lam, kind,
                                           None if sig is None else sig[order],
                                           None if pc is None else pc[np.ix_(order, r_order)])
    return _finish(match, order, r_order, r, s * v, total, s)


def _sigma(sigma_m, kind, n, where):
    if kind != "normalized":
        if sigma_m is not None:
            raise InputError(where, "sigma_m", "only used with cost='normalized'")
        return None
    if sigma_m is None:
        raise InputError(where, "sigma_m", "cost='normalized' needs one st. dev. (m) per detection")
    sg = _per_box(sigma_m, n, where, "sigma_m", "st. dev. (m)", "st. devs", per="detection")
    if not np.all(np.isfinite(sg)) or np.any(sg <= 0):
        raise InputError(where, "sigma_m", "expected finite st. devs > 0 m")
    return sg


def _pair(pair_cost, n, m, where):
    if pair_cost is None:
        return None
    try:
        pc = np.asarray(pair_cost, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, "pair_cost", f"expected an ({n}, {m}) array of costs") from None
    if pc.size == 0 and n * m == 0:
        return np.zeros((n, m))
    if pc.shape != (n, m):
        raise InputError(where, "pair_cost", f"expected shape ({n}, {m}) (detections x returns), got {pc.shape}")
    if not np.all(np.isfinite(pc)) or np.any(pc < 0):
        raise InputError(where, "pair_cost", "expected finite costs >= 0")
    return pc


def ground_plane_sigma(depth_m, intrinsics: CameraIntrinsics, camera_height_m: float, *, sigma_px: float = 1.0,
                       sigma_0_m: float = 0.3) -> np.ndarray:
    """Expected st. dev. (m) of a ground-plane depth: ``sigma_px * z^2 / (f h) + sigma_0_m``.

    On a flat road a box bottom ``y`` px below the horizon is at depth
    ``z = f h / y`` (``f`` = ``intrinsics.fy`` px, ``h`` = camera height
    above the road, m), so ``dz/dy = z^2 / (f h)``: ``sigma_px`` px of
    box-bottom noise moves the depth by ``sigma_px z^2 / (f h)`` m;
    ``sigma_0_m`` (m) is a floor for everything else (the radar's nearest
    point against the box's road line, range quantisation). For
    ``cost="normalized"``.
    """
    where = "ground_plane_sigma"
    z = _positive(depth_m, where, "depth_m") if np.size(depth_m) else np.zeros(0)
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(where, "intrinsics", f"expected sensors.CameraIntrinsics, got {type(intrinsics).__name__}")
    h = float(camera_height_m)
    if not (np.isfinite(h) and h > 0):
        raise InputError(where, "camera_height_m", f"expected a number > 0 (m), got {camera_height_m!r}")
    if not (np.isfinite(sigma_px) and sigma_px >= 0 and np.isfinite(sigma_0_m) and sigma_0_m >= 0
            and sigma_px + sigma_0_m > 0):
        raise InputError(where, "sigma_px", "expected sigma_px >= 0 px and sigma_0_m >= 0 m, not both 0")
    return float(sigma_px) * z * z / (float(intrinsics.fy) * h) + float(sigma_0_m)


def _fit_scale(v_sorted, r_sorted, lam, kind="squared", n_grid: int = 41):
    if v_sorted.size == 0 or r_sorted.size == 0 or not np.any(r_sorted > 0):
        match, total = order_preserving_dp(v_sorted, r_sorted, lam, kind)
        return 1.0, match, total
    pos = r_sorted[r_sorted > 0]
    lo = np.log(pos.min() / v_sorted.max()) - 0.5
    hi = np.log(pos.max() / v_sorted.min()) + 0.5
    best = (np.inf, 1.0, None)
    for s in np.exp(np.linspace(lo, hi, n_grid)):
        for _ in range(5):  # alternate: assignment for s, then the s that fits that assignment
            match, total = order_preserving_dp(s * v_sorted, r_sorted, lam, kind)
            if total < best[0]:
                best = (total, s, match)
            ok = match >= 0
            if not ok.any():
                break
            if kind == "log":
                s_new = float(np.exp(np.mean(np.log(np.maximum(r_sorted[match[ok]], 1e-3)) - np.log(v_sorted[ok]))))
            else:
                s_new = float(np.sum(r_sorted[match[ok]] * v_sorted[ok]) / np.sum(v_sorted[ok] ** 2))
            if s_new <= 0 or abs(s_new - s) <= 1e-9 * s:
                break
            s = s_new
    total, s, match = best
    return s, match, total


def associate_hungarian(radar_ranges_m, boxes_xyxy, size_const, *, skip_cost: float | None = None,
                        scale: float = 1.0, cost: str = "squared", depth_m=None) -> Association:
    """Baseline: ``scipy.optimize.linear_sum_assignment`` on ``(r - v)^2``, no rank constraint.

    ``skip_cost=None`` makes ``min(n, m)`` pairs; a number adds one dummy
    "unassigned" column per detection at that cost (m^2).
    """
    where = "associate_hungarian"
    r, b, v = _prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = _cost_kind(cost, where)
    if kind == "normalized":
        raise InputError(where, "cost", "expected 'squared' or 'log' (the normalized cost is offered by "
                                        "associate_rank_constrained)")
    lam = _skip(skip_cost, where)
    s = float(scale)
    if not (np.isfinite(s) and s > 0):
        raise InputError(where, "scale", f"expected a number > 0, got {scale!r}")
    vs = s * v
    n, m = vs.size, r.size
    order = _rank(b) if n else np.zeros(0, dtype=int)
    det_to_ret = np.full(n, -1, dtype=int)
    if n and m:
        cm = cost_matrix(vs, r, kind)
        if lam is not None:
            big = np.full((n, n), np.inf)
            np.fill_diagonal(big, lam)
            cm = np.hstack([cm, big])
        rows, cols = scipy.optimize.linear_sum_assignment(cm)
        total = float(cm[rows, cols].sum())
        real = cols < m
        det_to_ret[rows[real]] = cols[real]
    else:
        total = float(n * (lam or 0.0))
    ranges = np.full(n, np.nan)
    ranges[det_to_ret >= 0] = r[det_to_ret[det_to_ret >= 0]]
    used = np.zeros(m, dtype=bool)
    used[det_to_ret[det_to_ret >= 0]] = True
    return Association(det_to_ret, ranges, total, np.flatnonzero(~used), vs, order, s)


def brute_force_rank_constrained(radar_ranges_m, boxes_xyxy, size_const, *, skip_cost: float | None = None,
                                 cost: str = "squared", depth_m=None, sigma_m=None, pair_cost=None) -> Association:
    """Reference solver for tests: enumerate every order-preserving assignment (small cases only)."""
    where = "brute_force_rank_constrained"
    r, b, v = _prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = _cost_kind(cost, where)
    sig = _sigma(sigma_m, kind, v.size, where)
    pc = _pair(pair_cost, v.size, r.size, where)
    lam = _skip(skip_cost, where)
    n, m = v.size, r.size
    if n > 8 or m > 10:
        raise InputError(where, "boxes_xyxy", f"brute force is for n <= 8, m <= 10, got n={n}, m={m}")
    order = _rank(b) if n else np.zeros(0, dtype=int)
    r_order = np.argsort(r, kind="stable")
    vs, rs = v[order], r[r_order]
    ss = None if sig is None else sig[order]
    full = cost_matrix(vs, rs, kind, ss)
    if pc is not None:
        full = full + pc[np.ix_(order, r_order)]
    best = (np.inf, np.full(n, -1, dtype=int))
    ks = [min(n, m)] if lam is None else range(0, min(n, m) + 1)
    for k in ks:
        for dets in combinations(range(n), k):
            for rets in combinations(range(m), k):
                pair = full[np.ix_(list(dets), list(rets))]
                c = float(np.trace(pair)) + (n - k) * (lam or 0.0)
                if c < best[0] - 1e-12:
                    match = np.full(n, -1, dtype=int)
                    match[list(dets)] = rets
                    best = (c, match)
    return _finish(best[1], order, r_order, r, v, best[0], 1.0)


# --------------------------------------------------------------------------- 3-D positions


def positions_3d(boxes_xyxy, ranges_m, intrinsics: CameraIntrinsics, extrinsics: Pose | None = None, *,
                 anchor: str = "bottom", radar_position_m=None) -> np.ndarray:
    """3-D position of each detection from its box and its associated radar range.

    The ray through the box's anchor pixel -- ``"bottom"``: bottom-centre
    ``((x0 + x1) / 2, y1)``, where the vehicle's rear meets the road;
    ``"center"``: the box centre -- is back-projected with the pinhole
    ``intrinsics`` and scaled so that the point lies at the radar range.
    Without ``extrinsics`` the result is in the camera optical frame (x right,
    y down, z forward; m) and the range is measured from the camera centre.
    With ``extrinsics`` (camera optical -> rig) it is in the rig frame; if
    ``radar_position_m`` (rig frame, m) is also given, the point is the one on
    the ray whose distance from the *radar* equals the range (the nearer
    root of the quadratic), which removes the camera-radar offset error.
    Rows with a NaN range (unassigned) are NaN. Returns ``(n, 3)``.
    """
    where = "positions_3d"
    b = _boxes(boxes_xyxy, where)
    rng_m = _per_box(ranges_m, b.shape[0], where, "ranges_m", "range (m)", "ranges")
    if np.any(np.isinf(rng_m)) or np.any(rng_m[~np.isnan(rng_m)] < 0):
        raise InputError(where, "ranges_m", "expected ranges >= 0 m (NaN = unassigned)")
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(where, "intrinsics", f"expected sensors.CameraIntrinsics, got {type(intrinsics).__name__}")
    if anchor == "bottom":
        u, vpx = 0.5 * (b[:, 0] + b[:, 2]), b[:, 3]
    elif anchor == "center":
        u, vpx = 0.5 * (b[:, 0] + b[:, 2]), 0.5 * (b[:, 1] + b[:, 3])
    else:
        raise InputError(where, "anchor", f"expected 'bottom' or 'center', got {anchor!r}")
    d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (vpx - intrinsics.cy) / intrinsics.fy, np.ones_like(u)], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)  # unit rays, camera optical frame
    if extrinsics is None:
        if radar_position_m is not None:
            raise InputError(where, "radar_position_m", "needs extrinsics (camera optical -> rig) to place the radar")
        return d * rng_m[:, None]
    rot = np.asarray(extrinsics.rotation, dtype=float)
    cam = np.asarray(extrinsics.position_m, dtype=float)
    d_rig = d @ rot.T
    if radar_position_m is None:
        return cam + d_rig * rng_m[:, None]
    rad = np.asarray(radar_position_m, dtype=float).reshape(-1)
    if rad.shape != (3,) or not np.all(np.isfinite(rad)):
        raise InputError(where, "radar_position_m", f"expected 3 finite numbers (m, rig frame), got {radar_position_m!r}")
    # |cam + t d - rad| = r  ->  t^2 + 2 t d.(cam - rad) + |cam - rad|^2 - r^2 = 0, take the root t >= 0
    w = cam - rad
    bq = d_rig @ w
    disc = bq * bq - (w @ w - rng_m ** 2)
    with np.errstate(invalid="ignore"):
        t = -bq + np.sqrt(np.maximum(disc, 0.0))
    t = np.where(np.isnan(rng_m), np.nan, np.maximum(t, 0.0))
    return cam + d_rig * t[:, None]


def ground_plane_depth(boxes_xyxy, intrinsics: CameraIntrinsics, extrinsics: Pose, *, radar_position_m=None,
                       ground_z_m: float = 0.0) -> np.ndarray:
    """Depth of each detection from where its box bottom meets a flat road (an alternative cue to Eq. 28).

    Not the dissertation's method (it uses the box bottom only to *rank*),
    offered as an ablation: the ray through the bottom-centre pixel is
    intersected with the road plane ``z = ground_z_m`` of the rig frame
    (rig z up; ``extrinsics`` camera optical -> rig), and the distance from
    the radar (``radar_position_m``, rig frame) -- or from the camera if not
    given -- to that road point is returned (m). Unlike the size law it needs
    no assumption about the vehicle's size, but one pixel of box-bottom error
    moves a far vehicle by ``z^2 / (f h)`` metres. Rows whose ray does not
    meet the road ahead (at or above the horizon) are NaN; pass the result as
    ``depth_m`` to the association functions (replace NaNs first, e.g. by
    the size-law depth).
    """
    where = "ground_plane_depth"
    b = _boxes(boxes_xyxy, where)
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(where, "intrinsics", f"expected sensors.CameraIntrinsics, got {type(intrinsics).__name__}")
    if not isinstance(extrinsics, Pose):
        raise InputError(where, "extrinsics", f"expected sensors.Pose (camera optical -> rig), got {type(extrinsics).__name__}")
    u, vpx = 0.5 * (b[:, 0] + b[:, 2]), b[:, 3]
    d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (vpx - intrinsics.cy) / intrinsics.fy, np.ones_like(u)], axis=1)
    d_rig = d @ np.asarray(extrinsics.rotation, dtype=float).T
    cam = np.asarray(extrinsics.position_m, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (float(ground_z_m) - cam[2]) / d_rig[:, 2]
    t = np.where((d_rig[:, 2] < 0) & (t > 0), t, np.nan)
    p = cam + d_rig * t[:, None]
    if radar_position_m is None:
        origin = cam
    else:
        origin = np.asarray(radar_position_m, dtype=float).reshape(-1)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise InputError(where, "radar_position_m", f"expected 3 finite numbers (m, rig frame), got {radar_position_m!r}")
    return np.linalg.norm(p - origin, axis=1)


def ground_plane_range(boxes_xyxy, intrinsics: CameraIntrinsics, extrinsics: Pose, *, radar_position_m,
                       ground_z_m: float = 0.0, point: str = "nearest") -> np.ndarray:
    """Predicted radar range of each detection (m): horizontal distance from the radar to the box's road line.

    The radar reports the distance to a vehicle's *nearest point*; this
    predicts it from the box alone (an extension, not the dissertation's
    method). The rays through the two bottom corners ``(x0, y1)`` and
    ``(x1, y1)`` are intersected with the road plane ``z = ground_z_m`` of
    the rig frame (rig z up; ``extrinsics`` camera optical -> rig), giving a
    segment on the road at the vehicle's near face, spanning the box's
    columns. ``point="nearest"`` (default): the range is the horizontal
    distance from the radar (``radar_position_m``, rig frame, m) to the
    nearest point of that segment -- for a vehicle in another lane its inner
    rear corner, for one straight ahead the point of its rear face in front
    of the radar, as the radar's nearest-point echo; ``"centre"``: to the
    bottom-centre point (the segment's midpoint on the road). Horizontal,
    because vehicle faces are vertical: the nearest point at the radar's
    height lies straight above the road point. Rows whose bottom ray does not
    meet the road ahead (at or above the horizon) are NaN. Returns ``(n,)``.
    """
    where = "ground_plane_range"
    b = _boxes(boxes_xyxy, where)
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(where, "intrinsics", f"expected sensors.CameraIntrinsics, got {type(intrinsics).__name__}")
    if not isinstance(extrinsics, Pose):
        raise InputError(where, "extrinsics", f"expected sensors.Pose (camera optical -> rig), got {type(extrinsics).__name__}")
    if point not in ("nearest", "centre"):
        raise InputError(where, "point", f"expected 'nearest' or 'centre', got {point!r}")
    try:
        rad = np.asarray(radar_position_m, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        rad = np.zeros(0)
    if rad.shape != (3,) or not np.all(np.isfinite(rad)):
        raise InputError(where, "radar_position_m", f"expected 3 finite numbers (m, rig frame), got {radar_position_m!r}")
    rot = np.asarray(extrinsics.rotation, dtype=float)
    cam = np.asarray(extrinsics.position_m, dtype=float)

    def road_point(u):
        d = np.stack([(u - intrinsics.cx) / intrinsics.fx, (b[:, 3] - intrinsics.cy) / intrinsics.fy,
                      np.ones_like(u)], axis=1) @ rot.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (float(ground_z_m) - cam[2]) / d[:, 2]
        t = np.where((d[:, 2] < 0) & (t > 0), t, np.nan)
        return (cam + d * t[:, None])[:, :2]  # horizontal (rig x, y), m

    if point == "centre":
        q = road_point(0.5 * (b[:, 0] + b[:, 2]))
    else:
        p0, p1 = road_point(b[:, 0]), road_point(b[:, 2])
        seg = p1 - p0
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.sum((rad[:2] - p0) * seg, axis=1) / np.sum(seg * seg, axis=1)
        s = np.clip(np.nan_to_num(s, nan=0.5), 0.0, 1.0)
        q = p0 + seg * s[:, None]
    return np.linalg.norm(q - rad[:2], axis=1)


# --------------------------------------------------------------------------- amplitude cue


def apparent_rcs_db(amplitudes, ranges_m) -> np.ndarray:
    """Each return's radar cross section by the radar equation, ``10 log10(amplitude^2 R^4)`` (dB).

    Received power falls as ``sigma / R^4``, so ``amplitude^2 R^4`` is the
    target's RCS times a constant of the radar (transmit power, gains,
    losses, receiver scaling) that is not needed here: the result is in dB
    relative to that unknown constant, and a :class:`RcsPrior` fitted on
    returns of the same radar absorbs it. ``amplitudes`` in the radar's
    linear amplitude unit (> 0), ``ranges_m`` in m (>= 0; clipped at 0.5 m).
    """
    where = "apparent_rcs_db"
    a = _as_1d(amplitudes, where, "amplitudes", "amplitudes")
    r = _ranges(ranges_m, where, "ranges_m")
    if a.shape != r.shape:
        raise InputError(where, "amplitudes", f"expected one amplitude per range ({r.size}), got {a.size}")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(where, "amplitudes", "expected finite amplitudes > 0")
    return 20.0 * np.log10(a) + 40.0 * np.log10(np.maximum(r, 0.5))


class RcsPrior:
    """How strong a vehicle's echo should be, learned from labelled returns: apparent RCS (dB) against the
    vehicle's physical height (m).

    A box ``h`` px tall whose vehicle is at range ``R`` m is ``h R / f_y`` m
    tall (pinhole camera), and taller vehicles (vans, trucks, buses) have
    bigger flat rears and so bigger radar cross sections. :meth:`fit` learns
    that relation from pairs of (box, its own radar return) -- e.g. a
    calibration drive with ground truth -- as a non-decreasing step function
    (isotonic regression of :func:`apparent_rcs_db` on height), and the
    spread of the residuals as ``sigma_db_`` (1.4826 x their median absolute
    deviation, at least ``sigma_floor_db``). Nothing about the radar or the
    vehicle classes is assumed beyond "taller is not weaker".

    :meth:`pair_cost` is the (detections x returns) cue for
    :func:`associate_rank_constrained`'s ``pair_cost``: for box ``i`` placed
    at return ``j``'s range, ``min(((dB_j - predicted_ij) / sigma_db_)^2,
    cap)`` -- small when the return is as strong as a vehicle of that size at
    that range should be; capped so one fluctuating echo cannot veto a pair.
    """

    def __init__(self, sigma_floor_db: float = 1.0, cap: float = 9.0):
        self.sigma_floor_db = sigma_floor_db
        self.cap = cap

    def fit(self, heights_m, rcs_db) -> "RcsPrior":
        """``heights_m`` (n,) vehicle heights (m, > 0) and ``rcs_db`` (n,) their returns' apparent RCS (dB)."""
        from sklearn.isotonic import IsotonicRegression

        where = "RcsPrior.fit"
        h = _as_1d(heights_m, where, "heights_m", "heights (m)")
        d = _as_1d(rcs_db, where, "rcs_db", "apparent RCS values (dB)")
        if h.shape != d.shape:
            raise InputError(where, "rcs_db", f"expected one value per height ({h.size}), got {d.size}")
        if h.size < 2:
            raise InputError(where, "heights_m", f"expected at least 2 labelled returns, got {h.size}")
        if not (np.all(np.isfinite(h)) and np.all(h > 0)):
            raise InputError(where, "heights_m", "expected finite heights > 0 m")
        if not np.all(np.isfinite(d)):
            raise InputError(where, "rcs_db", "expected finite values (dB), got NaN or infinity")
        if not (np.isfinite(self.sigma_floor_db) and self.sigma_floor_db > 0 and np.isfinite(self.cap)
                and self.cap > 0):
            raise InputError(where, "sigma_floor_db", "expected sigma_floor_db > 0 dB and cap > 0")
        iso = IsotonicRegression(increasing=True, out_of_bounds="clip").fit(h, d)
        res = d - iso.predict(h)
        mad = float(np.median(np.abs(res - np.median(res))))
        self.heights_m_ = np.asarray(iso.X_thresholds_, dtype=float)
        self.rcs_db_ = np.asarray(iso.y_thresholds_, dtype=float)
        self.sigma_db_ = max(1.4826 * mad, float(self.sigma_floor_db))
        self.n_samples_ = int(h.size)
        return self

    def _check_fitted(self, where: str) -> None:
        if not hasattr(self, "sigma_db_"):
            raise InputError(where, "RcsPrior", "not fitted: call fit() (or from_dict()) first")

    def predict(self, heights_m) -> np.ndarray:
        """Expected apparent RCS (dB) of vehicles ``heights_m`` (m) tall; any array shape."""
        self._check_fitted("RcsPrior.predict")
        h = np.asarray(heights_m, dtype=float)
        return np.interp(h, self.heights_m_, self.rcs_db_)

    def pair_cost(self, boxes_xyxy, ranges_m, amplitudes, fy: float) -> np.ndarray:
        """(n, m) cost of box ``i`` taking return ``j`` (see the class docstring); ``fy`` in px."""
        where = "RcsPrior.pair_cost"
        self._check_fitted(where)
        b = _boxes(boxes_xyxy, where)
        app = apparent_rcs_db(amplitudes, ranges_m)
        if not (np.isfinite(fy) and fy > 0):
            raise InputError(where, "fy", f"expected a focal length > 0 px, got {fy!r}")
        r = np.maximum(np.asarray(ranges_m, dtype=float).reshape(-1), 0.5)
        height = (b[:, 3] - b[:, 1])[:, None] * r[None, :] / float(fy)
        return np.minimum(((app[None, :] - self.predict(height)) / self.sigma_db_) ** 2, float(self.cap))

    def to_dict(self) -> dict:
        """The fitted prior as plain numbers (JSON): knots, ``sigma_db``, ``cap``, ``n_samples``."""
        self._check_fitted("RcsPrior.to_dict")
        return {"heights_m": self.heights_m_.tolist(), "rcs_db": self.rcs_db_.tolist(), "sigma_db": self.sigma_db_,
                "sigma_floor_db": self.sigma_floor_db, "cap": self.cap, "n_samples": self.n_samples_}

    @classmethod
    def from_dict(cls, data: dict) -> "RcsPrior":
        """Inverse of :meth:`to_dict`."""
        where = "RcsPrior.from_dict"
        try:
            p = cls(float(data.get("sigma_floor_db", 1.0)), float(data["cap"]))
            p.heights_m_ = np.asarray(data["heights_m"], dtype=float).reshape(-1)
            p.rcs_db_ = np.asarray(data["rcs_db"], dtype=float).reshape(-1)
            p.sigma_db_ = float(data["sigma_db"])
            p.n_samples_ = int(data.get("n_samples", p.heights_m_.size))
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(where, "data", f"expected the keys of RcsPrior.to_dict(), got {e}") from None
        if p.heights_m_.size == 0 or p.heights_m_.shape != p.rcs_db_.shape or not p.sigma_db_ > 0:
            raise InputError(where, "data", "expected matching non-empty knots and sigma_db > 0")
        return p


def integrate_amplitudes(scans, gate_m: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Non-coherent integration of each return's power over consecutive scans, for the amplitude cue.

    ``scans``: :class:`sensors.RadarScan` objects, oldest first; the result
    describes the returns of the **last** one: ``(ranges_m, amplitudes,
    n_scans)`` -- its ranges (m), the root-mean-square amplitude of each return
    over the scans where it was found, and in how many scans that was. A return
    is followed back scan by scan to the nearest return within ``gate_m`` (m) of
    where it was last found (vehicles drift by their range rate times the scan
    interval, a few cm to tens of cm at 20 Hz), so a target missed in one scan
    simply contributes fewer scans. With scan-to-scan independent fluctuation
    (Swerling 1) the mean of ``K`` powers has ``1/sqrt(K)`` of one power's
    relative spread; a target whose RCS decorrelates more slowly gains less.
    """
    where = "integrate_amplitudes"
    scans = list(scans)
    if not scans:
        raise InputError(where, "scans", "expected at least one radar scan")
    if not (np.isfinite(gate_m) and gate_m > 0):
        raise InputError(where, "gate_m", f"expected a gate > 0 m, got {gate_m!r}")

    def arrays(scan, k):
        try:
            dets = scan.detections
        except AttributeError:
            raise InputError(where, f"scans[{k}]", f"expected a RadarScan, got {type(scan).__name__}") from None
        r = np.array([d.range_m for d in dets], dtype=float)
        a = np.array([d.amplitude for d in dets], dtype=float)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(a))):
            raise InputError(where, f"scans[{k}]", "expected finite ranges and amplitudes, got NaN or infinity")
        return r, a

    ranges, amps = arrays(scans[-1], len(scans) - 1)
    power = amps**2
    count = np.ones(ranges.size, dtype=int)
    track = ranges.copy()
    for k in range(len(scans) - 2, -1, -1):
        r, a = arrays(scans[k], k)
        if not (r.size and track.size):
            continue
        gap = np.abs(track[:, None] - r[None, :])
        j = np.argmin(gap, axis=1)
        hit = gap[np.arange(track.size), j] <= gate_m
        power[hit] += a[j[hit]] ** 2
        count[hit] += 1
        track[hit] = r[j[hit]]
    return ranges, np.sqrt(power / count), count
