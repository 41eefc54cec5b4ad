"""sim.indoor.layout: the start layout of a scene must be physically possible."""

from __future__ import annotations

import pytest

from sensors.errors import InputError
from sim.indoor.config import IndoorScenario
from sim.indoor.layout import check_layout


def _scene(occluders=(), people=((0.0, 2.0),)):
    return IndoorScenario.model_validate(dict(
        scenario=dict(name="t"),
        room=dict(x_min_m=-2.0, x_max_m=2.0, y_min_m=-1.0, y_max_m=5.0),
        occluder=list(occluders),
        person=[dict(id=f"p{i}", torso_depth_m=0.25, trajectory=dict(kind="stationary", position_m=xy))
                for i, xy in enumerate(people)]))


def test_touching_is_allowed():
    # a person whose body (radius 0.125 m) touches a box side and another person, a shelf flush with a wall
    check_layout(_scene([dict(kind="box", position_m=(0.0, 2.375), size_m=(0.5, 0.5, 1.0)),
                         dict(kind="box", position_m=(1.75, 0.0), size_m=(0.5, 1.0, 2.0))],
                        people=[(0.0, 2.0), (0.25, 2.0), (1.875 - 0.5, -0.5)]), "t")


def test_turned_box_and_pillar_footprints():
    # 45 deg turned square of side 0.5: its corner reaches 0.354 m from the centre along x
    turned = dict(kind="box", position_m=(0.45, 2.0), size_m=(0.5, 0.5, 1.0), yaw_deg=45.0)
    with pytest.raises(InputError, match="inside occluder 'occluder0'"):
        check_layout(_scene([turned]), "t")
    check_layout(_scene([{**turned, "yaw_deg": 0.0}]), "t")  # unturned, its side is 0.2 m away: clear
    with pytest.raises(InputError, match="person\\[0\\].trajectory.position_m: .*inside occluder 'col'"):
        check_layout(_scene([dict(kind="pillar", id="col", position_m=(0.3, 2.0), radius_m=0.2)]), "t")


def test_pillar_through_a_wall():
    with pytest.raises(InputError, match="occluder\\[0\\].position_m: occluder 'col'"):
        check_layout(_scene([dict(kind="pillar", id="col", position_m=(1.9, 2.0), radius_m=0.2)]), "t")


def test_nobody_stands_on_the_rig():
    from sensors.rig import Rig

    rig = Rig.model_validate(dict(pose_m=(0.5, 0.0, 0.0), ir_sensor=[dict(name="ir0", position_m=(0.0, 0.1, 0.7))]))
    check_layout(_scene(), "t", rig)
    with pytest.raises(InputError, match="on top of sensor 'ir0' at \\(0.500, 0.100\\) m"):
        check_layout(_scene(people=[(0.55, 0.15)]), "t", rig)
    moving = _scene(people=[(0.0, 0.2)]).model_copy(update={"platform": None})
    from sim.indoor.config import Platform

    moving = moving.model_copy(update={"platform": Platform(points_m=[(0.0, 0.0), (0.0, 1.0)], speeds_mps=[0.5])})
    with pytest.raises(InputError, match="on top of the robot platform"):
        check_layout(moving, "t", rig)
