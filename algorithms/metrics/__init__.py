"""Scoring against ground truth: :mod:`.tracking` (overlap, success curves, precision, RMSE, occluder
switches -- OTB/PTB conventions), :mod:`.boxes` (box IoU matrices) and :mod:`.association` (who owns which
radar return, which detection is which vehicle -- the one definition the radar-vision experiment and
``depthfusion associate`` both score with)."""
