"""RGB-D frames on disk: PNG round trips, the dataset's rgbd stream, bad files."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from sensors.formats.dataset import Dataset, DatasetContents, write_dataset_files
from sensors.errors import InputError
from sensors.records import CameraIntrinsics, GroundTruth, ImageTruth, IRReading, Pose, RGBDFrame
from sensors.formats.rgbd import (
    RGBDStreamWriter,
    depth_to_mm,
    read_color_png,
    read_depth_png,
    write_color_png,
    write_depth_png,
)
from sensors.rig import IRSensorSpec, Rig

K = CameraIntrinsics.from_fov(40, 30, 1.2, 1.0)
EXTR = Pose((0.0, 0.1, 1.0), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))


def frames(n=3, seed=0, sensor="kinect"):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        depth = rng.uniform(0.5, 4.5, size=(30, 40)).astype(np.float32)
        depth[rng.random((30, 40)) < 0.1] = 0.0
        color = rng.integers(0, 256, size=(30, 40, 3), dtype=np.uint8)
        out.append(RGBDFrame(t=i / 30, sensor=sensor, color=color, depth_m=depth, intrinsics=K, extrinsics=EXTR))
    return out


def test_png_round_trip_quantises_depth_to_mm(tmp_path):
    f = frames(1)[0]
    write_color_png(tmp_path / "c.png", f.color)
    write_depth_png(tmp_path / "d.png", f.depth_m)
    np.testing.assert_array_equal(read_color_png(tmp_path / "c.png"), f.color)
    raw = cv2.imread(str(tmp_path / "d.png"), cv2.IMREAD_UNCHANGED)
    assert raw.dtype == np.uint16 and raw.shape == (30, 40)  # the benchmark convention: 16-bit mm
    d = read_depth_png(tmp_path / "d.png", (40, 30))
    assert d.dtype == np.float32
    assert ((d == 0) == (f.depth_m == 0)).all()  # invalid stays invalid
    assert float(np.abs(d - f.depth_m).max()) <= 0.0005 + 1e-6  # mm quantisation
    np.testing.assert_array_equal(raw, np.rint(f.depth_m * 1000).astype(np.uint16))


def test_depth_to_mm_edge_cases():
    mm = depth_to_mm(np.array([0.0, np.nan, np.inf, -1.0, 70.0, 1.2344, 1.2346]))
    assert mm.tolist() == [0, 0, 0, 0, 0, 1234, 1235]


def test_dataset_rgbd_stream_round_trip(tmp_path):
    fr = frames(3)
    truth = [GroundTruth(t=f.t, object_id="target", cls="person", position_m=(0.0, 3.0, 0.0), heading_rad=0.0,
                         velocity_mps=(0.0, 0.0, 0.0), size_m=(0.3, 0.5, 1.8),
                         image=ImageTruth(camera="kinect", box_xyxy=(1.5, 2.5, 10.5, 20.5))) for f in fr]
    rig = Rig(name="r", ir_sensor=(IRSensorSpec(name="ir0", position_m=(0.0, 0.0, 0.7)),))
    ir = [IRReading(t=0.05, sensor="ir0", range_m=2.0, voltage_v=1.5)]
    write_dataset_files(tmp_path, DatasetContents(rig=rig, seed=1, ir=ir, truth=truth, rgbd=fr))
    m = json.loads((tmp_path / "manifest.json").read_text())
    entry = m["streams"]["rgbd"]["kinect"]
    assert entry["count"] == 3 and entry["intrinsics"]["width"] == 40 and entry["index"] == "rgbd/kinect/index.csv"
    assert (tmp_path / "rgbd/kinect/color/000002.png").exists() and (tmp_path / "rgbd/kinect/depth/000000.png").exists()
    ds = Dataset(tmp_path)
    assert ds.rgbd_sensors() == ["kinect"] and ds.rgbd_count() == 3
    back = list(ds.rgbd_frames("kinect"))
    for a, b in zip(fr, back):
        assert b.t == a.t and b.sensor == "kinect" and b.intrinsics == K
        np.testing.assert_allclose(b.extrinsics.matrix, EXTR.matrix)
        np.testing.assert_array_equal(b.color, a.color)
        assert float(np.abs(b.depth_m - a.depth_m).max()) <= 0.0005 + 1e-6
    # as a Source: ticks merge IR, truth and frames by time
    ds.reset()
    kinds = []
    while (tick := ds.step()) is not None:
        assert len({r.t for r in tick}) == 1
        kinds += [type(r).__name__ for r in tick]
    assert kinds.count("RGBDFrame") == 3 and kinds.count("GroundTruth") == 3 and kinds.count("IRReading") == 1
    assert ds.ground_truth()[0].image == ImageTruth(camera="kinect", box_xyxy=(1.5, 2.5, 10.5, 20.5))
    assert ds.ir_readings()[0].range_m == 2.0


def test_dataset_without_rgbd_is_unchanged(tmp_path):
    rig = Rig(name="r", ir_sensor=(IRSensorSpec(name="ir0", position_m=(0.0, 0.0, 0.7)),))
    write_dataset_files(tmp_path, DatasetContents(rig=rig, seed=1))
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["streams"] == {"ir": "ir.csv", "groundtruth": "groundtruth.csv"}
    ds = Dataset(tmp_path)
    assert ds.rgbd_sensors() == []
    with pytest.raises(InputError, match="no RGB-D stream"):
        ds.rgbd_frames()


def _stream(tmp_path):
    w = RGBDStreamWriter(tmp_path, "kinect")
    for f in frames(3):
        w.write(f)
    rig = Rig(name="r", ir_sensor=(IRSensorSpec(name="ir0", position_m=(0.0, 0.0, 0.7)),))
    write_dataset_files(tmp_path, DatasetContents(rig=rig, seed=1, rgbd_streams={"kinect": w.finish()}))
    return Dataset(tmp_path)


def test_missing_frame_is_an_input_error_naming_the_file(tmp_path):
    ds = _stream(tmp_path)
    (tmp_path / "rgbd/kinect/depth/000001.png").unlink()
    it = ds.rgbd_frames()
    next(it)
    with pytest.raises(InputError, match=r"rgbd/kinect/depth/000001\.png.*not found"):
        next(it)


def test_wrong_image_size_is_an_input_error_naming_the_file(tmp_path):
    ds = _stream(tmp_path)
    write_color_png(tmp_path / "rgbd/kinect/color/000002.png", np.zeros((31, 40, 3), np.uint8))
    with pytest.raises(InputError, match=r"color/000002\.png: colour image is 40x31, expected 40x30"):
        list(ds.rgbd_frames())


def test_wrong_depth_type_is_an_input_error(tmp_path):
    ds = _stream(tmp_path)
    cv2.imwrite(str(tmp_path / "rgbd/kinect/depth/000000.png"), np.zeros((30, 40), np.uint8))
    with pytest.raises(InputError, match=r"depth/000000\.png: depth image must be 16-bit"):
        next(ds.rgbd_frames())


def test_corrupt_png_is_an_input_error(tmp_path):
    ds = _stream(tmp_path)
    (tmp_path / "rgbd/kinect/color/000000.png").write_bytes(b"not a png")
    with pytest.raises(InputError, match=r"color/000000\.png: cannot read"):
        next(ds.rgbd_frames())


def test_camera_only_rig_gets_no_ir_stream_and_readers_cope(tmp_path):
    from sensors.rig import CameraSpec

    cam = CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 1.0), width=32, height=24)
    fr = frames()
    write_dataset_files(tmp_path, DatasetContents(rig=Rig(name="r", camera=(cam,)), seed=1, rgbd=fr))
    assert not (tmp_path / "ir.csv").exists()
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert "ir" not in m["streams"] and "ir" not in m["counts"]
    ds = Dataset(tmp_path)
    assert ds.ir_readings() == []
    ds.reset()
    kinds = []
    while (tick := ds.step()) is not None:
        kinds += [type(r).__name__ for r in tick]
    assert kinds.count("RGBDFrame") == 3 and "IRReading" not in kinds
