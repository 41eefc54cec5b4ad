"""export rosbag -> import rosbag gives back the same records, for IR, RGB-D and highway datasets."""

from __future__ import annotations

import json
import math

import pytest

from tests.conftest import run_cli
from tests.scenarios.ros.conftest import assert_same_records


@pytest.mark.parametrize("kind", ["ir_dataset", "rgbd_dataset", "highway_dataset"])
def test_round_trip_keeps_every_record(kind, request, tmp_path, capsys):
    ds = request.getfixturevalue(kind)
    bag = tmp_path / "bag"
    status, out, err = run_cli(["export", "rosbag", ds, "--out", bag, "--quiet"], capsys)
    assert status == 0, err
    assert (bag / "metadata.yaml").is_file() and (bag / "bag.mcap").is_file()
    status, out, err = run_cli(["import", "rosbag", bag, "--out", tmp_path / "back", "--quiet", "--json"], capsys)
    assert status == 0, err
    assert sum(json.loads(out)["counts"].values()) > 0
    assert_same_records(ds, tmp_path / "back")


@pytest.mark.parametrize("flags,storage_file", [(["--storage", "sqlite3"], "bag.db3"), (["--compress"], "bag.mcap")])
def test_sqlite3_and_compressed_bags_round_trip_too(flags, storage_file, rgbd_dataset, tmp_path, capsys):
    bag = tmp_path / "bag"
    assert run_cli(["export", "rosbag", rgbd_dataset, "--out", bag, *flags, "--quiet"], capsys)[0] == 0
    assert (bag / storage_file).is_file()
    if flags == ["--compress"]:
        assert b"zstd" in (bag / storage_file).read_bytes()[:4096]
    assert run_cli(["import", "rosbag", bag, "--out", tmp_path / "back", "--quiet"], capsys)[0] == 0
    assert_same_records(rgbd_dataset, tmp_path / "back")


def test_exported_bag_has_standard_messages(highway_dataset, rgbd_dataset, tmp_path):
    from rosbags.highlevel import AnyReader

    from scenarios.ros.export import export_rosbag

    export_rosbag(highway_dataset, tmp_path / "hw")
    export_rosbag(rgbd_dataset, tmp_path / "rgbd")
    with AnyReader([tmp_path / "hw"]) as r:
        types = {t: i.msgtype for t, i in r.topics.items()}
        assert types["/tf_static"] == "tf2_msgs/msg/TFMessage"
        assert types["/groundtruth/markers"] == "visualization_msgs/msg/MarkerArray"
        assert types["/groundtruth/front/boxes"] == "visualization_msgs/msg/ImageMarker"
        assert types["/front/image_raw"] == "sensor_msgs/msg/Image"
        assert types["/front/camera_info"] == "sensor_msgs/msg/CameraInfo"
        tf = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages() if c.topic == "/tf_static")
        children = {t.child_frame_id: t.header.frame_id for t in tf.transforms}
        assert children == {"rig": "world", "radar": "rig", "front_optical": "rig"}
        markers = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages() if c.topic == "/groundtruth/markers"]
        assert len(markers) == 4
        cube = markers[0].markers[1]
        assert cube.type == 1 and cube.ns == "car1" and markers[0].markers[0].action == 3
        assert (cube.scale.x, cube.scale.y, cube.scale.z) == (4.5, 1.8, 1.5)
        assert cube.pose.position.z == pytest.approx(0.75)  # box centre above the ground-contact point
    with AnyReader([tmp_path / "rgbd"]) as r:
        img = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages() if c.topic == "/kinect/depth/image_raw")
        assert img.encoding == "16UC1" and (img.width, img.height) == (8, 6) and img.header.frame_id == "kinect_optical"
        # the rig rides a platform: world -> rig on /tf, one per tick, turned with the platform's heading
        static = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages() if c.topic == "/tf_static")
        assert "rig" not in {t.child_frame_id for t in static.transforms}
        moving = [r.deserialize(raw, c.msgtype).transforms[0] for c, _, raw in r.messages() if c.topic == "/tf"]
        assert len(moving) == 6 and {(t.header.frame_id, t.child_frame_id) for t in moving} == {("world", "rig")}
        q = moving[3].transform.rotation
        assert moving[3].transform.translation.y == pytest.approx(0.3)
        assert 2 * math.atan2(q.z, q.w) == pytest.approx(0.3, abs=0.01)  # yaw = heading - 90 deg (pitch 0.01)


def test_export_is_atomic_and_refuses_to_overwrite(ir_dataset, tmp_path, capsys):
    bag = tmp_path / "bag"
    bag.mkdir()
    status, _, err = run_cli(["export", "rosbag", ir_dataset, "--out", bag, "--quiet"], capsys)
    assert status == 2 and "already exists" in err
    status, _, err = run_cli(["export", "rosbag", tmp_path / "nothing", "--out", tmp_path / "b2", "--quiet"], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
