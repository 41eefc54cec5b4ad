"""Section 2.5 datasets: the contract's files, byte-identical for any worker count, the moving rig, bad input,
and the shipped scenarios of scenarios/ir_camera."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scenarios import shipped
from scenarios.datasets.ir_camera import generate_ir_camera_dataset, target_coverage, target_frames
from scenarios.datasets.loader import load_scenario
from sensors import InputError
from sensors.formats.dataset import Dataset
from sensors.records import CameraFrame
from sim.indoor.platform import RigMotion
from tests.conftest import run_cli

SCENARIO = """
[scenario]
name = "tiny"
duration_s = 0.3
seed = 5
rig = "RIG"

[room]
x_min_m = -2.0
x_max_m = 2.0
y_min_m = -1.5
y_max_m = 9.0

[platform]
points_m = [[0.0, 0.0], [0.0, 3.0]]
speeds_mps = [0.8]

[[occluder]]
id = "crate"
position_m = [1.2, 4.0]

[[person]]
id = "target"
[person.trajectory]
kind = "straight"
start_m = [0.2, 3.0]
heading_deg = 90.0
speed_mps = 0.5

[[person]]
id = "other"
shirt_color = [0.2, 0.6, 0.3]
[person.trajectory]
kind = "stationary"
position_m = [-0.8, 5.0]
"""


def write(tmp_path, repo, text=SCENARIO, name="scn.toml"):
    path = tmp_path / name
    path.write_text(text.replace("RIG", (repo / "scenarios/rigs/sec2_5.toml").as_posix()))
    return path


def files(d):
    out = {}
    for f in sorted(d.rglob("*")):
        if f.is_file():
            data = f.read_bytes()
            if f.name == "manifest.json":
                m = json.loads(data)
                m.pop("created_utc")
                data = json.dumps(m, sort_keys=True).encode()
            out[str(f.relative_to(d))] = data
    return out


def test_generate_writes_the_contract_identically_for_any_worker_count(tmp_path, repo, capsys):
    scn = write(tmp_path, repo)
    status, out, err = run_cli(["generate", scn, "--out", tmp_path / "w2", "--workers", 2, "--quiet"], capsys)
    assert status == 0 and "warning" not in err
    generate_ir_camera_dataset(scn, tmp_path / "w1", progress=False, workers=1)
    run_cli(["generate", scn, "--out", tmp_path / "again", "--workers", 2, "--quiet"], capsys)
    a = files(tmp_path / "w2")
    assert a == files(tmp_path / "w1") == files(tmp_path / "again")
    assert "camera/c920/index.csv" in a and "camera/c920/color/000008.png" in a and "ir.csv" in a
    assert not any("detections" in k for k in a)

    ds = Dataset(tmp_path / "w2")
    rig = ds.rig
    assert [c.kind for c in rig.camera] == ["rgb"] and len(rig.ir_sensor) == 5
    entry = ds.manifest["streams"]["camera"]["c920"]
    assert (entry["width"], entry["height"], entry["count"], entry["fps"]) == (640, 480, 9, 30.0)
    frames = list(ds.camera_frames("c920"))
    assert all(isinstance(f, CameraFrame) and f.image.shape == (480, 640, 3) and f.image.dtype == np.uint8
               for f in frames)
    assert frames[0].intrinsics == rig.camera[0].intrinsics and frames[0].extrinsics == rig.camera[0].extrinsics
    assert [f.t for f in frames] == pytest.approx([k / 30 for k in range(9)])
    # IR: 10 Hz from every sensor of the rig, up to the last frame
    ir = ds.ir_readings()
    assert {r.sensor for r in ir} == set(rig.ir_names) and len(ir) == 5 * 3

    truth = ds.ground_truth()
    motion = RigMotion(rig, load_scenario(scn).scenario.platform, 5)
    for k, f in enumerate(frames):
        at = {g.object_id: g for g in truth if abs(g.t - f.t) < 1e-9}
        assert set(at) == {"target", "other", "platform"}
        assert all(g.frame == k for g in at.values())
        tgt = at["target"]
        assert tgt.target is True and at["other"].target is False and tgt.cls == "person"
        img = tgt.image
        assert img.camera == "c920" and img.box_xyxy and img.visible_box_xyxy and img.occlusion == "none"
        assert img.visible_fraction == pytest.approx(1.0)
        robot = at["platform"]
        assert robot.cls == "robot" and robot.position_m[:2] == pytest.approx((0.0, 0.8 * f.t), abs=1e-9)
        # position_rig_m is in the rig frame of that moment (the moving platform's, jitter and all)
        pose = motion.rig_pose(f.t)
        assert tgt.position_rig_m == pytest.approx(tuple(pose.inverse().apply(tgt.position_m)), abs=1e-9)
        assert tgt.position_rig_m[1] == pytest.approx(3.0 + 0.5 * f.t - 0.8 * f.t, abs=0.02)


def test_the_ir_and_the_camera_share_the_platform_pose_and_its_jitter(tmp_path, repo):
    from sim.indoor.simulation import run_scenario

    scn = write(tmp_path, repo)
    generate_ir_camera_dataset(scn, tmp_path / "ds", progress=False, frames=[0, 3, 6])
    cam = {round(g.t, 6): g for g in Dataset(tmp_path / "ds").ground_truth() if g.object_id == "platform"}
    ls = load_scenario(scn)
    _, truth = run_scenario(ls.scenario, ls.rig, 5)
    ir = {round(g.t, 6): g for g in truth if g.object_id == "platform"}
    assert set(cam) == set(ir) == {0.0, 0.1, 0.2}
    for t in cam:
        a, b = cam[t], ir[t]
        assert a.position_m == b.position_m and a.heading_rad == b.heading_rad and a.extra == b.extra
    assert cam[0.2].extra["pitch_rad"] != 0.0                 # driving: it shakes


def test_a_camera_only_rig_generates_without_ir(tmp_path, repo, capsys):
    text = SCENARIO.replace('rig = "RIG"\n', "").replace("[room]", '''[rig]
name = "camera-only"
[[rig.camera]]
name = "c920"
kind = "rgb"
position_m = [0.0, -0.5, 1.15]
width = 160
height = 120

[room]''')
    scn = write(tmp_path, repo, text)
    status, _, err = run_cli(["generate", scn, "--out", tmp_path / "ds", "--quiet"], capsys)
    assert status == 0, err
    ds = Dataset(tmp_path / "ds")
    assert ds.ir_readings() == [] and len(list(ds.camera_frames())) == 9
    assert {g.object_id for g in ds.ground_truth()} == {"target", "other", "platform"}


@pytest.mark.parametrize("change, field, expected", [
    (lambda s: s.replace("[[0.0, 0.0], [0.0, 3.0]]", "[[0.0, 0.0], [0.0, 9.5]]"), "platform.points_m", "through a wall"),
    (lambda s: s.replace("[[0.0, 0.0], [0.0, 3.0]]", "[[0.0, 0.0], [3.0, 0.0]]"), "platform.points_m", "through a wall"),
    (lambda s: s.replace("[[0.0, 0.0], [0.0, 3.0]]", "[[0.0, 0.0], [1.2, 4.0]]"), "platform.points_m", "occluder 'crate'"),
    (lambda s: s.replace("[[0.0, 0.0], [0.0, 3.0]]", "[[0.0, 0.0]]"), "platform.points_m", "at least 2"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [0.0]"), "platform.speeds_mps[0]", "greater than 0"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [12.0]"), "platform.speeds_mps[0]", "less than or equal to 3"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [0.8, 0.5]"), "platform", "1 or 1 values"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [0.8]\npauses_s = [-1.0, 0.0]"), "platform.pauses_s[0]", "greater than or equal to 0"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [0.8]\npauses_s = [1.0]"), "platform", "pauses_s needs 2"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [nan]"), "platform.speeds_mps[0]", "finite"),
    (lambda s: s.replace("[[0.0, 0.0], [0.0, 3.0]]", "[[0.0, 0.0], [nan, 3.0]]"), "platform.points_m[1][0]", "finite"),
    (lambda s: s.replace("start_m = [0.2, 3.0]", "start_m = [0.2, inf]"), "person[0].trajectory.start_m[1]", "finite"),
    (lambda s: s.replace("x_max_m = 2.0", "x_max_m = nan"), "room.x_max_m", "finite"),
    (lambda s: s.replace("speeds_mps = [0.8]", "speeds_mps = [0.8]\n[platform.jitter]\nband_hz = [9.0, 2.0]"), "platform.jitter.band_hz", "band_hz"),
    (lambda s: s.replace('id = "other"', 'id = "platform"'), None, "reserved"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, repo, capsys, change, field, expected):
    scn = write(tmp_path, repo, change(SCENARIO))
    with pytest.raises(InputError) as err:
        load_scenario(scn)
    msg = str(err.value)
    assert str(scn) in msg and expected in msg and "\n" not in msg
    if field:
        assert f": {field}" in msg
    status, _, errtext = run_cli(["generate", scn, "--out", tmp_path / "ds", "--quiet"], capsys)
    assert status == 2 and expected in errtext and errtext.strip().count("\n") == 0 and "Traceback" not in errtext
    assert not (tmp_path / "ds").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["scn.toml"]


def test_nan_in_a_rig_file_is_named(tmp_path, repo):
    rig = (repo / "scenarios/rigs/sec2_5.toml").read_text().replace("yaw_deg = 70.0", "yaw_deg = nan")
    (tmp_path / "rig.toml").write_text(rig)
    scn = tmp_path / "scn.toml"
    scn.write_text(SCENARIO.replace("RIG", "rig.toml"))
    with pytest.raises(InputError, match=r"rig\.toml: ir_sensor\[0\]\.yaw_deg: expected a finite number"):
        load_scenario(scn)


SHIPPED = shipped("ir_camera")


def test_the_shipped_set_mirrors_the_dissertation(repo):
    assert len(SHIPPED) >= 15
    loaded = [load_scenario(p) for p in SHIPPED]
    names = [p.stem for p in SHIPPED]
    assert sum(n.startswith("hallway") for n in names) >= 5 and sum(n.startswith("lab") for n in names) >= 5
    assert sum(ls.scenario.platform is not None for ls in loaded) >= 3
    kinds = {q.trajectory.kind for ls in loaded for q in ls.scenario.person if q.id == "target"}
    assert {"sudden_turn", "zigzag", "random_walk", "stop_and_go"} <= kinds
    text = " ".join(ls.text for ls in loaded)
    for fig in ("16(a)", "16(b)", "16(c)", "16(d)", "16(e)", "16(f)"):
        assert f"Fig. {fig}" in text
    assert any(c.params.get("lighting") for ls in loaded for c in ls.rig.camera)
    for ls in loaded:
        assert ls.text.startswith(f"# {ls.path.stem} -- ") and 8.0 <= ls.scenario.scenario.duration_s <= 15.0
        assert [c.kind for c in ls.rig.camera] == ["rgb"] and len(ls.rig.ir_sensor) == 5
    assert "scenarios/ir_camera/" in (repo / "README.md").read_text()


STANDING = """
[scenario]
name = "standing"
duration_s = 0.2
seed = 3
rig = "RIG"

[room]
x_min_m = -3.0
x_max_m = 3.0
y_min_m = -1.5
y_max_m = 9.0

[[person]]
id = "target"
shoulder_width_m = 0.45
[person.trajectory]
kind = "stationary"
position_m = [X, Y]
"""


FRONT = {"ir_left", "ir_center", "ir_right"}


@pytest.mark.parametrize("xy, beams", [
    ((0.0, 3.0), FRONT),
    ((0.3, 3.0), {"ir_right"}),                      # 0.12 m off the right beam, 0.3 m off the centre one
    ((-0.42, 3.0), set()),                           # 0.24 m off the left beam, far from the side beam
    ((0.0, 1.1), set()),                             # its near surface 0.875 m away: under the 1 m minimum
    ((0.0, 5.6), FRONT),                             # its near surface 5.375 m away: in range ...
    ((0.0, 5.8), set()),                             # ... 5.575 m: beyond the 5.5 m maximum
    ((-1.4, 0.5), {"ir_left70"}),                    # beside the robot, on a side beam: out of the camera's view
    ((1.4, 0.5), {"ir_right70"}),
])
def test_target_frames_cross_the_beams_of_the_rig(tmp_path, repo, xy, beams):
    scn = write(tmp_path, repo, STANDING.replace("X", str(xy[0])).replace("Y", str(xy[1])))
    names = [s.name for s in load_scenario(scn).rig.ir_sensor]
    f = target_frames(scn)
    assert f.beams.shape == (len(f.times), 5) and len(f.times) == 6
    assert all({n for n, b in zip(names, row) if b} == beams for row in f.beams)
    assert f.in_beam.all() == bool(beams) and f.in_view.all() == (abs(xy[0]) < 1.0)


def test_target_frames_follow_the_moving_rig(tmp_path, repo):
    """Driving at 0.8 m/s (with its jitter) towards a person 2.5 m ahead: the centre beam sees it until its
    near surface (0.225 m before its axis) is 1 m away."""
    text = SCENARIO.replace("duration_s = 0.3", "duration_s = 2.0").replace(
        'kind = "straight"\nstart_m = [0.2, 3.0]\nheading_deg = 90.0\nspeed_mps = 0.5',
        'kind = "stationary"\nposition_m = [0.0, 2.5]')
    scn = write(tmp_path, repo, text)
    f = target_frames(scn)
    near = 2.5 - 0.8 * f.times - 0.225
    centre = f.beams[:, 2]
    assert centre[near > 1.02].all() and not centre[near < 0.98].any()
    assert not f.beams[:, [0, 4]].any() and f.in_view.all()
    c = target_coverage(scn)
    assert c.in_beam == int(f.in_beam.sum()) and c.beam_fraction == pytest.approx(f.in_beam.mean())


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_the_target_is_in_view_and_in_an_ir_beam_most_of_the_time(path):
    c = target_coverage(path)
    assert c.frames >= 240 and c.view_fraction >= 0.95 and c.beam_fraction >= 0.60, c


def test_the_overtaking_robot_sees_the_walker_it_passes_with_a_side_beam():
    path = next(p for p in SHIPPED if p.stem == "hallway_platform_overtakes")
    f = target_frames(path, "slow_walker")
    side = f.beams[:, [0, 4]].any(axis=1)
    assert 0.5 <= side.sum() / 30.0 <= 2.0 and not (side & f.in_view).any()
