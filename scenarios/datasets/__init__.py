"""Scenario files -> dataset directories (``depthfusion generate``): :mod:`.loader` (indoor scenario files and their
rigs), :mod:`.generate` (the entry point, indoor IR scenes), :mod:`.rgbd` (RGB-D scenes, rendered in worker
processes), :mod:`.ir_camera` (section 2.5 colour-camera scenes on a robot, likewise), :mod:`.summary` (the
shipped IR scenarios' section of the report)."""
