"""The README's path: a bag of Range + Image + CameraInfo topics -> `import rosbag` -> `ir classify` and `track`."""

from __future__ import annotations

import json

import numpy as np

from scenarios import DATA_DIR
from sensors import Dataset
from tests.conftest import run_cli
from tests.scenarios.ros.test_independent import T0, _hdr, _image, _range, _tf

W, H = 80, 60


def _frame(k: int) -> np.ndarray:
    """A textured wall with a dark 'person' block moving right 1 px per frame."""
    img = np.full((H, W, 3), 180, np.uint8)
    img[::4] = 150
    x = 20 + k
    img[15:50, x:x + 12] = (40, 30, 90)
    return img


def _bag(path, readings):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from scenarios.ros.convert import camera_info_msg
    from sensors.records import CameraIntrinsics

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    s0 = T0 * 10**9
    k = CameraIntrinsics(W, H, 70.0, 70.0, (W - 1) / 2, (H - 1) / 2)
    msgs = [("/tf_static", T["tf2_msgs/msg/TFMessage"](transforms=[
        _tf(T, "base_link", "camera_optical", (-0.5, 0.0, 1.15), (-0.5, 0.5, -0.5, 0.5), s0)]), s0)]
    for r in readings:
        ns = s0 + int(round(r.t * 1e9))
        msgs.append((f"/{r.sensor}/range", _range(T, ns, r.sensor, r.range_m), ns))
    for i in range(20):
        ns = s0 + int(round((4.0 + i / 10) * 1e9))
        msgs.append(("/camera/image_raw", _image(T, ns, "camera_optical", "rgb8", _frame(i)), ns))
        msgs.append(("/camera/camera_info", camera_info_msg(T, k, ns, "camera_optical"), ns))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, msg, ns in sorted(msgs, key=lambda m: m[2]):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msg.__msgtype__, typestore=ts)
            w.write(conns[topic], ns, ts.serialize_cdr(msg, msg.__msgtype__))
    return path


def test_bag_to_ir_classify_and_track(ir_dataset, tmp_path, capsys):
    rig = DATA_DIR / "rigs" / "sec2_3.toml"
    names = Dataset(ir_dataset).rig.ir_names
    bag = _bag(tmp_path / "robot", Dataset(ir_dataset).ir_readings())
    (tmp_path / "map.toml").write_text("".join(f'[[ir]]\nsensor = "{n}"\ntopic = "/{n}/range"\n\n' for n in names)
                                       + '[[camera]]\nsensor = "c920"\ntopic = "/camera/image_raw"\n'
                                         'info_topic = "/camera/camera_info"\n')
    ds = tmp_path / "ds"
    status, out, err = run_cli(["import", "rosbag", bag, "--rig", rig, "--mapping", tmp_path / "map.toml",
                                "--out", ds, "--quiet"], capsys)
    assert status == 0, err
    assert "sensors placed from tf: c920" in out
    status, out, err = run_cli(["ir", "classify", ds / "ir.csv", "--rig", rig, "--events", "--json"], capsys)
    assert status == 0, err
    events = json.loads(out)["events"]
    assert events and max(e["range_m"] for e in events) > 0
    status, out, err = run_cli(["track", ds, "--init-box", "19.5,14.5,31.5,49.5", "--init-point", "0.0,2.5",
                                "--max-frames", "8", "--json"], capsys)
    assert status == 0, err
    res = json.loads(out)
    assert res["camera"] == "c920" and res["frames"] == len(res["boxes"]) == 7  # the frames after the first


def test_the_readme_mapping_is_valid(tmp_path):
    from scenarios.ros.mapping import load_mapping
    from tests.conftest import REPO

    text = (REPO / "README.md").read_text()
    section = text.split("## Bringing your own ROS recordings", 1)[1]
    block = section.split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "map.toml").write_text(block)
    m = load_mapping(tmp_path / "map.toml")
    assert [e.sensor for e in m.ir] == ["ir_left", "ir_middle", "ir_right"]
    assert m.camera[0].info_topic and m.rgbd[0].depth_topic and m.radar[0].frame_id == "radar_link"
