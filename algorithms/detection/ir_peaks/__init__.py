"""Section 2.4: true-motion peaks of a linear IR array -- extraction, features, the SVM and how it is chosen.

* :mod:`.extraction` -- :class:`PeakExtractor`, the sliding-window peaks of
  each sensor's range stream (:class:`Peaks`);
* :mod:`.features` -- :func:`peak_features`, the four features over the
  corroborating peaks of neighbouring sensors;
* :mod:`.classifier` -- :class:`PeakClassifier`, the SVM with its operating
  point and its pickle-free model file;
* :mod:`.selection` -- :class:`PeakPipeline` (every setting of the section 2.4
  pipeline) and :func:`select_and_fit`, the grouped cross-validation that
  chooses the neighbourhood, the SVM and the threshold.
"""

from algorithms.detection.ir_peaks.classifier import PeakClassifier
from algorithms.detection.ir_peaks.extraction import Peaks, PeakExtractor, WindowValues
from algorithms.detection.ir_peaks.features import FEATURE_NAMES, FEATURE_PARAM_KEYS, REFINEMENTS, peak_features
from algorithms.detection.ir_peaks.selection import (PeakPipeline, grouped_cv_decision, rates, select_and_fit,
                                                     select_threshold)

__all__ = ["FEATURE_NAMES", "FEATURE_PARAM_KEYS", "REFINEMENTS", "PeakClassifier", "PeakExtractor", "PeakPipeline",
           "Peaks", "WindowValues", "grouped_cv_decision", "peak_features", "rates", "select_and_fit",
           "select_threshold"]
