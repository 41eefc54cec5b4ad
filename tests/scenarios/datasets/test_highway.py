"""Highway datasets (section 4, scenarios/datasets/highway.py): camera and radar streams on disk, `depthfusion
generate` on a highway scenario, and the result replayed as a source -- the simulator replaced by a recorded log.
(`depthfusion associate` on such a dataset: tests/scenarios/cli/test_associate.py.)"""

import json

import numpy as np
import pytest

from sensors import CameraIntrinsics, InputError, Pose
from sensors.formats.camera import iter_camera_stream, write_camera_stream
from sensors.formats.dataset import Dataset
from sensors.formats.radar import read_radar_stream, write_radar_stream
from sensors.records import CameraFrame, Detection, GroundTruth, RadarDetection, RadarScan

K = CameraIntrinsics(width=64, height=48, fx=55.0, fy=55.0, cx=31.5, cy=23.5)


def _frames():
    rng = np.random.default_rng(0)
    return [CameraFrame(t=0.1 * i, sensor="front", image=rng.integers(0, 255, (48, 64, 3), dtype=np.uint8),
                        intrinsics=K, extrinsics=Pose(),
                        detections=tuple(Detection((1.0 + j, 2.0, 10.5 + j, 20.25), 0.9, "car") for j in range(i)))
            for i in range(3)]


def _scans():
    bins = np.arange(0.0, 10.0, 0.075)
    rng = np.random.default_rng(1)
    return [RadarScan(t=0.05 * i, sensor="radar", range_bins_m=bins, profile=rng.random(bins.size),
                      detections=tuple(RadarDetection(2.0 + i, 10.0 * (i + 1)) for _ in range(i)))
            for i in range(3)]


def test_camera_stream_round_trip(tmp_path):
    frames = _frames()
    entry = write_camera_stream(tmp_path, "front", frames)
    assert entry["count"] == 3 and entry["detections"]
    back = list(iter_camera_stream(tmp_path, "front", entry))
    for a, b in zip(frames, back):
        assert a.t == b.t and np.array_equal(a.image, b.image) and a.detections == b.detections
        assert b.intrinsics == K
    assert back[0].detections == ()  # a frame with no row has no detections (not None: the detector ran)


def test_radar_stream_round_trip(tmp_path):
    scans = _scans()
    entry = write_radar_stream(tmp_path, "radar", scans)
    back = read_radar_stream(tmp_path, "radar", entry)
    for a, b in zip(scans, back):
        assert a.t == b.t and a.detections == b.detections
        assert np.allclose(a.profile, b.profile, rtol=1e-6) and np.array_equal(a.range_bins_m, b.range_bins_m)


def _edit(path, old, new):
    path.write_text(path.read_text().replace(old, new, 1))


def test_bad_radar_files_are_one_line_errors(tmp_path):
    entry = write_radar_stream(tmp_path, "radar", _scans())
    det = tmp_path / entry["detections"]
    good = det.read_text()
    _edit(det, ",3.0,", ",nan,")
    with pytest.raises(InputError, match=r"detections.csv: line 2: range_m: expected a finite range"):
        read_radar_stream(tmp_path, "radar", entry)
    det.write_text(good.replace("scan,t,range_m,amplitude", "scan,t,rng,amplitude"))
    with pytest.raises(InputError, match="missing column 'range_m'"):
        read_radar_stream(tmp_path, "radar", entry)
    det.write_text(good.replace("\n2,", "\n7,", 1))
    with pytest.raises(InputError, match="scan 7 is not in the radar index"):
        read_radar_stream(tmp_path, "radar", entry)
    det.write_text(good)
    np.save(tmp_path / entry["profiles"], np.zeros((2, 5), dtype=np.float32))
    with pytest.raises(InputError, match=r"expected shape \(3, 134\)"):
        read_radar_stream(tmp_path, "radar", entry)
    prof = np.zeros((3, 134), dtype=np.float32)
    prof[1, 4] = np.nan
    np.save(tmp_path / entry["profiles"], prof)
    with pytest.raises(InputError, match="scan 1: profile has NaN"):
        read_radar_stream(tmp_path, "radar", entry)


def test_bad_camera_files_are_one_line_errors(tmp_path):
    entry = write_camera_stream(tmp_path, "front", _frames())
    det = tmp_path / entry["detections"]
    good = det.read_text()
    _edit(det, "10.5", "0.5")  # x1 < x0
    with pytest.raises(InputError, match="line 2: expected x1 > x0"):
        list(iter_camera_stream(tmp_path, "front", entry))
    det.write_text(good.replace("\n2,", "\n9,", 1))
    with pytest.raises(InputError, match="frame 9 is not in the camera index"):
        list(iter_camera_stream(tmp_path, "front", entry))
    det.write_text(good)
    (tmp_path / "camera/front/color/000001.png").unlink()
    with pytest.raises(InputError, match="000001.png: colour file not found"):
        list(iter_camera_stream(tmp_path, "front", entry))


@pytest.fixture(scope="module")
def highway_dataset(tmp_path_factory):
    from scenarios.datasets.generate import generate

    root = tmp_path_factory.mktemp("hw")
    scn = "scenarios/highway/mixed_cars_trucks.toml"
    from tests.conftest import REPO

    for name in ("a", "b"):
        generate(REPO / scn, root / name, seed=3, timestamp=False)
    return root


def test_highway_generate_is_deterministic_and_complete(highway_dataset):
    a, b = highway_dataset / "a", highway_dataset / "b"
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert {"groundtruth.csv", "manifest.json"} <= {str(f) for f in files}
    assert any(str(f).startswith("camera/front/color/") for f in files)
    assert any(str(f).endswith("radar/radar/profiles.npy") for f in files)
    for f in files:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    m = json.loads((a / "manifest.json").read_text())
    assert m["counts"]["camera"]["front"] == m["counts"]["radar"]["radar"] >= 2


def test_highway_dataset_replays_as_a_source(highway_dataset):
    ds = Dataset(highway_dataset / "a")
    ds.reset()
    kinds = set()
    while (tick := ds.step()) is not None:
        kinds |= {type(r).__name__ for r in tick}
        assert len({r.t for r in tick}) == 1
    assert {"GroundTruth", "CameraFrame", "RadarScan"} <= kinds
    truth = ds.ground_truth()
    assert all(isinstance(g, GroundTruth) and g.radar is not None and g.radar.range_m is not None for g in truth)
    scan = ds.radar_scans()[0]
    # every returning vehicle in the beam has a CFAR return within two range cells of its true range
    ranges = np.array([d.range_m for d in scan.detections])
    for g in [g for g in truth if g.t == scan.t and g.radar.returns and g.radar.range_m < 100]:
        assert np.min(np.abs(ranges - g.radar.range_m)) < 0.3, g.object_id
