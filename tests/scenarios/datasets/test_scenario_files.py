"""Scenario files: the shipped ones validate; every kind of bad file gets one clear line and exit 2."""

import pytest

from tests.conftest import run_cli
from scenarios import shipped as shipped_scenarios
from scenarios.datasets.loader import load_scenario
from sensors import InputError

LABELS = {"away", "towards", "left_to_right", "right_to_left", "diagonal_left_to_right",
          "diagonal_right_to_left", "stationary"}

GOOD = """
[scenario]
name = "t"
duration_s = 2.0
rig = "RIG"

[[person]]
id = "p1"
[person.trajectory]
kind = "straight"
start_m = [0.0, 2.0]
heading_deg = 0.0
speed_mps = 1.0
"""


def test_one_shipped_scenario_per_motion_class():
    labels = [load_scenario(p).scenario.scenario.label for p in shipped_scenarios("ir")]
    assert sorted(labels) == sorted(LABELS)
    arrays = shipped_scenarios("ir_array")
    assert len(arrays) >= 2
    assert all(len(load_scenario(p).rig.ir_sensor) == 10 for p in arrays)


def _write(tmp_path, repo, text):
    p = tmp_path / "scn.toml"
    p.write_text(text.replace("RIG", str(repo / "scenarios/rigs/sec2_3.toml")))
    return p


def test_good_file_loads(tmp_path, repo):
    loaded = load_scenario(_write(tmp_path, repo, GOOD))
    assert loaded.scenario.person[0].trajectory.speed_mps == 1.0
    assert loaded.rig.name == "sec2.3"


@pytest.mark.parametrize(
    "change, field, expected",
    [
        (lambda s: s.replace("speed_mps = 1.0", "speed_mps = -1.0"), "person[0].trajectory.straight.speed_mps", "greater than or equal to 0"),
        (lambda s: s.replace("speed_mps = 1.0", 'speed_mps = "fast"'), "speed_mps", "number"),
        (lambda s: s.replace('id = "p1"', 'id = "p1"\nwings = 2'), "person[0].wings", "unknown key"),
        (lambda s: s.replace('kind = "straight"', 'kind = "teleport"'), "person[0].trajectory", "teleport"),
        (lambda s: s.replace("duration_s = 2.0", "duration_s = 0"), "scenario.duration_s", "greater than 0"),
        (lambda s: s.replace('name = "t"\n', ""), "scenario.name", "required key is missing"),
        (lambda s: s + "[room]\nx_min_m = 3.0\nx_max_m = 1.0\n", "room", "x_min_m (3.0) must be below x_max_m (1.0)"),
        (lambda s: s + '[rig.ir_model]\nmin_range_m = 6.0\n', "rig.ir_model", "must be below"),
        (lambda s: s.replace('rig = "RIG"', 'rig = "nowhere.toml"'), "scenario.rig", "not found"),
        (lambda s: s.replace("[[person]]", "[[person]"), None, "not valid TOML"),
        (lambda s: s.replace('id = "p1"', 'id = "p1"\nshirt_color = [2, 0, 0]'), "person[0].shirt_color", "[0, 1]"),
    ],
)
def test_bad_scenario_files(tmp_path, repo, capsys, change, field, expected):
    path = _write(tmp_path, repo, change(GOOD))
    with pytest.raises(InputError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert str(path) in msg and expected in msg and "\n" not in msg
    if field:
        assert field in msg
    # and from the command line: one line on stderr, exit status 2, nothing written
    status, out, errtext = run_cli(["generate", path, "--out", tmp_path / "ds"], capsys)
    assert status == 2
    assert errtext.strip().count("\n") == 0 and expected in errtext and "Traceback" not in errtext
    assert not (tmp_path / "ds").exists()


def test_missing_scenario_file(tmp_path, capsys):
    status, _, err = run_cli(["generate", tmp_path / "nope.toml", "--out", tmp_path / "ds"], capsys)
    assert status == 2 and "nope.toml: file not found" in err
