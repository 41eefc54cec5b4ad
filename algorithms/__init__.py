"""The dissertation's methods and their baselines, grouped by component type (as Stone Soup groups them).

* :mod:`algorithms.filters` -- the one particle-filter core, its resamplers, motion models and likelihoods;
* :mod:`algorithms.tracking` -- trackers: the core plus a motion model and a likelihood (IR array, x-z RGB-D,
  RGB baselines);
* :mod:`algorithms.detection` -- detectors: CFAR on radar profiles, IR peaks, HOG vehicles;
* :mod:`algorithms.classification` -- IR motion-direction classification;
* :mod:`algorithms.association` -- radar-vision association (size law, rank-constrained DP, ground plane,
  RCS prior, Hungarian baseline);
* :mod:`algorithms.geometry` -- camera and ground-plane geometry shared by the others;
* :mod:`algorithms.metrics` -- scoring against ground truth.

Algorithms see only :mod:`sensors` records and numpy -- never a simulator -- so a recorded log can take the
simulator's place.
"""
