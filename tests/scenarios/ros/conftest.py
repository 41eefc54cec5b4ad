"""Tiny datasets of the three kinds (IR, RGB-D, highway) for the rosbag tests, and a record comparison."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sensors import Dataset
from sensors.atomic import atomic_dir
from sensors.formats.dataset import DatasetContents, write_dataset_files
from sensors.formats.rgbd import mm_to_depth
from sensors.records import (CameraFrame, Detection, GroundTruth, ImageTruth, RadarDetection, RadarScan,
                             RadarTruth, RGBDFrame)
from sensors.rig import CameraSpec, RadarSpec, Rig


def _write(path, contents):
    with atomic_dir(path) as tmp:
        write_dataset_files(tmp, contents)
    return path


@pytest.fixture(scope="package")
def ir_dataset(tmp_path_factory):
    """scenarios/ir/away.toml simulated at its own seed, as `depthfusion generate` writes it."""
    from scenarios import DATA_DIR
    from scenarios.datasets.generate import generate

    return generate(DATA_DIR / "ir" / "away.toml", tmp_path_factory.mktemp("ir") / "away", progress=False)


def _truth(t, k, camera, **kw):
    return GroundTruth(t=t, object_id="target", cls="person", position_m=(0.1 * k, 2.0 + 0.01 * k, 0.0),
                       heading_rad=0.3, velocity_mps=(0.5, 0.1, 0.0), size_m=(0.4, 0.4, 1.75),
                       position_rig_m=(0.1 * k, 2.0, 0.0), bbox_min_m=(-0.2, 1.8, 0.0), bbox_max_m=(0.2, 2.2, 1.75),
                       image=ImageTruth(camera=camera, box_xyxy=(1.5, 0.5, 4.5, 5.5), visible_box_xyxy=(1.5, 0.5, 3.5, 5.5),
                                        visible_fraction=0.7, occlusion="partial", in_view=True, visible_pixels=14,
                                        full_pixels=20, depth_m=2.0 + 1e-3 * k, xz_m=(0.1, 2.0)),
                       target=True, frame=k, **kw)


@pytest.fixture(scope="package")
def rgbd_dataset(tmp_path_factory):
    """Six 8x6 RGB-D frames at 30 Hz (random colour; depth in whole mm with invalid pixels) and their truth, the
    rig on a moving platform (one ``platform`` truth row per frame)."""
    rng = np.random.default_rng(4)
    spec = CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 1.0), pitch_deg=-5.0, width=8, height=6)
    rig = Rig(name="tiny-rgbd", camera=(spec,))
    frames, truth = [], []
    for k in range(6):
        t = k / 30.0
        mm = rng.integers(0, 4500, size=(6, 8)).astype(np.uint16)
        mm[0, :3] = 0
        frames.append(RGBDFrame(t=t, sensor="kinect", color=rng.integers(0, 256, (6, 8, 3), dtype=np.uint8),
                                depth_m=mm_to_depth(mm), intrinsics=spec.intrinsics, extrinsics=spec.extrinsics))
        truth.append(_truth(t, k, "kinect"))
        truth.append(GroundTruth(t=t, object_id="platform", cls="robot", position_m=(0.0, 0.1 * k, 0.0),
                                 heading_rad=math.pi / 2 + 0.1 * k, velocity_mps=(0.0, 3.0, 0.0), size_m=(0.6, 0.6, 1.0),
                                 frame=k, extra={"roll_rad": 0.0, "pitch_rad": 0.01}))
    return _write(tmp_path_factory.mktemp("rgbd") / "tiny", DatasetContents(
        rig=rig, seed=7, scenario_text="# tiny\n", rgbd=frames, truth=truth,
        scenario={"scenario": {"name": "tiny-rgbd"}, "platform": {"points_m": [[0.0, 0.0], [0.0, 1.0]]}}))


@pytest.fixture(scope="package")
def highway_dataset(tmp_path_factory):
    """Four 8x6 camera frames with detections, four radar scans (64 bins, CFAR-like returns) and vehicle truth."""
    rng = np.random.default_rng(5)
    cam = CameraSpec(name="front", kind="rgb", position_m=(0.0, 1.0, 1.4), width=8, height=6, hfov_deg=50.0)
    radar = RadarSpec(name="radar", position_m=(0.0, 2.0, 0.5), params={"carrier_hz": 76.5e9})
    rig = Rig(name="tiny-highway", camera=(cam,), radar=(radar,))
    bins = np.arange(64) * 0.15 + 0.075
    frames, scans, truth = [], [], []
    for k in range(4):
        t = 0.1 * k
        dets = () if k == 2 else (Detection((1.0, 1.0, 3.0, 4.0), 0.9, "car"), Detection((4.0, 2.0, 7.5, 5.0), 1.0, "truck"))
        frames.append(CameraFrame(t=t, sensor="front", image=rng.integers(0, 256, (6, 8, 3), dtype=np.uint8),
                                  intrinsics=cam.intrinsics, extrinsics=cam.extrinsics, detections=dets))
        profile = rng.random(64).astype(np.float32).astype(np.float64)
        scans.append(RadarScan(t=t, sensor="radar", range_bins_m=bins, profile=profile,
                               detections=(RadarDetection(bins[10 + k], float(profile[10 + k]) + 1.0),)))
        truth.append(GroundTruth(t=t, object_id="car1", cls="car", position_m=(0.0, 20.0 - k, 0.0), heading_rad=1.5707963267948966,
                                 velocity_mps=(0.0, -10.0, 0.0), size_m=(4.5, 1.8, 1.5),
                                 image=ImageTruth(camera="front", box_xyxy=(1.0, 1.0, 3.0, 4.0), visible_fraction=1.0),
                                 radar=RadarTruth(range_m=18.0 - k, azimuth_rad=0.01, returns=k != 1), lane=1,
                                 staged="lead", frame=k, extra={"note": "x"}))
    return _write(tmp_path_factory.mktemp("hw") / "tiny", DatasetContents(
        rig=rig, seed=11, scenario={"road": {"lanes": 3}}, camera=frames, radar=scans, truth=truth))


def _same(a, b, where: str) -> None:
    assert type(a) is type(b), where
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "t":
            assert abs(x - y) <= 1e-9, f"{where}: t {x!r} vs {y!r}"
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), f"{where}: {f.name}"
        elif isinstance(x, float) and math.isnan(x):
            assert math.isnan(y), f"{where}: {f.name}"
        else:
            assert x == y, f"{where}: {f.name}: {x!r} vs {y!r}"


def assert_same_records(original, imported) -> None:
    """Every stream of two datasets holds equal records (times within 1 ns, arrays bit-identical)."""
    a, b = Dataset(original), Dataset(imported)
    assert a.rig == b.rig
    pairs = [("ir", a.ir_readings(), b.ir_readings()), ("truth", a.ground_truth(), b.ground_truth())]
    assert a.rgbd_sensors() == b.rgbd_sensors() and a.camera_sensors() == b.camera_sensors()
    assert a.radar_sensors() == b.radar_sensors()
    pairs += [(f"rgbd {s}", list(a.rgbd_frames(s)), list(b.rgbd_frames(s))) for s in a.rgbd_sensors()]
    pairs += [(f"camera {s}", list(a.camera_frames(s)), list(b.camera_frames(s))) for s in a.camera_sensors()]
    pairs += [(f"radar {s}", a.radar_scans(s), b.radar_scans(s)) for s in a.radar_sensors()]
    for name, xs, ys in pairs:
        assert len(xs) == len(ys), name
        for i, (x, y) in enumerate(zip(xs, ys)):
            _same(x, y, f"{name}[{i}]")
    for key in ("seed", "scenario_text", "scenario"):
        assert a.manifest[key] == b.manifest[key], key
