"""The PyBullet indoor scene: room, occluders, walking people, the IR array and the RGB-D camera.

* :mod:`sim.indoor.config` -- the scenario file schema,
* :mod:`sim.indoor.trajectory` -- trajectories as vectorised path functions,
* :mod:`sim.indoor.humans` -- articulated walking people and their gait,
* :mod:`sim.indoor.scene` -- the PyBullet scene,
* :mod:`sim.indoor.simulation` -- :class:`IndoorSimulation` (a ``Source``) and
  :func:`run_scenario`,
* :mod:`sim.indoor.ir` -- the Sharp GP2Y0A710K0F array raycast in the scene,
* :mod:`sim.indoor.kinect` -- the Kinect v2-like RGB-D camera,
* :mod:`sim.indoor.rgbd` -- rendering the section 3 RGB-D scenarios frame by frame,
* :mod:`sim.indoor.walks` -- the section 2.4 array walks and their ground-truth labels.
* :mod:`sim.indoor.geometric` -- the same walks in an engine-free 2-D ray caster (no PyBullet).
"""
