"""Rank-constrained assignment of radar ranges to detections (Eq. 29), solved exactly.

Minimise ``sum (r - v)^2`` over assignments of radar ranges ``r`` (m) to
detections of relative depth ``v`` (m, the size law of
:mod:`algorithms.association.size_law` or another cue), subject to the rank
order from the boxes' bottom edges: a detection whose box bottom is lower in
the image is nearer on a flat road, so it must receive a *smaller* range than
any detection ranked behind it.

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
other and ordered by size inside the group, which keeps the DP exact. Default
0: the strict rank of Eq. 29.

Scale of ``v`` against ``r``: Eq. 29 compares ``v`` with ``r`` directly, which
needs ``const`` calibrated on a vehicle of average size (then ``v`` is in
metres). If ``const`` comes from another object (the dissertation's
chessboard) ``v`` is off by an unknown factor ``s``; ``scale="fit"`` then
minimises ``sum (r - s v)^2`` over ``s`` as well: the DP is solved for a
log-spaced set of candidate scales and refined by alternating the DP with the
closed-form ``s = sum r v / sum v^2`` (exact in the assignment for each
``s``; the outer search over ``s`` is a 1-D global search, not a proof of
optimality).

Extensions (off by default; the defaults are Eq. 29 as written): ``cost="log"``
(relative errors), ``depth_m=`` (depths from another cue, e.g.
:mod:`algorithms.association.ground_plane`), ``rank_by="depth"``,
``skip_cost=`` (a gate), ``cost="normalized"`` with ``sigma_m=`` (residuals in
units of each cue's st. dev.), ``pair_cost=`` (an extra cost per pair, e.g.
:class:`algorithms.association.rcs_prior.RcsPrior`).

Boxes are ``(x0, y0, x1, y1)`` in pixels, image ``y`` pointing down.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from algorithms.association import validation as check
from algorithms.association.size_law import rank_order
from sensors.errors import InputError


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


def prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m=None):
    """Checked ``(ranges (m), boxes (px), depths v (m))``: ``depth_m`` if given, else the size law's."""
    r = check.ranges(radar_ranges_m, where)
    b = check.boxes(boxes_xyxy, where)
    if depth_m is not None:
        v = check.per_box(depth_m, b.shape[0], where, "depth_m", "depth (m)", "depths")
        if not np.isfinite(v).all() or (v <= 0).any():
            raise InputError(where, "depth_m", "expected finite depths > 0 m")
        return r, b, v
    c = check.size_const(size_const, where)
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    v = np.sqrt(c / area) if area.size else np.zeros(0)
    return r, b, v


def cost_matrix(v, r, cost: str = "squared", sigma_m=None) -> np.ndarray:
    """Pairwise cost (n, m) of giving range ``r_j`` to a detection of depth ``v_i``.

    ``"squared"``: ``(r - v)^2`` (m^2), Eq. 29. ``"log"``: ``(ln r - ln v)^2``,
    the squared *relative* error -- the size and ground-plane cues both err in
    proportion to the range, so a far vehicle's depth is allowed to be off by
    as many metres more. Ranges below 1 mm are clipped to 1 mm for the log.
    ``"normalized"``: ``((r - v) / sigma_i)^2`` (dimensionless, a Mahalanobis
    distance), with ``sigma_m`` (n,) the expected st. dev. (m) of each
    detection's depth cue -- e.g. ``sigma_px * v^2 / (f h) + sigma_0`` for the
    ground-plane cue (:func:`algorithms.association.ground_plane.ground_plane_sigma`);
    a gate ``skip_cost = k^2`` then rejects pairs more than ``k`` sigmas apart.
    """
    v = np.asarray(v, dtype=float)
    r = np.asarray(r, dtype=float)
    if cost == "normalized":
        sig = np.asarray(sigma_m, dtype=float).reshape(-1)
        return ((v[:, None] - r[None, :]) / sig[:, None]) ** 2
    if cost == "log":
        return (np.log(np.maximum(v, 1e-3))[:, None] - np.log(np.maximum(r, 1e-3))[None, :]) ** 2
    return (v[:, None] - r[None, :]) ** 2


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
    return _backtrack(D, cost, skip_ret), total


def _backtrack(D: np.ndarray, cost: np.ndarray, skip_ret: float) -> np.ndarray:
    """The matching of the DP table ``D``; every equality re-evaluates the exact float expression of the
    forward pass, so the path found is the one the minimum came from."""
    n, m = cost.shape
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
    return match


def finish(match_sorted, order, r_order, r, v_scaled, total, scale) -> Association:
    """The :class:`Association` of a matching between sorted detections and sorted returns."""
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
    (px^2 m^2, from :func:`algorithms.association.size_law.size_constant_from_calibration`).
    ``skip_cost`` (m^2) and ``scale`` (a number multiplying ``v``, or ``"fit"``) as in the
    module docstring. ``tie_px`` (px): detections whose box bottoms lie
    within it are not ordered against each other (see :func:`rank_by_bottom`);
    the result is still exact, because within a tied group the cheapest
    matching to any set of returns pairs them sorted by ``v`` with the returns
    sorted by range (squared cost), which is the order the group is given.

    Extensions beyond the dissertation (defaults reproduce Eq. 29):
    ``cost="log"`` compares relative rather than absolute depth errors (see
    :func:`cost_matrix`); ``depth_m`` replaces the size-law depths
    ``sqrt(const / size)`` by depths from another cue, e.g. ``ground_plane_depth``
    or ``ground_plane_range`` (then ``size_const`` may be ``None``). ``rank_by``:
    ``"bottom"`` (default, Eq. 29) ranks by the box bottoms; ``"depth"`` ranks by the depths ``v``
    themselves (nearest first, ties by index) -- meant for ``depth_m`` from
    ``ground_plane_range``, whose order is the radar's range order,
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
    r, b, v = prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = check.cost_kind(cost, where)
    sig = check.sigma(sigma_m, kind, v.size, where)
    pc = check.pair_cost(pair_cost, v.size, r.size, where)
    lam = check.skip(skip_cost, where)
    tie = check.tie(tie_px, where)
    if rank_by == "bottom":
        order = rank_order(b, tie) if b.shape[0] else np.zeros(0, dtype=int)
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
    return finish(match, order, r_order, r, s * v, total, s)


def _fit_scale(v_sorted, r_sorted, lam, kind="squared", n_grid: int = 41):
    """``(scale, match, cost)`` of the best scale of ``v`` found by a log grid of ``n_grid`` candidate
    scales, each refined by alternating the DP with the closed-form scale of its assignment."""
    if v_sorted.size == 0 or r_sorted.size == 0 or not (r_sorted > 0).any():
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


def brute_force_rank_constrained(radar_ranges_m, boxes_xyxy, size_const, *, skip_cost: float | None = None,
                                 cost: str = "squared", depth_m=None, sigma_m=None, pair_cost=None) -> Association:
    """Reference solver for tests: enumerate every order-preserving assignment (small cases only)."""
    where = "brute_force_rank_constrained"
    r, b, v = prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = check.cost_kind(cost, where)
    sig = check.sigma(sigma_m, kind, v.size, where)
    pc = check.pair_cost(pair_cost, v.size, r.size, where)
    lam = check.skip(skip_cost, where)
    n, m = v.size, r.size
    if n > 8 or m > 10:
        raise InputError(where, "boxes_xyxy", f"brute force is for n <= 8, m <= 10, got n={n}, m={m}")
    order = rank_order(b) if n else np.zeros(0, dtype=int)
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
    return finish(best[1], order, r_order, r, v, best[0], 1.0)
