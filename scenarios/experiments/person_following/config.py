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
IRPoint = Literal["selected", "tracker", "carried", "ray"]
FOLLOWERS: tuple[str, ...] = typing.get_args(FollowerName)

TARGET_SUCCESS = 0.9
"""Target: the fused follower succeeds (no collision, never loses the target) in at least this share of the
episodes of the unoccluded kinds."""
DEFAULT_EPISODES = 50
"""Episodes per kind by default (the issue's 50): 900 closed-loop episodes at 320 px, plus the 720 development
episodes of the settings' selection (``select_episodes``; 12 settings) before them -- 971 s in all with 2
workers on the 2-core machine in the reference run (the IR-only follower's episodes render no camera)."""


SELECT_SEED_OFFSET = 8
"""The development episodes that select the followers' IR-point modes use seed ``seed + 8`` (see
:func:`scenarios.experiments.person_following.run.select_seed`)."""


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
    ir_point: IRPoint = pydantic.Field("selected", description=(
        "how the IR-using followers keep the target's IR point: 'tracker' (the IR tracker's estimate as it "
        "is), 'carried' (carried by odometry between gated rounds), 'ray' (fused only: also the IR points on "
        "the camera box's ray), 'selected' (each follower's selected default)"))
    feed_forward_s: float | None = pydantic.Field(None, ge=0, le=60, description=(
        "time constant (s) of the followers' feed-forward of the target's radial speed, 0 = off (the plain "
        "proportional law)"), json_schema_extra={"default_text": "selected per follower, off or 1 s"})
    select_episodes: int = pydantic.Field(30, ge=0, le=10_000, description=(
        "development episodes per selection kind (seed + 8, never the reported episodes) that choose each "
        "follower's settings left to selection (--ir-point 'selected', --feed-forward-s unset); 0 uses the "
        "settings chosen by the reference run"))
    select_kinds: tuple[Kind, ...] = pydantic.Field(("pillars", "random_walk"), min_length=1, description=(
        "scenario kinds of the selection episodes"), json_schema_extra={"metavar": "KIND"})
    workers: int = pydantic.Field(2, ge=1, description="episodes run in parallel processes")

    @pydantic.model_validator(mode="after")
    def _ray_needs_camera(self):
        if self.ir_point == "ray" and "ir_only" in self.followers:
            raise ValueError("ir_point 'ray' needs the camera: run it with --followers fused (camera_only ignores it)")
        return self
