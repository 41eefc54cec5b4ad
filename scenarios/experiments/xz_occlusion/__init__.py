"""§3 experiment: the x-z occlusion-handling tracker against two RGB baselines on every occlusion scenario.

Every scenario of ``scenarios/xz/`` is rendered once per seed (cached as a
dataset under ``results/datasets/xz/<name>-seed<N>/`` and reused while its
manifest still matches: same scenario text, seed and simulator source), and
every tracker runs on the same frames:

* ``xz`` -- :class:`algorithms.tracking.xz.XZTracker` (RGB-D, §3),
* ``xy_color_pf`` -- :class:`algorithms.tracking.rgb.ColorHistogramPF` (RGB),
* ``opencv_mil`` -- :class:`algorithms.tracking.rgb.OpenCVTracker` ("MIL", RGB).

Every tracker runs at each of ``tracker_seeds`` (five by default) on the same frames; then on ``heldout``
procedurally generated scenarios (:mod:`scenarios.authoring.generate_xz`, split ``heldout``, never used for
tuning; :mod:`.heldout`), whose success distribution over scenarios is reported. ``--select``
(:mod:`.select`) re-derives every tracker's key parameters on the generated ``tune`` split instead.

Each tracker starts on the target's ground-truth box in the first frame where
the target is fully in view (the only truth a tracker sees) and is scored on the frames after it
(:mod:`algorithms.metrics.tracking`: OTB success at IoU 0.5 with the Princeton
rule for fully occluded frames, precision at 20 px, x-z RMSE in m, identity
switches to an occluder).

The package: :mod:`.config` (options, tracker names and construction),
:mod:`.data` (scenarios, cached datasets), :mod:`.scoring` (one run, its
metrics), :mod:`.track` (``depthfusion track`` on a dataset or a Princeton sequence), :mod:`.run`,
:mod:`.heldout`, :mod:`.select`, :mod:`.report` and :mod:`.plots`.
"""

from __future__ import annotations

from scenarios.experiments.xz_occlusion.config import NAME, TRACKERS, Config, make_tracker
from scenarios.experiments.xz_occlusion.data import dataset_for
from scenarios.experiments.xz_occlusion.report import report, summary
from scenarios.experiments.xz_occlusion.run import run
from scenarios.experiments.xz_occlusion.track import track_ptb, track_rgbd_dataset

HELP = ("§3 x-z occlusion tracker vs x-y colour PF and OpenCV MIL on the Figs. 19-25 scenarios and generated "
        "held-out ones")
ORDER = 50
HELDOUT_OFF = {"heldout": 0}
"""``reproduce --no-heldout``: the shipped scenarios only."""

__all__ = ["NAME", "HELP", "ORDER", "HELDOUT_OFF", "Config", "run", "report", "summary", "TRACKERS", "make_tracker",
           "dataset_for", "track_ptb", "track_rgbd_dataset"]
