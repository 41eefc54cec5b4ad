"""Every simulator and synthetic sensor of depthfusion.

* :mod:`sim.physics` -- sensor physics that needs no engine, in pure numpy:
  the Sharp IR readout (Eq. 1, beam, noise, ADC), the 76.5 GHz radar range
  profile, Kinect depth noise, lighting. Both the PyBullet scene and the
  engine-free generators call these, so each sensor has one model.
* :mod:`sim.indoor` -- the PyBullet indoor scene: rooms, occluders, walking
  people, the IR array raycast, the Kinect-like RGB-D camera.
* :mod:`sim.highway` -- highway-env traffic with a forward camera and radar.
* :mod:`sim.synthetic` -- engine-free scenes for fast tests and benchmarks
  (the dissertation's synthetic line runs, a box-people RGB-D scene).

``sim`` imports :mod:`sensors` (the records it produces) and never
:mod:`algorithms` or :mod:`scenarios`; ``pybullet``, ``highway_env`` and
``gymnasium`` are imported nowhere else.
"""

from __future__ import annotations


def source_fingerprint() -> str:
    """SHA-256 over this package's source: recorded in dataset manifests so that a
    cached dataset made by different simulator code is regenerated rather than reused."""
    from sensors.provenance import code_fingerprint

    return code_fingerprint("sim")
