"""The baseline of section 4.3: optimal assignment of radar ranges to detections without the rank order.

:func:`associate_hungarian` runs ``scipy.optimize.linear_sum_assignment`` on the same cost matrix as
:func:`algorithms.association.rank_constrained.associate_rank_constrained` (size-law or given depths, m),
so the two differ only in Eq. 29's order constraint.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from algorithms.association import validation as check
from algorithms.association.rank_constrained import Association, cost_matrix, prepare
from algorithms.association.size_law import rank_order
from sensors.errors import InputError


def associate_hungarian(radar_ranges_m, boxes_xyxy, size_const, *, skip_cost: float | None = None,
                        scale: float = 1.0, cost: str = "squared", depth_m=None) -> Association:
    """Baseline: ``scipy.optimize.linear_sum_assignment`` on ``(r - v)^2``, no rank constraint.

    ``radar_ranges_m`` (m), ``boxes_xyxy`` (n, 4) px, ``size_const`` (px^2 m^2) or ``depth_m`` (m) as for
    the rank-constrained method. ``skip_cost=None`` makes ``min(n, m)`` pairs; a number adds one dummy
    "unassigned" column per detection at that cost (m^2).
    """
    where = "associate_hungarian"
    r, b, v = prepare(radar_ranges_m, boxes_xyxy, size_const, where, depth_m)
    kind = check.cost_kind(cost, where)
    if kind == "normalized":
        raise InputError(where, "cost", "expected 'squared' or 'log' (the normalized cost is offered by "
                                        "associate_rank_constrained)")
    lam = check.skip(skip_cost, where)
    s = float(scale)
    if not (np.isfinite(s) and s > 0):
        raise InputError(where, "scale", f"expected a number > 0, got {scale!r}")
    vs = s * v
    n, m = vs.size, r.size
    order = rank_order(b) if n else np.zeros(0, dtype=int)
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
