"""``depthfusion generate`` refuses impossible numbers (issue 12): one line naming the file and the field,
exit status 2, nothing written -- never a traceback, a hang, a crash or a silently wrong dataset.

Every case runs the real CLI in-process on a small scenario mutated one way; all of them fail in validation,
before anything is simulated, so the table is fast.
"""

from __future__ import annotations

import json
import math

import pytest

from scenarios.datasets.budget import check_budget, estimate_indoor
from scenarios.datasets.loader import load_scenario
from sensors.errors import InputError
from tests.conftest import REPO, run_cli

RIG = (REPO / "scenarios" / "rigs" / "sec2_3.toml").as_posix()

IR = f"""[scenario]
name = "t"
duration_s = 0.5
seed = 0
rig = "{RIG}"

[room]
x_min_m = -3.0
x_max_m = 3.0
y_min_m = -1.0
y_max_m = 3.81

[[person]]
id = "p1"
[person.trajectory]
kind = "straight"
start_m = [0.25, 1.2]
heading_deg = 90.0
speed_mps = 0.9
"""

# the same scene with an inline rig of one colour camera and one IR sensor
CAM = IR.replace(f'rig = "{RIG}"\n', "").replace('id = "p1"', 'id = "target"') + """
[rig]
name = "cam-rig"
[rig.ir_model]
sample_rate_hz = 10.0
[[rig.ir_sensor]]
name = "ir0"
position_m = [0.0, 0.0, 0.7]
[[rig.camera]]
name = "cam"
kind = "rgb"
position_m = [0.0, 0.0, 1.0]
width = 32
height = 24
hfov_deg = 60.0
min_range_m = 0.5
max_range_m = 4.5
[rig.camera.params]
fps = 5.0
"""

STRAIGHT = 'kind = "straight"\nstart_m = [0.25, 1.2]\nheading_deg = 90.0\nspeed_mps = 0.9'
BOX = '\n[[occluder]]\nkind = "box"\nposition_m = [0.25, 1.2]\nsize_m = [0.5, 0.5, 1.0]\n'
P2 = ('\n[[person]]\nid = "p2"\n[person.trajectory]\nkind = "straight"\nstart_m = [0.3, 1.25]\n'
      'heading_deg = 90.0\nspeed_mps = 0.5\n')


def _ir_model(line: str):
    return lambda s: s.replace(f'rig = "{RIG}"\n', "") + (
        f'\n[rig]\nname = "r"\n[rig.ir_model]\n{line}\n[[rig.ir_sensor]]\nname = "ir0"\nposition_m = [0.0, 0.0, 0.7]\n')


def _rig_file(tmp_path, text: str):
    rig = tmp_path / "rig.toml"
    rig.write_text(text)
    return lambda s: s.replace(RIG, rig.as_posix())


def _sub(old: str, new: str):
    def change(s: str) -> str:
        assert old in s, old
        return s.replace(old, new)
    return change


# (name, base, mutation, field fragment, message fragment)
CASES = [
    ("adc_vref_below_output", IR, _ir_model("adc_vref_v = 0.5"), "rig.ir_model", "adc_vref_v (0.5 V) is below"),
    ("start_nan", IR, _sub("start_m = [0.25, 1.2]", "start_m = [nan, 2.0]"),
     "person[0].trajectory.start_m[0]", "finite"),
    ("x_min_minus_inf", IR, _sub("x_min_m = -3.0", "x_min_m = -inf"), "room.x_min_m", "finite"),
    ("heading_inf", IR, _sub("heading_deg = 90.0", "heading_deg = inf"), "person[0].trajectory.heading_deg", "finite"),
    ("height_nan", IR, _sub('id = "p1"', 'id = "p1"\nheight_m = nan'), "person[0].height_m", "finite"),
    ("camera_params_nan", CAM, _sub("fps = 5.0", "fps = nan"), "rig.camera[0].params.fps", "finite"),
    ("camera_params_nested_inf", CAM, _sub("fps = 5.0", "fps = 5.0\nlighting = [{t_s = inf, gain = 0.5}]"),
     "rig.camera[0].params.lighting[0].t_s", "finite"),
    ("person_inside_box", IR, lambda s: s + BOX, "person[0].trajectory.start_m", "inside occluder 'occluder0'"),
    ("person_inside_wall", IR, _sub("start_m = [0.25, 1.2]", "start_m = [2.95, 1.2]"),
     "person[0].trajectory.start_m", "inside a wall"),
    ("person_outside_room", IR, _sub("start_m = [0.25, 1.2]", "start_m = [5.0, 1.2]"),
     "person[0].trajectory.start_m", "outside the room"),
    ("people_overlap", IR, lambda s: s + P2, "person[1].trajectory.start_m", "inside each other"),
    ("person_on_a_sensor", IR, _sub("start_m = [0.25, 1.2]", "start_m = [0.3, 0.05]"),
     "person[0].trajectory.start_m", "on top of sensor 'ir_middle'"),
    ("occluder_outside_room", IR, lambda s: s + BOX.replace("[0.25, 1.2]", "[10.0, 1.2]"),
     "occluder[0].position_m", "outside the room"),
    ("occluder_through_wall", IR, lambda s: s + BOX.replace("[0.25, 1.2]", "[2.9, 1.2]"),
     "occluder[0].position_m", "outside the room"),
    ("rig_outside_room", IR, _sub("y_min_m = -1.0", "y_min_m = 0.5"), "room", "sensor 'ir_left' of rig 'sec2.3'"),
    ("room_huge", IR, _sub("x_min_m = -3.0", "x_min_m = -1e6"), "room.x_min_m", "greater than or equal to -500"),
    ("occluder_huge", IR, lambda s: s + BOX.replace("[0.25, 1.2]", "[-2.0, 3.0]").replace("[0.5, 0.5, 1.0]",
                                                                                          "[0.5, 0.5, 1e9]"),
     "occluder[0].size_m", "<= 100"),
    ("waypoint_outside_room", IR, _sub(STRAIGHT, 'kind = "waypoints"\npoints_m = [[0.25, 1.2], [9.0, 1.2]]\n'
                                                 'speeds_mps = [1.0]'),
     "person[0].trajectory.points_m[1]", "outside the room"),
    ("hfov_tiny", CAM, _sub("hfov_deg = 60.0", "hfov_deg = 1e-9"), "rig.camera[0].hfov_deg",
     "greater than or equal to 1"),
    ("hfov_almost_180", CAM, _sub("hfov_deg = 60.0", "hfov_deg = 179.99999"), "rig.camera[0].hfov_deg",
     "less than or equal to 150"),
    ("resolution_huge", CAM, _sub("width = 32\nheight = 24", "width = 100000\nheight = 100000"),
     "rig.camera[0].width", "less than or equal to 4096"),
    ("pixels_above_cap", CAM, _sub("width = 32\nheight = 24", "width = 4096\nheight = 4096"), "rig.camera[0]",
     "above the limit of"),
    ("vfov_implied_tiny", CAM, _sub("width = 32\nheight = 24", "width = 4000\nheight = 10"), "rig.camera[0]",
     "vertical field of view"),
    ("fps_huge", CAM, _sub("fps = 5.0", "fps = 1e9"), "rig.camera[0].params.fps", "fps <= 240.0 (Hz), got 1000000000.0"),
    ("fps_zero", CAM, _sub("fps = 5.0", "fps = 0.0"), "rig.camera[0].params.fps", "0.1 <= fps"),
    ("fps_text", CAM, _sub("fps = 5.0", 'fps = "fast"'), "rig.camera[0].params.fps", "expected a finite number"),
    ("sample_rate_huge", IR, _ir_model("sample_rate_hz = 1e9"), "rig.ir_model.sample_rate_hz",
     "less than or equal to 1000"),
    ("near_zero", CAM, _sub("fps = 5.0", "fps = 5.0\nnear_m = 0.0"), "rig.camera[0].params.near_m", "near_m < far_m"),
    ("camera_min_above_max", CAM, _sub("min_range_m = 0.5", "min_range_m = 5.0"), "rig.camera[0]",
     "min_range_m (5.0) must be below max_range_m (4.5)"),
    ("rgbd_range_beyond_far", CAM, lambda s: s.replace('kind = "rgb"', 'kind = "rgbd"').replace(
        "min_range_m = 0.5\nmax_range_m = 4.5", "min_range_m = 20.0\nmax_range_m = 30.0"),
     "rig.camera[0].min_range_m", "every depth pixel would be invalid"),
    ("ir_min_range_at_pole", IR, _ir_model("min_range_m = 0.2"), "rig.ir_model.min_range_m",
     "greater than or equal to 0.3"),
    ("rig_path_dev_zero", IR, _sub(RIG, "/dev/zero"), "scenario.rig", "not a regular file"),
    ("rig_path_directory", IR, _sub(RIG, REPO.as_posix()), "scenario.rig", "directory"),
    ("boolean_for_a_number", IR, _sub("duration_s = 0.5", "duration_s = true"), "scenario",
     "duration_s: expected a number, not a boolean"),
    ("boolean_in_a_vector", IR, _sub("start_m = [0.25, 1.2]", "start_m = [true, 1.2]"), "person[0].trajectory",
     "start_m: expected a number, not a boolean"),
    ("heading_huge", IR, _sub("heading_deg = 90.0", "heading_deg = 99999999999999999"),
     "person[0].trajectory.straight.heading_deg", "less than or equal to 720"),
    ("sample_rate_tiny", IR, _ir_model("sample_rate_hz = 1e-9"), "rig.ir_model.sample_rate_hz",
     "greater than or equal to 0.1"),
    ("fps_tiny", CAM, _sub("fps = 5.0", "fps = 1e-9"), "rig.camera[0].params.fps", "0.1 <= fps"),
    ("seed_negative", IR, _sub("seed = 0", "seed = -5"), "scenario.seed", "greater than or equal to 0"),
    ("random_walk_seed_negative", IR, _sub(STRAIGHT, 'kind = "random_walk"\nstart_m = [0.25, 1.2]\nseed = -1'),
     "person[0].trajectory.random_walk.seed", "greater than or equal to 0"),
    ("size_above_limit", CAM, lambda s: s.replace("duration_s = 0.5", "duration_s = 3600.0").replace(
        "width = 32\nheight = 24", "width = 1920\nheight = 1080").replace("fps = 5.0", "fps = 60.0"),
     "rig.camera[0].params.fps", "above the limit of 4 GiB"),
]


@pytest.mark.parametrize("name, base, change, field, expected", CASES, ids=[c[0] for c in CASES])
def test_generate_rejects_impossible_numbers(tmp_path, capsys, name, base, change, field, expected):
    path = tmp_path / "scenario.toml"
    path.write_text(change(base))
    out = tmp_path / "ds"
    status, stdout, err = run_cli(["generate", path, "--out", out, "--quiet"], capsys)
    assert status == 2, (name, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and str(path) in err, err
    assert f": {field}" in err and expected in err, err
    assert not out.exists()


def test_rig_file_with_nan_names_the_rig_file(tmp_path, capsys):
    rig = tmp_path / "rig.toml"
    rig.write_text('name = "r"\n[[ir_sensor]]\nname = "a"\nposition_m = [nan, 0.0, 0.7]\n')
    path = tmp_path / "scenario.toml"
    path.write_text(IR.replace(RIG, rig.as_posix()))
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds"], capsys)
    assert status == 2 and err.count("\n") == 1
    assert f"{rig}: ir_sensor[0].position_m[0]: expected a finite number, got nan" in err


def test_scenario_path_that_is_a_device_is_refused(tmp_path, capsys):
    status, _, err = run_cli(["generate", "/dev/zero", "--out", tmp_path / "ds"], capsys)
    assert status == 2 and "/dev/zero" in err and "not a regular file" in err and err.count("\n") == 1


def test_negative_seed_flag_is_a_usage_error(tmp_path, capsys):
    path = tmp_path / "scenario.toml"
    path.write_text(IR)
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds", "--seed", "-1"], capsys)
    assert status == 2 and "--seed: expected a whole number >= 0, got '-1'" in err
    assert not (tmp_path / "ds").exists()


def test_max_gib_flag_sets_the_limit(tmp_path, capsys):
    path = tmp_path / "scenario.toml"
    path.write_text(IR)
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds", "--max-gib", "1e-9"], capsys)
    assert status == 2 and "rig.ir_model.sample_rate_hz" in err and "above the limit of 1e-09 GiB" in err
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds", "--max-gib", "inf"], capsys)
    assert status == 2 and "--max-gib" in err


def test_highway_file_with_infinity_is_refused(tmp_path, capsys):
    text = (REPO / "scenarios" / "highway" / "mixed_cars_trucks.toml").read_text()
    assert "ahead_m = [8.0, 60.0]" in text
    path = tmp_path / "hw.toml"
    path.write_text(text.replace("ahead_m = [8.0, 60.0]", "ahead_m = [8.0, inf]"))
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds"], capsys)
    assert status == 2 and "traffic.ahead_m[1]: expected a finite number, got inf" in err


def test_valid_scenario_generates_strict_json(tmp_path, capsys):
    path = tmp_path / "scenario.toml"
    path.write_text(IR)
    status, _, err = run_cli(["generate", path, "--out", tmp_path / "ds", "--quiet"], capsys)
    assert status == 0, err

    def no_constant(name):
        raise AssertionError(f"manifest.json holds {name}, which is not JSON")

    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text(), parse_constant=no_constant)
    assert manifest["seed"] == 0


def _shipped_indoor():
    groups = ("ir", "ir_array", "ir_camera", "xz")
    return sorted(p for g in groups for p in (REPO / "scenarios" / g).glob("*.toml"))


@pytest.mark.parametrize("path", _shipped_indoor(), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_indoor_scenario_validates_within_budget(path):
    loaded = load_scenario(path)
    gib = check_budget(estimate_indoor(loaded.scenario, loaded.rig), str(path))
    assert 0 < gib < 1.0


def test_every_shipped_rig_and_highway_scenario_validates():
    from scenarios.datasets.budget import estimate_highway
    from sensors.rig import Rig
    from sim.highway.config import load_scenario as load_highway

    rigs = sorted((REPO / "scenarios" / "rigs").glob("*.toml"))
    highway = sorted((REPO / "scenarios" / "highway").glob("*.toml"))
    assert rigs and highway
    for p in rigs:
        assert Rig.load(p).name
    for p in highway:
        assert check_budget(estimate_highway(load_highway(p)), str(p)) < 1.0


def test_budget_estimate_is_duration_times_rate_times_frame_size():
    loaded_text = CAM.replace("duration_s = 0.5", "duration_s = 2.0")
    import tomllib

    from sensors.validation import validate
    from sim.indoor.config import IndoorScenario

    sc = validate(IndoorScenario, tomllib.loads(loaded_text), "t")
    streams = {s.field: s for s in estimate_indoor(sc, sc.rig)}
    cam = streams["rig.camera[0].params.fps"]
    assert cam.bytes == pytest.approx(10 * (32 * 24 * 3 + 1 * 1200))  # 2 s x 5 Hz frames, one annotated person
    with pytest.raises(InputError, match="above the limit"):
        check_budget(list(streams.values()), "t", max_gib=1e-6)
    assert math.isfinite(check_budget(list(streams.values()), "t"))
