"""The preview's IR beam axes: ranges to people, occluders and walls from 2-D geometry."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.authoring.bodies import person_track
from scenarios.authoring.ir_beams import WALL, beam_hits
from sensors.rig import IRSensorSpec, Rig
from sensors.validation import validate
from sim.indoor.config import IndoorScenario


def _scenario(people, occluders=()):
    return validate(IndoorScenario, {"scenario": {"name": "beams", "duration_s": 4.0},
                                     "room": {"x_min_m": -3.0, "x_max_m": 3.0, "y_min_m": -1.0, "y_max_m": 4.0},
                                     "person": list(people), "occluder": list(occluders)}, "test")


RIG = Rig(name="one", ir_sensor=(IRSensorSpec(name="ir", position_m=(0.0, 0.0, 0.7)),
                                 IRSensorSpec(name="left", position_m=(0.0, 0.0, 0.7), yaw_deg=90.0)))


def test_axis_meets_the_body_the_wall_or_nothing():
    walker = {"id": "w", "torso_depth_m": 0.3, "shoulder_width_m": 0.5,
              "trajectory": {"kind": "straight", "start_m": [-2.0, 2.0], "heading_deg": 0.0, "speed_mps": 1.0}}
    sc = _scenario([walker])
    t = np.arange(0.0, 4.0, 0.05)
    hits = beam_hits(sc, RIG, [person_track(p, t, with_parts=False) for p in sc.person], seed=0)
    fwd = hits.range_m[0]
    on_body = hits.what[0] == "w"
    # crossing at 1 m/s, seen side-on: the torso depth (0.3 m) hides the wall for 0.3 s around t = 2 s
    assert on_body.sum() * 0.05 == pytest.approx(0.3, abs=0.06)
    assert fwd[np.argmin(np.abs(t - 2.0))] == pytest.approx(2.0 - 0.25, abs=1e-6)  # the body's near side
    assert np.allclose(fwd[~on_body], 4.0) and set(hits.what[0][~on_body]) == {WALL}
    # the side sensor looks along -x (yaw 90 = to the left): the wall 3 m away; the walker stays 2 m ahead of it
    assert np.allclose(hits.range_m[1], 3.0)


def test_occluder_taller_than_the_sensor_blocks_and_a_low_one_does_not():
    sc = _scenario([], [{"kind": "box", "id": "tall", "position_m": [0.0, 1.5], "size_m": [0.4, 0.4, 1.0]}])
    hits = beam_hits(sc, RIG, [person_track(p, np.zeros(1)) for p in sc.person], seed=0)
    assert hits.range_m[0][0] == pytest.approx(1.3) and hits.what[0][0] == "tall"
    low = _scenario([], [{"kind": "box", "id": "low", "position_m": [0.0, 1.5], "size_m": [0.4, 0.4, 0.5]}])
    hits = beam_hits(low, RIG, [], seed=0)
    assert hits.range_m[0][0] == pytest.approx(4.0) and hits.what[0][0] == WALL
