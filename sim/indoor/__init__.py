"""The PyBullet indoor simulator: room, occluders, walking humans, IR arrays.

* :mod:`sim.indoor.config` -- the scenario file schema,
* :mod:`sim.indoor.trajectory` -- trajectories as vectorised path functions,
* :mod:`sim.indoor.humans` -- articulated walking people and their gait,
* :mod:`sim.indoor.scene` -- the PyBullet scene,
* :mod:`sim.indoor.simulation` -- :class:`IndoorSimulation` (a ``Source``) and
  :func:`run_scenario`,
* :mod:`sim.indoor.ir` -- the Sharp GP2Y0A710K0F array model.
"""
