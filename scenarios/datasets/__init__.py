"""Scenario files -> dataset directories (``depthfusion generate``): :mod:`.loader` (indoor scenario files and their
rigs), :mod:`.generate` (the entry point, indoor IR scenes), :mod:`.rgbd` (RGB-D scenes, rendered in worker
processes), :mod:`.summary` (the shipped IR scenarios' section of the report)."""
