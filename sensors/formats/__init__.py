"""File formats: readers and writers that validate what they read.

* :mod:`.dataset` -- the dataset directory (``manifest.json`` + streams) and :class:`Dataset`, which replays one
  as a :class:`sensors.Source`;
* :mod:`.groundtruth` -- ``groundtruth.csv``; :mod:`.irlog` -- IR logs (``ir.csv``);
* :mod:`.rgbd` -- RGB-D streams (8-bit colour PNG, 16-bit depth PNG in mm); :mod:`.camera` -- colour streams with
  detections; :mod:`.radar` -- radar scans (profiles ``.npy``, CFAR returns CSV);
* :mod:`.ptb` -- the Princeton RGB-D Tracking Benchmark layout.
"""
