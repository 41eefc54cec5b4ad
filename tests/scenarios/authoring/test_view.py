"""``depthfusion view`` on small synthetic datasets of each kind: what the frames show."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from scenarios.authoring import view as V
from sensors.formats.dataset import DatasetContents, write_dataset_files
from sensors.records import (CameraFrame, CameraIntrinsics, Detection, GroundTruth, ImageTruth, IRReading, Pose,
                             RadarDetection, RadarScan, RadarTruth, RGBDFrame)
from sensors.rig import CameraSpec, IRSensorSpec, RadarSpec, Rig
from tests.conftest import run_cli

K = CameraIntrinsics.from_fov(64, 48, 1.2, 1.0)
OPT = Pose((0.0, 0.0, 1.0), ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)))
BOX = (20.0, 10.0, 40.0, 40.0)


def _truth(t, k, cam, **kw):
    return GroundTruth(t=t, object_id="target", cls="person", position_m=(0.0, 2.0, 0.0), heading_rad=0.0,
                       velocity_mps=(0.0, 0.0, 0.0), size_m=(0.3, 0.5, 1.7), frame=k,
                       image=ImageTruth(camera=cam, box_xyxy=BOX, visible_box_xyxy=(20.0, 10.0, 30.0, 40.0),
                                        visible_fraction=0.5), **kw)


@pytest.fixture
def rgbd_dataset(tmp_path):
    cam = CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 1.0), width=64, height=48, hfov_deg=68.8)
    rig = Rig(name="r", camera=(cam,), ir_sensor=(IRSensorSpec(name="ir0", position_m=(0.0, 0.0, 0.7)),))
    frames, truth, ir = [], [], []
    for k in range(6):
        t = k / 10
        depth = np.full((48, 64), 2.0, np.float32)
        depth[:, :8] = 0.0
        frames.append(RGBDFrame(t, "kinect", np.full((48, 64, 3), 90, np.uint8), depth, K, OPT))
        truth.append(_truth(t, k, "kinect"))
        ir.append(IRReading(t=t, sensor="ir0", voltage_v=1.5, range_m=2.0 + 0.1 * k))
    (tmp_path / "d").mkdir()
    write_dataset_files(tmp_path / "d", DatasetContents(rig=rig, seed=0, rgbd=frames, truth=truth, ir=ir))
    return tmp_path / "d"


@pytest.fixture
def highway_dataset(tmp_path):
    cam = CameraSpec(name="front", kind="rgb", position_m=(0.0, 1.5, 1.3), width=64, height=48, hfov_deg=60.0)
    rig = Rig(name="h", camera=(cam,), radar=(RadarSpec(name="radar", position_m=(0.0, 1.5, 0.5)),))
    bins = np.linspace(0.0, 60.0, 400)
    frames, scans, truth = [], [], []
    for k in range(3):
        t = 0.3 * k
        frames.append(CameraFrame(t, "front", np.full((48, 64, 3), 120, np.uint8), K, OPT,
                                  detections=(Detection(BOX, 1.0, "car"),)))
        prof = np.full(400, 1e-3)
        prof[200] = 1.0
        scans.append(RadarScan(t, "radar", bins, prof, (RadarDetection(bins[200], 1.0),)))
        truth.append(_truth(t, k, "front", radar=RadarTruth(range_m=float(bins[200]), returns=True)))
    (tmp_path / "h").mkdir()
    write_dataset_files(tmp_path / "h", DatasetContents(rig=rig, seed=0, camera=frames, radar=scans, truth=truth))
    return tmp_path / "h"


def test_rgbd_frames_show_boxes_depth_and_the_ir_plot(rgbd_dataset):
    data = V.load_view(rgbd_dataset)
    assert data.count == 6 and data.camera == "kinect" and set(data.ir) == {"ir0"}
    f = list(data.frames())[3]
    img = V.compose(data, f, {}, 4.5)
    s = V.PANEL_W / 64
    assert img.shape == (48 * s + V.PLOT_H, 2 * V.PANEL_W, 3)
    # the visible part's thick green box on its left edge, the depth half colour-mapped, invalid depth black
    assert tuple(img[int(25 * s), int(20 * s)]) == (0, 200, 0)
    assert img[int(25 * s), V.PANEL_W + int(30 * s)].max() > 100 and img[int(25 * s), V.PANEL_W + 2].max() == 0
    plot = img[int(48 * s):]
    assert (np.abs(plot.astype(int) - V.IR_COLORS[0][::-1]).max(axis=-1) <= 30).sum() > 20  # the IR series


def test_highway_frames_show_the_radar_profile_and_returns(highway_dataset, tmp_path, capsys):
    data = V.load_view(highway_dataset)
    assert data.count == 3 and not data.ir and data.radar_truth
    img = V.compose(data, next(data.frames()), {}, 4.5)
    plot = img[-V.PLOT_H:]
    assert (np.all(plot == (0, 0, 255), axis=-1)).sum() >= 9  # the CFAR return's red dot
    status, out, _ = run_cli(["view", highway_dataset, "--out", tmp_path / "h.mp4", "--json", "--quiet"], capsys)
    assert status == 0 and json.loads(out)["frames"] == 3
    assert cv2.imread(str(tmp_path / "h.png")).shape[1] == 3 * V.PANEL_W // 2


def test_view_input_errors(highway_dataset, tmp_path, capsys):
    status, _, err = run_cli(["view", highway_dataset, "--out", tmp_path / "h.avi"], capsys)
    assert status == 2 and "mp4" in err
    status, _, err = run_cli(["view", highway_dataset, "--out", tmp_path / "h.mp4", "--camera", "rear"], capsys)
    assert status == 2 and "no image stream 'rear'; have: front" in err
    bad = tmp_path / "t.json"
    bad.write_text(json.dumps({"per_frame": {"other": {}}}))
    status, _, err = run_cli(["view", highway_dataset, "--out", tmp_path / "h.mp4", "--tracks", bad], capsys)
    assert status == 2 and "no tracks of sequence" in err and not (tmp_path / "h.mp4").exists()
