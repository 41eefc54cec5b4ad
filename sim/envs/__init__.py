"""Gymnasium environments on depthfusion's simulators; importing this package registers them.

* ``depthfusion/PersonFollowing-v0`` (:class:`sim.envs.person_following.PersonFollowingEnv`): drive a
  differential-drive robot with the section 2.5 rig after a person in the PyBullet indoor scene;
* ``depthfusion/HighwayRadar-v0`` (:mod:`sim.envs.highway_radar`): highway-env's highway task observed
  through the 76.5 GHz radar and the forward camera; importing that module adds the observation type
  ``"RadarCamera"`` to highway-env's factory, for its other scenes too;
* :mod:`sim.envs.recording` -- :class:`~sim.envs.recording.RecordDataset`, a wrapper that saves episodes as
  depthfusion datasets.

Importing this package imports neither PyBullet nor highway-env; ``gymnasium.make`` loads the one it needs.

``gymnasium.make("depthfusion/PersonFollowing-v0", scenario="file.toml", image=True)`` works after
``import sim.envs`` and, without it, through the ``gymnasium.envs`` entry point of the package.
"""

from __future__ import annotations

PERSON_FOLLOWING_ID = "depthfusion/PersonFollowing-v0"
HIGHWAY_RADAR_ID = "depthfusion/HighwayRadar-v0"


def register_envs() -> None:
    """Register both environments with Gymnasium (idempotent; the ``gymnasium.envs`` entry point)."""
    from gymnasium.envs.registration import register, registry

    if PERSON_FOLLOWING_ID not in registry:
        register(id=PERSON_FOLLOWING_ID, entry_point="sim.envs.person_following:PersonFollowingEnv",
                 disable_env_checker=False)
    if HIGHWAY_RADAR_ID not in registry:
        register(id=HIGHWAY_RADAR_ID, entry_point="sim.envs.highway_radar:make_highway_radar")


register_envs()
