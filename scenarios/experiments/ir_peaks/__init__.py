"""Experiment ``ir-peaks``: the section 2.4 SVM telling true-motion peaks from noise peaks (Table 4, Fig. 10).

Simulated walks across the 10-sensor rig ``scenarios/rigs/sec2_4.toml``
(:func:`sim.indoor.walks.simulate_walk_set`; PyBullet unless ``source`` says
otherwise): one person per walk on a straight line with slight deviations at
1-3 ft/s, 1.3-3.5 m in front of the array, either direction, varied body size;
every other walk has a back wall inside the sensor's range (4.2-5.3 m, where
Eq. 1 noise is ~10-15 cm) and the others an empty background beyond range;
the simulator's noise (voltage noise, ADC, single spurious readings, mixed
edge returns) plus bursts of consistent wrong readings
(:func:`sim.indoor.walks.inject_bursts`).

Pipeline (:mod:`.scoring`): the peaks of
:class:`algorithms.detection.ir_peaks.PeakExtractor` -> labels from the ground
truth (a peak is a true-motion peak if the body entered/left that sensor's
beam within 0.5 s) -> the four features -> the SVM trained on the peaks of the
first half of the walks, tested on the other half. Everything that is chosen
-- the features' neighbourhood, the SVM's hyper-parameters and the operating
point -- is chosen by cross-validation grouped by walk on the training half
only (:func:`algorithms.detection.ir_peaks.select_and_fit`, bounded by
``max_cv_fpr``); the test half is used once, for the reported figures.
:mod:`.report` writes the Fig. 10 plot and the section.

JSON: ``tpr``, ``fpr``, ``confusion`` (``[[TN, FP], [FN, TP]]`` on the test
half), ``n_peaks`` (all walks), ``selection`` (the CV table and the choice),
``fig10`` (the plotted walk), and details.
"""

from __future__ import annotations

from scenarios.experiments.ir_peaks.config import Config
from scenarios.experiments.ir_peaks.report import report, summary
from scenarios.experiments.ir_peaks.scoring import evaluate

NAME = "ir-peaks"
HELP = "section 2.4: SVM classification of true-motion vs noise peaks on simulated 10-sensor array walks"
ORDER = 20

__all__ = ["NAME", "HELP", "ORDER", "Config", "run", "report", "summary"]


def run(config: Config, progress: bool = True) -> dict:
    """Simulate the walks, choose and fit the classifier on the first half, score the second (see above)."""
    return evaluate(config, progress)
