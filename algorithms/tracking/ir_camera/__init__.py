"""Section 2.5: IR-guided camera tracking of erratic human motion, with failure detection and restart.

The trackers see ``sensors`` records only -- :class:`~sensors.records.CameraFrame`, the
:class:`~sensors.records.IRReading` s since the previous frame, and the :class:`~sensors.rig.Rig` -- and
the user's initial box (px) and point (rig frame, m)::

    tracker = IRCameraTracker(rig, camera="c920", params=IRCameraParams(), seed=0)
    tracker.init(frame0, box_xyxy, point_rig_m=(x_right_m, y_forward_m))
    state = tracker.update(frame, ir_readings)          # -> IRCameraState

Modules:

* :mod:`.fusion` -- :class:`IRCameraTracker`, the algorithm box (Eqs. 16-19, the lost state and restart);
* :mod:`.baselines` -- :class:`IROnlyTracker`, :class:`CameraOnlyTracker`, :class:`OpenCVCameraTracker`;
* :mod:`.ir_tracker` -- the secondary IR tracker (Eqs. 11-13, gating, residual resampling);
* :mod:`.camera_tracker` -- the primary camera tracker's filter (Eqs. 14-15, Eqs. 18-19);
* :mod:`.features` -- colour histograms and HOG of many patches at once (integral histograms);
* :mod:`.common` -- the shared constructor, ``init``, IR projection (Eqs. 8-11) and box-centre offset;
* :mod:`.params` -- :class:`IRCameraParams`; :mod:`.state` -- :class:`IRCameraState`; :mod:`.inputs` -- checks.
"""

from algorithms.tracking.ir_camera.baselines import CameraOnlyTracker, IROnlyTracker, OpenCVCameraTracker
from algorithms.tracking.ir_camera.fusion import IRCameraTracker
from algorithms.tracking.ir_camera.params import IRCameraParams
from algorithms.tracking.ir_camera.state import MODES, IRCameraState

__all__ = ["CameraOnlyTracker", "IRCameraParams", "IRCameraState", "IRCameraTracker", "IROnlyTracker", "MODES",
           "OpenCVCameraTracker"]
