"""The PyBullet indoor scene: room, occluders, walking people, a robot platform, the IR array and the cameras.

* :mod:`sim.indoor.config` -- the scenario file schema,
* :mod:`sim.indoor.trajectory` -- trajectories as vectorised path functions,
* :mod:`sim.indoor.humans` -- articulated walking people and their gait,
* :mod:`sim.indoor.scene` -- the PyBullet scene,
* :mod:`sim.indoor.simulation` -- :class:`IndoorSimulation` (a ``Source``) and
  :func:`run_scenario`,
* :mod:`sim.indoor.ir` -- the Sharp GP2Y0A710K0F array raycast in the scene,
* :mod:`sim.indoor.platform` -- the rig's pose over time: static, or on a robot driving waypoints
  with vibration (:mod:`sim.physics.platform_jitter`),
* :mod:`sim.indoor.camera_base` -- what the rendered cameras share: pinhole rendering, lighting,
  image ground truth,
* :mod:`sim.indoor.kinect` -- the Kinect v2-like RGB-D camera,
* :mod:`sim.indoor.color_camera` -- the Logitech C920-like colour camera (section 2.5),
* :mod:`sim.indoor.frames` -- frame times, per-frame seeds, the worker-process renderer cache,
* :mod:`sim.indoor.rgbd` -- rendering the section 3 RGB-D scenarios frame by frame,
* :mod:`sim.indoor.rgb` -- rendering the section 2.5 colour-camera scenarios frame by frame,
* :mod:`sim.indoor.walks` -- the section 2.4 array walks and their ground-truth labels.
* :mod:`sim.indoor.geometric` -- the same walks in an engine-free 2-D ray caster (no PyBullet).
"""
