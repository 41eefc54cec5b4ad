"""ROS bags in and out: ``depthfusion import rosbag`` and ``depthfusion export rosbag``.

* :mod:`scenarios.ros.importer` -- a ROS 1 bag, or a ROS 2 bag (sqlite3 or MCAP), into a dataset, through a
  topic mapping (:mod:`scenarios.ros.mapping`);
* :mod:`scenarios.ros.export` -- a dataset into a ROS 2 bag (MCAP storage) with standard messages;
* :mod:`scenarios.ros.topics` -- the topics, frames and the std_msgs layouts where ROS has no standard
  message (IR voltage, radar profiles and detections, camera detections, ground-truth rows);
* :mod:`scenarios.ros.convert` -- message <-> array conversions; :mod:`scenarios.ros.streams` -- the
  per-stream state of an import.

Bags are read and written with ``rosbags`` (pure Python, no ROS install).
"""
