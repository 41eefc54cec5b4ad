"""``depthfusion experiment radar-vision``: radar-vision association on highway traffic (section 4).

Pipeline per scene: highway-env traffic frame -> forward-camera boxes and visible fractions -> a vision
detector (ground-truth boxes with noise, or HOG + linear SVM on the rendered image) -> 76.5 GHz range profile
of every vehicle in the radar beam and CFAR (:mod:`sim.highway.scenes`, :mod:`algorithms.detection.cfar`) ->
association of radar ranges to detections (:mod:`algorithms.association`) by three methods
(``METHODS``) -> score:

* ``rank_constrained`` -- the dissertation's Eq. 29 as written: size-law depth ``v = sqrt(const / box
  area)``, squared cost, exactly ``min(n, m)`` pairs under the box-bottom rank order, solved exactly (DP).
  The headline method.
* ``hungarian`` -- the unconstrained baseline on the same costs.
* ``rank_constrained_ground_plane`` -- **our extension, not the dissertation's method**: the same exact
  order-preserving DP, but each detection's depth comes from where its box bottom meets the flat road; its
  cue, rank order, cost, gate and amplitude cue are **selected** together from ``GP_GRID`` on calibration
  scenes of their own random stream, never on the reported scenes (the HOG run selects its own on the HOG
  detector's validation frames). The simulated radar's RCS is class-mean and constant (Swerling 0) by
  default, which makes the amplitude cue unrealistically clean, so the run repeats the truth-detector scenes
  with Swerling-1 returns, from single scans and with return powers integrated over several scans.

Held-out randomised scenes (:mod:`.heldout`): ``--heldout-scenes`` highway scenarios drawn by
:mod:`scenarios.authoring.generate_highway` (lanes, density, vehicle mix, staged pair, silent vehicle, camera
height and pitch) in ``--heldout-seeds`` scene seeds; the extension and the baselines' gates are re-selected on
a disjoint tuning split of generated scenarios and the methods scored on the held-out split, with 95 % Wilson
and cluster-bootstrap intervals and the per-seed spread (JSON ``heldout``). ``--select-only`` re-derives the
selected parameters alone (``config.REFERENCE_COMMAND`` -- the committed command behind ``GP_REFERENCE``).
The held-out split is one of the run's parallel blocks, so it is not a ``heldout_stage`` block: ``reproduce``
counts it in its core stage.

The size constant of Eq. 28 is calibrated once per run, as in Figs. 27-28. Scene types
(``scenarios/highway/*.toml``): ``same_size_cars``; ``mixed_cars_trucks`` (a truck or bus staged 4-15 m
behind a car in the next lane); ``occluded_vehicle`` (a car hidden behind a truck in the ego lane: radar
yes, camera no); ``radar_miss`` (one camera-visible vehicle gives no return).

The package, by module: :mod:`.config` (options, methods, the extension's grid, the dissertation's figures),
:mod:`.harness` (the scenes and their returns), :mod:`.scoring` and :mod:`.tally` (one scene's score, the
metrics), :mod:`.selection` (size-law calibration, RCS prior, the extension's selection), :mod:`.hog_training`
and :mod:`.hog_runs` (the HOG detector and its run), :mod:`.runs` (the runs and :func:`run`),
:mod:`.report`, :mod:`.discussion`, :mod:`.labels`, :mod:`.plots` (the report section and figures),
:mod:`.dataset` (the same association and scoring on a dataset, for ``depthfusion associate``).

JSON (fractions in [0, 1], ``None`` where there was nothing to count): ``scenes``, ``detected_vehicles``;
``accuracy``, ``false_return_rejection``, ``position_error_m`` (median, m), ``staged_accuracy``,
``false_alarm_assigned`` -- each ``{method: value}``; ``accuracy_interval`` (``{method: {"wilson",
"cluster_bootstrap", "clusters"}}``, 95 %, clusters = traffic episodes), ``accuracy_difference_vs_eq29``,
``staged_accuracy_wilson``, ``false_return_rejection_wilson``; ``by_scene_type`` (the same per scene type);
``rank_constrained_errors`` (Eq. 29's errors by cause, ``ERROR_KINDS``); ``extension_diagnostics``;
``calibration``; ``detector``; ``cfar``; ``seconds``; ``extension`` (its parameters, how they were selected,
every candidate's calibration accuracy, its learned ``rcs_prior``); ``fluctuation_check`` and
``fluctuation_check_integrated`` (the Swerling-1 repeats); ``radar_scans``; ``heldout``; ``hog``.
"""

from scenarios.experiments.radar_vision.config import (
    EXT_ERROR_KINDS,
    EXTENSION,
    GP_FIXED,
    GP_GRID,
    GP_KEYS,
    METHODS,
    SCENE_TYPES,
    Config,
)
from scenarios.experiments.radar_vision.report import report, summary
from scenarios.experiments.radar_vision.runs import run

NAME = "radar-vision"
HELP = ("section 4: associate radar ranges with camera detections on highway traffic (rank-constrained Eq. 29 vs "
        "Hungarian, plus our ground-plane extension)")
ORDER = 40
HELDOUT_OFF = {"heldout_scenes": 0}
"""``reproduce --no-heldout``: no held-out randomised scenes."""

__all__ = ["Config", "EXTENSION", "EXT_ERROR_KINDS", "GP_FIXED", "GP_GRID", "GP_KEYS", "HELDOUT_OFF", "HELP", "METHODS",
           "NAME", "ORDER", "SCENE_TYPES", "report", "run", "summary"]
