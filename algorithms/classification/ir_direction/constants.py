"""The seven motion classes, the two feature names and the dissertation's constants (SI units).

Every default of the section 2.3 pipeline that more than one function takes
is written here once; :class:`~.params.PipelineParams` collects them for a run.
"""

from __future__ import annotations

from sensors.units import FT

LABELS: tuple[str, ...] = (
    "away",
    "towards",
    "left_to_right",
    "right_to_left",
    "diagonal_left_to_right",
    "diagonal_right_to_left",
    "stationary",
)
"""The seven motion classes, in the dissertation's order (classes 1-7)."""

FEATURE_NAMES: tuple[str, str] = ("x_slope_mps", "y_slope_mps")
"""The two features: slopes (m/s) of the x-t and y-t line fits of a cluster."""

"""One foot in metres."""

DEFAULT_THRESHOLD_M = 12 * FT
"""3.6576 m: "any value above 12 ft has been ignored"."""

DEFAULT_SEPARATION_M = 2 * FT
"""0.6096 m: the cluster separation of Eq. 2."""

DEFAULT_BIN_WIDTH_M = 0.1524
"""Width (m, half a foot) of the range-histogram bins that seed Eq. 2."""

DEFAULT_MAX_TIME_GAP_S = 0.5
"""Eq. 3: "time gap < 500 ms"."""

DEFAULT_MAX_SPEED_MPS = 0.8 * FT / 0.1
"""Eq. 3: 0.8 ft per 100 ms tick = 2.4384 m/s."""

DEFAULT_SAMPLE_PERIOD_S = 0.1
"""The Sharp sensor's sample period (s), 10 Hz; a pipeline takes its rig's."""

DEFAULT_VALID_RANGE_M = (1.0, 5.5)
"""The Sharp GP2Y0A710K0F's valid interval (m) when no rig supplies one."""

DEFAULT_BACKGROUND_MARGIN_M = 0.3
"""A learnt background drops readings within this distance (m) of it."""
