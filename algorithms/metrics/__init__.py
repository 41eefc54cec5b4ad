"""Scoring against ground truth: :mod:`.tracking` (overlap, success curves, precision, RMSE, occluder
switches -- OTB/PTB conventions)."""
