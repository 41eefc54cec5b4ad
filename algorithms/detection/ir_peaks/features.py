"""Section 2.4: the four geometric features of a peak, over the corroborating peaks of neighbouring sensors.

Features (section 2.4.3, four per peak) over the *corroborating* peaks of
the neighbouring sensors ``i - reach .. i + reach`` within ``+-time_window_s``:
the number of those peaks (the peak itself excluded), the standard deviation
of their ranges, the mean spacing between time-consecutive peaks in the
(lateral, range) plane, and the sum of squared residuals of a least-squares
line ``range = a + b lateral`` through them (the peak itself included in the
last three).

Refinements of the text's neighbourhood (documented, each switchable off in
:func:`peak_features`; with ``sensor_reach=1, range_gate_m=None,
same_sign=False, max_speed_mps=None`` the plain neighbourhood is recovered):

* **range gate** -- only neighbours whose range is within ``range_gate_m`` of
  the peak's count. The text's argument is that a true peak is corroborated by
  "peaks at similar range values" on the neighbouring sensors; a burst of
  wrong readings while the person passes nearby would otherwise inherit the
  person's peaks as neighbours;
* **signed gradient** -- on the *other* sensors only peaks with the same sign
  (a body *entering* beam ``i`` is corroborated by it entering beam ``i +- 1``,
  not by it leaving); on the peak's own sensor both signs count (its own
  enter/leave pair, "or even i" in the text);
* **x-t consistency** -- a neighbour on a sensor ``dx`` away must lie at least
  ``dx / max_speed_mps - crossing_slack_s`` away in time: one walking person
  cannot cross two beams 0.4 m apart in 0.1 s, whereas the flat far wall's
  noise and coincident bursts can show up on several sensors at once;
* **reach 2** -- a sensor whose step was too weak to flag (a person in front
  of a near wall) does not break the chain of neighbours.

The refinements' settings, :data:`REFINEMENTS`, are fixed from the physics
(not searched): a 0.3 m range gate (a few times the Eq. 1 noise at a walker's
1.3-3.5 m, less than the step to the wall or the spread of burst values); a
walking person crosses beams at <= 3 ft/s, so 1.5 m/s leaves room for beam
width and wobble; 50 ms of slack is half a 10 Hz sample period.

Units: seconds, metres, metres per second.
"""

from __future__ import annotations

import numpy as np

from algorithms.detection.ir_peaks.extraction import Peaks

FEATURE_NAMES = ("count", "range_std_m", "mean_spacing_m", "line_sse_m2")
"""The four features, in column order."""
FEATURE_PARAM_KEYS = ("time_window_s", "sensor_reach", "range_gate_m", "same_sign", "max_speed_mps",
                      "crossing_slack_s")
"""The keyword arguments of :func:`peak_features` (what a classifier's ``feature_params`` may hold)."""
REFINEMENTS = dict(range_gate_m=0.3, same_sign=True, max_speed_mps=1.5, crossing_slack_s=0.05)
"""The neighbourhood refinements' settings (m, -, m/s, s; see the module docstring)."""


def peak_features(peaks: Peaks, time_window_s: float = 1.0, sensor_reach: int = 2,
                  range_gate_m: float | None = REFINEMENTS["range_gate_m"],
                  same_sign: bool = REFINEMENTS["same_sign"],
                  max_speed_mps: float | None = REFINEMENTS["max_speed_mps"],
                  crossing_slack_s: float = REFINEMENTS["crossing_slack_s"]) -> np.ndarray:
    """``(N, 4)`` features of every peak (see the module docstring; :data:`FEATURE_NAMES`).

    Neighbours of peak ``p``: peaks ``q != p`` with ``|sensor_q - sensor_p| <=
    sensor_reach`` and ``|t_q - t_p| <= time_window_s`` (s), and, unless
    disabled (``None`` / ``False``): ``|range_q - range_p| <= range_gate_m``
    (m); the same gradient sign when ``q`` is on another sensor; ``|t_q - t_p|
    >= |lateral_q - lateral_p| / max_speed_mps - crossing_slack_s`` (m/s, s)
    when ``q`` is on another sensor.
    """
    n = len(peaks)
    out = np.zeros((n, 4))
    if n == 0:
        return out
    ds = np.abs(peaks.sensor[:, None] - peaks.sensor[None, :])
    dt = np.abs(peaks.t[:, None] - peaks.t[None, :])
    other = ds > 0
    near = (ds <= int(sensor_reach)) & (dt <= time_window_s)
    if range_gate_m is not None:
        near &= np.abs(peaks.range_m[:, None] - peaks.range_m[None, :]) <= range_gate_m
    if same_sign:
        sg = np.sign(peaks.gradient_mps)
        near &= ~other | (sg[:, None] == sg[None, :])
    if max_speed_mps is not None:
        dx = np.abs(peaks.lateral_m[:, None] - peaks.lateral_m[None, :])
        near &= ~other | (dt >= dx / max_speed_mps - crossing_slack_s)
    np.fill_diagonal(near, True)
    out[:, 0] = near.sum(axis=1) - 1
    order = np.argsort(peaks.t, kind="stable")
    for i in np.flatnonzero(out[:, 0] > 0):
        members = order[near[i, order]]          # the peak and its neighbours, in time order
        x = peaks.lateral_m[members]
        y = peaks.range_m[members]
        out[i, 1] = np.std(y)
        out[i, 2] = np.mean(np.hypot(np.diff(x), np.diff(y)))
        a = np.column_stack([np.ones_like(x), x - x.mean()])
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        out[i, 3] = float(np.sum((y - a @ coef) ** 2))
    return out
