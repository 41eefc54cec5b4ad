"""Experiment ``person-following``: closed-loop following in ``PersonFollowing-v0`` (section 2.5's motivation).

The dissertation's section 2.5 rig is meant for "a person following robot, to maintain a safe following
distance". Here the robot is driven by a follower (:mod:`.policy`: a section 2.5 tracker -- fused IR +
camera, IR-only or camera-only -- feeding a proportional controller, with or without a feed-forward of the
target's radial speed) in ``PersonFollowing-v0`` over seeded episodes of each scenario kind of
``scenarios/envs/person_following/`` (:mod:`.run`): success (no collision, the target never lost for
``lost_after_s``), mean following-distance error and time out of view, the fused follower beside the
single-sensor ones (:mod:`.report`).

JSON: ``runs`` (one row per episode and follower), ``selection`` (the development episodes' scores of every
candidate setting and each follower's choice), ``ir_points`` and ``feed_forward`` (the settings run),
``summary.table`` (kind -> follower -> success, collisions, lost, mean_distance_error_m, out_of_view_s),
``summary.targets``.
"""

from scenarios.experiments.person_following.config import Config
from scenarios.experiments.person_following.report import report, summary
from scenarios.experiments.person_following.run import run, run_episode

NAME = "person-following"
HELP = "closed-loop person following in PersonFollowing-v0: fused IR+camera follower vs IR-only and camera-only"
ORDER = 37
HELDOUT_OFF = "all"
"""The whole experiment is an evaluation over generated episodes: ``reproduce --no-heldout`` skips it."""

__all__ = ["NAME", "HELP", "ORDER", "HELDOUT_OFF", "Config", "run", "run_episode", "report", "summary"]
