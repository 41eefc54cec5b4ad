"""Experiment ``ir-camera-fusion``: section 2.5, IR-guided camera tracking of erratic human motion (Figs. 15-17).

Renders (or reuses) every scenario of ``scenarios/ir_camera/`` (:mod:`.data`), chooses the fused tracker's
thresholds on renderings with other seeds (:func:`.run.tune`), runs the fused tracker and its baselines on
every sequence (:mod:`.run`), scores them (:mod:`.scoring`: Eq. 20's mean track error at 3 Hz and on every
frame, success, failures and restarts, frames lost while visible and tracked while hidden, recovery after
occlusions) and writes the report section and figures (:mod:`.report`, :mod:`.plots`).

JSON: ``sequences`` -- ``{NAME: {TRACKER: {mean_track_error_px, mean_track_error_every_frame_px, success,
restarts, failures, lost_while_visible, tracked_while_hidden, recovery_s, ...}}}``; ``summary`` (means over the
sequences, the share where the fused tracker beats both single-sensor trackers, the fused / camera-only ratio,
the targets); ``tuning``; ``params`` (the fused tracker's settings); ``per_frame`` (boxes, modes, errors).
"""

from scenarios.experiments.ir_camera_fusion.config import TRACKERS, Config, make_tracker
from scenarios.experiments.ir_camera_fusion.report import report, summary
from scenarios.experiments.ir_camera_fusion.run import run, run_tracker

NAME = "ir-camera-fusion"
HELP = "section 2.5: IR-guided camera tracking with failure detection and restart vs IR-only, camera-only, MIL"
ORDER = 35

__all__ = ["NAME", "HELP", "ORDER", "Config", "TRACKERS", "make_tracker", "run", "run_tracker", "report",
           "summary"]
