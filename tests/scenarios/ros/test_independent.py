"""Bags written with rosbags' own writers and standard message types (not our exporter) import as expected."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from sensors import Dataset
from sensors.rig import CameraSpec
from tests.conftest import run_cli

T0 = 1_700_000_000  # s: a real recording's stamps are Unix times
W, H = 16, 12


def _hdr(T, ns, frame):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                    frame_id=frame)


def _tf(T, parent, child, xyz, quat_xyzw, ns):
    x, y, z, w = quat_xyzw
    return T["geometry_msgs/msg/TransformStamped"](
        header=_hdr(T, ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
                                                   rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)))


OPTICAL_Q = (-0.5, 0.5, -0.5, 0.5)  # camera_link (x forward) -> camera_optical (z forward, x right, y down)
YAW70_Q = (0.0, 0.0, math.sin(math.radians(35)), math.cos(math.radians(35)))
K = (20.0, 0.0, 7.5, 0.0, 21.0, 5.5, 0.0, 0.0, 1.0)


def _image(T, ns, frame, enc, arr, pad=0):
    h, w = arr.shape[:2]
    rows = arr.reshape(h, -1).view(np.uint8)
    data = np.concatenate([rows, np.zeros((h, pad), np.uint8)], axis=1).reshape(-1)
    return T["sensor_msgs/msg/Image"](header=_hdr(T, ns, frame), height=h, width=w, encoding=enc, is_bigendian=0,
                                      step=rows.shape[1] + pad, data=data)


def _info(T, ns, frame):
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return T["sensor_msgs/msg/CameraInfo"](header=_hdr(T, ns, frame), height=H, width=W, distortion_model="plumb_bob",
                                           d=np.zeros(5), k=np.array(K), r=np.eye(3).ravel(), p=np.zeros(12),
                                           binning_x=0, binning_y=0, roi=roi)


def _range(T, ns, frame, r):
    return T["sensor_msgs/msg/Range"](header=_hdr(T, ns, frame), radiation_type=1, field_of_view=0.06,
                                      min_range=1.0, max_range=5.5, range=r)


FRAMES = [np.random.default_rng(k).integers(0, 256, (H, W, 3), dtype=np.uint8) for k in range(4)]
DEPTHS = [np.random.default_rng(10 + k).uniform(0.5, 4.0, (H, W)).astype(np.float32) for k in range(4)]
RANGES = [1.5, 2.25, float("inf"), 3.125, 2.0]


def write_bag(path, storage="mcap"):
    """A robot's recording: two Range sensors, a bgr8 camera (padded rows), an RGB-D pair (PNG colour, 32FC1 depth
    2 ms after it) and the mounts on /tf_static (REP 103 base_link)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    msgs = []
    s0 = T0 * 10**9
    tfs = [_tf(T, "base_link", "ir_front_link", (0.2, 0.0, 0.7), (0, 0, 0, 1), s0),
           _tf(T, "base_link", "ir_left_link", (0.1, 0.15, 0.7), YAW70_Q, s0),
           _tf(T, "base_link", "camera_link", (-0.5, 0.0, 1.15), (0, 0, 0, 1), s0),
           _tf(T, "camera_link", "camera_optical", (0.0, 0.0, 0.0), OPTICAL_Q, s0),
           _tf(T, "base_link", "kinect_optical", (0.0, 0.0, 1.0), OPTICAL_Q, s0)]
    msgs.append(("/tf_static", T["tf2_msgs/msg/TFMessage"](transforms=tfs), s0))
    for k, r in enumerate(RANGES):
        ns = s0 + 50_000_000 + k * 100_000_000
        msgs.append(("/ir/front", _range(T, ns, "ir_front_link", r), ns + 1000))
        msgs.append(("/ir/left", _range(T, ns + 7, "ir_left_link", 4.0 - k * 0.5), ns + 2000))
    for k, (rgb, d) in enumerate(zip(FRAMES, DEPTHS)):
        ns = s0 + 100_000_000 + k * 33_333_333
        msgs.append(("/camera/image_raw", _image(T, ns, "camera_optical", "bgr8", np.ascontiguousarray(rgb[:, :, ::-1]), pad=4), ns))
        msgs.append(("/camera/camera_info", _info(T, ns, "camera_optical"), ns))
        ok, png = cv2.imencode(".png", rgb[:, :, ::-1])
        d = d.copy()
        d[0, 0] = np.nan
        msgs.append(("/kinect/color/compressed", T["sensor_msgs/msg/CompressedImage"](
            header=_hdr(T, ns, "kinect_optical"), format="rgb8; png compressed bgr8", data=png.reshape(-1)), ns))
        msgs.append(("/kinect/depth", _image(T, ns + 2_000_000, "kinect_optical", "32FC1", d), ns + 2_000_000))
        msgs.append(("/kinect/camera_info", _info(T, ns, "kinect_optical"), ns))
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {}
        for topic, msg, ns in sorted(msgs, key=lambda m: m[2]):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msg.__msgtype__, typestore=ts)
            w.write(conns[topic], ns, ts.serialize_cdr(msg, msg.__msgtype__))
    return path


MAPPING = """
rig_frame = "base_link"

[[ir]]
sensor = "ir_front"
topic = "/ir/front"

[[ir]]
sensor = "ir_left"
topic = "/ir/left"

[[camera]]
sensor = "camera"
topic = "/camera/image_raw"
info_topic = "/camera/camera_info"

[[rgbd]]
sensor = "kinect"
color_topic = "/kinect/color/compressed"
depth_topic = "/kinect/depth"
info_topic = "/kinect/camera_info"
"""

RIG = """
name = "robot"
[[ir_sensor]]
name = "ir_front"
position_m = [0.0, 0.2, 0.7]
"""


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    import io
    from contextlib import redirect_stdout

    from scenarios.cli import main

    d = tmp_path_factory.mktemp("indep")
    (d / "map.toml").write_text(MAPPING)
    (d / "rig.toml").write_text(RIG)
    with redirect_stdout(io.StringIO()):
        assert main(["import", "rosbag", str(write_bag(d / "robot")), "--rig", str(d / "rig.toml"), "--mapping",
                     str(d / "map.toml"), "--out", str(d / "ds"), "--quiet"]) == 0
    return Dataset(d / "ds")


def test_ranges_keep_their_stamps_and_float32_values(imported):
    front = [r for r in imported.ir_readings() if r.sensor == "ir_front"]
    # the +inf reading (REP 117: no return) is left out; t counts from the bag's first whole second
    assert [r.range_m for r in front] == [1.5, 2.25, 3.125, 2.0]
    assert [r.t for r in front] == pytest.approx([0.05, 0.15, 0.35, 0.45], abs=1e-9)
    assert all(math.isnan(r.voltage_v) for r in front)
    left = [r for r in imported.ir_readings() if r.sensor == "ir_left"]
    assert left[0].t == pytest.approx(0.05 + 7e-9, abs=1e-12) and len(left) == 5
    assert [r.range_m for r in left] == [4.0, 3.5, 3.0, 2.5, 2.0]


def test_sensors_the_rig_leaves_out_come_from_tf(imported):
    rig = imported.rig
    assert rig.ir("ir_front").position_m == (0.0, 0.2, 0.7)   # the rig file's pose wins
    left = rig.ir("ir_left")
    # REP 103 (x forward, y left) -> depthfusion rig (x right, y forward); the beam turned 70 deg to the left
    assert left.position_m == pytest.approx((-0.15, 0.1, 0.7)) and left.yaw_deg == pytest.approx(70.0)
    cam = next(c for c in rig.camera if c.name == "camera")
    assert cam.kind == "rgb" and cam.position_m == pytest.approx((0.0, -0.5, 1.15))
    assert cam.yaw_deg == pytest.approx(0.0, abs=1e-9) and cam.pitch_deg == pytest.approx(0.0, abs=1e-9)
    assert (cam.width, cam.height) == (W, H) and cam.hfov_deg == pytest.approx(math.degrees(2 * math.atan(8 / 20)))
    frame = next(imported.camera_frames("camera"))
    expected = CameraSpec(name="x", position_m=(0.0, -0.5, 1.15)).extrinsics
    assert np.allclose(frame.extrinsics.matrix, expected.matrix, atol=1e-12)


def test_images_decode_to_rgb_and_depth_to_mm(imported):
    cams = list(imported.camera_frames("camera"))
    assert len(cams) == 4 and all(np.array_equal(f.image, rgb) for f, rgb in zip(cams, FRAMES))
    assert cams[1].t == pytest.approx(0.1 + 0.033333333, abs=1e-9)
    k = cams[0].intrinsics
    assert (k.fx, k.fy, k.cx, k.cy) == (20.0, 21.0, 7.5, 5.5)
    rgbd = list(imported.rgbd_frames("kinect"))
    assert len(rgbd) == 4  # colour and depth 2 ms apart are paired (tolerance 10 ms)
    for f, rgb, d in zip(rgbd, FRAMES, DEPTHS):
        assert np.array_equal(f.color, rgb)
        assert f.depth_m[0, 0] == 0.0  # NaN -> invalid
        mm = np.rint(d.astype(np.float64) * 1000)
        assert np.array_equal(np.rint(f.depth_m[1:] * 1000), mm[1:])
    assert rgbd[0].t == cams[0].t  # the colour image's stamp


def test_sqlite3_bags_and_flag_mappings(tmp_path, capsys):
    bag = write_bag(tmp_path / "robot", storage="sqlite3")
    status, out, err = run_cli(["import", "rosbag", bag, "--ir", "ir_front=/ir/front", "--out", tmp_path / "ds",
                                "--quiet", "--json"], capsys)
    assert status == 0, err
    ds = Dataset(tmp_path / "ds")
    assert len(ds.ir_readings()) == 4 and ds.rig.ir("ir_front").yaw_deg == pytest.approx(0.0)
    assert ds.rig.ir("ir_front").position_m == pytest.approx((0.0, 0.2, 0.7))  # from tf: not in any rig file


def test_ros1_bag(tmp_path, capsys):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    with Writer(tmp_path / "old.bag") as w:
        c = w.add_connection("/range", "sensor_msgs/msg/Range", typestore=ts)
        for k in range(3):
            ns = (T0 + k) * 10**9
            msg = T["sensor_msgs/msg/Range"](header=T["std_msgs/msg/Header"](
                seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=T0 + k, nanosec=0), frame_id="ir"),
                radiation_type=1, field_of_view=0.06, min_range=1.0, max_range=5.5, range=1.0 + k)
            w.write(c, ns, ts.serialize_ros1(msg, "sensor_msgs/msg/Range"))
    (tmp_path / "rig.toml").write_text('[[ir_sensor]]\nname = "ir"\nposition_m = [0.0, 0.0, 0.7]\n')
    status, _, err = run_cli(["import", "rosbag", tmp_path / "old.bag", "--rig", tmp_path / "rig.toml",
                              "--ir", "ir=/range", "--out", tmp_path / "ds", "--quiet"], capsys)
    assert status == 0, err
    assert [(r.t, r.range_m) for r in Dataset(tmp_path / "ds").ir_readings()] == [(0.0, 1.0), (1.0, 2.0), (2.0, 3.0)]


def test_list_topics(tmp_path, capsys):
    bag = write_bag(tmp_path / "robot")
    status, out, err = run_cli(["import", "rosbag", bag, "--list-topics"], capsys)
    assert status == 0, err
    assert "/ir/front" in out and "sensor_msgs/msg/Range" in out
    status, out, err = run_cli(["import", "rosbag", bag, "--ir", "a=/ir/front"], capsys)
    assert status == 2 and "--out" in err
