"""Princeton RGB-D Tracking Benchmark layout: bit shift, export -> read round trip, bad input."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from scenarios.cli import main
from sensors.formats.dataset import DatasetContents, write_dataset_files
from sensors.errors import InputError
from sensors.formats.ptb import (
    decode_ptb_depth,
    encode_ptb_depth,
    ptb_to_xyxy,
    read_ptb,
    write_ptb,
    xyxy_to_ptb,
)
from sensors.records import CameraIntrinsics, GroundTruth, ImageTruth, Pose, RGBDFrame
from sensors.rig import CameraSpec, Rig

K = CameraIntrinsics.from_fov(48, 40, 1.23, 1.05)


def frames(n=4, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        d = rng.uniform(0.5, 4.5, size=(40, 48)).astype(np.float32)
        d[:3] = 0.0
        c = rng.integers(0, 256, size=(40, 48, 3), dtype=np.uint8)
        out.append(RGBDFrame(t=0.5 + i / 30, sensor="kinect", color=c, depth_m=d, intrinsics=K, extrinsics=Pose()))
    return out


BOXES = [(3.5, 4.5, 20.5, 30.5), (4.5, 4.5, 21.5, 31.5), None, (10.5, 2.5, 15.5, 9.5)]


def test_bit_rotation_is_the_toolkits():
    mm = np.array([0, 1, 1000, 4500, 8191, 8192, 65535], dtype=np.uint16)
    raw = encode_ptb_depth(mm)
    assert raw.dtype == np.uint16
    assert raw.tolist()[:4] == [0, 8, 8000, 36000]  # (d << 3) for d < 8192
    assert raw[5] == ((8192 << 3) & 0xFFFF) | (8192 >> 13) == 1
    # the MATLAB toolkit's read: bitor(bitshift(depth,-3), bitshift(depth,16-3)) in uint16
    toolkit = ((raw.astype(np.uint32) >> 3) | ((raw.astype(np.uint32) << 13) & 0xFFFF)).astype(np.uint16)
    np.testing.assert_array_equal(toolkit, mm)
    allv = np.arange(65536, dtype=np.uint16)
    np.testing.assert_array_equal(decode_ptb_depth(encode_ptb_depth(allv)), allv)


def test_box_conversion():
    assert xyxy_to_ptb((3.5, 4.5, 20.5, 30.5)) == (4.0, 5.0, 17.0, 26.0)
    assert ptb_to_xyxy((4, 5, 17, 26)) == (3.5, 4.5, 20.5, 30.5)
    assert all(math.isnan(v) for v in xyxy_to_ptb(None))
    assert ptb_to_xyxy((math.nan,) * 4) is None


def test_write_read_round_trip(tmp_path):
    fr = frames()
    seq = write_ptb(tmp_path / "bag1", fr, BOXES)
    names = sorted(f.name for f in (seq / "rgb").iterdir())
    assert names[0] == "r-500000-1.png" and len(names) == 4
    assert sorted(f.name for f in (seq / "depth").iterdir())[0] == "d-500000-1.png"
    meta = json.loads((seq / "frames.json").read_text())
    assert {"depthTimestamp", "imageTimestamp", "depthFrameID", "imageFrameID", "K"} <= set(meta)
    assert meta["K"][0][0] == pytest.approx(K.fx) and meta["K"][1][2] == pytest.approx(K.cy)
    assert (seq / "init.txt").read_text().strip() == "4,5,17,26"
    gt_lines = (seq / "bag1.txt").read_text().splitlines()
    assert gt_lines[2] == "NaN,NaN,NaN,NaN" and len(gt_lines) == 4
    # the stored depth carries the circular shift
    raw = cv2.imread(str(seq / "depth" / "d-500000-1.png"), cv2.IMREAD_UNCHANGED)
    mm = np.rint(fr[0].depth_m * 1000).astype(np.uint16)
    np.testing.assert_array_equal(raw, encode_ptb_depth(mm))
    assert not np.array_equal(raw, mm)

    back, init, gt = read_ptb(seq)
    assert len(back) == 4
    assert init == BOXES[0]
    assert gt == BOXES
    for a, b in zip(fr, back):
        assert b.t == pytest.approx(a.t, abs=1e-6)
        np.testing.assert_array_equal(b.color, a.color)
        np.testing.assert_allclose(b.depth_m, a.depth_m, atol=0.0005 + 1e-6)
        assert b.intrinsics.fx == pytest.approx(K.fx) and (b.intrinsics.width, b.intrinsics.height) == (48, 40)
    # relative time and without frames.json (file names only)
    (seq / "frames.json").unlink()
    back2, _, _ = read_ptb(seq, relative_time=True)
    assert [f.t for f in back2] == pytest.approx([i / 30 for i in range(4)], abs=1e-6)


def test_missing_init_is_an_input_error(tmp_path):
    seq = write_ptb(tmp_path / "s", frames(2), BOXES[:2])
    (seq / "init.txt").unlink()
    with pytest.raises(InputError, match=r"init\.txt: file not found"):
        read_ptb(seq)


def test_missing_frame_is_an_input_error(tmp_path):
    seq = write_ptb(tmp_path / "s", frames(3), BOXES[:3])
    (seq / "rgb" / "r-533333-2.png").unlink()
    with pytest.raises(InputError, match=r"r-533333-2\.png: colour file not found"):
        read_ptb(seq)


def test_wrong_image_size_is_an_input_error(tmp_path):
    seq = write_ptb(tmp_path / "s", frames(3), BOXES[:3])
    cv2.imwrite(str(seq / "depth" / "d-566667-3.png"), np.zeros((41, 48), np.uint16))
    with pytest.raises(InputError, match=r"d-566667-3\.png: depth image is 48x41, expected 48x40"):
        read_ptb(seq)


def test_bad_box_line_is_an_input_error(tmp_path):
    seq = write_ptb(tmp_path / "s", frames(2), BOXES[:2])
    (seq / "s.txt").write_text("1,2,3,4\n1,2,three,4\n")
    with pytest.raises(InputError, match=r"s\.txt: line 2"):
        read_ptb(seq)


def test_write_is_atomic(tmp_path):
    seq = write_ptb(tmp_path / "s", frames(2), BOXES[:2])
    before = sorted(p.name for p in seq.rglob("*"))
    with pytest.raises(FileExistsError):
        write_ptb(seq, frames(3), BOXES[:3])
    bad = frames(2)
    bad.append(RGBDFrame(t=9.0, sensor="k", color=np.zeros((10, 10, 3), np.uint8), depth_m=np.zeros((10, 10), np.float32),
                         intrinsics=CameraIntrinsics.from_fov(10, 10, 1.0), extrinsics=Pose()))
    with pytest.raises(InputError):
        write_ptb(seq, bad, [None, None, None], init_box=BOXES[0], overwrite=True)
    assert sorted(p.name for p in seq.rglob("*")) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def _dataset(tmp_path, occluded_first=False):
    fr = frames()
    truth = []
    for i, f in enumerate(fr):
        vis = BOXES[i]
        occ = "full" if vis is None or (occluded_first and i == 0) else "partial"
        for oid in ("target", "occluder"):
            truth.append(GroundTruth(t=f.t, object_id=oid, cls="person", position_m=(0.0, 3.0, 0.0), heading_rad=0.0,
                                     velocity_mps=(0.0, 0.0, 0.0), size_m=(0.3, 0.5, 1.8),
                                     image=ImageTruth(camera="kinect", visible_box_xyxy=tuple(vis) if vis else None,
                                                      box_xyxy=(0.5, 0.5, 30.5, 35.5), occlusion=occ,
                                                      visible_fraction=0.0 if vis is None else 0.7)))
    rig = Rig(name="r", camera=(CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 1.0), width=48, height=40),))
    (tmp_path / "ds").mkdir(parents=True)
    write_dataset_files(tmp_path / "ds", DatasetContents(rig=rig, seed=0, truth=truth, rgbd=fr))
    return tmp_path / "ds", fr


def test_export_command_round_trip(tmp_path, capsys):
    ds, fr = _dataset(tmp_path)
    out = tmp_path / "seq"
    assert main(["export", "ptb", str(ds), "--out", str(out)]) == 0
    assert "4 frames" in capsys.readouterr().out
    back, init, gt = read_ptb(out)
    assert len(back) == len(fr) and init == BOXES[0] and gt == BOXES
    np.testing.assert_allclose(back[3].depth_m, fr[3].depth_m, atol=0.0005 + 1e-6)
    # an existing output is not replaced without --overwrite
    assert main(["export", "ptb", str(ds), "--out", str(out)]) == 2
    assert main(["export", "ptb", str(ds), "--out", str(out), "--overwrite"]) == 0


def test_export_errors_exit_2(tmp_path, capsys):
    ds, _ = _dataset(tmp_path, occluded_first=True)
    assert main(["export", "ptb", str(ds), "--out", str(tmp_path / "seq")]) == 2
    assert "not visible in the first frame" in capsys.readouterr().err
    assert not (tmp_path / "seq").exists()
    assert main(["export", "ptb", str(tmp_path / "nope"), "--out", str(tmp_path / "seq")]) == 2
    ds2, _ = _dataset(tmp_path / "b")
    (ds2 / "rgbd/kinect/color/000001.png").unlink()
    assert main(["export", "ptb", str(ds2), "--out", str(tmp_path / "seq2")]) == 2
    assert "000001.png" in capsys.readouterr().err
    assert not (tmp_path / "seq2").exists()


def test_export_function_is_what_the_command_runs(tmp_path):
    from scenarios.datasets.rgbd import export_ptb

    ds, fr = _dataset(tmp_path)
    n, hidden = export_ptb(ds, tmp_path / "seq")
    assert (n, hidden) == (4, 1)
    _, init, gt = read_ptb(tmp_path / "seq")
    assert init == BOXES[0] and gt == BOXES


def test_track_command_scores_like_the_experiment(tmp_path, capsys):
    """`track` on an exported sequence: the experiment's tracker names, seed default and scores."""
    from scenarios.experiments.xz_occlusion.track import track_ptb
    from sim.synthetic.xz_scene import occlusion_sequence
    from tests.conftest import run_cli

    frames_, truth = occlusion_sequence(8, rng=np.random.default_rng(3))
    seq = write_ptb(tmp_path / "synth", frames_, [t[0].image.box_xyxy for t in truth])
    status, out, _ = run_cli(["track", seq, "--tracker", "xy_color_pf", "--json"], capsys)
    assert status == 0 and json.loads(out) == json.loads(json.dumps(track_ptb(seq, "xy_color_pf", 0)))
    status, _, err = run_cli(["track", seq, "--max-frames", "1"], capsys)
    assert status == 2 and "--max-frames" in err
    status, _, err = run_cli(["track", seq, "--tracker", "nope"], capsys)
    assert status == 2
