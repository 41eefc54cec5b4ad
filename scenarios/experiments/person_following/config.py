"""Options of the person-following experiment, the scenario kinds it runs and its targets."""

from __future__ import annotations

import typing
from typing import Literal

import pydantic

from scenarios.experiments.base import ExperimentConfig

NAME = "person-following"

Kind = Literal["random_walk", "zigzag", "stop_and_go", "sudden_turn", "crossing", "pillars"]
KINDS: tuple[str, ...] = typing.get_args(Kind)
"""The scenario files of ``scenarios/envs/person_following/`` (one per kind)."""
OCCLUSION_KINDS = ("crossing", "pillars")
"""The kinds where something comes between the robot and the target; the others are unoccluded."""
FollowerName = Literal["fused", "ir_only", "camera_only"]
FOLLOWERS: tuple[str, ...] = typing.get_args(FollowerName)

TARGET_SUCCESS = 0.9
"""Target: the fused follower succeeds (no collision, never loses the target) in at least this share of the
episodes of the unoccluded kinds."""
DEFAULT_EPISODES = 10
"""Episodes per kind by default: with the ray-cast camera a closed-loop episode at 320 px costs about 1.5 s of
rendering and tracking on one core (36 episodes took 27 s with 2 workers on the shared 2-core machine), so
``reproduce`` runs 10 per kind (180 episodes, about 2-3 min) -- enough that 40 successes in 40 unoccluded
episodes would put the Wilson interval's lower end above the 90 % target. The issue's 50 per kind is
``--episodes 50``, 900 episodes, about 13 min at the 153 s that 180 took in the reference run."""


def episode_seed(seed: int, index: int) -> int:
    """The ``reset`` seed of episode ``index`` of a run seeded ``seed`` (the same for every follower)."""
    return int(seed) * 100_003 + int(index)


class Config(ExperimentConfig):
    """Options of ``depthfusion experiment person-following``."""

    episodes: int = pydantic.Field(DEFAULT_EPISODES, ge=1, le=10_000, description=(
        "seeded episodes per scenario kind (each follower drives the same seeds)"))
    kinds: tuple[Kind, ...] = pydantic.Field(KINDS, min_length=1, description="scenario kinds to run",
                                             json_schema_extra={"metavar": "KIND"})
    followers: tuple[FollowerName, ...] = pydantic.Field(FOLLOWERS, min_length=1, description="followers to run",
                                                         json_schema_extra={"metavar": "FOLLOWER"})
    image_width: int = pydantic.Field(320, ge=64, le=640, description=(
        "width (px) of the camera images the followers track on (4:3; 640 = the C920's full size)"))
    max_steps: int | None = pydantic.Field(None, ge=1, description=(
        "cut every episode after this many 0.1 s steps"),
        json_schema_extra={"default_text": "the scenario's time limit"})
    workers: int = pydantic.Field(2, ge=1, description="episodes run in parallel processes")
