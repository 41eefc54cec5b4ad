"""``depthfusion track`` on an RGB-D dataset directory and on a Princeton sequence: the experiment's scoring,
the start frame of a target that appears later, and bad input (one line, exit 2).

The datasets are the numpy x-z scene (:mod:`sim.synthetic.xz_scene`, no rendering) written in the dataset
layout at half the Kinect's resolution (256 x 212), so they take a second to make and to track.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import run_cli

METRICS = ("success", "auc", "precision", "hidden_frames", "hidden_frames_correct", "switches",
           "frames_on_occluder", "rmse_m", "rmse_px", "frames")


def _intrinsics():
    import math

    from sensors.records import CameraIntrinsics

    return CameraIntrinsics.from_fov(256, 212, math.radians(70.6), math.radians(60.0))


def _crossing_scene():
    """44 frames: the target walks left to right, an occluder passes in front of it (fully hidden mid-way)."""
    from sim.synthetic.xz_scene import SynthPerson, render_scene

    people = [SynthPerson("target", x0=-0.9, z0=2.5, vx=0.9),
              SynthPerson("occluder", x0=0.7, z0=1.6, vx=-0.6, shirt=(40, 160, 60), trousers=(90, 70, 40))]
    return render_scene(people, 44, rng=np.random.default_rng(0), intrinsics=_intrinsics())


def _write(path, frames, truth):
    from sensors.formats.dataset import DatasetContents, write_dataset_files
    from sensors.rig import CameraSpec, Rig

    k = frames[0].intrinsics
    rig = Rig(name="synthetic", camera=(CameraSpec(name="kinect", kind="rgbd", position_m=(0.0, 0.0, 0.8),
                                                   width=k.width, height=k.height),))
    path.mkdir()
    write_dataset_files(path, DatasetContents(rig=rig, seed=0, truth=[g for t in truth for g in t], rgbd=frames))
    return path


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    frames, truth = _crossing_scene()
    return _write(tmp_path_factory.mktemp("trk") / "crossing", frames, truth), truth


@pytest.fixture(scope="module")
def late(tmp_path_factory):
    """24 frames: the target walks out from behind a static panel, so it is hidden at first."""
    from sim.synthetic.xz_scene import SynthPerson, render_scene

    people = [SynthPerson("target", x0=-0.45, z0=3.0, vx=1.0),
              SynthPerson("panel", x0=-0.35, z0=1.4, width_m=0.7, height_m=2.5, shirt=(60, 160, 60),
                          trousers=(60, 160, 60))]
    frames, truth = render_scene(people, 24, rng=np.random.default_rng(1), intrinsics=_intrinsics())
    return _write(tmp_path_factory.mktemp("trk") / "late", frames, truth), truth


def test_track_on_a_dataset_scores_as_the_experiment(crossing, capsys):
    """The command on the dataset directory gives exactly the experiment's figures on the same frames."""
    from scenarios.experiments.xz_occlusion.data import load_sequence
    from scenarios.experiments.xz_occlusion.scoring import run_tracker

    ds, truth = crossing
    fr, tr = load_sequence(ds)
    exp = run_tracker("xz", fr, tr, 0)
    status, out, err = run_cli(["track", ds, "--json", "--init-frame", exp["start_frame"]], capsys)
    assert status == 0, err
    res = json.loads(out)
    assert {k: res[k] for k in METRICS} == {k: exp[k] for k in METRICS}
    assert res["boxes"] == exp["boxes"] and res["status"] == exp["status"]
    # the occluder hides the target for some frames: the Princeton rule and the switch count are exercised
    hidden = sum(t[0].image.visible_fraction < 0.1 for t in truth[exp["start_frame"] + 1:])
    assert res["hidden_frames"] == hidden > 0
    assert res["rmse_m"] is not None and res["switches"] is not None
    # here the target is in plain view from frame 0: the command's own start rule agrees with the experiment's
    assert exp["start_frame"] == 0


def test_a_target_that_appears_later_starts_when_half_visible(late, capsys):
    ds, truth = late
    vf = [t[0].image.visible_fraction for t in truth]
    want = next(k for k, v in enumerate(vf) if v >= 0.5)
    assert want > 0 and vf[0] < 0.5                        # the scene does what the test needs
    status, out, err = run_cli(["track", ds, "--json"], capsys)
    assert status == 0, err
    res = json.loads(out)
    assert res["init_frame"] == want and res["init_visible_fraction"] >= 0.5
    assert res["init_box"] == pytest.approx(truth[want][0].image.box_xyxy)
    assert res["init_box_source"] == "ground truth" and len(res["boxes"]) == res["frames"] == 23 - want
    # a chosen frame is honoured
    status, out, _ = run_cli(["track", ds, "--json", "--init-frame", want + 3], capsys)
    assert status == 0 and json.loads(out)["init_frame"] == want + 3
    status, out, _ = run_cli(["track", ds], capsys)
    lines = out.strip().splitlines()
    assert status == 0 and lines[-3].startswith(f"started on frame {want} ")
    assert f"success {res['success']:.3f}" in lines[-1] and "hidden frames answered correctly" in lines[-1]
    assert "RMSE x-z" in lines[-1] and "switches to an occluder" in lines[-1]


def test_a_target_never_half_visible_and_an_init_frame_out_of_range_exit_2(late, capsys):
    ds, truth = late
    vf = [t[0].image.visible_fraction for t in truth]
    first = next(k for k, v in enumerate(vf) if v >= 0.5)
    status, _, err = run_cli(["track", ds, "--max-frames", first], capsys)     # cut before it shows
    assert status == 2 and "never at least 50% visible" in err and len(err.strip().splitlines()) == 1
    for bad in ("23", "500"):
        status, _, err = run_cli(["track", ds, "--init-frame", bad], capsys)
        assert status == 2 and "--init-frame: expected a frame 0..22" in err and len(err.strip().splitlines()) == 1


def test_princeton_sequence(tmp_path, capsys):
    """A PTB sequence: starts on init.txt (or --init-frame's ground truth) and reports hidden frames; it says
    nothing of occluders or x-z, so those are null, not zero."""
    from sensors.formats.ptb import write_ptb

    frames, truth = _crossing_scene()
    boxes = [t[0].image.visible_box_xyxy if t[0].image.visible_fraction >= 0.1 else None for t in truth]
    seq = write_ptb(tmp_path / "crossing", frames, boxes)
    status, out, err = run_cli(["track", seq, "--json"], capsys)
    assert status == 0, err
    res = json.loads(out)
    assert res["init_frame"] == 0 and res["init_box_source"] == "init.txt" and res["frames"] == 43
    assert res["hidden_frames"] == sum(b is None for b in boxes[1:]) > 0
    assert res["switches"] is None and res["rmse_m"] is None and res["rmse_px"] > 0
    assert res["success"] >= 0.85
    status, out, _ = run_cli(["track", seq, "--json", "--init-frame", 5], capsys)
    res = json.loads(out)
    assert status == 0 and res["init_frame"] == 5 and res["frames"] == 38
    assert res["init_box"] == pytest.approx(boxes[5], abs=0.5)
    status, out, _ = run_cli(["track", seq], capsys)
    assert status == 0 and "switches to an occluder n/a" in out.splitlines()[-1]


def test_bad_input_is_one_line_and_exit_2(crossing, tmp_path, capsys):
    import shutil

    ds, _ = crossing
    cases = [([tmp_path], "not a dataset (no manifest.json) nor a Princeton sequence"),
             ([tmp_path / "nope"], "it does not exist"),
             ([ds, "--target", "nobody"], "no object 'nobody' in the ground truth; have: occluder, target"),
             ([ds, "--tracker", "ir_camera"], "has no colour-camera stream"),
             ([ds, "--init-box", "10,10,5,20"], "--init-box: expected x0,y0,x1,y1 with x1 > x0"),
             ([ds, "--init-box", "300,10,400,100"], "lies outside the 256x212 image")]
    copy = tmp_path / "copy"
    shutil.copytree(ds, copy)
    png = sorted((copy / "rgbd" / "kinect").rglob("*.png"))[5]
    png.unlink()
    cases.append(([copy], png.name))
    for argv, message in cases:
        status, _, err = run_cli(["track", *argv], capsys)
        assert status == 2 and message in err, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_dataset_without_truth_is_tracked_from_a_given_box_and_not_scored(crossing, tmp_path, capsys):
    import shutil

    ds, truth = crossing
    copy = tmp_path / "no_truth"
    shutil.copytree(ds, copy)
    (copy / "groundtruth.csv").write_text((ds / "groundtruth.csv").read_text().splitlines()[0] + "\n")
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["counts"]["groundtruth"] = 0
    (copy / "manifest.json").write_text(json.dumps(manifest))
    status, _, err = run_cli(["track", copy], capsys)
    assert status == 2 and "give --init-box" in err
    box = truth[0][0].image.box_xyxy
    status, out, err = run_cli(["track", copy, "--init-box", ",".join(str(v) for v in box), "--max-frames", 6,
                                "--json"], capsys)
    assert status == 0, err
    res = json.loads(out)
    assert res["init_frame"] == 0 and res["init_box_source"] == "--init-box" and not res["scored"]
    assert res["success"] is None and len(res["boxes"]) == 5 and all(b is not None for b in res["boxes"])
