"""Highway traffic from highway-env: classes, dimensions, determinism, scenario validation."""

from __future__ import annotations

import numpy as np
import pytest

from sensors.errors import InputError
from sim.highway.config import load_scenario, scenario_from_dict
from sim.highway.traffic import HighwayTraffic
from sim.highway.vehicles import CLASS_SPECS, VEHICLE_TYPES


def _scenario(**traffic):
    base = {"density_per_km_lane": 60.0, "class_mix": {"car": 1, "van": 1, "truck": 1, "bus": 1}}
    base.update(traffic)
    return scenario_from_dict({"scenario": {"name": "t"}, "road": {"lanes": 4}, "traffic": base})


def test_requested_classes_with_their_dimensions():
    tr = HighwayTraffic(_scenario(class_mix={"car": 1, "truck": 1}))
    tr.reset(seed=3)
    truths = tr.step()
    classes = {g.cls for g in truths}
    assert classes == {"car", "truck"}
    for g in truths:
        spec = CLASS_SPECS[g.cls]
        assert g.size_m == (spec.length_m, spec.width_m, spec.height_m)
    # highway-env's own geometry uses the class sizes (set before creation, not patched)
    for v in tr.road.vehicles:
        poly = v.polygon()
        length = np.linalg.norm(poly[2] - poly[1])
        assert length == pytest.approx(type(v).LENGTH)
    assert VEHICLE_TYPES["truck"].LENGTH > VEHICLE_TYPES["car"].LENGTH
    assert CLASS_SPECS["truck"].height_m == pytest.approx(3.5)


def test_all_four_classes_appear_in_a_mixed_scene():
    tr = HighwayTraffic(_scenario())
    tr.reset(seed=1)
    assert {g.cls for g in tr.step()} == {"car", "van", "truck", "bus"}


def test_deterministic_by_seed():
    a, b = HighwayTraffic(_scenario()), HighwayTraffic(_scenario())
    a.reset(seed=7)
    b.reset(seed=7)
    for _ in range(3):
        ta, tb = a.step(), b.step()
        assert [(g.object_id, g.cls, g.position_m) for g in ta] == [(g.object_id, g.cls, g.position_m) for g in tb]
    c2 = HighwayTraffic(_scenario())
    c2.reset(seed=8)
    a2 = HighwayTraffic(_scenario())
    a2.reset(seed=7)
    assert [g.position_m for g in c2.step()] != [g.position_m for g in a2.step()]


def test_frames_advance_time_and_end():
    sc = _scenario(frames=2, frame_interval_s=0.4, warmup_steps=0)
    tr = HighwayTraffic(sc)
    tr.reset(seed=0)
    t0 = tr.step()[0].t
    t1 = tr.step()[0].t
    assert t1 - t0 == pytest.approx(0.4, abs=1e-9)
    assert tr.step() is None


def test_rig_frame_positions():
    """Vehicles ahead have rig y > 0; lane 0 (highway-env's leftmost) lies to the rig's left."""
    tr = HighwayTraffic(_scenario(staged="car_behind_truck"))
    tr.reset(seed=2)
    truths = tr.step()
    truck = next(g for g in truths if g.staged == "occluder")
    hidden = next(g for g in truths if g.staged == "hidden")
    assert abs(truck.position_rig_m[0]) < 0.5 and abs(hidden.position_rig_m[0]) < 0.5
    assert hidden.position_rig_m[1] > truck.position_rig_m[1] > 0
    ego_lane = tr.ego.lane_index[2]
    for g in truths:
        if g.lane >= 0 and g.lane != ego_lane:
            assert np.sign(g.position_rig_m[0]) == np.sign(g.lane - ego_lane)


@pytest.mark.parametrize("section,key,value,field", [
    ("traffic", "density_per_km_lane", -5.0, "traffic.density_per_km_lane"),
    ("traffic", "class_mix", {"tank": 1.0}, "traffic.class_mix"),
    ("road", "lanes", 0, "road.lanes"),
])
def test_bad_scene_parameters(tmp_path, section, key, value, field):
    path = tmp_path / "bad.toml"
    val = "{ tank = 1.0 }" if isinstance(value, dict) else repr(value)
    path.write_text(f'[scenario]\nname = "bad"\n[{section}]\n{key} = {val}\n', encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert str(path) in msg and field in msg
    assert "\n" not in msg


def test_unknown_class_message_lists_the_known_ones():
    with pytest.raises(InputError, match="unknown vehicle class 'tank'.*bus.*car.*truck.*van"):
        scenario_from_dict({"scenario": {"name": "x"}, "traffic": {"class_mix": {"tank": 1}}}, "f.toml")


def test_shipped_highway_scenarios_load(repo):
    paths = sorted((repo / "scenarios" / "highway").glob("*.toml"))
    assert {p.stem for p in paths} == {"same_size_cars", "mixed_cars_trucks", "occluded_vehicle", "radar_miss"}
    for p in paths:
        assert load_scenario(p).scenario.name == p.stem


def test_scene_type_is_not_a_setting():
    with pytest.raises(InputError, match="scene_type is not a setting"):
        scenario_from_dict({"scenario": {"name": "x", "scene_type": "radar_miss"}}, "f.toml")
