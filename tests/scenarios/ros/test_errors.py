"""Bad input to import/export rosbag: one line naming the topic or file, exit 2, nothing half-written."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import run_cli
from tests.scenarios.ros.test_independent import write_bag


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("bad") / "robot")


def _fails(capsys, tmp_path, *argv, expect: str):
    out = tmp_path / "ds"
    status, _, err = run_cli(["import", "rosbag", *argv, "--out", out, "--quiet"], capsys)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and expect in lines[0], err
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".ds")]
    return lines[0]


def test_unknown_topic(bag, tmp_path, capsys):
    line = _fails(capsys, tmp_path, bag, "--ir", "ir_front=/ir/back", expect="topic /ir/back")
    assert "not in the bag" in line and "/ir/front" in line


def test_wrong_message_type_for_the_sensor(bag, tmp_path, capsys):
    line = _fails(capsys, tmp_path, bag, "--ir", "ir_front=/camera/image_raw", expect="topic /camera/image_raw")
    assert "sensor_msgs/msg/Image" in line and "sensor_msgs/msg/Range" in line
    _fails(capsys, tmp_path, bag, "--camera", "camera=/camera/camera_info", expect="topic /camera/camera_info")


def test_unsupported_encoding_stops_midway_and_leaves_nothing(tmp_path, capsys):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    with Writer(tmp_path / "yuv", version=9) as w:
        c = w.add_connection("/cam", "sensor_msgs/msg/Image", typestore=ts)
        for k, enc in enumerate(["rgb8", "yuv422"]):
            hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=k, nanosec=0), frame_id="cam")
            msg = T["sensor_msgs/msg/Image"](header=hdr, height=2, width=2, encoding=enc, is_bigendian=0, step=6,
                                             data=np.zeros(12, np.uint8))
            w.write(c, k * 10**9, ts.serialize_cdr(msg, "sensor_msgs/msg/Image"))
    (tmp_path / "rig.toml").write_text('[[camera]]\nname = "cam"\nposition_m = [0.0, 0.0, 1.0]\nwidth = 2\nheight = 2\n')
    line = _fails(capsys, tmp_path, tmp_path / "yuv", "--rig", tmp_path / "rig.toml", "--camera", "cam=/cam",
                  expect="topic /cam")
    assert "'yuv422' is not supported" in line


def test_truncated_and_not_a_bag(bag, tmp_path, capsys):
    data = (bag / "robot.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    _fails(capsys, tmp_path, cut, "--ir", "ir_front=/ir/front", expect=f"{cut}: not a readable ROS bag")
    junk = tmp_path / "junk.mcap"
    junk.write_text("hello")
    _fails(capsys, tmp_path, junk, "--ir", "ir_front=/ir/front", expect=f"{junk}: not a readable ROS bag")
    (tmp_path / "empty").mkdir()
    _fails(capsys, tmp_path, tmp_path / "empty", "--ir", "a=/b", expect="not a readable ROS bag")
    _fails(capsys, tmp_path, tmp_path / "missing", "--ir", "a=/b", expect="file not found")


def test_mapping_errors(bag, tmp_path, capsys):
    _fails(capsys, tmp_path, bag, expect="no topic mapping")
    _fails(capsys, tmp_path, bag, "--ir", "ir_front", expect="--ir: expected SENSOR=TOPIC")
    (tmp_path / "map.toml").write_text('[[ir]]\nsensor = "a"\ntopic = "/ir/front"\n[[ir]]\nsensor = "a"\ntopic = "/ir/left"\n')
    _fails(capsys, tmp_path, bag, "--mapping", tmp_path / "map.toml", expect="mapped twice")
    (tmp_path / "map.toml").write_text('[[ir]]\nsensor = "a"\ntopik = "/ir/front"\n')
    _fails(capsys, tmp_path, bag, "--mapping", tmp_path / "map.toml", expect="map.toml: ir[0].topic: required key is missing")
    (tmp_path / "rig.toml").write_text('[[camera]]\nname = "ir_front"\nposition_m = [0.0, 0.0, 1.0]\n')
    _fails(capsys, tmp_path, bag, "--rig", tmp_path / "rig.toml", "--ir", "ir_front=/ir/front",
           expect="the rig describes it as rgb")


def test_sensor_without_a_pose_anywhere(bag, tmp_path, capsys):
    line = _fails(capsys, tmp_path, bag, "--rig-frame", "odom", "--ir", "ir_front=/ir/front",
                  expect="ir_front")
    assert "no transform from its frame 'ir_front_link' to the rig frame 'odom'" in line
